//! The float type of the scalar reference: f32 (the renderer's precision) or f64 (a reference
//! for what f32 costs). Each float names its glam vector (Vec3, DVec3) and the constants that
//! depend on its bit layout (machine epsilon, the slab test's rounding margin, γ(n) of the error
//! bounds).
//!
//! Scene data stays f32; an f64 render converts it exactly (every f32 is an f64) and computes
//! everything geometric from there in f64. The f32 instantiation performs the same operations
//! in the same order as the non-generic code it replaced, so its images are the same bits.

use glam::{DVec3, Vec3};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub};

/// A float the scalar kernels, traversal and shading run in.
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialEq
    + PartialOrd
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
{
    /// Its 3-vector: Vec3 for f32, DVec3 for f64.
    type V3: RealVec3<Self>;
    const ZERO: Self;
    const ONE: Self;
    const INFINITY: Self;
    /// Machine epsilon (2⁻²³ or 2⁻⁵²).
    const EPSILON: Self;
    /// 1 + 2γ(3) with γ(n) = nε/(1−nε), ε the unit roundoff: scaling the far slab distance by
    /// this makes the slab test conservative (pbrt-v4, "Robust Ray–Bounds Intersections").
    const SLAB_FAR_SCALE: Self;
    /// "f32" or "f64".
    const NAME: &'static str;

    fn from_f32(x: f32) -> Self;
    fn from_u32(x: u32) -> Self;
    fn to_f32(self) -> f32;
    fn to_f64(self) -> f64;
    /// The largest f32 not above self, and the smallest not below: boxes built in f32 around
    /// f64 primitives round outward so they stay conservative.
    fn to_f32_down(self) -> f32;
    fn to_f32_up(self) -> f32;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    fn signum(self) -> Self;
    fn powf(self, e: Self) -> Self;
    fn is_finite(self) -> bool;
    fn max(self, o: Self) -> Self;
    fn min(self, o: Self) -> Self;
    /// The next float toward +∞ and toward −∞ (self for NaN and the infinity on that side).
    fn next_up(self) -> Self;
    fn next_down(self) -> Self;
    /// γ(n) = nu/(1 − nu), u = ε/2 the unit roundoff: |fl(x₁ ∘ … ∘ xₙ) − exact| ≤ γ(n)·|…| for n
    /// rounded operations (Higham; pbrt-v4 section 6.8). Rounded up a little, never down.
    #[inline]
    fn gamma(n: u32) -> Self {
        let nu = Self::from_u32(n) * Self::EPSILON * Self::from_f32(0.5);
        (nu / (Self::ONE - nu)).next_up()
    }
}

/// The vector operations the generic code uses (all of them glam's own).
pub trait RealVec3<R>:
    Copy
    + Debug
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<Output = Self>
    + Mul<R, Output = Self>
    + Div<R, Output = Self>
    + AddAssign
    + MulAssign<R>
{
    const ZERO: Self;
    const ONE: Self;
    const Z: Self;
    fn new(x: R, y: R, z: R) -> Self;
    fn from_vec3(v: Vec3) -> Self;
    fn to_vec3(self) -> Vec3;
    fn to_array(self) -> [R; 3];
    fn dot(self, o: Self) -> R;
    fn cross(self, o: Self) -> Self;
    fn length(self) -> R;
    fn normalize(self) -> Self;
    fn normalize_or_zero(self) -> Self;
    fn min(self, o: Self) -> Self;
    fn max(self, o: Self) -> Self;
    fn abs(self) -> Self;
    fn max_element(self) -> R;
    fn is_finite(self) -> bool;
    fn recip(self) -> Self;
    fn any_orthonormal_pair(self) -> (Self, Self);
    /// Dot product with fused multiply-adds, (x·x' + y·y') + z·z' each addition fused with
    /// the product it adds, where the target has FMA (x86-64-v3); elsewhere the same order
    /// unfused. The packet kernels' `Vec3x8::dot_fused` rounds the same way, lane for lane.
    fn dot_fused(self, o: Self) -> R;
    /// Cross product with fused multiply-subtracts: x = y·z' − (z·y'), the second product
    /// rounded, the subtraction fused (FMA targets; elsewhere unfused). As `Vec3x8::cross_fused`.
    fn cross_fused(self, o: Self) -> Self;
    /// Per component: ±inf where a component is NaN on either side, else (min, max) of a, b —
    /// the slab of one axis (see `Aabb::intersect`).
    fn slab(a: Self, b: Self) -> (Self, Self);
}

/// a·b + c, rounded once where the target has FMA (as `wide`'s `f32x8::mul_add` there), else
/// rounded twice (as `wide`'s fallback): scalar and packet kernels pick the same form.
#[inline(always)]
pub fn fmadd<F: FusedMulAdd>(a: F, b: F, c: F) -> F {
    a.fmadd(b, c)
}

/// The float types [`fmadd`] works on.
pub trait FusedMulAdd: Copy {
    fn fmadd(self, b: Self, c: Self) -> Self;
}

