//! One ray through the 8-wide tree: all 8 child boxes of a node in one SIMD slab test, the
//! nearest hit child visited next, the others stacked farthest first.

use super::Bvh8;
use super::node::{EMPTY, INDEX, LEAF_BIT, MIXED, SPHERES_ONLY, leaf_of};
use crate::accel::Hit;
use crate::accel::leaves::Leaves;
use crate::geometry::aabb::SLAB_FAR_SCALE;
use crate::geometry::{Ray, RayPacket, Vec3x8};
use glam::Vec3;
use std::mem::MaybeUninit;
use wide::f32x8;

impl Bvh8 {
    /// Closest hit (or, with `any_hit`, the first hit found) of one ray.
    pub fn intersect(&self, leaves: &Leaves, ray: &Ray, any_hit: bool) -> Option<Hit> {
        if self.root == EMPTY {
            return None;
        }
        self.intersect_from(leaves, self.root, ray, any_hit)
    }

    pub(crate) fn intersect_from(&self, leaves: &Leaves, root: u32, ray: &Ray, any_hit: bool) -> Option<Hit> {
        // An infinite reciprocal (a zero direction component, or one so small that 1/d
        // overflows, also after the far-plane scale) makes 0·inf = NaN possible in the slab
        // test; only such rays pay for the NaN guard.
        let inv = crate::geometry::ray::reciprocal(ray.dir);
        if !(inv * SLAB_FAR_SCALE).is_finite() {
            self.traverse::<true>(leaves, root, ray, inv, any_hit)
        } else {
            self.traverse::<false>(leaves, root, ray, inv, any_hit)
        }
    }

    /// The traversal of `ray`, whose reciprocal direction is `inv` (made once, by
    /// [`Bvh8::intersect_from`]: the same value in every lane as the packet's own division).
    ///
    /// The far planes' reciprocal has the conservative scale folded in: (far − o)·(inv·s)
    /// carries the same three roundings as ((far − o)·inv)·s, so the same bound holds. Empty
    /// child slots never pass (an all-+inf box passes a ray with tmax = inf and a positive
    /// direction, so they are masked out). A node with two or more hit children pushes them
    /// farthest first, so the nearest is popped next (for any hit, in slot order: the order
    /// does not change whether a hit is found, and sorting cost more than it saved, PERF.md §5).
    fn traverse<const GUARD: bool>(
        &self,
        leaves: &Leaves,
        root: u32,
        ray: &Ray,
        inv: Vec3,
        any_hit: bool,
    ) -> Option<Hit> {
        let packet = RayPacket {
            origin: Vec3x8::splat(ray.origin),
            dir: Vec3x8::splat(ray.dir),
            inv_dir: Vec3x8::splat(inv),
            tmin: f32x8::splat(ray.tmin),
            tmax: f32x8::splat(ray.tmax),
        };
        let sheared = leaves.sheared1(ray);
        let slabs = RaySlabs::new(ray);
        let mut tmax = ray.tmax;
        let mut best: Option<Hit> = None;
        // Stack of (child reference, entry distance), uninitialised: every entry is written
        // before it is read, and clearing it for every ray buys nothing.
        let mut stack = [const { MaybeUninit::<(u32, f32)>::uninit() }; 8 * 32];
        let mut sp = 0usize;
        // The nearest child of the last node, visited next without a trip through the stack.
        let mut next = Some((root, ray.tmin));
        loop {
            let (r, tnear) = match next.take() {
                Some(e) => e,
                None if sp == 0 => break,
                None => {
                    sp -= 1;
                    // SAFETY: every entry below `sp` was written before `sp` passed it.
                    unsafe { stack[sp].assume_init_read() }
                }
            };
            if tnear > tmax {
                continue;
            }
            if r & LEAF_BIT != 0 {
                let leaf = &leaf_of(leaves, r);
                if let Some(h) = leaves.leaf1(leaf, &packet, sheared.as_ref(), tmax) {
                    tmax = h.t;
                    best = Some(h);
                    if any_hit {
                        return best;
                    }
                }
                continue;
            }
            let n = self.node(r);
            let (enter, bits) = slab_test8::<GUARD>(&slabs, n.boxes(), tmax);
            // Empty slots never pass (an all-+inf box passes a ray with tmax = inf and a
            // positive direction, so they are masked out here).
            let mut bits = bits & n.occupied();
            if bits == 0 {
                continue;
            }
            let tn = enter.to_array();
            let i0 = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            if bits == 0 {
                // One child: visited next, nothing stacked (most nodes).
                let c = n.children()[i0];
                self.prefetch_child(leaves, c);
                next = Some((c, tn[i0]));
                continue;
            }
            // Two or more: pushed farthest first (see above).
            let mut order = [(0.0f32, 0u32); 8];
            order[0] = (tn[i0], n.children()[i0]);
            let mut k = 1;
            while bits != 0 {
                let i = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                order[k] = (tn[i], n.children()[i]);
                k += 1;
            }
            let order = &mut order[..k];
            if !any_hit {
                sort_farthest_first(order, |o| o.0);
            }
            let (&(t_near, nearest), farther) = order.split_last().expect("two or more children");
            self.prefetch_child(leaves, nearest);
            next = Some((nearest, t_near));
            for &(t, c) in farther.iter() {
                self.prefetch_child(leaves, c);
                if sp < stack.len() {
                    stack[sp].write((c, t));
                    sp += 1;
                } else if let Some(h) = self.intersect_from(leaves, c, &Ray { tmax, ..*ray }, any_hit) {
                    tmax = h.t;
                    best = Some(h);
                    if any_hit {
                        return best;
                    }
                }
            }
        }
        best
    }
}

