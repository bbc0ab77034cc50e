//! Coherent packet traversal of the 8-wide BVH: the packet's interval frustum alone walks the
//! inner nodes, and the 8 rays meet only the leaves (the idea of Embree's `intersectCoherent`
//! path for packets flagged coherent).
//!
//! A node costs one frustum test of its 8 child boxes (`packet_frustum.rs`), the same work as
//! one single ray's node test, instead of one 8-lane slab test per child. The children that
//! pass are visited nearest first by the frustum's entry bound (closest hits; occlusion takes
//! them in slot order, which finds the same answer without the sort); the stack holds one
//! scalar bound per entry, and an entry whose bound lies beyond the largest tmax of the lanes is
//! skipped. A leaf child that passes gets the lanes' own box test too (a leaf test costs
//! 8 triangle tests); in a leaf some lane enters, the frustum tests the 8 triangles' (or
//! spheres') own boxes (one test for all 8, `Frustum8::triangles`), and only those that
//! pass meet the 8 lanes in the packet leaf kernels (most triangles of a visited leaf hit no
//! lane); after it the frustum's tmax shrinks to the lanes' largest.
//!
//! Where the frustum is much wider than the rays (lanes far apart, as where a compacted list
//! of shadow rays wraps from one image row to the next), it passes leaves no lane enters.
//! Once more than `HAND_OVER_AFTER` such leaves outnumber the leaves some lane enters, the
//! packet hands what is left (the current node's children and the stack) to the per-lane
//! traversal of `traversal8`. Without that, such a packet visits most of a large mesh and
//! runs far slower than the per-lane traversal.
//!
//! Guarantees: the frustum's bounds are wider than every lane's own conservative slab test
//! (see `packet_frustum.rs`), so every leaf a lane's own traversal would test is tested here;
//! a leaf visited only because of the frustum adds no wrong hit (its hits are real and the
//! leaf kernels keep the closest). A primitive is skipped only where the frustum misses the
//! box the BVH builder puts around it, widened as the node boxes' test is, so as a leaf of
//! its own it would have been skipped too (`packet_frustum`'s tests check that no primitive a
//! lane hits is culled, axis-aligned, sliver, tiny and huge triangles included). Each lane's
//! closest hit therefore has the scalar t, u, v (the primitive may differ only where two
//! primitives give exactly the same t). Only for one-octant packets with finite reciprocal
//! directions, as the frustum needs.
//!
//! Costs more than the per-lane traversal when the frustum is wider than the rays but not
//! enough to hand over, or when the lanes stop at very different distances (one lane missing
//! the object keeps tmax at infinity for the whole packet; PERF.md section 5).

use super::Bvh8;
use super::child_order::sort_farthest_first;
use super::node::{EMPTY, LEAF_BIT, leaf_of};
use super::quantised::Planes;
use super::traversal8::{SlabRays8, child_interval8};
use crate::accel::config::TraversalConfig;
use crate::accel::frustum::Frustum8;
use crate::accel::leaves::Leaves;
use crate::geometry::Hit8;
use crate::geometry::Ray8;
use crate::simd::f32x8;
use crate::simd::set_lanes;
use std::mem::MaybeUninit;

/// Stack entries: up to 7 siblings per level; deeper than this, the per-lane traversal
/// finishes the subtree.
const STACK: usize = 256;
/// Leaves passed by the frustum alone (no lane enters them) before the packet may hand over
/// to the per-lane traversal; it does once they also outnumber the leaves some lane enters.
const HAND_OVER_AFTER: u32 = 8;

/// Whether some lane's own slab test enters child `i`'s box.
#[inline]
fn lanes_enter(p: &Planes, i: usize, rays: &Ray8, neg: [bool; 3]) -> bool {
    let (enter, exit) = child_interval8::<false>(p, i, rays, &SlabRays8::new(rays), neg);
    enter.simd_le(exit).any()
}

