//! Packet traversal of the 8-wide BVH: 8 coherent rays against a node's 8 child boxes
//! (Embree's `bvh_intersector_hybrid8` shape on our [`Bvh8`]).
//!
//! One-octant packets take the frustum traversal of `bvh8_intersector_coherent8` by default
//! ([`PacketCull::Frustum`]), which hands packets whose lanes part ways back to this one. With
//! `PacketCull::FrustumThenLanes` (a measurement variant, feature `variants`), at each node of a one-octant packet one interval-frustum
//! test over the 8 child boxes (`packet_frustum.rs`) first drops the children no lane can
//! enter. Every remaining child box is tested for all 8 lanes at once; the children some lane
//! enters go on a stack with each lane's entry distance (+inf for lanes that miss), nearest
//! last so it is popped next (occlusion pushes them in slot order: no sort). A popped entry
//! is re-checked against the lanes' current tmax, so subtrees behind a closer hit are skipped
//! lane by lane. When at most `single_ray_threshold` lanes still want a subtree, each finishes
//! it alone through the single-ray BVH8 traversal.
//!
//! Guarantees: the same leaves and leaf kernels as every other traversal (bit-equal to the
//! scalar kernels), so each lane's closest hit has the scalar t, u, v; the child box test is
//! conservative (rays lying in a box's face plane included: those packets take the NaN-guarded
//! slab test). Fastest for packets whose active lanes share a direction octant; others take the
//! order-free slab test and stay correct.

use super::Bvh8;
use super::child_order::sort_farthest_first;
use super::node::{EMPTY, LEAF_BIT, leaf_of};
use super::quantised::Planes;
use crate::accel::config::{PacketCull, TraversalConfig};
use crate::accel::frustum::Frustum8;
use crate::accel::leaves::Leaves;
use crate::geometry::Hit8;
use crate::geometry::Ray8;
use crate::geometry::aabb::SLAB_FAR_SCALE;
use crate::simd::f32x8;
use crate::simd::set_lanes;
use std::mem::MaybeUninit;

/// Stack entries: up to 7 siblings per level; deeper than this, the lanes finish alone.
const STACK: usize = 256;

impl Bvh8 {
    /// Closest hits (or, with `any_hit`, occlusion in `hits.mask`) of a packet; `coherent` says
    /// the caller found its active lanes in one octant (`PacketBvh::coherent`).
    ///
    /// # Safety
    /// Compiled for AVX2 (`simd::isa`): called from code compiled for it, or after
    /// `isa::require()`.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub fn traverse_packet(
        &self,
        leaves: &Leaves,
        cfg: &TraversalConfig,
        rays: &mut Ray8,
        hits: &mut Hit8,
        any_hit: bool,
        coherent: bool,
    ) {
        if self.root == EMPTY {
            return;
        }
        let active = rays.active();
        let bits = active.to_bitmask();
        if bits == 0 {
            return;
        }
        if self.root_leaf_packet(leaves, rays, hits, any_hit) {
            return;
        }
        // Coherent packets: one octant, read from the first active lane. Packets with lanes in
        // other octants, or with an infinite reciprocal direction (a zero component, or one so
        // small that 1/d overflows: 0·inf = NaN possible), take the order-free, NaN-guarded
        // slab test.
        let d0 = rays.dir.lane(bits.trailing_zeros() as usize);
        let neg = [d0.x < 0.0, d0.y < 0.0, d0.z < 0.0];
        let inf = f32x8::INFINITY;
        let inv = rays.inv_dir;
        let flat = (inv.x.abs().simd_eq(inf) | inv.y.abs().simd_eq(inf) | inv.z.abs().simd_eq(inf)) & active;
        if flat.any() || !coherent {
            self.traverse_packet_with::<true>(leaves, cfg, self.root, rays, hits, any_hit, neg);
        } else if cfg.cull == PacketCull::Frustum {
            self.traverse_coherent(leaves, cfg, rays, hits, any_hit, neg);
        } else {
            self.traverse_packet_with::<false>(leaves, cfg, self.root, rays, hits, any_hit, neg);
        }
    }

    /// The per-lane traversal of the subtree `root` (the tree's root, or what a coherent
    /// traversal hands over).
    #[allow(clippy::too_many_arguments)]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn traverse_packet_with<const GUARD: bool>(
        &self,
        leaves: &Leaves,
        cfg: &TraversalConfig,
        root: u32,
        rays: &mut Ray8,
        hits: &mut Hit8,
        any_hit: bool,
        neg: [bool; 3],
    ) {
        // The watertight test's per-ray shear, once per packet (origins and directions stay).
        let sheared = leaves.sheared8(rays);
        let slabs = SlabRays8::new(rays);
        // Uninitialised: every entry is written before it is read, and zero-filling the stack
        // for every packet costs more than the traversal it serves.
        let mut stack = [const { MaybeUninit::<(u32, f32x8)>::uninit() }; STACK];
        stack[0].write((root, rays.active().select(rays.tmin, f32x8::INFINITY)));
        let mut sp = 1usize;
        // Children are ordered by one lane's entry distance (a horizontal minimum over the
        // lanes costs more than the better order gains): the first lane active at the start.
        let start = rays.active();
        let lead = start.to_bitmask().trailing_zeros() as usize;
        // One-octant packets cull each node's children with one frustum test first; made at
        // the first inner node (a packet that meets only a leaf, in a small scene, skips it).
        let cull = !GUARD && cfg.frustum_then_lanes();
        let mut frustum: Option<Frustum8> = None;
        while sp > 0 {
            sp -= 1;
            // SAFETY: every entry below `sp` was written before `sp` passed it.
            let (r, tnear) = unsafe { stack[sp].assume_init_read() };
            // Lanes that entered this subtree and have not found anything closer since.
            let want = tnear.simd_le(rays.tmax);
            let want_bits = want.to_bitmask();
            if want_bits == 0 {
                continue;
            }
            if want_bits.count_ones() <= cfg.single_ray_threshold {
                for lane in set_lanes(want_bits) {
                    self.single_lane(leaves, r, rays, hits, lane, any_hit);
                }
            } else if r & LEAF_BIT != 0 {
                let frustum = frustum.as_ref().filter(|_| cfg.cull_leaves);
                leaves.leaf_packet(&leaf_of(leaves, r), rays, hits, sheared.as_ref(), any_hit, frustum);
            } else {
                let n = self.node(r);
                let planes = n.planes();
                // Hit children as (lead lane's entry, reference, slot); entry vectors by slot.
                let mut order = [(0.0f32, 0u32, 0usize); 8];
                let mut entry = [const { MaybeUninit::<f32x8>::uninit() }; 8];
                let mut k = 0;
                let cand = if cull {
                    frustum.get_or_insert_with(|| Frustum8::new(rays, start, neg)).children(planes.boxes())
                } else {
                    0xff
                };
                for i in set_lanes(cand) {
                    let child = n.children()[i];
                    if child == EMPTY {
                        break; // Slots are filled from the front.
                    }
                    let slot = &mut entry[i];
                    let (enter, exit) = child_interval8::<GUARD>(&planes, i, rays, &slabs, neg);
                    let inside = enter.simd_le(exit);
                    if inside.any() {
                        let t = inside.select(enter, f32x8::INFINITY);
                        slot.write(t);
                        order[k] = (t.as_array()[lead], child, i);
                        k += 1;
                    }
                }
                let order = &mut order[..k];
                if !any_hit {
                    sort_farthest_first(order, |o| o.0);
                }
                for &(_, c, i) in order.iter() {
                    // SAFETY: `order` names only slots whose entry vector was written above.
                    let t = unsafe { entry[i].assume_init_read() };
                    self.prefetch_child(leaves, c);
                    if sp < STACK {
                        stack[sp].write((c, t));
                        sp += 1;
                    } else {
                        let lanes = t.simd_le(rays.tmax).to_bitmask();
                        for lane in set_lanes(lanes) {
                            self.single_lane(leaves, c, rays, hits, lane, any_hit);
                        }
                    }
                }
                continue;
            }
            if any_hit {
                // Occluded lanes are done: deactivate them.
                rays.tmax = hits.mask.select(f32x8::NEG_INFINITY, rays.tmax);
                if !rays.active().any() {
                    return;
                }
            }
            // A leaf or single lanes may have shortened some lanes' tmax.
            if let Some(f) = &mut frustum {
                f.update_tmax(rays, start);
            }
        }
    }
}

