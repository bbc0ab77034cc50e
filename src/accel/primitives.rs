//! Every primitive of a scene in intersection-ready form. Primitive ids: spheres first
//! (0..spheres), then triangles (spheres..spheres+triangles), in scene order.

use crate::geometry::{
    Aabb, Ray, Real, RealVec3, sphere_intersector::intersect_sphere, triangle_intersector_moeller::intersect_triangle,
};
use crate::scene::Scene;
use glam::Vec3;

/// Closest hit: distance, primitive id and the barycentrics (u, v) of a triangle's second and
/// third vertex (0 for spheres), in the ray's precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit<R: Real = f32> {
    pub t: R,
    pub prim: u32,
    pub u: R,
    pub v: R,
}

/// Möller–Trumbore's precomputed form of one triangle: v0 and the two edges from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleEdges<R: Real = f32> {
    pub v0: R::V3,
    pub e1: R::V3,
    pub e2: R::V3,
}

/// The scene's primitives in precision R (f32 for the renderer, f64 for the reference: the
/// scene's f32 data converted exactly, edges computed in f64).
#[derive(Debug, Clone, Default)]
pub struct PrimitiveSet<R: Real = f32> {
    /// (centre, radius) per sphere.
    pub spheres: Vec<(R::V3, R)>,
    pub triangles: Vec<TriangleEdges<R>>,
}

impl PrimitiveSet<f32> {
    pub fn from_scene(scene: &Scene) -> Self {
        Self::from_scene_in(scene)
    }
}

impl<R: Real> PrimitiveSet<R> {
    /// The scene's primitives in precision R.
    pub fn from_scene_in(scene: &Scene) -> Self {
        let v = R::V3::from_vec3;
        let spheres = scene.spheres.iter().map(|s| (v(s.center), R::from_f32(s.radius))).collect();
        let triangles = scene
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = scene.vertices.corners(t).map(v);
                TriangleEdges { v0: a, e1: b - a, e2: c - a }
            })
            .collect();
        PrimitiveSet { spheres, triangles }
    }

    pub fn len(&self) -> usize {
        self.spheres.len() + self.triangles.len()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The f32 box of a primitive (for f64 primitives rounded outward, so it contains them).
    pub fn bounds(&self, prim: u32) -> Aabb {
        let i = prim as usize;
        let (lo, hi) = if i < self.spheres.len() {
            let (c, r) = self.spheres[i];
            let r = R::V3::new(r, r, r);
            (c - r, c + r)
        } else {
            let t = &self.triangles[i - self.spheres.len()];
            let pts = [t.v0, t.v0 + t.e1, t.v0 + t.e2];
            let inf = R::V3::new(R::INFINITY, R::INFINITY, R::INFINITY);
            (pts.iter().fold(inf, |b, &p| b.min(p)), pts.iter().fold(-inf, |b, &p| b.max(p)))
        };
        let down = |p: R::V3| Vec3::from_array(p.to_array().map(R::to_f32_down));
        let up = |p: R::V3| Vec3::from_array(p.to_array().map(R::to_f32_up));
        Aabb::new(down(lo), up(hi))
    }

    /// Tests one primitive; on a hit within (tmin, tmax) returns it.
    #[inline]
    pub fn intersect(&self, prim: u32, ray: &Ray<R>) -> Option<Hit<R>> {
        let i = prim as usize;
        if i < self.spheres.len() {
            let (c, r) = self.spheres[i];
            intersect_sphere(ray, c, r).map(|t| Hit { t, prim, u: R::ZERO, v: R::ZERO })
        } else {
            let tri = &self.triangles[i - self.spheres.len()];
            intersect_triangle(ray, tri.v0, tri.e1, tri.e2).map(|h| Hit { t: h.t, prim, u: h.u, v: h.v })
        }
    }
}
