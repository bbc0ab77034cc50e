//! Axis-aligned bounding boxes and the conservative slab test.

use super::real::{Real, RealVec3};
use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

/// 1 + 2γ(3) with γ(n) = nε/(1−nε): scaling the far slab distance by this makes the slab test
/// conservative under f32 rounding (pbrt-v4, "Robust Ray–Bounds Intersections").
/// (The f32 value of [`Real::SLAB_FAR_SCALE`].)
pub const SLAB_FAR_SCALE: f32 = <f32 as Real>::SLAB_FAR_SCALE;

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: Vec3::INFINITY, max: Vec3::NEG_INFINITY };

    pub fn new(min: Vec3, max: Vec3) -> Self {
        Aabb { min, max }
    }
    pub fn from_points(points: &[Vec3]) -> Self {
        points.iter().fold(Aabb::EMPTY, |b, &p| b.grow(p))
    }
    #[inline]
    pub fn grow(self, p: Vec3) -> Self {
        Aabb { min: self.min.min(p), max: self.max.max(p) }
    }
    #[inline]
    pub fn union(self, o: Aabb) -> Self {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }
    pub fn is_empty(&self) -> bool {
        !(self.min.cmple(self.max).all())
    }
    pub fn centroid(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
    pub fn extent(&self) -> Vec3 {
        (self.max - self.min).max(Vec3::ZERO)
    }
    /// Surface area (0 for an empty box).
    pub fn area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    /// Slab test against the interval [tmin, tmax]; returns the entry distance on a hit.
    /// `inv_dir` is 1/dir with ±inf for zero components. NaN from 0·inf (a ray lying in a
    /// slab's plane) means the ray is inside that closed slab for every t, so such a slab
    /// does not constrain the interval (conservative: never misses a box that contains a hit).
    /// Runs in the ray's precision; the box's f32 corners convert to f64 exactly.
    #[inline]
    pub fn intersect<R: Real>(&self, origin: R::V3, inv_dir: R::V3, tmin: R, tmax: R) -> Option<R> {
        let t0 = (R::V3::from_vec3(self.min) - origin) * inv_dir;
        let t1 = (R::V3::from_vec3(self.max) - origin) * inv_dir;
        let (near, far) = R::V3::slab(t0, t1);
        let (near, far) = (near.to_array(), far.to_array());
        let enter = tmin.max(near[0]).max(near[1]).max(near[2]);
        let s = R::SLAB_FAR_SCALE;
        let exit = tmax.min(far[0] * s).min(far[1] * s).min(far[2] * s);
        (enter <= exit).then_some(enter)
    }
}
