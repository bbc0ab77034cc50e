//! The eight-lane vectors every kernel, traversal and shading stage computes with
//! ([`f32x8`], [`i32x8`], [`u32x8`]), and the instruction set they run with ([`isa`]).
//!
//! On x86-64 they are AVX registers with AVX2 instructions (`x86`), whichever CPU octoray was
//! compiled on: the functions that do the work carry `#[target_feature]` (see [`isa`]), so no
//! compiler flag is needed, by octoray or by a crate that depends on it. Elsewhere they are
//! wide's vectors for the architecture.

pub mod isa;
#[cfg(target_arch = "x86_64")]
mod x86;

#[cfg(not(target_arch = "x86_64"))]
pub use wide::{f32x8, i32x8, u32x8};
#[cfg(target_arch = "x86_64")]
pub use x86::{f32x8, i32x8, u32x8};

/// The columns of the 8×8 matrix whose rows are `rows`: lane j of result i is lane i of row j.
#[inline(always)]
pub fn transpose8(rows: [f32x8; 8]) -> [f32x8; 8] {
    #[cfg(target_arch = "x86_64")]
    {
        f32x8::transpose8(rows)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let a = rows.map(|r| r.to_array());
        std::array::from_fn(|i| f32x8::from(std::array::from_fn::<f32, 8, _>(|j| a[j][i])))
    }
}

/// The lanes whose bits are set in `bits`, in increasing order, one step per set bit: how a
/// mask's lanes are visited everywhere (`for lane in set_lanes(mask.to_bitmask())`).
#[inline(always)]
pub fn set_lanes(mut bits: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (bits != 0).then(|| {
            let lane = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            lane
        })
    })
}
