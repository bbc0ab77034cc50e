//! The packet BVH's leaves, made from the binary tree's leaf ranges: one SoA batch of each kind
//! per leaf, built in parallel (leaf after leaf in node order, so the batches' order, and the
//! tree, do not depend on the thread count) and without an allocation per leaf.

use super::Primitives;
use super::bvh2::BvhNode;
use super::leaves::{Leaf, Leaves, NONE};
use crate::kernels::{SphereBatch, TriangleBatch, TriangleTest};
use rayon::prelude::*;

/// Which kinds a leaf holds.
const TRIANGLES: u8 = 1;
const SPHERES: u8 = 2;

/// Makes the batches of the binary tree's leaves (`nodes`, whose leaves index `order`) and
/// writes each leaf's batches into its node ([`Leaf::encode`]).
pub(super) fn build_leaves<P: Primitives>(prims: &P, nodes: &mut [BvhNode], order: &[u32]) -> Leaves {
    let n_spheres = prims.sphere_count() as u32;
    let test = prims.triangle_test();
    let range = |n: &BvhNode| &order[n.first as usize..(n.first + n.count) as usize];
    let leaf_nodes: Vec<u32> = (0..nodes.len() as u32).filter(|&k| nodes[k as usize].is_leaf()).collect();
    let kinds: Vec<u8> = leaf_nodes
        .par_iter()
        .map(|&k| {
            range(&nodes[k as usize])
                .iter()
                .fold(0, |kind, &p| kind | if p < n_spheres { SPHERES } else { TRIANGLES })
        })
        .collect();
    // Batch numbers in leaf order.
    let mut leaves = Leaves { watertight: test == TriangleTest::Watertight, ..Leaves::default() };
    let (mut tri_leaves, mut sph_leaves) = (Vec::new(), Vec::new());
    let mut encoded = Vec::with_capacity(leaf_nodes.len());
    for (&k, &kind) in leaf_nodes.iter().zip(&kinds) {
        let mut leaf = Leaf { triangles: NONE, spheres: NONE };
        if kind & TRIANGLES != 0 {
            leaf.triangles = tri_leaves.len() as u32;
            tri_leaves.push(k);
        }
        if kind & SPHERES != 0 {
            leaf.spheres = sph_leaves.len() as u32;
            sph_leaves.push(k);
        }
        if kind == TRIANGLES | SPHERES {
            leaves.mixed.push(leaf);
        }
        encoded.push(leaf);
    }
    let nodes_ro: &[BvhNode] = nodes;
    leaves.triangles = tri_leaves
        .par_iter()
        .map(|&k| {
            let ids = range(&nodes_ro[k as usize]).iter().filter(|&&p| p >= n_spheres);
            let j = |p: u32| (p - n_spheres) as usize;
            match test {
                TriangleTest::Moeller => TriangleBatch::collect(
                    test,
                    ids.map(|&p| {
                        let t = prims.triangle(j(p));
                        (p, [t.v0, t.e1, t.e2])
                    }),
                ),
                TriangleTest::Watertight => TriangleBatch::collect(test, ids.map(|&p| (p, prims.corners(j(p))))),
            }
        })
        .collect();
    leaves.spheres = sph_leaves
        .par_iter()
        .map(|&k| {
            let ids = range(&nodes_ro[k as usize]).iter().filter(|&&p| p < n_spheres);
            SphereBatch::collect(ids.map(|&p| {
                let (c, r) = prims.sphere(p as usize);
                (p, c, r)
            }))
        })
        .collect();
    for (&k, leaf) in leaf_nodes.iter().zip(&encoded) {
        leaf.encode(&mut nodes[k as usize]);
    }
    leaves
}
