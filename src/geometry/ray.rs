//! A ray with its parametric interval (tmin, tmax).

use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    /// Unit length for every ray the renderer makes (t is then a distance); the kernels accept
    /// any non-zero direction.
    pub dir: Vec3,
    pub tmin: f32,
    pub tmax: f32,
}

impl Ray {
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Ray { origin, dir, tmin: 0.0, tmax: f32::INFINITY }
    }
    pub fn segment(origin: Vec3, dir: Vec3, tmax: f32) -> Self {
        Ray { origin, dir, tmin: 0.0, tmax }
    }
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// Reciprocal direction for slab tests. A zero component becomes ±inf (the sign of the zero
/// kept), so axis-parallel rays need no special case.
#[inline]
pub fn reciprocal(dir: Vec3) -> Vec3 {
    Vec3::ONE / dir
}
