//! One ray through the 8-wide tree: all 8 child boxes of a node in one SIMD slab test, the
//! nearest hit child visited next, the others stacked farthest first.

use super::Bvh8;
use super::Bvh8Node;
use super::child_order::Stack;
use super::node::{EMPTY, INDEX, LEAF_BIT, MIXED, SPHERES_ONLY, leaf_of};
use crate::accel::leaves::Leaves;
use crate::geometry::Hit;
use crate::geometry::aabb::SLAB_FAR_SCALE;
use crate::geometry::{Ray, Ray8, Vec3x8};
use crate::simd::f32x8;
use crate::simd::set_lanes;
use glam::Vec3;

impl Bvh8 {
    /// Closest hit (or, with `any_hit`, the first hit found) of one ray.
    pub fn intersect(&self, leaves: &Leaves, ray: &Ray, any_hit: bool) -> Option<Hit> {
        if self.root == EMPTY {
            return None;
        }
        crate::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
        unsafe { self.intersect_from(leaves, self.root, ray, any_hit) }
    }

    /// The closest hit (or any hit) of `ray` in the subtree `root`, by the copy of the one-ray
    /// traversal for the instruction set in use (`simd::isa`): both copies are the same source
    /// and find the same hit, bit for bit.
    ///
    /// # Safety
    /// The CPU has what the kernels are compiled for (`isa::require` returned).
    #[inline(always)]
    pub(crate) unsafe fn intersect_from(&self, leaves: &Leaves, root: u32, ray: &Ray, any_hit: bool) -> Option<Hit> {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::isa::avx512() {
            // SAFETY: `isa::avx512` is true only where the CPU has AVX-512 F, BW, CD, DQ and VL.
            return unsafe { self.intersect_from_avx512(leaves, root, ray, any_hit) };
        }
        // SAFETY: the caller's promise.
        unsafe { self.intersect_from_avx2(leaves, root, ray, any_hit) }
    }

