//! BVH traversal for packets of 8 rays, with a switch to single rays when few stay active.
//!
//! The tree is the binned-SAH BVH of [`Bvh`] built with leaves of at most 8 primitives; each
//! leaf holds one SoA [`TriangleBatch`] and/or one [`SphereBatch`]. A packet tests a node's box
//! for all its lanes at once and descends while any lane is inside, nearer child first by the
//! vote of the lanes that enter both. When at most `single_ray_threshold` lanes are left in a
//! subtree, each of them finishes that subtree alone, testing a leaf's 8 primitives at once
//! with the ray broadcast across the lanes (Embree's "hybrid" idea on the same tree).
//!
//! Guarantees: the leaf kernels are bit-equal to the scalar kernels, so a lane's closest hit
//! has the t, u, v of the scalar closest hit (the primitive may differ only where two
//! primitives give exactly the same t); the box test is conservative (it never rejects a box
//! that contains a hit, including rays lying in a box's face plane).

use super::bvh::{BuildOptions, Bvh, BvhNode, traverse_binary};
use super::bvh8::Bvh8;
use super::packet_frustum::PacketFrustum;
use super::{Hit, PrimitiveSet};
use crate::geometry::aabb::SLAB_FAR_SCALE;
use crate::geometry::triangle_intersector_watertight::ShearedRay;
use crate::geometry::{Ray, TriangleTest};
use crate::packet::ray_packet::{Vec3x8, lane_min};
use crate::packet::triangle_intersector_watertight8::{self, ShearedRays8};
use crate::packet::{
    HitPacket, RayPacket, SphereBatch, TriangleBatch, sphere_intersector8, triangle_intersector_moeller8,
};
use wide::f32x8;

const NONE: u32 = u32::MAX;

/// The batches of one leaf (NONE where it has no primitive of that kind), decoded from its
/// node: `first` is the triangle batch, `count` the sphere batch + 1 (u32::MAX for none), so a
/// leaf costs no more than its node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leaf {
    pub triangles: u32,
    pub spheres: u32,
}

impl Leaf {
    #[inline]
    pub fn of(node: &BvhNode) -> Leaf {
        Leaf { triangles: node.first, spheres: if node.count == NONE { NONE } else { node.count - 1 } }
    }
}

pub struct PacketBvh {
    /// Topology and boxes of the BVH; leaves encode their batches (see [`Leaf`]).
    pub nodes: Vec<BvhNode>,
    pub triangle_batches: Vec<TriangleBatch>,
    pub sphere_batches: Vec<SphereBatch>,
    /// Subtrees entered by this many active lanes or fewer are traversed one ray at a time.
    pub single_ray_threshold: u32,
    /// The same tree collapsed to 8-wide nodes, for single rays.
    pub bvh8: Bvh8,
    /// Which tree coherent packets traverse.
    pub packet_tree: PacketTree,
    /// The triangle batches hold corners for the watertight test (which needs each ray's shear;
    /// Möller–Trumbore batches do not, so their traversals skip computing it).
    pub watertight: bool,
    /// How one-octant packets on the 8-wide tree choose a node's children.
    pub cull: PacketCull,
    /// Packets with a frustum (`Frustum`, `FrustumThenLanes`) test the boxes of a leaf's
    /// primitives (8 triangles, 8 spheres) against it and skip those it misses. Measured:
    /// PERF.md §5.
    pub cull_leaves: bool,
}

/// How a one-octant packet on the 8-wide tree decides which children of a node it enters.
/// Measured: PERF.md §5.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PacketCull {
    /// Every child box is tested for all 8 lanes.
    Lanes,
    /// One interval-frustum test of the 8 child boxes first; the children that pass get the
    /// per-lane test (`bvh8_intersector_packet8`).
    FrustumThenLanes,
    /// The frustum test alone decides at inner nodes and the lanes meet only the leaves
    /// (`bvh8_intersector_coherent8`).
    Frustum,
}

/// The tree a coherent packet walks: the binary tree (2 child boxes per step) or the 8-wide
/// one (8 child boxes per step, a third of the steps). Measured: PERF.md §5.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PacketTree {
    Binary,
    Wide,
}

