//! Eight i32 or u32 lanes in one AVX register (AVX2 integer instructions), with the same
//! meaning and bits as wide's AVX2 path; see [`super::f32x8`] for how they are compiled.

use super::f32x8;
use std::arch::x86_64::*;
use std::ops::{
    Add, AddAssign, BitAnd, BitAndAssign, BitOr, BitOrAssign, BitXor, BitXorAssign, Mul, Not, Shl, Shr, Sub, SubAssign,
};

/// Eight i32 lanes.
#[allow(non_camel_case_types)]
#[derive(Clone, Copy)]
#[repr(transparent)]
pub struct i32x8(pub(crate) __m256i);

/// Eight u32 lanes.
#[allow(non_camel_case_types)]
#[derive(Clone, Copy)]
#[repr(transparent)]
pub struct u32x8(pub(crate) __m256i);

/// What the two lane types share: constructors, arrays, bitwise and wrapping arithmetic,
/// equality masks.
macro_rules! int8 {
    ($T:ident, $E:ty) => {
        // SAFETY: 32 bytes of plain data, no padding; any bits are a valid value.
        unsafe impl bytemuck::Zeroable for $T {}
        // SAFETY: as above; Copy, 'static, repr(transparent) over __m256i.
        unsafe impl bytemuck::Pod for $T {}

        impl Default for $T {
            #[inline(always)]
            fn default() -> Self {
                $T::ZERO
            }
        }

        impl PartialEq for $T {
            #[inline(always)]
            fn eq(&self, o: &Self) -> bool {
                self.to_array() == o.to_array()
            }
        }

        impl Eq for $T {}

        impl std::fmt::Debug for $T {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}({:?})", stringify!($T), self.to_array())
            }
        }

        impl $T {
            pub const ZERO: $T = $T::splat(0);
            pub const ONE: $T = $T::splat(1);

            #[inline(always)]
            pub const fn new(lanes: [$E; 8]) -> Self {
                // SAFETY: same size, any bits valid; a plain copy, no AVX instruction.
                $T(unsafe { std::mem::transmute::<[$E; 8], __m256i>(lanes) })
            }

            #[inline(always)]
            pub const fn splat(x: $E) -> Self {
                $T::new([x; 8])
            }

            #[inline(always)]
            pub const fn to_array(self) -> [$E; 8] {
                // SAFETY: same size, any bits valid.
                unsafe { std::mem::transmute::<__m256i, [$E; 8]>(self.0) }
            }

            #[inline(always)]
            pub const fn as_array(&self) -> &[$E; 8] {
                // SAFETY: repr(transparent) over 32 bytes; the array needs less alignment.
                unsafe { &*(self as *const $T as *const [$E; 8]) }
            }

            #[inline(always)]
            pub fn as_mut_array(&mut self) -> &mut [$E; 8] {
                // SAFETY: as `as_array`; any bits written are a valid value.
                unsafe { &mut *(self as *mut $T as *mut [$E; 8]) }
            }

            /// Lanes equal: all ones, else zero.
            #[inline(always)]
            pub fn simd_eq(self, o: Self) -> Self {
                // SAFETY: see the module documentation of `f32x8`.
                $T(unsafe { _mm256_cmpeq_epi32(self.0, o.0) })
            }

            /// Per lane `t` where this mask lane's sign bit is set, else `f` (`vblendvps`).
            #[inline(always)]
            pub fn select(self, t: Self, f: Self) -> Self {
                // SAFETY: see the module documentation of `f32x8`.
                unsafe {
                    $T(_mm256_castps_si256(_mm256_blendv_ps(
                        _mm256_castsi256_ps(f.0),
                        _mm256_castsi256_ps(t.0),
                        _mm256_castsi256_ps(self.0),
                    )))
                }
            }

            /// Per lane `t` where this mask lane's sign bit is set, else `f`.
            #[inline(always)]
            pub fn blend(self, t: Self, f: Self) -> Self {
                self.select(t, f)
            }

            /// Bit i: the sign bit of lane i.
            #[inline(always)]
            pub fn to_bitmask(self) -> u32 {
                // SAFETY: see the module documentation of `f32x8`.
                unsafe { _mm256_movemask_ps(_mm256_castsi256_ps(self.0)) as u32 }
            }

            #[inline(always)]
            pub fn any(self) -> bool {
                self.to_bitmask() != 0
            }

            #[inline(always)]
            pub fn all(self) -> bool {
                self.to_bitmask() == 0xff
            }

            #[inline(always)]
            pub fn none(self) -> bool {
                self.to_bitmask() == 0
            }
        }

        impl From<[$E; 8]> for $T {
            #[inline(always)]
            fn from(a: [$E; 8]) -> Self {
                $T::new(a)
            }
        }

        impl From<$E> for $T {
            #[inline(always)]
            fn from(x: $E) -> Self {
                $T::splat(x)
            }
        }

        impl From<$T> for [$E; 8] {
            #[inline(always)]
            fn from(v: $T) -> Self {
                v.to_array()
            }
        }

        int_op!($T, Add add AddAssign add_assign => _mm256_add_epi32);
        int_op!($T, Sub sub SubAssign sub_assign => _mm256_sub_epi32);
        int_op!($T, BitAnd bitand BitAndAssign bitand_assign => _mm256_and_si256);
        int_op!($T, BitOr bitor BitOrAssign bitor_assign => _mm256_or_si256);
        int_op!($T, BitXor bitxor BitXorAssign bitxor_assign => _mm256_xor_si256);

        impl Mul for $T {
            type Output = $T;
            /// The low 32 bits of each product (wrapping).
            #[inline(always)]
            fn mul(self, o: $T) -> $T {
                // SAFETY: see the module documentation of `f32x8`.
                $T(unsafe { _mm256_mullo_epi32(self.0, o.0) })
            }
        }

        impl Not for $T {
            type Output = $T;
            #[inline(always)]
            fn not(self) -> $T {
                self ^ $T::splat(!0)
            }
        }

        impl Shl<u32> for $T {
            type Output = $T;
            /// Every lane shifted left by `n` (0 for n ≥ 32).
            #[inline(always)]
            fn shl(self, n: u32) -> $T {
                // SAFETY: see the module documentation of `f32x8`.
                $T(unsafe { _mm256_sll_epi32(self.0, _mm_cvtsi32_si128(n as i32)) })
            }
        }
    };
}

