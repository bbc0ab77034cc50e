//! What shading asks of the geometry a hit lies on: its surface point, and whether a ray meets
//! one given primitive (the self-hit count). The scene's own primitives answer directly
//! ([`PrimitiveSet`], the engines' in-place sources); an instanced scene answers through the
//! placement the hit's primitive number belongs to (`engine::instanced`).

use super::surface::{SurfacePoint, surface_point};
use crate::scene::Scene;
use octoray_intersect::accel::{PrimitiveSet, Primitives};
use octoray_intersect::geometry::{Hit, Ray, Real};

/// The geometry a scene's hits lie on, by primitive number, in precision R.
pub trait HitGeometry<R: Real = f32>: Sync {
    /// The surface point of `hit` (of `ray`).
    fn surface_point(&self, scene: &Scene, hit: &Hit<R>, ray: &Ray<R>) -> SurfacePoint<R>;
    /// Whether `ray` meets primitive `prim` within its interval.
    fn meets(&self, prim: u32, ray: &Ray<R>) -> bool;
}

impl<R: Real> HitGeometry<R> for PrimitiveSet<R> {
    #[inline]
    fn surface_point(&self, scene: &Scene, hit: &Hit<R>, ray: &Ray<R>) -> SurfacePoint<R> {
        surface_point(scene, self, hit, ray)
    }
    #[inline]
    fn meets(&self, prim: u32, ray: &Ray<R>) -> bool {
        Primitives::intersect(self, prim, ray).is_some()
    }
}
