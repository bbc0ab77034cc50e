//! Instanced geometry: prototypes (meshes kept once, in their own space) and their placements.
//!
//! A prototype's triangles index the scene's one vertex pool, as the scene's own triangles do,
//! with its positions and normals in object space; each [`Instance`] places one prototype with
//! a transform (object to world). The scene's own spheres and triangles are placed once,
//! untransformed. The engines trace placements through a top-level tree
//! ([`octoray_intersect::accel::instances`]) and shade their hits in world space.

use super::shape::{Sphere, Triangle};
pub use octoray_intersect::accel::instances::Transform;

/// Geometry kept once and placed by [`Instance`]s.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Prototype {
    /// Where it came from (for messages and `octoray info`): the mesh file, or the glTF mesh.
    pub name: String,
    pub spheres: Vec<Sphere>,
    pub triangles: Vec<Triangle>,
}

impl Prototype {
    pub fn primitive_count(&self) -> usize {
        self.spheres.len() + self.triangles.len()
    }
}

/// One placement of prototype `prototype`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instance {
    pub prototype: u32,
    pub transform: Transform,
}

/// The most primitives a scene may hold once its placements are counted: every primitive the
/// engines meet has a 32-bit number (and u32::MAX means none).
pub const MAX_INSTANCED_PRIMITIVES: u64 = u32::MAX as u64 - 1;

/// Spheres and triangles of one mesh of a scene: its own (placed once) or a prototype's.
#[derive(Debug, Clone, Copy)]
pub struct MeshView<'a> {
    pub spheres: &'a [Sphere],
    pub triangles: &'a [Triangle],
}

impl<'a> MeshView<'a> {
    pub fn of_prototype(p: &'a Prototype) -> Self {
        MeshView { spheres: &p.spheres, triangles: &p.triangles }
    }
    pub fn len(&self) -> usize {
        self.spheres.len() + self.triangles.len()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