/// BVH build settings for 8-wide leaves.
pub const PACKET_BUILD: BuildOptions =
    BuildOptions { bins: 16, max_leaf: 8, traversal_cost: 1.0, leaf_batch: 8, batch_cost: BATCH_COST };

/// SAH cost of testing one 8-wide leaf batch, relative to a traversal step. Measured: PERF.md.
pub const BATCH_COST: f32 = 2.0;

impl PacketBvh {
    pub fn build(prims: &PrimitiveSet) -> Self {
        Self::build_with(prims, PACKET_BUILD)
    }

    /// Builds with other SAH settings (for measurements); leaves still hold at most 8
    /// primitives, one batch of each kind.
    pub fn build_with(prims: &PrimitiveSet, opts: BuildOptions) -> Self {
        let opts = BuildOptions { max_leaf: opts.max_leaf.clamp(1, 8), ..opts };
        let bvh = Bvh::build_with(prims, opts);
        let n_spheres = prims.spheres.len() as u32;
        let mut nodes = bvh.nodes.clone();
        let mut triangle_batches = Vec::new();
        let mut sphere_batches = Vec::new();
        for node in nodes.iter_mut().filter(|n| n.is_leaf()) {
            let ids = &bvh.order[node.first as usize..(node.first + node.count) as usize];
            let tris: Vec<u32> = ids.iter().copied().filter(|&p| p >= n_spheres).collect();
            let sphs: Vec<_> = ids
                .iter()
                .filter(|&&p| p < n_spheres)
                .map(|&p| {
                    let (c, r) = prims.spheres[p as usize];
                    (p, c, r)
                })
                .collect();
            let mut leaf = Leaf { triangles: NONE, spheres: NONE };
            // Leaves hold at most 8 primitives (max_leaf = 8), so each kind fits one batch
            // (the batch constructors assert it).
            if !tris.is_empty() {
                leaf.triangles = triangle_batches.len() as u32;
                let j = |p: u32| (p - n_spheres) as usize;
                triangle_batches.push(match prims.triangle_test {
                    TriangleTest::Moeller => {
                        TriangleBatch::new(&tris.iter().map(|&p| (p, prims.triangles[j(p)])).collect::<Vec<_>>())
                    }
                    TriangleTest::Watertight => TriangleBatch::new_watertight(
                        &tris.iter().map(|&p| (p, prims.corners[j(p)])).collect::<Vec<_>>(),
                    ),
                });
            }
            if !sphs.is_empty() {
                leaf.spheres = sphere_batches.len() as u32;
                sphere_batches.push(SphereBatch::new(&sphs));
            }
            node.first = leaf.triangles;
            node.count = if leaf.spheres == NONE { NONE } else { leaf.spheres + 1 };
        }
        let mut p = PacketBvh {
            nodes,
            triangle_batches,
            sphere_batches,
            single_ray_threshold: 2,
            bvh8: Bvh8 { nodes: Vec::new(), root: u32::MAX },
            packet_tree: PacketTree::Wide,
            cull: PacketCull::Frustum,
            cull_leaves: true,
            watertight: prims.triangle_test == TriangleTest::Watertight,
        };
        p.bvh8 = Bvh8::from_binary(&p);
        p
    }