macro_rules! fused_impl {
    ($f:ty) => {
        impl FusedMulAdd for $f {
            #[inline(always)]
            fn fmadd(self, b: Self, c: Self) -> Self {
                #[cfg(target_arch = "x86_64")]
                {
                    self.mul_add(b, c)
                }
                #[cfg(not(target_arch = "x86_64"))]
                {
                    self * b + c
                }
            }
        }
    };
}

fused_impl!(f32);
fused_impl!(f64);
fused_impl!(crate::simd::f32x8);

macro_rules! real_impl {
    ($f:ty, $v:ty, $name:literal) => {
        impl Real for $f {
            type V3 = $v;
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const INFINITY: Self = <$f>::INFINITY;
            const EPSILON: Self = <$f>::EPSILON;
            const SLAB_FAR_SCALE: Self = 1.0 + 2.0 * (3.0 * <$f>::EPSILON * 0.5) / (1.0 - 3.0 * <$f>::EPSILON * 0.5);
            const NAME: &'static str = $name;

            #[inline(always)]
            fn from_f32(x: f32) -> Self {
                x as $f
            }
            #[inline(always)]
            fn from_u32(x: u32) -> Self {
                x as $f
            }
            #[inline(always)]
            fn to_f32(self) -> f32 {
                self as f32
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn to_f32_down(self) -> f32 {
                let r = self as f32;
                if (r as $f) > self { r.next_down() } else { r }
            }
            #[inline]
            fn to_f32_up(self) -> f32 {
                let r = self as f32;
                if (r as $f) < self { r.next_up() } else { r }
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                <$f>::sqrt(self)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                <$f>::abs(self)
            }
            #[inline(always)]
            fn signum(self) -> Self {
                <$f>::signum(self)
            }
            #[inline(always)]
            fn powf(self, e: Self) -> Self {
                <$f>::powf(self, e)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$f>::is_finite(self)
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                <$f>::max(self, o)
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                <$f>::min(self, o)
            }
            #[inline(always)]
            fn next_up(self) -> Self {
                <$f>::next_up(self)
            }
            #[inline(always)]
            fn next_down(self) -> Self {
                <$f>::next_down(self)
            }
        }

        impl RealVec3<$f> for $v {
            const ZERO: Self = <$v>::ZERO;
            const ONE: Self = <$v>::ONE;
            const Z: Self = <$v>::Z;
            #[inline(always)]
            fn new(x: $f, y: $f, z: $f) -> Self {
                <$v>::new(x, y, z)
            }
            #[inline(always)]
            fn from_vec3(v: Vec3) -> Self {
                <$v>::new(v.x as $f, v.y as $f, v.z as $f)
            }
            #[inline(always)]
            fn to_vec3(self) -> Vec3 {
                Vec3::new(self.x as f32, self.y as f32, self.z as f32)
            }
            #[inline(always)]
            fn to_array(self) -> [$f; 3] {
                <$v>::to_array(&self)
            }
            #[inline(always)]
            fn dot(self, o: Self) -> $f {
                <$v>::dot(self, o)
            }
            #[inline(always)]
            fn cross(self, o: Self) -> Self {
                <$v>::cross(self, o)
            }
            #[inline(always)]
            fn dot_fused(self, o: Self) -> $f {
                fmadd(self.z, o.z, fmadd(self.y, o.y, self.x * o.x))
            }
            #[inline(always)]
            fn cross_fused(self, o: Self) -> Self {
                <$v>::new(
                    fmadd(self.y, o.z, -(self.z * o.y)),
                    fmadd(self.z, o.x, -(self.x * o.z)),
                    fmadd(self.x, o.y, -(self.y * o.x)),
                )
            }
            #[inline(always)]
            fn length(self) -> $f {
                <$v>::length(self)
            }
            #[inline(always)]
            fn normalize(self) -> Self {
                <$v>::normalize(self)
            }
            #[inline(always)]
            fn normalize_or_zero(self) -> Self {
                <$v>::normalize_or_zero(self)
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                <$v>::min(self, o)
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                <$v>::max(self, o)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                <$v>::abs(self)
            }
            #[inline(always)]
            fn max_element(self) -> $f {
                <$v>::max_element(self)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$v>::is_finite(self)
            }
            #[inline(always)]
            fn recip(self) -> Self {
                <$v>::ONE / self
            }
            #[inline(always)]
            fn any_orthonormal_pair(self) -> (Self, Self) {
                <$v>::any_orthonormal_pair(self)
            }
            #[inline(always)]
            fn slab(a: Self, b: Self) -> (Self, Self) {
                // glam's min/max return the second operand when either is NaN, which for a ray
                // in the min face plane would give ±inf and wrongly narrow the interval: make a
                // NaN slab (−inf, +inf) explicitly.
                let flat = a.is_nan_mask() | b.is_nan_mask();
                (<$v>::select(flat, <$v>::NEG_INFINITY, a.min(b)), <$v>::select(flat, <$v>::INFINITY, a.max(b)))
            }
        }
    };
}

real_impl!(f32, Vec3, "f32");
real_impl!(f64, DVec3, "f64");