    /// [`Self::intersect_from`] compiled for AVX2.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(crate) fn intersect_from_avx2(&self, leaves: &Leaves, root: u32, ray: &Ray, any_hit: bool) -> Option<Hit> {
        // SAFETY: this function is compiled for the kernels' set.
        unsafe { self.intersect_from_body(leaves, root, ray, any_hit) }
    }

    /// [`Self::intersect_from`] compiled for AVX-512 (`isa::AVX512_FEATURES`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt,avx512f,avx512bw,avx512cd,avx512dq,avx512vl")]
    pub(crate) fn intersect_from_avx512(&self, leaves: &Leaves, root: u32, ray: &Ray, any_hit: bool) -> Option<Hit> {
        // SAFETY: this function is compiled for a superset of the kernels' set.
        unsafe { self.intersect_from_body(leaves, root, ray, any_hit) }
    }

    /// # Safety
    /// Inlined only into functions compiled for the kernels' set (or a wider one).
    #[inline(always)]
    unsafe fn intersect_from_body(&self, leaves: &Leaves, root: u32, ray: &Ray, any_hit: bool) -> Option<Hit> {
        // An infinite reciprocal (a zero direction component, or one so small that 1/d
        // overflows, also after the far-plane scale) makes 0·inf = NaN possible in the slab
        // test; only such rays pay for the NaN guard.
        let inv = crate::geometry::ray::reciprocal(ray.dir);
        let packet = splat_with_reciprocal(ray, inv);
        if !(inv * SLAB_FAR_SCALE).is_finite() {
            // SAFETY: this function is compiled for, and only called with, the kernels' set.
            unsafe {
                self.traverse(
                    leaves,
                    root,
                    ray,
                    &packet,
                    &AnyNode::<true>(RaySlabs::from_packet(&packet, ray)),
                    any_hit,
                )
            }
        } else if self.qnodes.is_empty() {
            // SAFETY: this function is compiled for, and only called with, the kernels' set.
            unsafe { self.traverse(leaves, root, ray, &packet, &OctantSlabs::new(&packet, ray), any_hit) }
        } else {
            // SAFETY: this function is compiled for, and only called with, the kernels' set.
            unsafe {
                self.traverse(
                    leaves,
                    root,
                    ray,
                    &packet,
                    &AnyNode::<false>(RaySlabs::from_packet(&packet, ray)),
                    any_hit,
                )
            }
        }
    }

    /// The one-ray traversal loop, whatever the node layout and guard (`T`): descends through
    /// inner nodes, a node's hit children handled by count (one: descend, nothing stacked; two:
    /// one comparison; more: every one prefetched, then sorted by `child_order`'s network, the
    /// nearest visited next and the others stacked farthest first), and stack entries checked
    /// against the current hit's distance as they are popped. For any hit the children go in
    /// slot order: the order does not change whether a hit is found.
    ///
    /// Inlined into `intersect_from` (compiled for AVX2 there), once per child test.
    ///
    /// # Safety
    /// The CPU has what the kernels are compiled for (`isa::require` returned).
    #[inline(always)]
    unsafe fn traverse<T: ChildTest>(
        &self,
        leaves: &Leaves,
        root: u32,
        ray: &Ray,
        packet: &Ray8,
        test: &T,
        any_hit: bool,
    ) -> Option<Hit> {
        let sheared = leaves.sheared1(ray);
        let mut tmax = ray.tmax;
        let mut best: Option<Hit> = None;
        let mut stack = Stack::new();
        let mut sp = 0usize;
        let mut cur = root;
        'pop: loop {
            // Descend through inner nodes until a leaf, or until no child is hit.
            while cur & LEAF_BIT == 0 {
                let (enter, mut bits, child) = test.children(self, cur, tmax);
                if bits == 0 {
                    match stack.pop_within(&mut sp, tmax) {
                        Some(c) => {
                            cur = c;
                            continue;
                        }
                        None => break 'pop,
                    }
                }
                let all = bits;
                let i0 = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if bits == 0 {
                    cur = child[i0];
                    self.prefetch_child(leaves, cur);
                    continue;
                }
                let i1 = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if bits == 0 && Stack::has_room(sp, 1) {
                    let tn = enter.to_array();
                    // Equal entries: the later slot first.
                    let (near, far) = if !any_hit && tn[i0] < tn[i1] { (i0, i1) } else { (i1, i0) };
                    stack.push(&mut sp, child[far], tn[far]);
                    self.prefetch_child(leaves, child[far]);
                    cur = child[near];
                    self.prefetch_child(leaves, cur);
                    continue;
                }
                if !Stack::has_room(sp, 8) {
                    // Stack full (a pathological tree): this node's children by recursion.
                    // SAFETY: the caller's promise.
                    let found = unsafe { self.overflow(leaves, child, all, ray, &mut tmax, &mut best, any_hit) };
                    if found {
                        return best;
                    }
                    match stack.pop_within(&mut sp, tmax) {
                        Some(c) => {
                            cur = c;
                            continue;
                        }
                        None => break 'pop,
                    }
                }
                // Every hit child's lines are requested before the order is known.
                for i in set_lanes(all) {
                    self.prefetch_child(leaves, child[i]);
                }
                if any_hit {
                    // Slot order (the order does not change whether a hit is found): the last
                    // slot visited next, the others stacked.
                    let last = (31 - all.leading_zeros()) as usize;
                    let tn = enter.to_array();
                    for i in set_lanes(all & !(1 << last)) {
                        stack.push(&mut sp, child[i], tn[i]);
                    }
                    cur = child[last];
                } else {
                    // SAFETY: room for 8 (checked above); the caller's promise.
                    cur = unsafe { stack.push_sorted(&mut sp, enter, all, child) };
                }
            }
            if let Some(h) = leaves.leaf1(&leaf_of(leaves, cur), packet, sheared.as_ref(), tmax)
                && h.improves(&best)
            {
                tmax = h.search_limit();
                best = Some(h);
                if any_hit {
                    return best;
                }
            }
            match stack.pop_within(&mut sp, tmax) {
                Some(c) => cur = c,
                None => break,
            }
        }
        best
    }

    /// The children `child[i]` for i in `bits` by recursion, the closest hit kept in `best` and
    /// `tmax`: what a full stack falls back on. True when `any_hit` found one.
    #[allow(clippy::too_many_arguments)]
    #[cold]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn overflow(
        &self,
        leaves: &Leaves,
        child: &[u32; 8],
        bits: u32,
        ray: &Ray,
        tmax: &mut f32,
        best: &mut Option<Hit>,
        any_hit: bool,
    ) -> bool {
        for i in set_lanes(bits) {
            // SAFETY: this function is compiled for, and only called with, the kernels' set.
            let found = unsafe { self.intersect_from(leaves, child[i], &Ray { tmax: *tmax, ..*ray }, any_hit) };
            if let Some(h) = found
                && h.improves(best)
            {
                *tmax = h.search_limit();
                *best = Some(h);
                if any_hit {
                    return true;
                }
            }
        }
        false
    }
}