    /// Bytes of nodes, leaf table and batches.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<BvhNode>()
            + self.triangle_batches.len() * std::mem::size_of::<TriangleBatch>()
            + self.sphere_batches.len() * std::mem::size_of::<SphereBatch>()
            + self.bvh8.memory_bytes()
    }

    fn is_empty(&self) -> bool {
        self.triangle_batches.is_empty() && self.sphere_batches.is_empty()
    }

    /// The 8 lanes against one node's box: (lanes inside, their entry distances).
    #[inline]
    fn box8(node: &BvhNode, r: &RayPacket) -> (f32x8, f32x8) {
        #[inline]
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

    /// Closest hits of all 8 lanes: each lane's `tmax` becomes its hit distance. Coherent
    /// packets (every active lane's direction in the same octant) traverse together; others
    /// send each lane through the 8-wide tree alone, which is faster for scattered rays.
    pub fn intersect8(&self, rays: &mut RayPacket, hits: &mut HitPacket) {
        if self.is_empty() || self.root_leaf_packet(rays, hits, false) {
            return;
        }
        if let Some(coherent) = Self::bundle(rays) {
            self.traverse_packet(rays, hits, false, coherent);
        } else {
            self.each_lane_alone(rays, hits, false);
        }
    }

    /// Shadow rays: the lanes that hit anything within (tmin, tmax), as a bit mask (coherent
    /// packets together, others lane by lane, as [`intersect8`](Self::intersect8)).
    pub fn occluded8(&self, rays: &RayPacket) -> u32 {
        let mut r = *rays;
        self.occluded8_mut(&mut r)
    }

    /// [`occluded8`](Self::occluded8) of a packet the caller no longer needs: the traversal
    /// shortens its lanes' tmax as it goes (no copy of the 352-byte packet, 2% of soft_shadow's
    /// instructions).
    #[inline(always)]
    pub fn occluded8_mut(&self, rays: &mut RayPacket) -> u32 {
        if self.is_empty() {
            return 0;
        }
        let mut hits = HitPacket::default();
        if self.root_leaf_packet(rays, &mut hits, true) {
            return hits.hit.to_bitmask();
        }
        if let Some(coherent) = Self::bundle(rays) {
            self.traverse_packet(rays, &mut hits, true, coherent);
        } else {
            self.each_lane_alone(rays, &mut hits, true);
        }
        hits.hit.to_bitmask()
    }

    /// [`occluded8_mut`](Self::occluded8_mut) of shadow rays whose origins may lie far apart:
    /// the shadow rays of secondary rays' hits, which land all over the scene. Toward one
    /// light their directions still share an octant (or [`BUNDLE_COS`]'s cone), yet their beam
    /// is as wide as their origins' spread, and together they visit the union of the subtrees
    /// each visits alone. Such a packet is traced together only when its directions lie within
    /// [`SCATTERED_SHADOW_COS`]'s cone (its origins within about that angle of each other,
    /// seen from the light), or when the 8-wide tree is a single node, whose few leaves every
    /// lane meets anyway (glossy_balls' 9 primitives: lane by lane cost it 2% more
    /// instructions); lane by lane otherwise. (Out of line: the shadow stage's common path
    /// stays as it was.)
    #[inline(never)]
    pub fn occluded8_scattered(&self, rays: &mut RayPacket) -> u32 {
        if self.bvh8.nodes.len() <= 1 || Self::within_cone(rays, SCATTERED_SHADOW_COS) {
            return self.occluded8_mut(rays);
        }
        let mut hits = HitPacket::default();
        self.each_lane_alone(rays, &mut hits, true);
        hits.hit.to_bitmask()
    }

    /// A scene whose tree is one leaf: its primitives meet the lanes straight away, without
    /// the coherence test, the lane-by-lane traversal or the frustum that would cull some of
    /// its at most 16 (soft_shadow at 400×300, callgrind: the frustum skipped, 0.6% fewer
    /// instructions; the coherence test too, 3.8% fewer again). False, nothing done, for any
    /// other tree.
    #[inline]
    pub(super) fn root_leaf_packet(&self, rays: &mut RayPacket, hits: &mut HitPacket, any_hit: bool) -> bool {
        let root = &self.nodes[0];
        if !root.is_leaf() {
            return false;
        }
        if rays.active().any() {
            let sheared = self.watertight.then(|| ShearedRays8::new(rays));
            self.leaf_packet(&Leaf::of(root), rays, hits, sheared.as_ref(), any_hit, None);
        }
        true
    }

    /// Packet traversal only (no coherence test), for measurements.
    pub fn intersect8_packet(&self, rays: &mut RayPacket, hits: &mut HitPacket) {
        self.traverse_packet(rays, hits, false, Self::coherent(rays));
    }

    /// Packet traversal of the chosen tree; `coherent`: the caller has checked that the active
    /// lanes share one octant (the binary tree's slab test does not need it).
    #[inline]
    fn traverse_packet(&self, rays: &mut RayPacket, hits: &mut HitPacket, any_hit: bool, coherent: bool) {
        match self.packet_tree {
            PacketTree::Binary => self.traverse(rays, hits, any_hit),
            PacketTree::Wide => self.bvh8.traverse_packet(self, rays, hits, any_hit, coherent),
        }
    }

    /// How a packet is traced: `Some(true)` together, its lanes in one direction octant (the
    /// ordered box test); `Some(false)` together, its lanes in several octants but within a
    /// cone of [`BUNDLE_COS`] around the first active lane (the order-free box test: a light's
    /// shadow rays, a glossy lobe); None lane by lane, scattered rays.
    #[inline]
    pub fn bundle(rays: &RayPacket) -> Option<bool> {
        if Self::coherent(rays) {
            return Some(true);
        }
        Self::within_cone(rays, BUNDLE_COS).then_some(false)
    }

    /// True when every active lane's direction lies within angle acos(`cos`) of the first
    /// active lane's.
    #[inline]
    fn within_cone(rays: &RayPacket, cos: f32) -> bool {
        let active = rays.active();
        let d = rays.dir;
        let d0 = Vec3x8::splat(d.lane(active.to_bitmask().trailing_zeros() as usize));
        // cos(d, d0) ≥ c  ⇔  d·d0 > 0 and (d·d0)² ≥ c²·|d|²·|d0|² (no square roots).
        let dot = d.dot(d0);
        let c2 = f32x8::splat(cos * cos);
        let within = dot.simd_gt(f32x8::ZERO) & (dot * dot).simd_ge(c2 * d.dot(d) * d0.dot(d0));
        (within | !active).to_bitmask() == 0xff
    }

    /// True when the active lanes' directions all lie in one octant.
    #[inline]
    pub fn coherent(rays: &RayPacket) -> bool {
        let active = rays.active().to_bitmask();
        let same = |c: f32x8| {
            let neg = c.to_bitmask() & active; // sign bits
            neg == 0 || neg == active
        };
        same(rays.dir.x) && same(rays.dir.y) && same(rays.dir.z)
    }

    fn traverse(&self, rays: &mut RayPacket, hits: &mut HitPacket, any_hit: bool) {
        if self.is_empty() {
            return;
        }
        // The watertight test's per-ray shear, once per packet (origins and directions stay).
        let sheared = self.watertight.then(|| ShearedRays8::new(rays));
        let mut stack = [0u32; 64];
        let mut sp = 0usize;
        let mut node = 0usize;
        let (mut mask, _) = Self::box8(&self.nodes[0], rays);
        if !mask.any() {
            return;
        }
        loop {
            let bits = mask.to_bitmask();
            let n = &self.nodes[node];
            if bits.count_ones() <= self.single_ray_threshold {
                for lane in 0..8 {
                    if bits & (1 << lane) != 0 {
                        self.single_lane(node, rays, hits, lane, any_hit);
                    }
                }
            } else if n.is_leaf() {
                self.leaf_packet(&Leaf::of(n), rays, hits, sheared.as_ref(), any_hit, None);
            } else {
                let (a, b) = (n.first as usize, n.first as usize + 1);
                let (ma, ta) = Self::box8(&self.nodes[a], rays);
                let (mb, tb) = Self::box8(&self.nodes[b], rays);
                match (ma.any(), mb.any()) {
                    (true, true) => {
                        // Nearer child first, by majority of the lanes that enter both.
                        let both = ma & mb;
                        let a_first =
                            (ta.simd_le(tb) & both).to_bitmask().count_ones() * 2 >= both.to_bitmask().count_ones();
                        let (near, far, near_mask) = if a_first { (a, b, ma) } else { (b, a, mb) };
                        self.prefetch(near);
                        self.prefetch(far);
                        if sp < stack.len() {
                            stack[sp] = far as u32;
                            sp += 1;
                        } else {
                            // Deeper than the stack: finish the far side lane by lane now.
                            let far_bits = if a_first { mb } else { ma }.to_bitmask();
                            for lane in 0..8 {
                                if far_bits & (1 << lane) != 0 {
                                    self.single_lane(far, rays, hits, lane, any_hit);
                                }
                            }
                        }
                        node = near;
                        mask = near_mask;
                        continue;
                    }
                    (true, false) => {
                        self.prefetch(a);
                        node = a;
                        mask = ma;
                        continue;
                    }
                    (false, true) => {
                        self.prefetch(b);
                        node = b;
                        mask = mb;
                        continue;
                    }
                    (false, false) => {}
                }
            }
            if any_hit {
                // Occluded lanes are done: deactivate them.
                rays.tmax = hits.hit.select(f32x8::NEG_INFINITY, rays.tmax);
            }
            loop {
                if sp == 0 || !rays.active().any() {
                    return;
                }
                sp -= 1;
                node = stack[sp] as usize;
                let (m, _) = Self::box8(&self.nodes[node], rays);
                if m.any() {
                    mask = m;
                    break;
                }
            }
        }
    }

    #[inline]
    pub(super) fn leaf_packet(
        &self,
        leaf: &Leaf,
        rays: &mut RayPacket,
        hits: &mut HitPacket,
        sheared: Option<&ShearedRays8>,
        any_hit: bool,
        frustum: Option<&PacketFrustum>,
    ) {
        let frustum = frustum.filter(|_| self.cull_leaves);
        let triangles = |b: &TriangleBatch| frustum.map_or(u32::MAX, |f| f.triangles(b));
        let spheres = |b: &SphereBatch| frustum.map_or(u32::MAX, |f| f.spheres(b));
        if any_hit {
            let mut occ = hits.hit;
            if leaf.triangles != NONE {
                let b = &self.triangle_batches[leaf.triangles as usize];
                b.occluded_packet_with(rays, &mut occ, sheared, triangles(b));
            }
            if leaf.spheres != NONE {
                let b = &self.sphere_batches[leaf.spheres as usize];
                b.occluded_packet_with(rays, &mut occ, spheres(b));
            }
            hits.hit = occ;
        } else {
            if leaf.triangles != NONE {
                let b = &self.triangle_batches[leaf.triangles as usize];
                b.intersect_packet_with(rays, hits, sheared, triangles(b));
            }
            if leaf.spheres != NONE {
                let b = &self.sphere_batches[leaf.spheres as usize];
                b.intersect_packet_with(rays, hits, spheres(b));
            }
        }
    }

    /// One lane finishes the subtree under binary `node` alone; its result goes back into the
    /// packet.
    /// Every active lane through the 8-wide tree alone, from its root.
    #[inline]
    fn each_lane_alone(&self, rays: &mut RayPacket, hits: &mut HitPacket, any_hit: bool) {
        let active = rays.active().to_bitmask();
        for lane in (0..8).filter(|l| active & (1 << l) != 0) {
            self.single_lane(0, rays, hits, lane, any_hit);
        }
    }

    fn single_lane(&self, node: usize, rays: &mut RayPacket, hits: &mut HitPacket, lane: usize, any_hit: bool) {
        let ray = lane_ray(rays, lane);
        let found = if node == 0 {
            self.bvh8.intersect(self, &ray, any_hit)
        } else {
            self.intersect1_from(node, &ray, any_hit)
        };
        Self::lane_result(rays, hits, lane, found);
    }

    /// One lane finishes the subtree under the 8-wide tree's child reference `r` alone.
    pub(super) fn single_lane_wide(
        &self,
        r: u32,
        rays: &mut RayPacket,
        hits: &mut HitPacket,
        lane: usize,
        any_hit: bool,
    ) {
        let found = self.bvh8.intersect_from(self, r, &lane_ray(rays, lane), any_hit);
        Self::lane_result(rays, hits, lane, found);
    }

    #[inline]
    fn lane_result(rays: &mut RayPacket, hits: &mut HitPacket, lane: usize, found: Option<Hit>) {
        if let Some(h) = found {
            let mut t = rays.tmax.to_array();
            t[lane] = h.t;
            rays.tmax = f32x8::from(t);
            let mut lane_mask = [0.0f32; 8];
            lane_mask[lane] = f32::from_bits(u32::MAX);
            let m = f32x8::from(lane_mask);
            hits.record(m, h.prim, f32x8::splat(h.u), f32x8::splat(h.v));
        }
    }

    /// Closest hit of a single ray (through the 8-wide tree).
    pub fn intersect1(&self, ray: &Ray) -> Option<Hit> {
        if self.is_empty() {
            return None;
        }
        self.bvh8.intersect(self, ray, false)
    }

    /// Any hit of a single ray (through the 8-wide tree).
    pub fn occluded1(&self, ray: &Ray) -> bool {
        !self.is_empty() && self.bvh8.intersect(self, ray, true).is_some()
    }

    /// Closest hit of a single ray through the binary tree (for comparisons).
    pub fn intersect1_binary(&self, ray: &Ray) -> Option<Hit> {
        if self.is_empty() {
            return None;
        }
        self.intersect1_from(0, ray, false)
    }

    /// Starts loading what visiting `node` will read next: its children's boxes (adjacent, one
    /// or two cache lines) or its leaf's triangle batch.
    #[inline(always)]
    fn prefetch(&self, node: usize) {
        let n = &self.nodes[node];
        if !n.is_leaf() {
            // Two lines: the pair of 32-byte children need not be 64-byte aligned.
            super::prefetch_lines(self.nodes.as_ptr().wrapping_add(n.first as usize), 2);
        } else if n.first != NONE {
            super::prefetch_lines(self.triangle_batches.as_ptr().wrapping_add(n.first as usize), 5);
        }
    }

    /// One ray (broadcast in `packet`, and its watertight shear in `sheared`, see
    /// [`ShearedRays8::splat`]; needed for watertight batches) against a leaf's batches; hits
    /// closer than `tmax`.
    #[inline]
    pub fn leaf1(&self, leaf: &Leaf, packet: &RayPacket, sheared: Option<&ShearedRays8>, mut tmax: f32) -> Option<Hit> {
        let mut best = None;
        if leaf.triangles != NONE
            && let Some(h) = triangles1(&self.triangle_batches[leaf.triangles as usize], packet, sheared, tmax)
        {
            tmax = h.t;
            best = Some(h);
        }
        if leaf.spheres != NONE
            && let Some(h) = spheres1(&self.sphere_batches[leaf.spheres as usize], packet, tmax)
        {
            best = Some(h);
        }
        best
    }

    fn intersect1_from(&self, root: usize, ray: &Ray, any_hit: bool) -> Option<Hit> {
        let packet = RayPacket::splat(ray);
        let sheared = self.watertight.then(|| ShearedRays8::splat(&ShearedRay::new(ray)));
        traverse_binary(&self.nodes, root, ray, any_hit, &mut |n: &BvhNode, r: &Ray| {
            self.leaf1(&Leaf::of(n), &packet, sheared.as_ref(), r.tmax)
        })
    }
}

