//! Acceleration: the primitives in intersection-ready form, the binned-SAH BVH over them, and
//! the brute-force loop the BVH is tested against.

pub mod brute_force;
pub mod bvh;
pub mod bvh8;
pub mod bvh_intersector_packet8;
pub mod primitives;

pub use brute_force::BruteForce;
pub use bvh::{Bvh, BvhNode};
pub use bvh_intersector_packet8::PacketBvh;
pub use primitives::{Hit, PrimitiveSet};

use crate::geometry::Ray;

/// Anything that answers closest-hit and any-hit queries over a [`PrimitiveSet`].
pub trait Aggregate: Sync {
    fn intersect(&self, ray: &Ray) -> Option<Hit>;
    fn occluded(&self, ray: &Ray) -> bool;
}
