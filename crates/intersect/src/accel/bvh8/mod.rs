//! An 8-wide BVH for single rays: each node holds its children's boxes as SoA f32x8 lanes, so
//! one ray tests all 8 child boxes with a handful of SIMD instructions (Embree's BVH8 idea).
//!
//! Built by collapsing the binary SAH tree (`collapse`): a node keeps opening its
//! largest-area inner child until it has 8 children. Leaves are the binary tree's
//! leaves, with the same 8-wide primitive batches, so a ray's closest hit is bit-identical to
//! the other traversals', the primitive of a tie at exactly equal t included (the lowest
//! number, `Hit::precedes`). The child box test is conservative, NaN from rays lying in a
//! slab's plane included.

//! One file per traversal: one ray (`traversal1`), 8 rays lane by lane against each child box
//! (`traversal8`), 8 coherent rays by their interval frustum (`coherent8`, `frustum`); the
//! order hit children are visited in, and the one-ray stack, in `child_order`.

pub(crate) mod all_hits;
mod child_order;
pub(crate) mod coherent8;
mod collapse;
pub(crate) mod node;
pub(crate) mod quantised;
#[cfg(feature = "variants")]
pub mod stream;
mod traversal1;
pub(crate) mod traversal8;

pub use node::Bvh8Node;
pub use quantised::Bvh8QNode;

use crate::accel::leaves::Leaves;
use crate::geometry::Hit;
use crate::geometry::ray8::set_lane_hit;
use crate::geometry::{Hit8, Ray8};
use crate::simd::set_lanes;
use node::{EMPTY, LEAF_BIT, leaf_of};
use quantised::{NodeRef, QUANTISED, quantise};
use rayon::prelude::*;

pub struct Bvh8 {
    /// The nodes; where the tree is quantised, only the few kept exact.
    pub nodes: Vec<Bvh8Node>,
    /// The quantised nodes (empty for an exact tree): node r is `qnodes[r]`, or, where its
    /// `exact` names one, that entry of `nodes`.
    pub qnodes: Vec<Bvh8QNode>,
    /// The root's own child reference (a leaf for tiny scenes).
    pub root: u32,
}

impl Bvh8 {
    /// Bytes allocated for the nodes.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Bvh8Node>()
            + self.qnodes.capacity() * std::mem::size_of::<Bvh8QNode>()
    }

    /// Nodes in the tree.
    pub fn node_count(&self) -> usize {
        if self.qnodes.is_empty() { self.nodes.len() } else { self.qnodes.len() }
    }

    /// Node `r` as the traversals read it.
    #[inline(always)]
    pub(crate) fn node(&self, r: u32) -> NodeRef<'_> {
        if self.qnodes.is_empty() {
            return NodeRef::Exact(&self.nodes[r as usize]);
        }
        let q = &self.qnodes[r as usize];
        if q.exact == QUANTISED { NodeRef::Quantised(q) } else { NodeRef::Exact(&self.nodes[q.exact as usize]) }
    }

    /// The same tree with quantised nodes (`quantised`): each node's child boxes as bytes,
    /// conservative, in parallel; a node the bytes cannot span stays exact.
    pub fn quantise(self) -> Self {
        let q: Vec<Option<Bvh8QNode>> = self.nodes.par_iter().map(quantise).collect();
        let mut exact = Vec::new();
        let qnodes = q
            .into_iter()
            .zip(&self.nodes)
            .map(|(q, n)| {
                q.unwrap_or_else(|| {
                    exact.push(*n);
                    Bvh8QNode { exact: exact.len() as u32 - 1, ..Bvh8QNode::STAND_IN }
                })
            })
            .collect();
        Bvh8 { nodes: exact, qnodes, root: self.root }
    }

    /// A tree that is one leaf: its primitives meet the lanes straight away, without the
    /// coherence test, the lane-by-lane traversal or the frustum that would cull some of its
    /// at most 16 (PERF.md section 5). False, nothing done, for any other tree.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(crate) fn root_leaf_packet(&self, leaves: &Leaves, rays: &mut Ray8, hits: &mut Hit8, any_hit: bool) -> bool {
        if self.root == EMPTY || self.root & LEAF_BIT == 0 {
            return false;
        }
        if rays.active().any() {
            let sheared = leaves.sheared8(rays);
            leaves.leaf_packet(&leaf_of(leaves, self.root), rays, hits, sheared.as_ref(), any_hit, None);
        }
        true
    }

    /// Lane `lane` finishes the subtree under child reference `r` alone; its hit goes back into
    /// the packet.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(crate) fn single_lane(
        &self,
        leaves: &Leaves,
        r: u32,
        rays: &mut Ray8,
        hits: &mut Hit8,
        lane: usize,
        any_hit: bool,
    ) {
        // SAFETY: this function is compiled for, and only called with, the kernels' set.
        let found: Option<Hit> = unsafe { self.intersect_from(leaves, r, &rays.lane(lane), any_hit) };
        set_lane_hit(rays, hits, lane, found);
    }

    /// The lanes in `bits` finish the subtree under child reference `r` alone, one after
    /// another; their hits go back into the packet. A lane's hit changes only its own lane, so
    /// the lanes are made rays once, by one transpose ([`Ray8::lanes`]): for a scattered packet,
    /// all of whose lanes go alone; [`Self::single_lane`] is for the one or two lanes the packet
    /// traversal hands over.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(crate) fn single_lanes(
        &self,
        leaves: &Leaves,
        r: u32,
        rays: &mut Ray8,
        hits: &mut Hit8,
        bits: u32,
        any_hit: bool,
    ) {
        let lanes = rays.lanes();
        for lane in set_lanes(bits) {
            // SAFETY: this function is compiled for, and only called with, the kernels' set.
            let found: Option<Hit> = unsafe { self.intersect_from(leaves, r, &lanes[lane], any_hit) };
            set_lane_hit(rays, hits, lane, found);
        }
    }
}