/// One ray, broadcast, as the 8-child slab test reads it.
#[derive(Clone, Copy)]
pub(crate) struct RaySlabs {
    o: [f32x8; 3],
    inv: [f32x8; 3],
    /// The far planes' reciprocal with the conservative scale folded in: (far − o)·(inv·s)
    /// carries the same three roundings as ((far − o)·inv)·s, so the same bound holds.
    inv_far: [f32x8; 3],
    far_scale: f32x8,
    neg: [bool; 3],
    tmin: f32x8,
}

impl RaySlabs {
    #[inline(always)]
    pub fn new(ray: &Ray) -> Self {
        let inv = RayPacket::splat(ray).inv_dir;
        let inv = [inv.x, inv.y, inv.z];
        let far_scale = f32x8::splat(SLAB_FAR_SCALE);
        RaySlabs {
            o: [f32x8::splat(ray.origin.x), f32x8::splat(ray.origin.y), f32x8::splat(ray.origin.z)],
            inv,
            inv_far: inv.map(|i| i * far_scale),
            far_scale,
            neg: [ray.dir.x < 0.0, ray.dir.y < 0.0, ray.dir.z < 0.0],
            tmin: f32x8::splat(ray.tmin),
        }
    }
}

/// One ray against 8 child boxes (`boxes`: low and high planes per axis) within (tmin, `tmax`):
/// each child's entry distance, and bit i set where the ray enters child i. Conservative: the
/// far distances carry [`SLAB_FAR_SCALE`]; with `GUARD` the order-free test, in which a NaN slab
/// (0·inf: the ray lies in the slab's plane) does not constrain the ray, for rays with an
/// infinite reciprocal; without, the near and far planes of the ray's octant.
#[inline(always)]
pub(crate) fn slab_test8<const GUARD: bool>(r: &RaySlabs, (lo, hi): ([f32x8; 3], [f32x8; 3]), tmax: f32) -> (f32x8, u32) {
    let RaySlabs { o, inv, inv_far, far_scale, neg, tmin } = *r;
    let mut enter = tmin;
    let mut exit = f32x8::splat(tmax);
    for a in 0..3 {
        if GUARD {
            let t0 = (lo[a] - o[a]) * inv[a];
            let t1 = (hi[a] - o[a]) * inv[a];
            let flat = t0.is_nan() | t1.is_nan();
            enter = enter.fast_max(flat.select(f32x8::NEG_INFINITY, t0.fast_min(t1)));
            exit = exit.fast_min(flat.select(f32x8::INFINITY, t0.fast_max(t1) * far_scale));
        } else {
            let (near, far) = if neg[a] { (hi[a], lo[a]) } else { (lo[a], hi[a]) };
            enter = enter.fast_max((near - o[a]) * inv[a]);
            exit = exit.fast_min((far - o[a]) * inv_far[a]);
        }
    }
    (enter, enter.simd_le(exit).to_bitmask())
}

/// Sorts a node's hit children by entry distance, farthest first (so the nearest is pushed
/// last and popped next): insertion sort, at most 8 entries, usually 1 to 3.
#[inline]
pub(crate) fn sort_farthest_first<T>(order: &mut [T], entry: impl Fn(&T) -> f32) {
    for i in 1..order.len() {
        let mut j = i;
        while j > 0 && entry(&order[j - 1]) < entry(&order[j]) {
            order.swap(j - 1, j);
            j -= 1;
        }
    }
}

impl Bvh8 {
    /// Starts loading a child's node (or its leaf's triangle batch) while the current node
    /// finishes.
    #[inline(always)]
    pub(crate) fn prefetch_child(&self, leaves: &Leaves, r: u32) {
        if r & LEAF_BIT == 0 {
            if self.qnodes.is_empty() {
                crate::accel::prefetch_lines(self.nodes.as_ptr().wrapping_add(r as usize), 4);
            } else {
                crate::accel::prefetch_lines(self.qnodes.as_ptr().wrapping_add(r as usize), 2);
            }
        } else if r & (MIXED | SPHERES_ONLY) == 0 {
            leaves.prefetch_triangles(r & INDEX, 4);
        }
    }
}