impl Bvh8 {
    /// Closest hits (or, with `any_hit`, occlusion in `hits.mask`) of a packet whose active
    /// lanes share the direction octant `neg` and have finite reciprocal directions.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn traverse_coherent(
        &self,
        leaves: &Leaves,
        cfg: &TraversalConfig,
        rays: &mut Ray8,
        hits: &mut Hit8,
        any_hit: bool,
        neg: [bool; 3],
    ) {
        let sheared = leaves.sheared8(rays);
        let start = rays.active();
        let mut frustum = Frustum8::new(rays, start, neg);
        let mut stack = [const { MaybeUninit::<(u32, f32)>::uninit() }; STACK];
        let mut sp = 0usize;
        // The nearest child of the last node, visited next without a trip through the stack.
        let mut next = Some((self.root, f32::NEG_INFINITY));
        // Leaf children the frustum passed that some lane enters, and that none does.
        let (mut useful, mut wasted) = (0u32, 0u32);
        loop {
            let (r, tnear) = match next.take() {
                Some(e) => e,
                None if sp == 0 => return,
                None => {
                    sp -= 1;
                    // SAFETY: every entry below `sp` was written before `sp` passed it.
                    unsafe { stack[sp].assume_init_read() }
                }
            };
            // No lane can reach this subtree before its tmax (the bound is below every lane's
            // entry, the frustum's tmax above every lane's tmax).
            if tnear > frustum.tmax() {
                continue;
            }
            if r & LEAF_BIT != 0 {
                let cull = Some(&frustum).filter(|_| cfg.cull_leaves);
                leaves.leaf_packet(&leaf_of(leaves, r), rays, hits, sheared.as_ref(), any_hit, cull);
                if any_hit {
                    // Occluded lanes are done.
                    rays.tmax = hits.mask.select(f32x8::NEG_INFINITY, rays.tmax);
                    if !rays.active().any() {
                        return;
                    }
                }
                frustum.update_tmax(rays, start);
                continue;
            }
            let n = self.node(r);
            let planes = n.planes();
            let (bits, enter) = frustum.children_entry(planes.boxes());
            if bits == 0 {
                continue;
            }
            let tn = enter.to_array();
            let mut order = [(0.0f32, 0u32); 8];
            let mut k = 0;
            for i in set_lanes(bits) {
                let c = n.children()[i];
                if c == EMPTY {
                    continue;
                }
                if c & LEAF_BIT != 0 {
                    // A leaf's box gets the lanes' own test: the frustum passes leaves no lane
                    // enters where the lanes part ways, and these counts tell when it does.
                    if !lanes_enter(&planes, i, rays, neg) {
                        wasted += 1;
                        continue;
                    }
                    useful += 1;
                }
                order[k] = (tn[i], c);
                k += 1;
            }
            let order = &mut order[..k];
            if !any_hit {
                sort_farthest_first(order, |o| o.0);
            }
            if wasted > HAND_OVER_AFTER && wasted > useful {
                // The frustum is much wider than the rays: the lanes' own traversal finishes
                // this node's children and everything on the stack, in the order above.
                let rest = order.iter().rev().map(|&(t, c)| (c, t));
                // SAFETY: every entry below `sp` was written before `sp` passed it.
                let stacked = (0..sp).rev().map(|j| unsafe { stack[j].assume_init_read() });
                for (c, t) in rest.chain(stacked) {
                    if t > frustum.tmax() {
                        continue;
                    }
                    self.traverse_packet_with::<false>(leaves, cfg, c, rays, hits, any_hit, neg);
                    if !rays.active().any() {
                        return;
                    }
                    frustum.update_tmax(rays, start);
                }
                return;
            }
            let Some((&(t_near, nearest), farther)) = order.split_last() else {
                continue;
            };
            self.prefetch_child(leaves, nearest);
            next = Some((nearest, t_near));
            for &(t, c) in farther.iter() {
                self.prefetch_child(leaves, c);
                if sp < STACK {
                    stack[sp].write((c, t));
                    sp += 1;
                } else {
                    // The stack is full: the per-lane traversal finishes this subtree first.
                    self.traverse_packet_with::<false>(leaves, cfg, c, rays, hits, any_hit, neg);
                    if !rays.active().any() {
                        return;
                    }
                    frustum.update_tmax(rays, start);
                }
            }
        }
    }
}
