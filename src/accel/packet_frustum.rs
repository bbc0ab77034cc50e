//! Interval frustum of a coherent packet: one SIMD test culls the child boxes of an 8-wide node
//! that no lane of the packet can enter (the idea of Embree's coherent-ray path).
//!
//! For each axis the packet's origins lie in [o_lo, o_hi] and its reciprocal directions in
//! [i_lo, i_hi], all of one sign (the packet shares an octant). Each lane's slab distances
//! (plane − o)·i then lie between the interval products' extremes, so
//!
//!   L = max(min tmin, max over axes of min (near − o)·i),  U = min(max tmax, min over axes of max (far − o)·i)
//!
//! bound every lane's entry from below and exit from above; a child with L > U is missed by
//! all lanes. The 8 children are the 8 lanes of the test, so a node costs one test instead of
//! one 8-ray test per child; only children that pass get the exact per-lane slab test.
//!
//! Guarantee: the cull is wider than every lane's own conservative slab test. L and U carry at
//! most three roundings each (the reciprocal, the subtraction, the product) relative to the
//! exact values, like the per-lane distances; widening them by 2^-20 of their magnitude (about
//! five times those errors together) plus an absolute 1e-30 (for underflow) means a box any
//! lane's slab test enters is never culled. So the traversal visits the same leaves a
//! frustum-free traversal would reach and the hits are identical.

use super::bvh8::Bvh8Node;
use crate::packet::RayPacket;
use crate::packet::ray_packet::{lane_max as hmax, lane_min as hmin};
use wide::f32x8;

/// Relative widening of the bounds (see the module note).
const WIDEN: f32 = 1.0 / (1 << 20) as f32;
/// Absolute widening: covers products that underflow.
const TINY: f32 = 1e-30;

#[derive(Clone, Copy)]
pub(super) struct PacketFrustum {
    /// The origin extreme that minimises (near − o): o_hi for a positive axis, o_lo for a negative one.
    near_org: [f32; 3],
    /// The one that maximises (far − o).
    far_org: [f32; 3],
    inv_lo: [f32; 3],
    inv_hi: [f32; 3],
    tmin: f32,
    tmax: f32,
    neg: [bool; 3],
}

impl PacketFrustum {
    /// The frustum of the lanes in `active` (a lane mask), whose directions all have the signs
    /// `neg` and finite reciprocals.
    pub fn new(rays: &RayPacket, active: f32x8, neg: [bool; 3]) -> Self {
        let o = [rays.origin.x, rays.origin.y, rays.origin.z];
        let inv = [rays.inv_dir.x, rays.inv_dir.y, rays.inv_dir.z];
        let (inf, ninf) = (f32x8::INFINITY, f32x8::NEG_INFINITY);
        let lo = |v: f32x8| hmin(active.select(v, inf));
        let hi = |v: f32x8| hmax(active.select(v, ninf));
        let mut f = PacketFrustum {
            near_org: [0.0; 3],
            far_org: [0.0; 3],
            inv_lo: [0.0; 3],
            inv_hi: [0.0; 3],
            tmin: lo(rays.tmin),
            tmax: hi(rays.tmax),
            neg,
        };
        for a in 0..3 {
            let (olo, ohi) = (lo(o[a]), hi(o[a]));
            // Positive axis: near − o is smallest at o_hi, far − o largest at o_lo; negative
            // axis (near = the box's hi plane): the largest near − o makes the smallest product.
            (f.near_org[a], f.far_org[a]) = if neg[a] { (olo, ohi) } else { (ohi, olo) };
            f.inv_lo[a] = lo(inv[a]);
            f.inv_hi[a] = hi(inv[a]);
        }
        f
    }

    /// Narrows the upper bound after hits: the largest tmax of the lanes in `active`.
    #[inline]
    pub fn update_tmax(&mut self, rays: &RayPacket, active: f32x8) {
        self.tmax = hmax(active.select(rays.tmax, f32x8::NEG_INFINITY));
    }

    /// The children of `n` (bit i for child slot i) that some lane may enter.
    #[inline]
    pub fn children(&self, n: &Bvh8Node) -> u32 {
        self.children_entry(n).0
    }

    /// [`children`](Self::children) and, per slot, a lower bound of every lane's entry
    /// distance (the widened L), which orders the children and is compared with tmax later.
    #[inline]
    pub fn children_entry(&self, n: &Bvh8Node) -> (u32, f32x8) {
        let zero = f32x8::ZERO;
        let mut enter = f32x8::splat(self.tmin);
        let mut exit = f32x8::splat(self.tmax);
        for a in 0..3 {
            let (near, far) = if self.neg[a] { (&n.hi[a], &n.lo[a]) } else { (&n.lo[a], &n.hi[a]) };
            let (ilo, ihi) = (f32x8::splat(self.inv_lo[a]), f32x8::splat(self.inv_hi[a]));
            // min of x·i over i in [ilo, ihi]: ilo where x ≥ 0, ihi where x < 0 (any sign of i).
            let x = f32x8::from(*near) - f32x8::splat(self.near_org[a]);
            enter = enter.fast_max(x * x.simd_ge(zero).select(ilo, ihi));
            // max of y·i: ihi where y ≥ 0, ilo where y < 0.
            let y = f32x8::from(*far) - f32x8::splat(self.far_org[a]);
            exit = exit.fast_min(y * y.simd_ge(zero).select(ihi, ilo));
        }
        let (w, tiny) = (f32x8::splat(WIDEN), f32x8::splat(TINY));
        let enter = enter - (enter.abs() * w + tiny);
        let exit = exit + (exit.abs() * w + tiny);
        (enter.simd_le(exit).to_bitmask(), enter)
    }

    /// The largest tmax of the lanes the frustum was made for (every lane's upper bound).
    #[inline]
    pub fn tmax(&self) -> f32 {
        self.tmax
    }
}
