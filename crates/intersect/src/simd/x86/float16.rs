//! Sixteen f32 lanes in one AVX-512 register, and their mask: what the AVX-512 leaf test runs
//! 8 rays against 2 triangles with. Each operation is the one AVX-512 instruction doing what
//! [`f32x8`]'s does on 8 lanes, so every lane gets the same bits at either width.
//!
//! Every method is `#[inline(always)]` without a `#[target_feature]` of its own; they are
//! used only inside functions compiled with `isa::AVX512_FEATURES`, which run only where the
//! CPU has them (`isa::avx512`).

use super::f32x8;
use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Sixteen f32 lanes, 64 bytes.
#[allow(non_camel_case_types)]
#[derive(Clone, Copy)]
#[repr(transparent)]
pub struct f32x16(__m512);

/// Which lanes of 8 [`f32x16::pick`] takes: `i` into lanes 0–7, `j` into lanes 8–15.
#[derive(Clone, Copy)]
pub struct Pick16(__m512i);

impl Pick16 {
    /// Lanes `i` and `j` (each below 8).
    #[inline(always)]
    pub fn new(i: usize, j: usize) -> Self {
        debug_assert!(i < 8 && j < 8);
        // SAFETY: see the module documentation.
        Pick16(unsafe { _mm512_mask_blend_epi32(0xff00, _mm512_set1_epi32(i as i32), _mm512_set1_epi32(j as i32)) })
    }
}

/// One flag per lane of an [`f32x16`]: bit i is lane i (an AVX-512 mask register).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mask16(pub u16);

impl std::fmt::Debug for f32x16 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "f32x16({:?})", self.to_array())
    }
}

/// A comparison with the predicate `$p` as one `vcmpps` into a mask register.
macro_rules! compare {
    ($($name:ident => $p:ident;)*) => {
        $(
            #[inline(always)]
            pub fn $name(self, o: Self) -> Mask16 {
                // SAFETY: see the module documentation.
                Mask16(unsafe { _mm512_cmp_ps_mask::<$p>(self.0, o.0) })
            }
        )*
    };
}

impl f32x16 {
    #[inline(always)]
    pub const fn new(lanes: [f32; 16]) -> Self {
        // SAFETY: same size, any bits valid; a plain copy.
        f32x16(unsafe { std::mem::transmute::<[f32; 16], __m512>(lanes) })
    }

    #[inline(always)]
    pub const fn splat(x: f32) -> Self {
        f32x16::new([x; 16])
    }

    #[inline(always)]
    pub const fn to_array(self) -> [f32; 16] {
        // SAFETY: same size, any bits valid.
        unsafe { std::mem::transmute::<__m512, [f32; 16]>(self.0) }
    }

    /// Lanes 0–7 from `lo`, 8–15 from `hi`.
    #[inline(always)]
    pub fn from_halves(lo: f32x8, hi: f32x8) -> Self {
        // SAFETY: see the module documentation.
        f32x16(unsafe { _mm512_insertf32x8::<1>(_mm512_castps256_ps512(lo.0), hi.0) })
    }

    /// Lane `i` of `row` in lanes 0–7 and lane `j` in lanes 8–15 (`pick = Pick16::new(i, j)`):
    /// one load and one `vpermps`.
    #[inline(always)]
    pub fn pick(row: &[f32; 8], pick: Pick16) -> Self {
        // SAFETY: see the module documentation; the load reads the 8 floats of `row`, and the
        // indices (below 8) read only them, never the undefined upper half.
        f32x16(unsafe { _mm512_permutexvar_ps(pick.0, _mm512_castps256_ps512(_mm256_loadu_ps(row.as_ptr()))) })
    }

    /// `v` in both halves.
    #[inline(always)]
    pub fn twice(v: f32x8) -> Self {
        f32x16::from_halves(v, v)
    }