/// Lane `lane` of a packet as a single ray.
#[inline]
fn lane_ray(rays: &RayPacket, lane: usize) -> Ray {
    Ray {
        origin: rays.origin.lane(lane),
        dir: rays.dir.lane(lane),
        tmin: rays.tmin.as_array()[lane],
        tmax: rays.tmax.as_array()[lane],
    }
}

/// The cone, as its cosine, within which a packet of rays in several octants is still traced
/// together (see [`PacketBvh::bundle`]). Measured: PERF.md section 5.
pub const BUNDLE_COS: f32 = 0.9;

/// The cone (cosine of its half angle) within which [`PacketBvh::occluded8_scattered`] still
/// traces a packet together. Measured: PERF.md section 5 ("Twelfth pass").
pub const SCATTERED_SHADOW_COS: f32 = 0.99;

/// The first lane (in batch order) with the smallest t among the hit lanes: the primitive a
/// sequential loop with a shrinking tmax would keep. (Hit lanes have t > tmin ≥ 0, never NaN.)
#[inline]
fn closest_lane(mask: f32x8, t: f32x8) -> Option<usize> {
    if mask.to_bitmask() == 0 {
        return None;
    }
    let tm = mask.select(t, f32x8::INFINITY);
    let nearest = tm.simd_eq(f32x8::splat(lane_min(tm))) & mask;
    Some(nearest.to_bitmask().trailing_zeros() as usize)
}

