//! Primitives read in place from plain vertex and index buffers, without the copy a
//! [`PrimitiveSet`](super::PrimitiveSet) makes (36 or 72 bytes per triangle); the values are
//! the [`PrimitiveSet`](super::PrimitiveSet)'s bit for bit (edges computed from the corners by
//! the same subtraction). The renderer reads a scene's own arrays the same way, through its
//! own [`Primitives`] source.

use super::Primitives;
use crate::kernels::TriangleTest;
use glam::Vec3;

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
