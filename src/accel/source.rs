//! Primitives read in place: from a scene's own spheres and vertex pool, or from plain vertex
//! and index buffers, without the copy a [`PrimitiveSet`](super::PrimitiveSet) makes (36 or
//! 72 bytes per triangle). The packet BVH is built from them, and the packet engine's shading
//! reads its hits' triangles from them; the values are the [`PrimitiveSet`]'s bit for bit
//! (edges computed from the corners by the same subtraction).

use super::Primitives;
use crate::kernels::TriangleTest;
use crate::scene::Scene;
use glam::Vec3;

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

/// Spheres and triangle meshes given as plain buffers: sphere centres and radii, and one
/// vertex pool with the triangles' vertex indices into it (what [`crate::Accel`] is built
/// from).
#[derive(Debug, Clone, Default)]
pub struct MeshBuffers {
    pub spheres: Vec<(Vec3, f32)>,
    pub positions: Vec<Vec3>,
    pub indices: Vec<[u32; 3]>,
    pub test: TriangleTest,
}

impl Primitives for MeshBuffers {
    #[inline]
    fn sphere_count(&self) -> usize {
        self.spheres.len()
    }
    #[inline]
    fn triangle_count(&self) -> usize {
        self.indices.len()
    }
    #[inline]
    fn sphere(&self, i: usize) -> (Vec3, f32) {
        self.spheres[i]
    }
    #[inline]
    fn corners(&self, j: usize) -> [Vec3; 3] {
        self.indices[j].map(|i| self.positions[i as usize])
    }
    #[inline]
    fn triangle_test(&self) -> TriangleTest {
        self.test
    }
}
