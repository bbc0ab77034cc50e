//! The packet BVH's leaves, made from the binary tree's leaf ranges: one SoA batch of each kind
//! per leaf, built in parallel (leaf after leaf in node order, so the batches' order, and the
//! tree, do not depend on the thread count) and without an allocation per leaf.

use super::Primitives;
use super::bvh2::BvhNode;
use super::config::LeafLayout;
use super::leaves::{LEAF_INDEX_LIMIT, Leaf, Leaves, NONE};
use crate::kernels::triangle_packed::{PAD, pack, packed_words};
use crate::kernels::{Spheres8, TriangleTest, Triangles8};
use glam::Vec3;
use rayon::prelude::*;

/// Which kinds a leaf holds.
const TRIANGLES: u8 = 1;
const SPHERES: u8 = 2;

/// Makes the batches of the binary tree's leaves (`nodes`, whose leaves index `order`), their
/// triangles laid out as `layout` says, and writes each leaf's batches into its node
/// ([`Leaf::encode`]).
pub(super) fn build_leaves<P: Primitives>(
    prims: &P,
    nodes: &mut [BvhNode],
    order: &[u32],
    layout: LeafLayout,
) -> Leaves {
    let n_spheres = prims.sphere_count() as u32;
    let test = prims.triangle_test();
    let range = |n: &BvhNode| &order[n.first as usize..(n.first + n.count) as usize];
    let leaf_nodes: Vec<u32> = (0..nodes.len() as u32).filter(|&k| nodes[k as usize].is_leaf()).collect();
    let kinds: Vec<u8> = leaf_nodes
        .par_iter()
        .map(|&k| {
            range(&nodes[k as usize]).iter().fold(0, |kind, &p| kind | if p < n_spheres { SPHERES } else { TRIANGLES })
        })
        .collect();
    // Batch numbers in leaf order.
    let mut leaves = Leaves { watertight: test == TriangleTest::Watertight, ..Leaves::default() };
    let (mut tri_leaves, mut sph_leaves) = (Vec::new(), Vec::new());
    let mut encoded: Vec<Leaf> = Vec::with_capacity(leaf_nodes.len());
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
    // A leaf's triangles: (id, corners, the vectors its batch holds).
    let triangles = |k: u32| {
        let mut tris = [(0u32, [Vec3::ZERO; 3], [Vec3::ZERO; 3]); 8];
        let mut n = 0;
        for &p in range(&nodes_ro[k as usize]).iter().filter(|&&p| p >= n_spheres) {
            let j = (p - n_spheres) as usize;
            let corners = prims.corners(j);
            let vectors = match test {
                TriangleTest::Moeller => {
                    let t = prims.triangle(j);
                    [t.v0, t.e1, t.e2]
                }
                TriangleTest::Watertight => corners,
            };
            tris[n] = (p, corners, vectors);
            n += 1;
        }
        (tris, n)
    };
    match layout {
        LeafLayout::Batches => {
            leaves.triangles = tri_leaves
                .par_iter()
                .map(|&k| {
                    let (tris, n) = triangles(k);
                    Triangles8::collect(test, tris[..n].iter().map(|t| (t.0, t.2)))
                })
                .collect();
        }
        LeafLayout::Packed => {
            let offsets = pack_leaves(&tri_leaves, &triangles, test, &mut leaves.packed);
            for leaf in &mut encoded {
                if leaf.triangles != NONE {
                    leaf.triangles = offsets[leaf.triangles as usize];
                }
            }
            for m in &mut leaves.mixed {
                m.triangles = offsets[m.triangles as usize];
            }
        }
    }
    leaves.spheres = sph_leaves
        .par_iter()
        .map(|&k| {
            let ids = range(&nodes_ro[k as usize]).iter().filter(|&&p| p < n_spheres);
            Spheres8::collect(ids.map(|&p| {
                let (c, r) = prims.sphere(p as usize);
                (p, c, r)
            }))
        })
        .collect();
    for (&k, leaf) in leaf_nodes.iter().zip(&encoded) {
        nodes[k as usize].set_packet_leaf(leaf);
    }
    leaves.mixed.shrink_to_fit();
    leaves
}

/// Packs the triangle leaves `tri_leaves` (whose triangles `triangles` gives) into `packed`, in
/// order, followed (where there is one) by the spare words unpacking reads past the last leaf; returns each leaf's
/// word offset. Two parallel passes: each leaf's size, then each leaf into its own slice.
fn pack_leaves<F>(tri_leaves: &[u32], triangles: &F, test: TriangleTest, packed: &mut Vec<u32>) -> Vec<u32>
where
    F: Fn(u32) -> ([(u32, [Vec3; 3], [Vec3; 3]); 8], usize) + Sync,
{
    let sizes: Vec<usize> = tri_leaves
        .par_iter()
        .map(|&k| {
            let (tris, n) = triangles(k);
            packed_words(&tris[..n], test)
        })
        .collect();
    let mut offsets = Vec::with_capacity(sizes.len());
    let mut total = 0usize;
    for &s in &sizes {
        offsets.push(total as u32);
        total += s;
    }
    assert!(
        total <= LEAF_INDEX_LIMIT,
        "{total} words of packed leaves: more than a leaf reference addresses (use LeafLayout::Batches)"
    );
    // No leaf, no spare words: the leaves of an empty scene stay empty.
    *packed = if total == 0 { Vec::new() } else { vec![0u32; total + PAD] };
    let mut slices = Vec::with_capacity(sizes.len());
    let mut rest = &mut packed[..total];
    for &s in &sizes {
        let (leaf, tail) = rest.split_at_mut(s);
        slices.push(leaf);
        rest = tail;
    }
    slices.into_par_iter().zip(tri_leaves).for_each(|(out, &k)| {
        let (tris, n) = triangles(k);
        pack(&tris[..n], test, out);
    });
    offsets
}