    /// Lanes 0–7.
    #[inline(always)]
    pub fn lo(self) -> f32x8 {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm512_castps512_ps256(self.0) })
    }

    /// Lanes 8–15.
    #[inline(always)]
    pub fn hi(self) -> f32x8 {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm512_extractf32x8_ps::<1>(self.0) })
    }

    compare! {
        simd_lt => _CMP_LT_OQ;
        simd_le => _CMP_LE_OQ;
        simd_gt => _CMP_GT_OQ;
        simd_ge => _CMP_GE_OQ;
        simd_eq => _CMP_EQ_OQ;
    }

    /// Lanes neither infinite nor NaN (the exponent bits not all ones), as [`f32x8::is_finite`].
    #[inline(always)]
    pub fn is_finite(self) -> Mask16 {
        // SAFETY: see the module documentation.
        unsafe {
            let exp = _mm512_set1_epi32(0x7f80_0000);
            let e = _mm512_and_si512(_mm512_castps_si512(self.0), exp);
            Mask16(_mm512_cmpneq_epi32_mask(e, exp))
        }
    }

    #[inline(always)]
    pub fn mul_add(self, a: Self, b: Self) -> Self {
        // SAFETY: see the module documentation.
        f32x16(unsafe { _mm512_fmadd_ps(self.0, a.0, b.0) })
    }
}

impl Mask16 {
    /// Per lane `t` where set, else `f` (`vblendmps`).
    #[inline(always)]
    pub fn select(self, t: f32x16, f: f32x16) -> f32x16 {
        // SAFETY: see the module documentation.
        f32x16(unsafe { _mm512_mask_blend_ps(self.0, f.0, t.0) })
    }

    #[inline(always)]
    pub fn bits(self) -> u32 {
        u32::from(self.0)
    }

    /// The mask of 8 lanes `bits` (bit i: lane i) in both halves.
    #[inline(always)]
    pub fn twice(bits: u32) -> Mask16 {
        Mask16(((bits & 0xff) | (bits & 0xff) << 8) as u16)
    }

    /// Lanes 0–7 as an [`f32x8`] mask (all ones or zeros per lane, `vpmovm2d`).
    #[inline(always)]
    pub fn lo(self) -> f32x8 {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_castsi256_ps(_mm256_movm_epi32(self.0 as u8)) })
    }

    /// Lanes 8–15 as an [`f32x8`] mask.
    #[inline(always)]
    pub fn hi(self) -> f32x8 {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_castsi256_ps(_mm256_movm_epi32((self.0 >> 8) as u8)) })
    }
}

/// `impl $Op for f32x16` as one intrinsic.
macro_rules! op {
    ($Op:ident $op:ident => $intr:ident) => {
        impl $Op for f32x16 {
            type Output = f32x16;
            #[inline(always)]
            fn $op(self, o: f32x16) -> f32x16 {
                // SAFETY: see the module documentation.
                f32x16(unsafe { $intr(self.0, o.0) })
            }
        }
    };
}

op!(Add add => _mm512_add_ps);
op!(Sub sub => _mm512_sub_ps);
op!(Mul mul => _mm512_mul_ps);
op!(Div div => _mm512_div_ps);

impl Neg for f32x16 {
    type Output = f32x16;
    /// The sign bit flipped, as [`f32x8`]'s.
    #[inline(always)]
    fn neg(self) -> f32x16 {
        // SAFETY: see the module documentation.
        f32x16(unsafe {
            _mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(self.0), _mm512_set1_epi32(i32::MIN)))
        })
    }
}

macro_rules! mask_op {
    ($Op:ident $op:ident $sym:tt) => {
        impl $Op for Mask16 {
            type Output = Mask16;
            #[inline(always)]
            fn $op(self, o: Mask16) -> Mask16 {
                Mask16(self.0 $sym o.0)
            }
        }
    };
}

mask_op!(BitAnd bitand &);
mask_op!(BitOr bitor |);

impl Not for Mask16 {
    type Output = Mask16;
    #[inline(always)]
    fn not(self) -> Mask16 {
        Mask16(!self.0)
    }
}
