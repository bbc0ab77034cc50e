//! The eight-lane vectors every kernel, traversal and shading stage computes with
//! ([`f32x8`], [`i32x8`], [`u32x8`]): one place that names them, so the rest of octoray does
//! not depend on how they are implemented.

pub use wide::{f32x8, i32x8, u32x8};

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
