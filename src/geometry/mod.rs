//! Rays, boxes and the scalar intersection kernels shared by every engine.

pub mod aabb;
pub mod offset;
pub mod ray;
pub mod real;
pub mod sphere_intersector;
pub mod triangle_intersector_moeller;
pub mod triangle_intersector_watertight;

pub use aabb::Aabb;
pub use offset::offset_ray_origin;
pub use ray::Ray;
pub use real::{Real, RealVec3};

/// Which ray–triangle test the aggregates run (both engines, scalar and 8-wide kernels alike).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TriangleTest {
    /// Möller–Trumbore on a vertex and two edges: fast, but rays aimed at shared edges and
    /// vertices can pass between neighbouring triangles.
    Moeller,
    /// Woop, Benthin and Wald (2013): no ray passes between triangles sharing an edge or vertex.
    #[default]
    Watertight,
}

impl TriangleTest {
    pub fn name(self) -> &'static str {
        match self {
            TriangleTest::Moeller => "moeller",
            TriangleTest::Watertight => "watertight",
        }
    }
}