/// What differs between the one-ray traversals: how an inner node's 8 child boxes are read and
/// tested against the ray.
trait ChildTest {
    /// Each child's entry distance, bit i set where the ray enters child i within `tmax`
    /// (empty slots never set), and the node's child references.
    fn children<'a>(&self, bvh: &'a Bvh8, r: u32, tmax: f32) -> (f32x8, u32, &'a [u32; 8]);
}

impl ChildTest for OctantSlabs {
    /// Exact nodes, a finite reciprocal: the common case. Empty slots are inverted boxes,
    /// which the ordered test rejects: no occupancy mask.
    #[inline(always)]
    fn children<'a>(&self, bvh: &'a Bvh8, r: u32, tmax: f32) -> (f32x8, u32, &'a [u32; 8]) {
        let n = &bvh.nodes[r as usize];
        let (enter, bits) = self.test(n, tmax);
        (enter, bits, &n.child)
    }
}

/// Exact or quantised nodes through [`slab_test8`], with or without the NaN guard. The far
/// planes' reciprocal has the conservative scale folded in: (far − o)·(inv·s) carries the same
/// three roundings as ((far − o)·inv)·s, so the same bound holds. Empty child slots are masked
/// out (the order-free test of `GUARD` accepts the inverted box, and a quantised node's empty
/// slots decode to a box at its origin).
struct AnyNode<const GUARD: bool>(RaySlabs);

impl<const GUARD: bool> ChildTest for AnyNode<GUARD> {
    #[inline(always)]
    fn children<'a>(&self, bvh: &'a Bvh8, r: u32, tmax: f32) -> (f32x8, u32, &'a [u32; 8]) {
        let n = bvh.node(r);
        let (enter, bits) = slab_test8::<GUARD>(&self.0, n.boxes(), tmax);
        (enter, bits & n.occupied(), n.children())
    }
}

/// `ray` broadcast to 8 lanes with its reciprocal direction `inv` (the packet's own
/// division's value, made once by the caller).
#[inline(always)]
fn splat_with_reciprocal(ray: &Ray, inv: Vec3) -> Ray8 {
    Ray8 {
        origin: Vec3x8::splat(ray.origin),
        dir: Vec3x8::splat(ray.dir),
        inv_dir: Vec3x8::splat(inv),
        tmin: f32x8::splat(ray.tmin),
        tmax: f32x8::splat(ray.tmax),
    }
}

/// One ray, broadcast, with the byte offsets in a [`Bvh8Node`] of its octant's near and far
/// planes per axis (`lo` for a positive direction, `hi` for a negative one).
#[derive(Clone, Copy)]
struct OctantSlabs {
    o: [f32x8; 3],
    inv: [f32x8; 3],
    /// As [`RaySlabs::inv_far`].
    inv_far: [f32x8; 3],
    near: [usize; 3],
    far: [usize; 3],
    tmin: f32x8,
}