/// One ray (broadcast in `packet`) against the 8 triangles of a batch at once.
#[inline]
fn triangles1(b: &TriangleBatch, packet: &RayPacket, sheared: Option<&ShearedRays8>, tmax: f32) -> Option<Hit> {
    let r = RayPacket { tmax: f32x8::splat(tmax), ..*packet };
    let (p0, p1, p2) = b.lanes();
    let (mut mask, t, u, vv) = match b.test {
        TriangleTest::Moeller => triangle_intersector_moeller8::intersect8(&r, p0, p1, p2),
        TriangleTest::Watertight => {
            let s = sheared.expect("a watertight batch needs the ray's shear");
            triangle_intersector_watertight8::intersect8(s, r.tmin, r.tmax, p0, p1, p2)
        }
    };
    mask &= LANES_BELOW[b.len as usize];
    closest_lane(mask, t).map(|i| Hit { t: t.as_array()[i], prim: b.prim[i], u: u.as_array()[i], v: vv.as_array()[i] })
}

/// One ray (broadcast in `packet`) against the 8 spheres of a batch at once.
#[inline]
fn spheres1(b: &SphereBatch, packet: &RayPacket, tmax: f32) -> Option<Hit> {
    let c = Vec3x8 { x: f32x8::from(b.center[0]), y: f32x8::from(b.center[1]), z: f32x8::from(b.center[2]) };
    let r = RayPacket { tmax: f32x8::splat(tmax), ..*packet };
    let (mut mask, t) = sphere_intersector8::intersect8(&r, c, f32x8::from(b.radius));
    mask &= LANES_BELOW[b.len as usize];
    closest_lane(mask, t).map(|i| Hit { t: t.as_array()[i], prim: b.prim[i], u: 0.0, v: 0.0 })
}

