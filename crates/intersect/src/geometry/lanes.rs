//! What the width-generic kernels compute with: a vector of f32 lanes and its mask
//! ([`Lanes`]), and a test's per-lane result ([`LaneHits`]).
//!
//! The triangle tests are written once over [`Lanes`]. They run as 8 lanes (8 rays against one
//! triangle, or one ray against 8) on every CPU, and as 16 lanes (8 rays against 2 triangles)
//! in the AVX-512 leaf test. Each operation is the same IEEE operation in every lane whatever
//! the width, so a lane's bits do not depend on which width computed it.

use super::real::FusedMulAdd;
use crate::simd::f32x8;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// A vector of f32 lanes with the operations the kernels use.
pub trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
where
    Self: FusedMulAdd,
{
    /// One flag per lane, as the comparisons return them.
    type Mask: Copy + BitAnd<Output = Self::Mask> + BitOr<Output = Self::Mask> + Not<Output = Self::Mask>;
    /// The lanes as an array.
    type Array: Copy + AsRef<[f32]> + AsMut<[f32]>;

    fn splat(x: f32) -> Self;
    fn simd_eq(self, o: Self) -> Self::Mask;
    fn simd_lt(self, o: Self) -> Self::Mask;
    fn simd_le(self, o: Self) -> Self::Mask;
    fn simd_gt(self, o: Self) -> Self::Mask;
    fn simd_ge(self, o: Self) -> Self::Mask;
    /// Lanes neither infinite nor NaN.
    fn is_finite(self) -> Self::Mask;
    /// Per lane `t` where `m` is set, else `f`.
    fn select(m: Self::Mask, t: Self, f: Self) -> Self;
    /// Bit i: lane i of `m`.
    fn bits(m: Self::Mask) -> u32;
    fn to_array(self) -> Self::Array;
    fn from_array(a: Self::Array) -> Self;
}

/// A test's result in every lane: where `mask` is set the lane hits at `t` with barycentrics
/// `u`, `v`; elsewhere the values mean nothing.
#[derive(Debug, Clone, Copy)]
pub struct LaneHits<V: Lanes> {
    pub mask: V::Mask,
    pub t: V,
    pub u: V,
    pub v: V,
}

impl<V: Lanes> LaneHits<V> {
    /// No lane hits.
    #[inline(always)]
    pub fn none() -> Self {
        let zero = V::splat(0.0);
        // 0 < 0 holds in no lane.
        LaneHits { mask: zero.simd_lt(zero), t: zero, u: zero, v: zero }
    }
}

impl Lanes for f32x8 {
    type Mask = f32x8;
    type Array = [f32; 8];

    #[inline(always)]
    fn splat(x: f32) -> Self {
        f32x8::splat(x)
    }
    #[inline(always)]
    fn simd_eq(self, o: Self) -> Self {
        f32x8::simd_eq(self, o)
    }
    #[inline(always)]
    fn simd_lt(self, o: Self) -> Self {
        f32x8::simd_lt(self, o)
    }
    #[inline(always)]
    fn simd_le(self, o: Self) -> Self {
        f32x8::simd_le(self, o)
    }
    #[inline(always)]
    fn simd_gt(self, o: Self) -> Self {
        f32x8::simd_gt(self, o)
    }
    #[inline(always)]
    fn simd_ge(self, o: Self) -> Self {
        f32x8::simd_ge(self, o)
    }
    #[inline(always)]
    fn is_finite(self) -> Self {
        f32x8::is_finite(self)
    }
    #[inline(always)]
    fn select(m: Self, t: Self, f: Self) -> Self {
        m.select(t, f)
    }
    #[inline(always)]
    fn bits(m: Self) -> u32 {
        m.to_bitmask()
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 8] {
        f32x8::to_array(self)
    }
    #[inline(always)]
    fn from_array(a: [f32; 8]) -> Self {
        f32x8::from(a)
    }
}

#[cfg(target_arch = "x86_64")]
impl Lanes for crate::simd::f32x16 {
    type Mask = crate::simd::Mask16;
    type Array = [f32; 16];

    #[inline(always)]
    fn splat(x: f32) -> Self {
        Self::splat(x)
    }
    #[inline(always)]
    fn simd_eq(self, o: Self) -> Self::Mask {
        Self::simd_eq(self, o)
    }
    #[inline(always)]
    fn simd_lt(self, o: Self) -> Self::Mask {
        Self::simd_lt(self, o)
    }
    #[inline(always)]
    fn simd_le(self, o: Self) -> Self::Mask {
        Self::simd_le(self, o)
    }
    #[inline(always)]
    fn simd_gt(self, o: Self) -> Self::Mask {
        Self::simd_gt(self, o)
    }
    #[inline(always)]
    fn simd_ge(self, o: Self) -> Self::Mask {
        Self::simd_ge(self, o)
    }
    #[inline(always)]
    fn is_finite(self) -> Self::Mask {
        Self::is_finite(self)
    }
    #[inline(always)]
    fn select(m: Self::Mask, t: Self, f: Self) -> Self {
        m.select(t, f)
    }
    #[inline(always)]
    fn bits(m: Self::Mask) -> u32 {
        m.bits()
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 16] {
        Self::to_array(self)
    }
    #[inline(always)]
    fn from_array(a: [f32; 16]) -> Self {
        Self::new(a)
    }
}
