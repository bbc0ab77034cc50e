//! The scene as the intersection crate's primitives: spheres first (ids 0..spheres), then
//! triangles, in scene order. The scalar reference copies them into a [`PrimitiveSet`]; the
//! packet engine reads them in place from the scene's own vertex pool ([`ScenePrimitives`]),
//! with the same values bit for bit (edges computed from the corners by the same subtraction).

use crate::scene::{MeshView, Scene, VertexPool};
use crate::shading::geometry::HitGeometry;
use crate::shading::surface::{SurfacePoint, surface_point};
use glam::Vec3;
use octoray_intersect::accel::{PrimitiveSet, Primitives};
use octoray_intersect::geometry::{Hit, Ray, Real, RealVec3};
use octoray_intersect::kernels::TriangleTest;

/// A [`PrimitiveSet`] made from a scene.
pub trait ScenePrimitiveSet: Sized {
    /// The scene's primitives with the default (watertight) triangle test.
    fn from_scene(scene: &Scene) -> Self {
        Self::from_scene_in(scene, TriangleTest::default())
    }
    /// The scene's primitives with triangle test `test`, in the set's precision (the scene's
    /// f32 data converted exactly; an f64 set always uses Möller–Trumbore).
    fn from_scene_in(scene: &Scene, test: TriangleTest) -> Self;
}

impl<R: Real> ScenePrimitiveSet for PrimitiveSet<R> {
    fn from_scene_in(scene: &Scene, test: TriangleTest) -> Self {
        let v = R::V3::from_vec3;
        let spheres = scene.spheres.iter().map(|s| (v(s.center), R::from_f32(s.radius))).collect();
        let corners = scene.triangles.iter().map(|t| scene.vertices.corners(t).map(v)).collect();
        PrimitiveSet::from_parts(spheres, corners, test)
    }
}

/// A scene's primitives, read from the scene (f32).
#[derive(Clone, Copy)]
pub struct ScenePrimitives<'a> {
    pub scene: &'a Scene,
    pub test: TriangleTest,
}

impl<'a> ScenePrimitives<'a> {
    pub fn new(scene: &'a Scene, test: TriangleTest) -> Self {
        ScenePrimitives { scene, test }
    }
}

impl Primitives for ScenePrimitives<'_> {
    #[inline]
    fn sphere_count(&self) -> usize {
        self.scene.spheres.len()
    }
    #[inline]
    fn triangle_count(&self) -> usize {
        self.scene.triangles.len()
    }
    #[inline]
    fn sphere(&self, i: usize) -> (Vec3, f32) {
        let s = &self.scene.spheres[i];
        (s.center, s.radius)
    }
    #[inline]
    fn corners(&self, j: usize) -> [Vec3; 3] {
        self.scene.vertices.corners(&self.scene.triangles[j])
    }
    #[inline]
    fn triangle_test(&self) -> TriangleTest {
        self.test
    }
}

impl HitGeometry for ScenePrimitives<'_> {
    #[inline]
    fn surface_point(&self, scene: &Scene, hit: &Hit, ray: &Ray) -> SurfacePoint {
        surface_point(scene, self, hit, ray)
    }
    #[inline]
    fn meets(&self, prim: u32, ray: &Ray) -> bool {
        Primitives::intersect(self, prim, ray).is_some()
    }
}

/// One mesh of a scene (its own primitives or a prototype's), read in place from the scene's
/// vertex pool as [`ScenePrimitives`] reads the scene's own.
#[derive(Clone, Copy)]
pub struct MeshPrimitives<'a> {
    pub mesh: MeshView<'a>,
    pub vertices: &'a VertexPool,
    pub test: TriangleTest,
}

impl Primitives for MeshPrimitives<'_> {
    #[inline]
    fn sphere_count(&self) -> usize {
        self.mesh.spheres.len()
    }
    #[inline]
    fn triangle_count(&self) -> usize {
        self.mesh.triangles.len()
    }
    #[inline]
    fn sphere(&self, i: usize) -> (Vec3, f32) {
        let s = &self.mesh.spheres[i];
        (s.center, s.radius)
    }
    #[inline]
    fn corners(&self, j: usize) -> [Vec3; 3] {
        self.vertices.corners(&self.mesh.triangles[j])
    }
    #[inline]
    fn triangle_test(&self) -> TriangleTest {
        self.test
    }
}

/// A [`PrimitiveSet`] of one mesh of a scene, in precision R (as [`ScenePrimitiveSet`]).
pub fn mesh_primitive_set<R: Real>(scene: &Scene, mesh: MeshView, test: TriangleTest) -> PrimitiveSet<R> {
    let v = R::V3::from_vec3;
    let spheres = mesh.spheres.iter().map(|s| (v(s.center), R::from_f32(s.radius))).collect();
    let corners = mesh.triangles.iter().map(|t| scene.vertices.corners(t).map(v)).collect();
    PrimitiveSet::from_parts(spheres, corners, test)
}
