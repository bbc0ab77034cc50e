//! The 8-wide tree built by collapsing the binary SAH tree: a node keeps opening its
//! largest-area inner child until it has 8 children. Leaves are the binary tree's leaves.
//!
//! Nodes are stored in preorder (a node, then its children's subtrees in slot order). The top
//! levels' subtrees collapse as parallel tasks into their own arrays, appended in slot order,
//! so the layout is the sequential one whatever the thread count.

use super::Bvh8;
use super::node::{Bvh8Node, EMPTY, EMPTY_HI, EMPTY_LO, LEAF_BIT, leaf_ref};
use crate::accel::bvh2::BvhNode;
use crate::accel::leaves::Leaves;
use rayon::prelude::*;

/// Levels of the 8-wide tree whose children's subtrees collapse as parallel tasks (up to 8 and
/// 64 of them).
const PARALLEL_LEVELS: u32 = 2;

/// A node with no child yet: empty slots hold the inverted box of [`EMPTY_LO`] and
/// [`EMPTY_HI`].
const NO_CHILDREN: Bvh8Node = Bvh8Node { lo: [[EMPTY_LO; 8]; 3], hi: [[EMPTY_HI; 8]; 3], child: [EMPTY; 8] };

impl Bvh8 {
    /// Collapses the binary tree `bin`, whose leaves encode their batches in `leaves`
    /// (`BvhNode::packet_leaf`), into 8-wide nodes.
    pub fn from_binary(bin: &[BvhNode], leaves: &Leaves) -> Self {
        if leaves.is_empty() {
            return Bvh8 { nodes: Vec::new(), qnodes: Vec::new(), root: EMPTY };
        }
        if bin[0].is_leaf() {
            return Bvh8 { nodes: Vec::new(), qnodes: Vec::new(), root: leaf_ref(bin[0].packet_leaf(), leaves) };
        }
        let mut nodes = collapse(bin, 0, leaves, PARALLEL_LEVELS);
        nodes.shrink_to_fit();
        Bvh8 { nodes, qnodes: Vec::new(), root: 0 }
    }
}

/// The binary nodes that become the children of the 8-wide node made from binary node `root`,
/// in slot order: its two children, then while fewer than 8, the inner one of largest surface
/// area (the last of equal ones) replaced by its two children (moving the last slot into its
/// place).
fn open(bin: &[BvhNode], root: usize) -> ([usize; 8], usize) {
    let area = |k: usize| bin[k].aabb().area();
    let first = bin[root].first as usize;
    let (mut kids, mut areas) = ([0usize; 8], [0.0f32; 8]);
    (kids[0], kids[1]) = (first, first + 1);
    (areas[0], areas[1]) = (area(first), area(first + 1));
    let mut n = 2;
    while n < 8 {
        let mut pick: Option<usize> = None;
        for i in 0..n {
            if !bin[kids[i]].is_leaf() && pick.is_none_or(|p| areas[i].total_cmp(&areas[p]).is_ge()) {
                pick = Some(i);
            }
        }
        let Some(p) = pick else { break };
        let k = bin[kids[p]].first as usize;
        (kids[p], areas[p]) = (kids[n - 1], areas[n - 1]);
        (kids[n - 1], areas[n - 1]) = (k, area(k));
        (kids[n], areas[n]) = (k + 1, area(k + 1));
        n += 1;
    }
    (kids, n)
}

/// Writes child `slot` of `node`: binary node `b`'s box and the reference `child`.
fn set_child(node: &mut Bvh8Node, slot: usize, b: &BvhNode, child: u32) {
    for a in 0..3 {
        node.lo[a][slot] = b.min[a];
        node.hi[a][slot] = b.max[a];
    }
    node.child[slot] = child;
}

/// The 8-wide subtree made from binary node `root` (an inner node), its root first and child
/// indices relative to it; the children's subtrees in parallel for `levels` more levels.
fn collapse(bin: &[BvhNode], root: usize, leaves: &Leaves, levels: u32) -> Vec<Bvh8Node> {
    let mut nodes = Vec::new();
    if levels == 0 {
        collapse_into(bin, root, leaves, &mut nodes);
        return nodes;
    }
    let (kids, n) = open(bin, root);
    let subtrees: Vec<Option<Vec<Bvh8Node>>> =
        kids[..n].par_iter().map(|&k| (!bin[k].is_leaf()).then(|| collapse(bin, k, leaves, levels - 1))).collect();
    nodes.push(NO_CHILDREN);
    for (slot, (&k, sub)) in kids[..n].iter().zip(subtrees).enumerate() {
        let child = match sub {
            None => leaf_ref(bin[k].packet_leaf(), leaves),
            Some(sub) => {
                let base = nodes.len() as u32;
                nodes.extend(sub.into_iter().map(|mut c| {
                    for r in &mut c.child {
                        if *r != EMPTY && *r & LEAF_BIT == 0 {
                            *r += base;
                        }
                    }
                    c
                }));
                base
            }
        };
        set_child(&mut nodes[0], slot, &bin[k], child);
    }
    nodes
}

/// [`collapse`] on one thread, appending to `nodes`: returns the new node's index.
fn collapse_into(bin: &[BvhNode], root: usize, leaves: &Leaves, nodes: &mut Vec<Bvh8Node>) -> u32 {
    let (kids, n) = open(bin, root);
    let me = nodes.len();
    nodes.push(NO_CHILDREN);
    for (slot, &k) in kids[..n].iter().enumerate() {
        let b = &bin[k];
        let child = if b.is_leaf() { leaf_ref(b.packet_leaf(), leaves) } else { collapse_into(bin, k, leaves, nodes) };
        set_child(&mut nodes[me], slot, b, child);
    }
    me as u32
}
