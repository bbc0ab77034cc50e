//! Every primitive of a scene in intersection-ready form. Primitive ids: spheres first
//! (0..spheres), then triangles (spheres..spheres+triangles), in scene order.

use crate::geometry::{Aabb, Hit, Ray, Real, RealVec3};
use crate::kernels::TriangleTest;
use crate::kernels::sphere::intersect_sphere;
use crate::kernels::triangle_moeller::{TriangleEdges, intersect_triangle};
use crate::kernels::triangle_watertight::{ShearedRay, intersect_sheared};
use glam::Vec3;

/// The scene's primitives in precision R (f32 for the renderer, f64 for the reference: the
/// scene's f32 data converted exactly, edges computed in f64).
#[derive(Debug, Clone, Default)]
pub struct PrimitiveSet<R: Real = f32> {
    /// (centre, radius) per sphere.
    pub spheres: Vec<(R::V3, R)>,
    /// Each triangle in Möller–Trumbore's form.
    pub triangles: Vec<TriangleEdges<R>>,
    /// Each triangle's corners as given (the watertight test's form: a vertex shared by
    /// neighbours is the same float in each, which is what makes that test watertight).
    pub corners: Vec<[R::V3; 3]>,
    /// The triangle test [`intersect`](Self::intersect) and the packet batches run. The
    /// watertight test is an f32 kernel: f64 sets use Möller–Trumbore (in f64).
    pub triangle_test: TriangleTest,
}

impl PrimitiveSet<f32> {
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
}

impl<R: Real> PrimitiveSet<R> {
    /// Spheres (centre, radius) and triangles given by their corners in precision R, with
    /// triangle test `test` (f64: always Möller–Trumbore, see
    /// [`triangle_test`](Self::triangle_test)). The edges are computed as `v1 − v0` and
    /// `v2 − v0`, as every [`Primitives`] source computes them.
    pub fn from_parts(spheres: Vec<(R::V3, R)>, corners: Vec<[R::V3; 3]>, test: TriangleTest) -> Self {
        let triangles = corners.iter().map(|&[a, b, c]| TriangleEdges { v0: a, e1: b - a, e2: c - a }).collect();
        let triangle_test = if R::NAME == "f32" { test } else { TriangleTest::Moeller };
        PrimitiveSet { spheres, triangles, corners, triangle_test }
    }

    pub fn len(&self) -> usize {
        self.spheres.len() + self.triangles.len()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The f32 box of a primitive (for f64 primitives rounded outward, so it contains them).
    pub fn bounds(&self, prim: u32) -> Aabb {
        Primitives::bounds(self, prim)
    }

    /// Tests one primitive; on a hit within (tmin, tmax) returns it.
    #[inline]
    pub fn intersect(&self, prim: u32, ray: &Ray<R>) -> Option<Hit<R>> {
        Primitives::intersect(self, prim, ray)
    }

    /// [`intersect`](Self::intersect) with the ray's watertight shear computed once by the
    /// caller for many primitives (`sheared` must be [`sheared_ray`] of a ray with the same
    /// origin and direction; the interval is taken from `ray`).
    #[inline]
    pub fn intersect_with(&self, prim: u32, ray: &Ray<R>, sheared: &ShearedRay) -> Option<Hit<R>> {
        Primitives::intersect_with(self, prim, ray, sheared)
    }
}

/// The primitives of a scene as the trees are built from them and as shading reads them after
/// a hit: by primitive id (spheres first, then triangles), in precision R. [`PrimitiveSet`]
/// holds them (the scalar reference's copy); [`MeshBuffers`](super::MeshBuffers) and the
/// renderer's `ScenePrimitives` read them from a shared vertex pool, at no cost in memory. Every form gives the same values bit for bit: a triangle's edges are always
/// computed as `v1 − v0` and `v2 − v0` of its corners (or given, for sets made in that form).
pub trait Primitives<R: Real = f32>: Sync {
    fn sphere_count(&self) -> usize;
    fn triangle_count(&self) -> usize;
    /// Sphere `i`'s centre and radius.
    fn sphere(&self, i: usize) -> (R::V3, R);
    /// Triangle `j` (0-based among the triangles) in Möller–Trumbore's form: by default the
    /// edges from its first corner; a source that stores the edges returns them instead.
    #[inline]
    fn triangle(&self, j: usize) -> TriangleEdges<R> {
        let [a, b, c] = self.corners(j);
        TriangleEdges { v0: a, e1: b - a, e2: c - a }
    }
    /// Triangle `j`'s corners as given.
    fn corners(&self, j: usize) -> [R::V3; 3];
    /// The triangle test every tree and [`intersect`](Self::intersect) run.
    fn triangle_test(&self) -> TriangleTest;

