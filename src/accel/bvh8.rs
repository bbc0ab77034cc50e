//! An 8-wide BVH for single rays: each node holds its children's boxes as SoA f32x8 lanes, so
//! one ray tests all 8 child boxes with a handful of SIMD instructions (Embree's BVH8 idea).
//!
//! Built by collapsing the binary SAH BVH of [`PacketBvh`](super::PacketBvh): a node keeps
//! opening its largest-area inner child until it has 8 children. Leaves are the binary tree's
//! leaves, with the same 8-wide primitive batches, so a ray's closest hit is bit-identical to
//! the other traversals' (up to ties at exactly equal t). The child box test is conservative,
//! NaN from rays lying in a slab's plane included.

use super::Hit;
use super::bvh::BvhNode;
use super::bvh_intersector_packet8::{Leaf, PacketBvh};
use crate::geometry::Ray;
use crate::geometry::aabb::SLAB_FAR_SCALE;
use crate::geometry::triangle_intersector_watertight::ShearedRay;
use crate::packet::triangle_intersector_watertight8::ShearedRays8;
use std::mem::MaybeUninit;
use wide::f32x8;

/// Child reference: an inner node index, or a leaf: `LEAF_BIT | kind | index`, where the kind
/// says what the index is (a triangle batch, a sphere batch, or for a leaf holding both the
/// binary leaf node), so the common single-kind leaf costs no extra memory access.
/// `EMPTY` for no child.
pub(super) const LEAF_BIT: u32 = 1 << 31;
const SPHERES_ONLY: u32 = 1 << 30;
const MIXED: u32 = 1 << 29;
const INDEX: u32 = MIXED - 1;

/// The child reference of the binary leaf node `k`.
fn leaf_ref(bin: &[BvhNode], k: usize) -> u32 {
    let leaf = Leaf::of(&bin[k]);
    match (leaf.triangles != u32::MAX, leaf.spheres != u32::MAX) {
        (true, false) => LEAF_BIT | leaf.triangles,
        (false, true) => LEAF_BIT | SPHERES_ONLY | leaf.spheres,
        _ => LEAF_BIT | MIXED | k as u32,
    }
}

/// The batches a leaf reference names.
#[inline]
pub(super) fn leaf_of(pbvh: &PacketBvh, r: u32) -> Leaf {
    let i = r & INDEX;
    if r & MIXED != 0 {
        Leaf::of(&pbvh.nodes[i as usize])
    } else if r & SPHERES_ONLY != 0 {
        Leaf { triangles: u32::MAX, spheres: i }
    } else {
        Leaf { triangles: i, spheres: u32::MAX }
    }
}
pub(super) const EMPTY: u32 = u32::MAX;

#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
pub struct Bvh8Node {
    /// Child boxes, SoA: lo[axis][child], hi[axis][child]. Empty slots hold a box at +inf.
    pub lo: [[f32; 8]; 3],
    pub hi: [[f32; 8]; 3],
    pub child: [u32; 8],
}

impl Bvh8Node {
    /// Bit i set: slot i holds a child.
    #[inline(always)]
    pub fn occupied(&self) -> u32 {
        use wide::u32x8;
        !u32x8::from(self.child).simd_eq(u32x8::splat(EMPTY)).to_bitmask() & 0xff
    }
}

pub struct Bvh8 {
    pub nodes: Vec<Bvh8Node>,
    /// The root's own child reference (a leaf for tiny scenes).
    pub root: u32,
}