/// `impl $Op for $T` as one intrinsic, with the assigning form.
macro_rules! int_op {
    ($T:ident, $Op:ident $op:ident $OpA:ident $opa:ident => $intr:ident) => {
        impl $Op for $T {
            type Output = $T;
            #[inline(always)]
            fn $op(self, o: $T) -> $T {
                // SAFETY: see the module documentation of `f32x8`.
                $T(unsafe { $intr(self.0, o.0) })
            }
        }
        impl $OpA for $T {
            #[inline(always)]
            fn $opa(&mut self, o: $T) {
                *self = $Op::$op(*self, o);
            }
        }
    };
}

int8!(i32x8, i32);
int8!(u32x8, u32);

impl i32x8 {
    /// Lanes where `self > o` (signed).
    #[inline(always)]
    pub fn simd_gt(self, o: Self) -> Self {
        // SAFETY: see the module documentation of `f32x8`.
        i32x8(unsafe { _mm256_cmpgt_epi32(self.0, o.0) })
    }

    /// Lanes where `self < o` (signed).
    #[inline(always)]
    pub fn simd_lt(self, o: Self) -> Self {
        o.simd_gt(self)
    }

    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        // SAFETY: see the module documentation of `f32x8`.
        i32x8(unsafe { _mm256_max_epi32(self.0, o.0) })
    }

    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        // SAFETY: see the module documentation of `f32x8`.
        i32x8(unsafe { _mm256_min_epi32(self.0, o.0) })
    }

    /// Each lane as f32, rounded to nearest (`vcvtdq2ps`).
    #[inline(always)]
    pub fn round_float(self) -> f32x8 {
        // SAFETY: see the module documentation of `f32x8`.
        f32x8(unsafe { _mm256_cvtepi32_ps(self.0) })
    }
}

impl Shr<u32> for i32x8 {
    type Output = i32x8;
    /// Every lane shifted right by `n`, the sign copied in (all sign for n ≥ 32).
    #[inline(always)]
    fn shr(self, n: u32) -> i32x8 {
        // SAFETY: see the module documentation of `f32x8`.
        i32x8(unsafe { _mm256_sra_epi32(self.0, _mm_cvtsi32_si128(n as i32)) })
    }
}

impl u32x8 {
    /// Lanes where `self > o` (unsigned: the sign bits flipped, then a signed compare).
    #[inline(always)]
    pub fn simd_gt(self, o: Self) -> Self {
        let high = u32x8::splat(1 << 31);
        // SAFETY: see the module documentation of `f32x8`.
        u32x8(unsafe { _mm256_cmpgt_epi32((self ^ high).0, (o ^ high).0) })
    }

    /// Lanes where `self < o` (unsigned).
    #[inline(always)]
    pub fn simd_lt(self, o: Self) -> Self {
        o.simd_gt(self)
    }

    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        // SAFETY: see the module documentation of `f32x8`.
        u32x8(unsafe { _mm256_max_epu32(self.0, o.0) })
    }

    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        // SAFETY: see the module documentation of `f32x8`.
        u32x8(unsafe { _mm256_min_epu32(self.0, o.0) })
    }
}

impl Shr<u32> for u32x8 {
    type Output = u32x8;
    /// Every lane shifted right by `n`, zeros shifted in (0 for n ≥ 32).
    #[inline(always)]
    fn shr(self, n: u32) -> u32x8 {
        // SAFETY: see the module documentation of `f32x8`.
        u32x8(unsafe { _mm256_srl_epi32(self.0, _mm_cvtsi32_si128(n as i32)) })
    }
}
