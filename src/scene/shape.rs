//! The scene's primitives: spheres, and triangles indexing one shared vertex pool.

use glam::{Vec2, Vec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    pub material: u32,
}

/// Marks a missing per-vertex normal or UV index.
pub const NO_INDEX: u32 = u32::MAX;

/// A triangle of the shared [`VertexPool`]: positions always, normals and UVs optional
/// (all three or none; `NO_INDEX` otherwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    pub p: [u32; 3],
    pub n: [u32; 3],
    pub uv: [u32; 3],
    pub material: u32,
}

impl Triangle {
    pub fn has_normals(&self) -> bool {
        self.n[0] != NO_INDEX
    }
    pub fn has_uvs(&self) -> bool {
        self.uv[0] != NO_INDEX
    }
}

/// Vertex attributes of every triangle in the scene (meshes are flattened into it at load).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VertexPool {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
}

impl VertexPool {
    #[inline]
    pub fn corners(&self, t: &Triangle) -> [Vec3; 3] {
        [self.positions[t.p[0] as usize], self.positions[t.p[1] as usize], self.positions[t.p[2] as usize]]
    }
}