impl Bvh8 {
    /// Collapses the binary tree of `pbvh` into 8-wide nodes.
    pub fn from_binary(pbvh: &PacketBvh) -> Self {
        let bin = &pbvh.nodes;
        let mut nodes = Vec::new();
        if pbvh.triangle_batches.is_empty() && pbvh.sphere_batches.is_empty() {
            return Bvh8 { nodes, root: EMPTY };
        }
        if bin[0].is_leaf() {
            return Bvh8 { nodes, root: leaf_ref(bin, 0) };
        }
        fn collapse(bin: &[BvhNode], root: usize, nodes: &mut Vec<Bvh8Node>) -> u32 {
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
                let child = if b.is_leaf() { leaf_ref(bin, k) } else { collapse(bin, k, nodes) };
                let n = &mut nodes[me];
                for a in 0..3 {
                    n.lo[a][slot] = b.min[a];
                    n.hi[a][slot] = b.max[a];
                }
                n.child[slot] = child;
            }
            me as u32
        }
        let root = collapse(bin, 0, &mut nodes);
        Bvh8 { nodes, root }
    }

    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Bvh8Node>()
    }

    /// Closest hit (or, with `any_hit`, the first hit found) of one ray.
    pub fn intersect(&self, pbvh: &PacketBvh, ray: &Ray, any_hit: bool) -> Option<Hit> {
        if self.root == EMPTY {
            return None;
        }
        self.intersect_from(pbvh, self.root, ray, any_hit)
    }

    pub(super) fn intersect_from(&self, pbvh: &PacketBvh, root: u32, ray: &Ray, any_hit: bool) -> Option<Hit> {
        // An infinite reciprocal (a zero direction component, or one so small that 1/d
        // overflows, also after the far-plane scale) makes 0·inf = NaN possible in the slab
        // test; only such rays pay for the NaN guard.
        if !(crate::geometry::ray::reciprocal(ray.dir) * SLAB_FAR_SCALE).is_finite() {
            self.traverse::<true>(pbvh, root, ray, any_hit)
        } else {
            self.traverse::<false>(pbvh, root, ray, any_hit)
        }
    }

    fn traverse<const GUARD: bool>(&self, pbvh: &PacketBvh, root: u32, ray: &Ray, any_hit: bool) -> Option<Hit> {
        let packet = crate::packet::RayPacket::splat(ray);
        let sheared = pbvh.watertight.then(|| ShearedRays8::splat(&ShearedRay::new(ray)));
        let o = [f32x8::splat(ray.origin.x), f32x8::splat(ray.origin.y), f32x8::splat(ray.origin.z)];
        let inv = packet.inv_dir;
        let inv = [inv.x, inv.y, inv.z];
        let neg = [ray.dir.x < 0.0, ray.dir.y < 0.0, ray.dir.z < 0.0];
        let tmin = f32x8::splat(ray.tmin);
        let far_scale = f32x8::splat(SLAB_FAR_SCALE);
        // The far planes' reciprocal with the conservative scale folded in: (far − o)·(inv·s)
        // carries the same three roundings as ((far − o)·inv)·s, so the same bound holds.
        let inv_far = inv.map(|i| i * far_scale);
        let mut tmax = ray.tmax;
        let mut best: Option<Hit> = None;
        // Stack of (child reference, entry distance).
        // Uninitialised: clearing it cost a few percent per ray.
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
                let leaf = &leaf_of(pbvh, r);
                if let Some(h) = pbvh.leaf1(leaf, &packet, sheared.as_ref(), tmax) {
                    tmax = h.t;
                    best = Some(h);
                    if any_hit {
                        return best;
                    }
                }
                continue;
            }
            let n = &self.nodes[r as usize];
            let mut enter = tmin;
            let mut exit = f32x8::splat(tmax);
            for a in 0..3 {
                if GUARD {
                    let t0 = (f32x8::from(n.lo[a]) - o[a]) * inv[a];
                    let t1 = (f32x8::from(n.hi[a]) - o[a]) * inv[a];
                    // A NaN slab (0·inf: the ray lies in the slab's plane) does not constrain it.
                    let flat = t0.is_nan() | t1.is_nan();
                    enter = enter.fast_max(flat.select(f32x8::NEG_INFINITY, t0.fast_min(t1)));
                    exit = exit.fast_min(flat.select(f32x8::INFINITY, t0.fast_max(t1) * far_scale));
                } else {
                    // Near and far planes chosen once per ray from the direction's signs.
                    let (near, far) = if neg[a] { (&n.hi[a], &n.lo[a]) } else { (&n.lo[a], &n.hi[a]) };
                    enter = enter.fast_max((f32x8::from(*near) - o[a]) * inv[a]);
                    exit = exit.fast_min((f32x8::from(*far) - o[a]) * inv_far[a]);
                }
            }
            // Empty slots never pass (an all-+inf box passes a ray with tmax = inf and a
            // positive direction, so they are masked out here).
            let mut bits = enter.simd_le(exit).to_bitmask() & n.occupied();
            if bits == 0 {
                continue;
            }
            let tn = enter.to_array();
            let i0 = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            if bits == 0 {
                // One child: visited next, nothing stacked (most nodes).
                let c = n.child[i0];
                self.prefetch_child(pbvh, c);
                next = Some((c, tn[i0]));
                continue;
            }
            // Two or more: pushed farthest first, so the nearest is popped next (for any hit,
            // in slot order: the order does not change whether a hit is found, and sorting
            // cost more than it saved, PERF.md §5).
            let mut order = [(0.0f32, 0u32); 8];
            order[0] = (tn[i0], n.child[i0]);
            let mut k = 1;
            while bits != 0 {
                let i = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                order[k] = (tn[i], n.child[i]);
                k += 1;
            }
            let order = &mut order[..k];
            if !any_hit {
                sort_farthest_first(order, |o| o.0);
            }
            let (&(t_near, nearest), farther) = order.split_last().expect("two or more children");
            self.prefetch_child(pbvh, nearest);
            next = Some((nearest, t_near));
            for &(t, c) in farther.iter() {
                self.prefetch_child(pbvh, c);
                if sp < stack.len() {
                    stack[sp].write((c, t));
                    sp += 1;
                } else if let Some(h) = self.intersect_from(pbvh, c, &Ray { tmax, ..*ray }, any_hit) {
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

/// Sorts a node's hit children by entry distance, farthest first (so the nearest is pushed
/// last and popped next): insertion sort, at most 8 entries, usually 1 to 3.
#[inline]
pub(super) fn sort_farthest_first<T>(order: &mut [T], entry: impl Fn(&T) -> f32) {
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
    pub(super) fn prefetch_child(&self, pbvh: &PacketBvh, r: u32) {
        if r & LEAF_BIT == 0 {
            super::prefetch_lines(self.nodes.as_ptr().wrapping_add(r as usize), 4);
        } else if r & (MIXED | SPHERES_ONLY) == 0 {
            super::prefetch_lines(pbvh.triangle_batches.as_ptr().wrapping_add((r & INDEX) as usize), 4);
        }
    }
}
