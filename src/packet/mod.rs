//! SIMD packet kernels: 8 rays in structure-of-arrays form (`wide::f32x8`) against
//! primitives, and SoA batches of 8 primitives.
//!
//! Every kernel performs the same IEEE operations in the same order as its scalar twin in
//! `geometry`, lane by lane, so packet results equal scalar results bit for bit (tested in
//! tests/packet_kernels.rs). These are the building blocks of the packet engine.

pub mod ray_packet;
pub mod sphere_intersector8;
pub mod triangle_intersector_moeller8;
pub mod triangle_intersector_watertight8;

pub use ray_packet::{HitPacket, RayPacket};
pub use sphere_intersector8::SphereBatch;
pub use triangle_intersector_moeller8::TriangleBatch;

/// Rays per packet and primitives per batch.
pub const WIDTH: usize = 8;