    fn len(&self) -> usize {
        self.sphere_count() + self.triangle_count()
    }
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The f32 box of a primitive (for f64 primitives rounded outward, so it contains them).
    fn bounds(&self, prim: u32) -> Aabb {
        let i = prim as usize;
        let inf = R::V3::new(R::INFINITY, R::INFINITY, R::INFINITY);
        let (lo, hi) = if i < self.sphere_count() {
            let (c, r) = self.sphere(i);
            let r = R::V3::new(r, r, r);
            (c - r, c + r)
        } else {
            let j = i - self.sphere_count();
            let pts = match self.triangle_test() {
                TriangleTest::Moeller => {
                    let t = self.triangle(j);
                    [t.v0, t.v0 + t.e1, t.v0 + t.e2]
                }
                TriangleTest::Watertight => self.corners(j),
            };
            (pts.iter().fold(inf, |b, &p| b.min(p)), pts.iter().fold(-inf, |b, &p| b.max(p)))
        };
        let down = |p: R::V3| Vec3::from_array(p.to_array().map(R::to_f32_down));
        let up = |p: R::V3| Vec3::from_array(p.to_array().map(R::to_f32_up));
        Aabb::new(down(lo), up(hi))
    }

    /// Tests one primitive; on a hit within (tmin, tmax) returns it.
    #[inline]
    fn intersect(&self, prim: u32, ray: &Ray<R>) -> Option<Hit<R>> {
        self.intersect_with(prim, ray, &sheared_ray(ray))
    }

    /// [`intersect`](Self::intersect) with the ray's watertight shear computed by the caller.
    #[inline]
    fn intersect_with(&self, prim: u32, ray: &Ray<R>, sheared: &ShearedRay) -> Option<Hit<R>> {
        let i = prim as usize;
        if i < self.sphere_count() {
            let (c, r) = self.sphere(i);
            intersect_sphere(ray, prim, c, r)
        } else {
            let j = i - self.sphere_count();
            match self.triangle_test() {
                TriangleTest::Moeller => {
                    let tri = self.triangle(j);
                    intersect_triangle(ray, prim, tri.v0, tri.e1, tri.e2)
                }
                TriangleTest::Watertight => {
                    // f32 only (from_parts): the conversions are the identity.
                    let [a, b, c] = self.corners(j).map(|p| p.to_vec3());
                    let r = ShearedRay { tmin: ray.tmin.to_f32(), tmax: ray.tmax.to_f32(), ..*sheared };
                    intersect_sheared(&r, prim, a, b, c)
                        .map(|h| Hit::new(R::from_f32(h.t), R::from_f32(h.u), R::from_f32(h.v), prim))
                }
            }
        }
    }
}

impl<R: Real> Primitives<R> for PrimitiveSet<R> {
    #[inline]
    fn sphere_count(&self) -> usize {
        self.spheres.len()
    }
    #[inline]
    fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
    #[inline]
    fn sphere(&self, i: usize) -> (R::V3, R) {
        self.spheres[i]
    }
    #[inline]
    fn triangle(&self, j: usize) -> TriangleEdges<R> {
        self.triangles[j]
    }
    #[inline]
    fn corners(&self, j: usize) -> [R::V3; 3] {
        self.corners[j]
    }
    #[inline]
    fn triangle_test(&self) -> TriangleTest {
        self.triangle_test
    }
}

/// The watertight test's per-ray shear of `ray` (its f32 rounding; f32 rays as they are).
#[inline]
pub fn sheared_ray<R: Real>(ray: &Ray<R>) -> ShearedRay {
    ShearedRay::new(&Ray {
        origin: ray.origin.to_vec3(),
        dir: ray.dir.to_vec3(),
        tmin: ray.tmin.to_f32(),
        tmax: ray.tmax.to_f32(),
    })
}
