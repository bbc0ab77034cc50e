//! The binary tree's node: 32 bytes, a box and either a leaf's range or its children.

use crate::accel::leaves::{Leaf, NONE};
use crate::geometry::Aabb;
use glam::Vec3;

/// One node: its box, and either (first primitive, count > 0) for a leaf or (left child, 0)
/// for an inner node whose right child is left + 1.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct BvhNode {
    pub min: [f32; 3],
    pub first: u32,
    pub max: [f32; 3],
    pub count: u32,
}

impl BvhNode {
    #[inline]
    pub fn aabb(&self) -> Aabb {
        Aabb::new(Vec3::from(self.min), Vec3::from(self.max))
    }
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }

    /// The packet BVH's leaf this leaf node encodes: `first` is the triangle batch, `count` the
    /// sphere batch + 1 (u32::MAX for none), so a leaf costs no more than its node.
    #[inline]
    pub fn packet_leaf(&self) -> Leaf {
        Leaf { triangles: self.first, spheres: if self.count == NONE { NONE } else { self.count - 1 } }
    }

    /// Makes this node the leaf node that encodes `leaf` ([`packet_leaf`](Self::packet_leaf)).
    pub(crate) fn set_packet_leaf(&mut self, leaf: &Leaf) {
        self.first = leaf.triangles;
        self.count = if leaf.spheres == NONE { NONE } else { leaf.spheres + 1 };
    }
}

/// A placeholder node, overwritten before the build returns.
pub(crate) const EMPTY_NODE: BvhNode = BvhNode { min: [0.0; 3], first: 0, max: [0.0; 3], count: 0 };
