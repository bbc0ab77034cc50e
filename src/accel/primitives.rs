//! Every primitive of a scene in intersection-ready form. Primitive ids: spheres first
//! (0..spheres), then triangles (spheres..spheres+triangles), in scene order.

use crate::geometry::{
    Aabb, Ray, TriangleTest,
    sphere_intersector::intersect_sphere,
    triangle_intersector_moeller::intersect_triangle,
    triangle_intersector_watertight::{ShearedRay, intersect_sheared},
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
    /// Each triangle in Möller–Trumbore's form.
    pub triangles: Vec<TriangleEdges>,
    /// Each triangle's corners as given (the watertight test's form: a vertex shared by
    /// neighbours is the same float in each, which is what makes that test watertight).
    pub corners: Vec<[Vec3; 3]>,
    /// The triangle test [`intersect`](Self::intersect) and the packet batches run.
    pub triangle_test: TriangleTest,
}

impl PrimitiveSet {
    pub fn from_scene(scene: &Scene) -> Self {
        Self::from_scene_with(scene, TriangleTest::default())
    }

    pub fn from_scene_with(scene: &Scene, test: TriangleTest) -> Self {
        let spheres = scene.spheres.iter().map(|s| (s.center, s.radius)).collect();
        let corners = scene.triangles.iter().map(|t| scene.vertices.corners(t)).collect();
        Self::from_corners(spheres, corners, test)
    }

    /// Triangles given by their corners.
    pub fn from_corners(spheres: Vec<(Vec3, f32)>, corners: Vec<[Vec3; 3]>, test: TriangleTest) -> Self {
        let triangles = corners.iter().map(|&[a, b, c]| TriangleEdges { v0: a, e1: b - a, e2: c - a }).collect();
        PrimitiveSet { spheres, triangles, corners, triangle_test: test }
    }

    /// Triangles given in Möller–Trumbore's form (corners v0, v0 + e1, v0 + e2 as rounded).
    pub fn from_edges(spheres: Vec<(Vec3, f32)>, triangles: Vec<TriangleEdges>, test: TriangleTest) -> Self {
        let corners = triangles.iter().map(|t| [t.v0, t.v0 + t.e1, t.v0 + t.e2]).collect();
        PrimitiveSet { spheres, triangles, corners, triangle_test: test }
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
            let j = i - self.spheres.len();
            match self.triangle_test {
                TriangleTest::Moeller => {
                    let t = &self.triangles[j];
                    Aabb::from_points(&[t.v0, t.v0 + t.e1, t.v0 + t.e2])
                }
                TriangleTest::Watertight => Aabb::from_points(&self.corners[j]),
            }
        }
    }

    /// Tests one primitive; on a hit within (tmin, tmax) returns it.
    #[inline]
    pub fn intersect(&self, prim: u32, ray: &Ray) -> Option<Hit> {
        self.intersect_with(prim, ray, &ShearedRay::new(ray))
    }

    /// [`intersect`](Self::intersect) with the ray's watertight shear computed once by the
    /// caller for many primitives (`sheared` must be `ShearedRay::new` of a ray with the same
    /// origin and direction; the interval is taken from `ray`).
    #[inline]
    pub fn intersect_with(&self, prim: u32, ray: &Ray, sheared: &ShearedRay) -> Option<Hit> {
        let i = prim as usize;
        if i < self.spheres.len() {
            let (c, r) = self.spheres[i];
            intersect_sphere(ray, c, r).map(|t| Hit { t, prim, u: 0.0, v: 0.0 })
        } else {
            let j = i - self.spheres.len();
            let h = match self.triangle_test {
                TriangleTest::Moeller => {
                    let tri = &self.triangles[j];
                    intersect_triangle(ray, tri.v0, tri.e1, tri.e2)
                }
                TriangleTest::Watertight => {
                    let [a, b, c] = self.corners[j];
                    let r = ShearedRay { tmin: ray.tmin, tmax: ray.tmax, ..*sheared };
                    intersect_sheared(&r, a, b, c)
                }
            };
            h.map(|h| Hit { t: h.t, prim, u: h.u, v: h.v })
        }
    }
}
