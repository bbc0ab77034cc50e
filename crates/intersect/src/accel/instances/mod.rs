//! Instances: a small tree over placements of shared geometries, each placement a
//! [`Transform`] and the number of one geometry (the caller's array of inner structures), the
//! two-level structure of Embree's instance geometries and pbrt's object instances.
//!
//! The top level is its own binary tree (built by the same binned-SAH builder as every tree,
//! over the placements' world boxes) and its own traversals; a leaf's placements move the
//! ray(s) into object space ([`Transform`], 8 at a time for packets) and ask the inner
//! structure's existing queries (one ray, 8 rays, occlusion), then keep the closest hit.
//! Hits come back as the inner structure's hit (t is the same in both spaces: directions are
//! not renormalised) and the placement's number ([`InstanceHit`]); mapping surface data back to
//! world space is the caller's (the renderer's shading).
//!
//! **Ties.** Two placements may give exactly the same t (two identical placements, or one
//! surface shared by two): the lower placement number wins, whatever order a traversal meets
//! them in, so every traversal and both engines report the same placement. Each inner query
//! runs to the search limit of the best hit so far ([`Hit::search_limit`], a little beyond
//! it), and what it finds is kept if nearer, or at the same t on a lower placement. (Within one
//! placement the inner structure's own rule holds: the lower primitive number.)

mod one_ray;
mod packet;
mod transform;

pub use packet::{Packet8, PacketInstances};
pub use transform::{Rows, Transform};

use super::bvh2::{self, BvhNode};
use super::config::BuildOptions;
use crate::geometry::{Aabb, Hit, Real};

/// One placement: geometry number `geometry` (an index into the caller's inner structures) seen
/// through `transform`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instance {
    pub geometry: u32,
    pub transform: Transform,
}

/// A hit through an [`InstanceTree`]: the inner structure's hit and the placement's number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstanceHit<R: Real = f32> {
    pub hit: Hit<R>,
    pub instance: u32,
}

/// The top-level tree over placements.
#[derive(Debug, Clone)]
pub struct InstanceTree {
    nodes: Vec<BvhNode>,
    /// Placement numbers in leaf order.
    order: Vec<u32>,
    instances: Vec<Instance>,
}

/// The top level's build: leaves of up to 2 placements (an inner query costs far more than a
/// box test).
const TOP_BUILD: BuildOptions =
    BuildOptions { bins: 16, max_leaf: 2, traversal_cost: 1.0, leaf_batch: 1, batch_cost: 1.0 };

impl InstanceTree {
    /// The tree over `instances`, geometry g having object-space box `bounds[g]` (an empty box
    /// for an empty geometry: its placements are never met).
    ///
    /// # Panics
    /// When a placement names a geometry past `bounds`.
    pub fn build(instances: Vec<Instance>, bounds: &[Aabb]) -> Self {
        let boxes: Vec<Aabb> =
            instances.iter().map(|i| i.transform.world_bounds(bounds[i.geometry as usize])).collect();
        let (nodes, order) = bvh2::build(instances.len(), |k| boxes[k as usize], TOP_BUILD);
        InstanceTree { nodes, order, instances }
    }

    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }

    /// Bytes of the top level: its nodes, leaf order and placements.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<BvhNode>()
            + self.order.capacity() * 4
            + self.instances.capacity() * std::mem::size_of::<Instance>()
    }

    /// Nodes of the top-level tree.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
}

#[cfg(test)]
mod tests;