/// `LANES_BELOW[n]`: a mask of the first `n` lanes.
static LANES_BELOW: [f32x8; 9] = {
    let mut m = [f32x8::ZERO; 9];
    let mut n = 0;
    while n <= 8 {
        let mut a = [0.0f32; 8];
        let mut i = 0;
        while i < n {
            a[i] = f32::from_bits(u32::MAX);
            i += 1;
        }
        m[n] = f32x8::new(a);
        n += 1;
    }
    m
};

impl super::Aggregate for PacketBvh {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.intersect1(ray)
    }
    fn occluded(&self, ray: &Ray) -> bool {
        self.occluded1(ray)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(bits: u32) -> f32x8 {
        f32x8::from(std::array::from_fn::<f32, 8, _>(
            |i| if bits & (1 << i) != 0 { f32::from_bits(u32::MAX) } else { 0.0 },
        ))
    }

    #[test]
    fn closest_lane_keeps_the_first_of_equal_nearest_hits() {
        let t = f32x8::from([5.0, 2.0, 9.0, 2.0, 1.0, 2.0, 0.5, 3.0]);
        assert_eq!(closest_lane(mask(0), t), None);
        assert_eq!(closest_lane(mask(0xff), t), Some(6));
        assert_eq!(closest_lane(mask(0b0010_1110), t), Some(1)); // 2.0 in lanes 1, 3, 5
        assert_eq!(closest_lane(mask(0b0010_1000), t), Some(3));
        assert_eq!(closest_lane(mask(0b1000_0000), t), Some(7));
        for (n, m) in LANES_BELOW.iter().enumerate() {
            assert_eq!(m.to_bitmask(), (1u32 << n) - 1);
        }
    }
}
