//! Packets of 8 rays through the binary tree (the packet BVH's [`PacketTree::Binary`]
//! setting), and one ray through it on the leaf batches.
//!
//! A packet tests a node's box for all its lanes at once and descends while any lane is
//! inside, nearer child first by the vote of the lanes that enter both. When at most
//! `single_ray_threshold` lanes are left in a subtree, each of them finishes that subtree
//! alone, testing a leaf's 8 primitives at once with the ray broadcast across the lanes
//! (Embree's "hybrid" idea on the same tree). The box test is conservative: it never rejects a
//! box that contains a hit, including rays lying in a box's face plane.
//!
//! [`PacketTree::Binary`]: crate::accel::config::PacketTree::Binary

use super::node::BvhNode;
use super::traversal::traverse_binary;
use crate::accel::config::TraversalConfig;
use crate::accel::leaves::{Leaves, NONE};
use crate::geometry::Hit;
use crate::geometry::aabb::SLAB_FAR_SCALE;
use crate::geometry::ray8::set_lane_hit;
use crate::geometry::{Hit8, Ray, Ray8};
use crate::simd::f32x8;

/// Closest hits (or, with `any_hit`, occlusion in `hits.mask`) of a packet through the binary
/// tree `nodes`, whose leaves encode their batches in `leaves`.
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
pub(crate) fn traverse_packet8(
    nodes: &[BvhNode],
    leaves: &Leaves,
    cfg: &TraversalConfig,
    rays: &mut Ray8,
    hits: &mut Hit8,
    any_hit: bool,
) {
    if leaves.is_empty() {
        return;
    }
    // The watertight test's per-ray shear, once per packet (origins and directions stay).
    let sheared = leaves.sheared8(rays);
    let mut stack = [0u32; 64];
    let mut sp = 0usize;
    let mut node = 0usize;
    let (mut mask, _) = box8(&nodes[0], rays);
    if !mask.any() {
        return;
    }
    loop {
        let bits = mask.to_bitmask();
        let n = &nodes[node];
        if bits.count_ones() <= cfg.single_ray_threshold {
            for lane in 0..8 {
                if bits & (1 << lane) != 0 {
                    single_lane(nodes, leaves, node, rays, hits, lane, any_hit);
                }
            }
        } else if n.is_leaf() {
            leaves.leaf_packet(&n.packet_leaf(), rays, hits, sheared.as_ref(), any_hit, None);
        } else {
            let (a, b) = (n.first as usize, n.first as usize + 1);
            let (ma, ta) = box8(&nodes[a], rays);
            let (mb, tb) = box8(&nodes[b], rays);
            match (ma.any(), mb.any()) {
                (true, true) => {
                    // Nearer child first, by majority of the lanes that enter both.
                    let both = ma & mb;
                    let a_first =
                        (ta.simd_le(tb) & both).to_bitmask().count_ones() * 2 >= both.to_bitmask().count_ones();
                    let (near, far, near_mask) = if a_first { (a, b, ma) } else { (b, a, mb) };
                    prefetch(nodes, leaves, near);
                    prefetch(nodes, leaves, far);
                    if sp < stack.len() {
                        stack[sp] = far as u32;
                        sp += 1;
                    } else {
                        // Deeper than the stack: finish the far side lane by lane now.
                        let far_bits = if a_first { mb } else { ma }.to_bitmask();
                        for lane in 0..8 {
                            if far_bits & (1 << lane) != 0 {
                                single_lane(nodes, leaves, far, rays, hits, lane, any_hit);
                            }
                        }
                    }
                    node = near;
                    mask = near_mask;
                    continue;
                }
                (true, false) => {
                    prefetch(nodes, leaves, a);
                    node = a;
                    mask = ma;
                    continue;
                }
                (false, true) => {
                    prefetch(nodes, leaves, b);
                    node = b;
                    mask = mb;
                    continue;
                }
                (false, false) => {}
            }
        }
        if any_hit {
            // Occluded lanes are done: deactivate them.
            rays.tmax = hits.mask.select(f32x8::NEG_INFINITY, rays.tmax);
        }
        loop {
            if sp == 0 || !rays.active().any() {
                return;
            }
            sp -= 1;
            node = stack[sp] as usize;
            let (m, _) = box8(&nodes[node], rays);
            if m.any() {
                mask = m;
                break;
            }
        }
    }
}

/// Lane `lane` finishes the subtree under `node` alone; its hit goes back into the packet.
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
fn single_lane(
    nodes: &[BvhNode],
    leaves: &Leaves,
    node: usize,
    rays: &mut Ray8,
    hits: &mut Hit8,
    lane: usize,
    any_hit: bool,
) {
    let found = intersect1(nodes, leaves, node, &rays.lane(lane), any_hit);
    set_lane_hit(rays, hits, lane, found);
}

/// One ray through the binary tree from node `root`.
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
pub(crate) fn intersect1(nodes: &[BvhNode], leaves: &Leaves, root: usize, ray: &Ray, any_hit: bool) -> Option<Hit> {
    let packet = Ray8::splat(ray);
    let sheared = leaves.sheared1(ray);
    traverse_binary(nodes, root, ray, any_hit, &mut |n: &BvhNode, r: &Ray, best: Option<&Hit>| {
        leaves.leaf1(&n.packet_leaf(), &packet, sheared.as_ref(), r.tmax).filter(|h| best.is_none_or(|b| h.precedes(b)))
    })
}

/// The 8 lanes against one node's box: (lanes inside, their entry distances).
#[inline(always)]
pub(crate) fn box8(node: &BvhNode, r: &Ray8) -> (f32x8, f32x8) {
    #[inline(always)]
    fn slab(lo: f32, hi: f32, o: f32x8, inv: f32x8) -> (f32x8, f32x8) {
        let t0 = (f32x8::splat(lo) - o) * inv;
        let t1 = (f32x8::splat(hi) - o) * inv;
        // A NaN slab (ray in the slab's plane, 0·inf) does not constrain the ray.
        let flat = t0.is_nan() | t1.is_nan();
        (flat.select(f32x8::NEG_INFINITY, t0.fast_min(t1)), flat.select(f32x8::INFINITY, t0.fast_max(t1)))
    }
    let (nx, fx) = slab(node.min[0], node.max[0], r.origin.x, r.inv_dir.x);
    let (ny, fy) = slab(node.min[1], node.max[1], r.origin.y, r.inv_dir.y);
    let (nz, fz) = slab(node.min[2], node.max[2], r.origin.z, r.inv_dir.z);
    let s = f32x8::splat(SLAB_FAR_SCALE);
    let enter = r.tmin.fast_max(nx).fast_max(ny).fast_max(nz);
    let exit = r.tmax.fast_min(fx * s).fast_min(fy * s).fast_min(fz * s);
    (enter.simd_le(exit), enter)
}

/// Starts loading what visiting `node` will read next: its children's boxes (adjacent, one
/// or two cache lines) or its leaf's triangle batch.
#[inline(always)]
fn prefetch(nodes: &[BvhNode], leaves: &Leaves, node: usize) {
    let n = &nodes[node];
    if !n.is_leaf() {
        // Two lines: the pair of 32-byte children need not be 64-byte aligned.
        crate::accel::prefetch_lines(nodes.as_ptr().wrapping_add(n.first as usize), 2);
    } else if n.first != NONE {
        leaves.prefetch_triangles(n.first, 5);
    }
}