impl OctantSlabs {
    #[inline(always)]
    fn new(packet: &Ray8, ray: &Ray) -> Self {
        let r = RaySlabs::from_packet(packet, ray);
        const LANES: usize = std::mem::size_of::<[f32; 8]>();
        const HI: usize = std::mem::offset_of!(Bvh8Node, hi);
        let near = std::array::from_fn(|a| if r.neg[a] { HI } else { 0 } + a * LANES);
        let far = std::array::from_fn(|a| if r.neg[a] { 0 } else { HI } + a * LANES);
        OctantSlabs { o: r.o, inv: r.inv, inv_far: r.inv_far, near, far, tmin: r.tmin }
    }

    /// [`slab_test8`] without the guard, on node `n`'s planes.
    #[inline(always)]
    fn test(&self, n: &Bvh8Node, tmax: f32) -> (f32x8, u32) {
        let base = (n as *const Bvh8Node).cast::<u8>();
        // SAFETY: the offsets name `lo[a]` or `hi[a]`, 32-byte aligned rows of 8 floats.
        let plane = |off: usize| unsafe { *base.add(off).cast::<f32x8>() };
        let mut enter = self.tmin;
        let mut exit = f32x8::splat(tmax);
        for a in 0..3 {
            enter = enter.fast_max((plane(self.near[a]) - self.o[a]) * self.inv[a]);
            exit = exit.fast_min((plane(self.far[a]) - self.o[a]) * self.inv_far[a]);
        }
        (enter, enter.simd_le(exit).to_bitmask())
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
    #[cfg(test)]
    pub fn new(ray: &Ray) -> Self {
        Self::from_packet(&Ray8::splat(ray), ray)
    }

    /// The slabs of `ray`, broadcast in `packet` (its reciprocal made once).
    #[inline(always)]
    pub fn from_packet(packet: &Ray8, ray: &Ray) -> Self {
        let inv = packet.inv_dir;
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
pub(crate) fn slab_test8<const GUARD: bool>(
    r: &RaySlabs,
    (lo, hi): ([f32x8; 3], [f32x8; 3]),
    tmax: f32,
) -> (f32x8, u32) {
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

#[cfg(test)]
mod tests {
    use super::super::node::{EMPTY_HI, EMPTY_LO};
    use super::*;
    use proptest::prelude::*;

    fn coord() -> impl Strategy<Value = f32> {
        prop_oneof![-10.0f32..10.0, Just(0.0), Just(1.0), Just(-1.0)]
    }

    proptest! {
        /// The octant form reads the same planes as the per-node choice of `slab_test8`, so
        /// entry distances and hit bits agree bit for bit, for every slot; empty slots (the
        /// inverted box) never pass, whatever tmax.
        #[test]
        fn octant_offsets_equal_the_per_node_choice(
            lo in prop::array::uniform24(coord()),
            ext in prop::array::uniform24(0.0f32..5.0),
            o in prop::array::uniform3(coord()),
            d in prop::array::uniform3(prop_oneof![-1.0f32..-1e-3, 1e-3f32..1.0]),
            empty in 0u32..256,
            tmax in prop_oneof![Just(f32::INFINITY), 0.0f32..20.0],
        ) {
            let mut n = Bvh8Node { lo: [[0.0; 8]; 3], hi: [[0.0; 8]; 3], child: [0; 8] };
            for a in 0..3 {
                for i in 0..8 {
                    let (l, h) = if empty & 1 << i != 0 { (EMPTY_LO, EMPTY_HI) } else { (lo[a * 8 + i], lo[a * 8 + i] + ext[a * 8 + i]) };
                    n.lo[a][i] = l;
                    n.hi[a][i] = h;
                }
            }
            let ray = Ray { origin: Vec3::from(o), dir: Vec3::from(d), tmin: 0.0, tmax };
            let packet = Ray8::splat(&ray);
            let (want_t, want) = slab_test8::<false>(&RaySlabs::from_packet(&packet, &ray), (n.lo.map(f32x8::from), n.hi.map(f32x8::from)), tmax);
            let (got_t, got) = OctantSlabs::new(&packet, &ray).test(&n, tmax);
            prop_assert_eq!(want, got);
            prop_assert_eq!(want_t.to_array().map(f32::to_bits), got_t.to_array().map(f32::to_bits));
            prop_assert_eq!(got & empty, 0, "an empty slot passed");
        }
    }

    /// The AVX-512 copy of the one-ray traversal finds the AVX2 copy's hits bit for bit, in both
    /// node layouts and both leaf layouts, with both triangle tests, closest and any hit, on
    /// rays through, beside, inside and along the axes of a random cluster of triangles and
    /// spheres. Where the CPU lacks AVX-512 only the AVX2 copy can run: the test says so and
    /// checks nothing more; `scripts/avx512/check.sh` (in .ci/run) runs it on an emulated
    /// AVX-512 CPU. (x86-64 only: elsewhere there is one copy.)
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx512_copy_finds_the_avx2_copys_hits() {
        use crate::accel::config::{LeafLayout, NodeLayout, PacketLayout};
        use crate::accel::{BuildOptions, PacketBvh, PrimitiveSet};
        use crate::kernels::TriangleTest;
        use crate::simd::isa::{self, Isa};
        use crate::test_rng::TestRng;
        if isa::detected() != Isa::Avx512 {
            eprintln!("this CPU has no AVX-512 ({}): only the AVX2 copy runs here", isa::detected().name());
            return;
        }
        let mut rng = TestRng::new(512);
        let corners: Vec<[Vec3; 3]> = (0..600)
            .map(|_| {
                let c = rng.vec3(-4.0, 4.0);
                [c, c + rng.vec3(-0.6, 0.6), c + rng.vec3(-0.6, 0.6)]
            })
            .collect();
        let spheres: Vec<(Vec3, f32)> = (0..60).map(|_| (rng.vec3(-4.0, 4.0), rng.range(0.05, 0.5))).collect();
        let rays: Vec<Ray> = (0..3000)
            .map(|i| {
                let o = if i % 3 == 0 { rng.vec3(-3.0, 3.0) } else { rng.vec3(-9.0, 9.0) };
                let mut d = rng.vec3(-1.0, 1.0);
                if i % 7 == 0 {
                    d = [Vec3::X, Vec3::NEG_Y, Vec3::Z][i % 3];
                }
                if i % 11 == 0 {
                    d.x = 0.0;
                }
                Ray { origin: o, dir: d, tmin: 0.0, tmax: if i % 5 == 0 { rng.range(0.5, 6.0) } else { f32::INFINITY } }
            })
            .collect();
        let mut hits = 0;
        for test in [TriangleTest::Moeller, TriangleTest::Watertight] {
            let set = PrimitiveSet::from_corners(spheres.clone(), corners.clone(), test);
            for nodes in [NodeLayout::Exact, NodeLayout::Quantised] {
                for leaf_layout in [LeafLayout::Batches, LeafLayout::Packed] {
                    // The update fills `keep_binary`, a field only with the `variants` feature.
                    #[allow(clippy::needless_update)]
                    let layout = PacketLayout { leaves: leaf_layout, nodes, ..PacketLayout::default() };
                    let bvh = PacketBvh::build_layout(&set, BuildOptions::default(), layout);
                    let (tree, leaves) = (bvh.bvh8(), bvh.leaves());
                    for ray in &rays {
                        for any_hit in [false, true] {
                            // SAFETY: the CPU has AVX-512 F, BW, CD, DQ and VL (checked above), so AVX2 too.
                            let (a, b) = unsafe {
                                (
                                    tree.intersect_from_avx2(leaves, tree.root, ray, any_hit),
                                    tree.intersect_from_avx512(leaves, tree.root, ray, any_hit),
                                )
                            };
                            let bits =
                                |h: Option<Hit>| h.map(|h| (h.t.to_bits(), h.u.to_bits(), h.v.to_bits(), h.primitive));
                            assert_eq!(bits(a), bits(b), "{ray:?} any_hit {any_hit} {test:?} {layout:?}");
                            hits += a.is_some() as usize;
                        }
                    }
                }
            }
        }
        assert!(hits > 4000, "only {hits} hits");
    }
}
