//! A ray with its parametric interval (tmin, tmax), in f32 (the renderer) or f64 (the
//! reference, see [`Real`]).

use super::real::{Real, RealVec3};
use glam::Vec3;

/// A ray: origin, direction and the interval (tmin, tmax) a hit must lie in, in f32 or f64.
///
/// `repr(C)`: in f32 a ray is the eight floats (origin, dir, tmin, tmax) in that order, so a
/// packet's lanes become rays by one transpose ([`Ray8::lanes`](super::Ray8::lanes)).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct Ray<R: Real = f32> {
    pub origin: R::V3,
    /// Unit length for every ray the renderer makes (t is then a distance); the kernels accept
    /// any non-zero direction.
    pub dir: R::V3,
    pub tmin: R,
    pub tmax: R,
}

impl Ray<f32> {
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Ray { origin, dir, tmin: 0.0, tmax: f32::INFINITY }
    }
    pub fn segment(origin: Vec3, dir: Vec3, tmax: f32) -> Self {
        Ray { origin, dir, tmin: 0.0, tmax }
    }
}

impl<R: Real> Ray<R> {
    /// The ray from `origin` along `dir` over (0, tmax), in any precision.
    #[inline]
    pub fn up_to(origin: R::V3, dir: R::V3, tmax: R) -> Self {
        Ray { origin, dir, tmin: R::ZERO, tmax }
    }
    #[inline]
    pub fn at(&self, t: R) -> R::V3 {
        self.origin + self.dir * t
    }
}

/// Reciprocal direction for slab tests. A zero component becomes ±inf (the sign of the zero
/// kept), so axis-parallel rays need no special case.
#[inline]
pub fn reciprocal<R: Real<V3 = V>, V: RealVec3<R>>(dir: V) -> V {
    dir.recip()
}
