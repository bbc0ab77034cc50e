//! The 8-wide tree built by collapsing the binary SAH tree: a node keeps opening its
//! largest-area inner child until it has 8 children. Leaves are the binary tree's leaves.

use super::node::{Bvh8Node, EMPTY, leaf_ref};
use super::Bvh8;
use crate::accel::bvh2::BvhNode;
use crate::accel::leaves::{Leaf, Leaves};

impl Bvh8 {
    /// Collapses the binary tree `bin`, whose leaves encode their batches in `leaves`
    /// ([`Leaf::of`]), into 8-wide nodes; leaves holding both kinds go to `leaves.mixed`.
    pub fn from_binary(bin: &[BvhNode], leaves: &mut Leaves) -> Self {
        let mut nodes = Vec::new();
        if leaves.is_empty() {
            return Bvh8 { nodes, root: EMPTY };
        }
        if bin[0].is_leaf() {
            return Bvh8 { nodes, root: leaf_ref(Leaf::of(&bin[0]), leaves) };
        }
        fn collapse(bin: &[BvhNode], root: usize, nodes: &mut Vec<Bvh8Node>, leaves: &mut Leaves) -> u32 {
            let area = |i: usize| bin[i].aabb().area();
            let mut kids: Vec<usize> = vec![bin[root].first as usize, bin[root].first as usize + 1];
            while kids.len() < 8 {
                // Open the inner child of largest surface area.
                let Some((pos, _)) = kids
                    .iter()
                    .enumerate()
                    .filter(|(_, k)| !bin[**k].is_leaf())
                    .max_by(|a, b| area(*a.1).total_cmp(&area(*b.1)))
                else {
                    break;
                };
                let k = kids.swap_remove(pos);
                kids.push(bin[k].first as usize);
                kids.push(bin[k].first as usize + 1);
            }
            let me = nodes.len();
            // Empty slots: a box at +inf in every axis, which no finite ray enters.
            nodes.push(Bvh8Node { lo: [[f32::INFINITY; 8]; 3], hi: [[f32::INFINITY; 8]; 3], child: [EMPTY; 8] });
            for (slot, &k) in kids.iter().enumerate() {
                let b = &bin[k];
                let child = if b.is_leaf() { leaf_ref(Leaf::of(b), leaves) } else { collapse(bin, k, nodes, leaves) };
                let n = &mut nodes[me];
                for a in 0..3 {
                    n.lo[a][slot] = b.min[a];
                    n.hi[a][slot] = b.max[a];
                }
                n.child[slot] = child;
            }
            me as u32
        }
        let root = collapse(bin, 0, &mut nodes, leaves);
        Bvh8 { nodes, root }
    }
}