/// A packet's origins and reciprocal directions by axis, and the far-plane scale, read once
/// per traversal for [`child_interval8`].
#[derive(Clone, Copy)]
pub(super) struct SlabRays8 {
    o: [f32x8; 3],
    inv: [f32x8; 3],
    far_scale: f32x8,
}

impl SlabRays8 {
    #[inline(always)]
    pub fn new(rays: &Ray8) -> Self {
        SlabRays8 {
            o: [rays.origin.x, rays.origin.y, rays.origin.z],
            inv: [rays.inv_dir.x, rays.inv_dir.y, rays.inv_dir.z],
            far_scale: f32x8::splat(SLAB_FAR_SCALE),
        }
    }
}

/// Each lane's slab interval (entry, exit) for child slot `i` of `n`, starting from its
/// (tmin, tmax): the near and far planes of the direction octant `neg`, or with `GUARD` the
/// order-free test in which a NaN slab (0·inf: the ray lies in the slab's plane) does not
/// constrain the ray. Both are conservative: far distances carry [`SLAB_FAR_SCALE`].
#[inline(always)]
pub(super) fn child_interval8<const GUARD: bool>(
    p: &Planes,
    i: usize,
    rays: &Ray8,
    slabs: &SlabRays8,
    neg: [bool; 3],
) -> (f32x8, f32x8) {
    let SlabRays8 { o, inv, far_scale } = *slabs;
    let mut enter = rays.tmin;
    let mut exit = rays.tmax;
    for a in 0..3 {
        let (lo, hi) = (f32x8::splat(p.lo()[a][i]), f32x8::splat(p.hi()[a][i]));
        if GUARD {
            let t0 = (lo - o[a]) * inv[a];
            let t1 = (hi - o[a]) * inv[a];
            let nan = t0.is_nan() | t1.is_nan();
            enter = enter.fast_max(nan.select(f32x8::NEG_INFINITY, t0.fast_min(t1)));
            exit = exit.fast_min(nan.select(f32x8::INFINITY, t0.fast_max(t1) * far_scale));
        } else {
            let (near, far) = if neg[a] { (hi, lo) } else { (lo, hi) };
            enter = enter.fast_max((near - o[a]) * inv[a]);
            exit = exit.fast_min((far - o[a]) * inv[a] * far_scale);
        }
    }
    (enter, exit)
}
