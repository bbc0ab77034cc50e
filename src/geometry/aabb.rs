//! Axis-aligned bounding boxes and the conservative slab test.

use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

/// 1 + 2γ(3) with γ(n) = nε/(1−nε): scaling the far slab distance by this makes the slab test
/// conservative under f32 rounding (pbrt-v4, "Robust Ray–Bounds Intersections").
pub const SLAB_FAR_SCALE: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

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
    #[inline]
    pub fn intersect(&self, origin: Vec3, inv_dir: Vec3, tmin: f32, tmax: f32) -> Option<f32> {
        let t0 = (self.min - origin) * inv_dir;
        let t1 = (self.max - origin) * inv_dir;
        // glam's min/max return the second operand when either is NaN, which for a ray in the
        // min face plane would give ±inf and wrongly narrow the interval: make a NaN slab
        // (−inf, +inf) explicitly.
        let flat = t0.is_nan_mask() | t1.is_nan_mask();
        let near = Vec3::select(flat, Vec3::NEG_INFINITY, t0.min(t1));
        let far = Vec3::select(flat, Vec3::INFINITY, t0.max(t1));
        let enter = tmin.max(near.x).max(near.y).max(near.z);
        let exit = tmax.min(far.x * SLAB_FAR_SCALE).min(far.y * SLAB_FAR_SCALE).min(far.z * SLAB_FAR_SCALE);
        (enter <= exit).then_some(enter)
    }
}
