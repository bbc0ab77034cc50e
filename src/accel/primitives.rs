//! Every primitive of a scene in intersection-ready form. Primitive ids: spheres first
//! (0..spheres), then triangles (spheres..spheres+triangles), in scene order.

use crate::geometry::{
    Aabb, Ray, sphere_intersector::intersect_sphere, triangle_intersector_moeller::intersect_triangle,
};
use crate::scene::Scene;
use glam::Vec3;

/// Closest hit: distance, primitive id and the barycentrics (u, v) of a triangle's second and
/// third vertex (0 for spheres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub prim: u32,
    pub u: f32,
    pub v: f32,
}

/// Möller–Trumbore's precomputed form of one triangle: v0 and the two edges from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleEdges {
    pub v0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
}

#[derive(Debug, Clone, Default)]
pub struct PrimitiveSet {
    /// (centre, radius) per sphere.
    pub spheres: Vec<(Vec3, f32)>,
    pub triangles: Vec<TriangleEdges>,
}

impl PrimitiveSet {
    pub fn from_scene(scene: &Scene) -> Self {
        let spheres = scene.spheres.iter().map(|s| (s.center, s.radius)).collect();
        let triangles = scene
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = scene.vertices.corners(t);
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

    pub fn bounds(&self, prim: u32) -> Aabb {
        let i = prim as usize;
        if i < self.spheres.len() {
            let (c, r) = self.spheres[i];
            Aabb::new(c - r, c + r)
        } else {
            let t = &self.triangles[i - self.spheres.len()];
            Aabb::from_points(&[t.v0, t.v0 + t.e1, t.v0 + t.e2])
        }
    }

    /// Tests one primitive; on a hit within (tmin, tmax) returns it.
    #[inline]
    pub fn intersect(&self, prim: u32, ray: &Ray) -> Option<Hit> {
        let i = prim as usize;
        if i < self.spheres.len() {
            let (c, r) = self.spheres[i];
            intersect_sphere(ray, c, r).map(|t| Hit { t, prim, u: 0.0, v: 0.0 })
        } else {
            let tri = &self.triangles[i - self.spheres.len()];
            intersect_triangle(ray, tri.v0, tri.e1, tri.e2).map(|h| Hit { t: h.t, prim, u: h.u, v: h.v })
        }
    }
}
