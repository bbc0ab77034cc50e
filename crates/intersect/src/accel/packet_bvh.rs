//! The packet engine's acceleration structure: the binned-SAH tree built with leaves of at most
//! 8 primitives (one SoA [`Triangles8`](crate::kernels::Triangles8) and/or one
//! [`Spheres8`](crate::kernels::Spheres8) each), its 8-wide
//! collapse, and the one entry point that picks a traversal for a query from its
//! [`Coherence`].
//!
//! * one ray: the 8-wide tree (`bvh8::traversal1`);
//! * a packet whose active lanes share a direction octant: the 8-wide tree by the packet's
//!   interval frustum (`bvh8::coherent8`), handing over to the per-lane child test
//!   (`bvh8::traversal8`) where its lanes part ways; in several octants but within a cone:
//!   the per-lane child test; scattered rays: each lane alone.
//!
//! Guarantees: every traversal meets the same leaves through the same leaf kernels, bit-equal
//! to the scalar kernels, so a lane's closest hit has the t, u, v of the scalar closest hit
//! (the primitive may differ only where two primitives give exactly the same t); every box test
//! is conservative.

use super::build_stages::{BuildStages, Laps};
#[cfg(feature = "variants")]
use super::bvh2::packet8::{intersect1 as binary_intersect1, traverse_packet8};
use super::bvh2::{self, BvhNode};
use super::bvh8::Bvh8;
#[cfg(feature = "variants")]
use super::bvh8::stream::{StreamRays, StreamScratch};
use super::config::{
    BUNDLE_COS, BuildOptions, Coherence, NodeLayout, PacketLayout, SCATTERED_SHADOW_COS, TraversalConfig,
};
use super::leaves::Leaves;
use super::packet_build::build_leaves;
use super::{Hit, Primitives};
use crate::geometry::{Hit8, Ray, Ray8, Vec3x8};
use crate::simd::f32x8;

pub struct PacketBvh {
    /// Topology and boxes of the binary tree, whose leaves encode their batches (see
    /// [`Leaf`](super::leaves::Leaf)), when the layout keeps it (`PacketLayout::keep_binary`,
    /// feature `variants`; empty otherwise).
    nodes: Vec<BvhNode>,
    /// Nodes the binary tree had.
    binary_nodes: usize,
    leaves: Leaves,
    /// The same tree collapsed to 8-wide nodes.
    bvh8: Bvh8,
    config: TraversalConfig,
    /// Seconds of each stage of the build.
    stages: BuildStages,
}

impl PacketBvh {
    pub fn build(prims: &impl Primitives) -> Self {
        Self::build_with(prims, BuildOptions::PACKET)
    }

    /// Builds with other SAH settings; leaves still hold at most 8 primitives, one batch of
    /// each kind.
    pub fn build_with(prims: &impl Primitives, opts: BuildOptions) -> Self {
        Self::build_layout(prims, opts, PacketLayout::default())
    }

    /// Builds with other SAH settings and another layout. The tree, its leaves and their
    /// order do not depend on the thread count.
    pub fn build_layout(prims: &impl Primitives, opts: BuildOptions, layout: PacketLayout) -> Self {
        let opts = BuildOptions { max_leaf: opts.max_leaf.clamp(1, 8), ..opts };
        let mut stages = BuildStages::default();
        let (mut nodes, order) = bvh2::build_timed(prims.len(), |p| prims.bounds(p), opts, &mut stages);
        let mut laps = Laps::start();
        let leaves = build_leaves(prims, &mut nodes, &order, layout.leaves);
        drop(order);
        stages.leaves = laps.lap();
        let mut bvh8 = Bvh8::from_binary(&nodes, &leaves);
        stages.collapse = laps.lap();
        if layout.nodes == NodeLayout::Quantised {
            bvh8 = bvh8.quantise();
            stages.quantise = laps.lap();
        }
        let binary_nodes = nodes.len();
        #[cfg(feature = "variants")]
        let keep = layout.keep_binary;
        #[cfg(not(feature = "variants"))]
        let keep = false;
        if !keep {
            nodes = Vec::new();
        }
        PacketBvh { nodes, binary_nodes, leaves, bvh8, config: TraversalConfig::default(), stages }
    }

    /// Traverses with other settings from now on (feature `variants`) (for measurements; every setting gives the
    /// same hits).
    ///
    /// # Panics
    /// [`PacketTree::Binary`] on a tree built without the binary tree
    /// ([`PacketLayout::keep_binary`]).
    #[cfg(feature = "variants")]
    pub fn set_config(&mut self, config: TraversalConfig) {
        assert!(
            config.packet_tree != crate::accel::config::PacketTree::Binary || self.has_binary(),
            "PacketTree::Binary needs the binary tree: build with PacketLayout {{ keep_binary: true, .. }}"
        );
        self.config = config;
    }

    /// Whether the binary tree was kept ([`PacketLayout::keep_binary`]).
    #[cfg(feature = "variants")]
    pub fn has_binary(&self) -> bool {
        !self.nodes.is_empty() || self.leaves.is_empty()
    }

    pub fn config(&self) -> &TraversalConfig {
        &self.config
    }

    /// Bytes of what the structure keeps, as allocated: the 8-wide nodes, the leaves, and the
    /// binary nodes where they are kept (tested against the allocator's count).
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<BvhNode>() + self.leaves.memory_bytes() + self.bvh8.memory_bytes()
    }

    /// Seconds each stage of the build took.
    pub fn build_stages(&self) -> &BuildStages {
        &self.stages
    }

    /// Nodes the binary tree had (kept or not).
    pub fn binary_nodes(&self) -> usize {
        self.binary_nodes
    }

    /// The leaves' primitive batches.
    pub fn leaves(&self) -> &Leaves {
        &self.leaves
    }

    /// The 8-wide tree.
    pub fn bvh8(&self) -> &Bvh8 {
        &self.bvh8
    }

    /// Closest hits of all 8 lanes (the first by [`Hit::precedes`]: of hits at exactly the
    /// same t, the lowest primitive number's): each lane's `tmax` becomes its hit distance.
    #[inline(always)]
    pub fn intersect8(&self, rays: &mut Ray8, hits: &mut Hit8, coherence: Coherence) {
        crate::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
        unsafe { self.trace8_from_root(rays, hits, false, coherence) };
        // The traversals leave a hit lane's tmax at its search limit, a little beyond it.
        rays.tmax = hits.mask.select(hits.t, rays.tmax);
    }

    /// Shadow rays: the lanes that hit anything within (tmin, tmax), as a bit mask. The
    /// traversal shortens the lanes' tmax as it goes (no copy of the packet: pass a copy if the
    /// rays are needed afterwards).
    #[inline(always)]
    pub fn occluded8(&self, rays: &mut Ray8, coherence: Coherence) -> u32 {
        let mut hits = Hit8::default();
        crate::simd::isa::require();
        // SAFETY: as in `intersect8`.
        unsafe { self.trace8_from_root(rays, &mut hits, true, coherence) };
        hits.mask.to_bitmask()
    }

    /// A packet from the root: a tree that is one leaf meets the lanes at once. Inlined into
    /// the caller, which is AVX2 code in the renderer's stages.
    ///
    /// # Safety
    /// The CPU has what the kernels are compiled for (`isa::require` returned).
    #[inline(always)]
    unsafe fn trace8_from_root(&self, rays: &mut Ray8, hits: &mut Hit8, any_hit: bool, coherence: Coherence) {
        // SAFETY: the caller's promise.
        unsafe {
            if self.leaves.is_empty() || self.bvh8.root_leaf_packet(&self.leaves, rays, hits, any_hit) {
                return;
            }
            self.trace8(rays, hits, any_hit, coherence);
        }
    }

    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn trace8(&self, rays: &mut Ray8, hits: &mut Hit8, any_hit: bool, coherence: Coherence) {
        match coherence {
            Coherence::Auto => match Self::bundle(rays) {
                Some(coherent) => self.traverse_packet(rays, hits, any_hit, coherent),
                None => self.trace8_apart(rays, hits, any_hit),
            },
            Coherence::Scattered => self.trace8_scattered(rays, hits, any_hit),
            Coherence::Coherent => self.traverse_packet(rays, hits, any_hit, Self::coherent(rays)),
            Coherence::Incoherent => self.each_lane_alone(rays, hits, any_hit),
        }
    }

    /// A packet whose lanes part ways ([`Self::bundle`] None): lane by lane, or together when
    /// the tree is one node. (Out of line: the common path stays as it was.)
    #[inline(never)]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn trace8_apart(&self, rays: &mut Ray8, hits: &mut Hit8, any_hit: bool) {
        if self.one_node() {
            self.traverse_packet(rays, hits, any_hit, false);
        } else {
            self.each_lane_alone(rays, hits, any_hit);
        }
    }

    /// [`Coherence::Scattered`]: the shadow rays of secondary rays' hits, which land all over
    /// the scene. Toward one light their directions still share an octant (or
    /// [`BUNDLE_COS`]'s cone), yet their beam is as wide as their origins' spread, and together
    /// they visit the union of the subtrees each visits alone. Such a packet is traced together
    /// only when its directions lie within [`SCATTERED_SHADOW_COS`]'s cone (its origins within
    /// about that angle of each other, seen from the light), or when the 8-wide tree is a
    /// single node, whose few leaves every lane meets anyway; lane by lane otherwise. (Out of
    /// line: the common path stays as it was.)
    #[inline(never)]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn trace8_scattered(&self, rays: &mut Ray8, hits: &mut Hit8, any_hit: bool) {
        if self.one_node() || Self::within_cone(rays, SCATTERED_SHADOW_COS) {
            self.trace8(rays, hits, any_hit, Coherence::Auto);
        } else {
            self.each_lane_alone(rays, hits, any_hit);
        }
    }

    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn traverse_packet(&self, rays: &mut Ray8, hits: &mut Hit8, any_hit: bool, coherent: bool) {
        #[cfg(feature = "variants")]
        if self.config.packet_tree == crate::accel::config::PacketTree::Binary {
            return traverse_packet8(&self.nodes, &self.leaves, &self.config, rays, hits, any_hit);
        }
        self.bvh8.traverse_packet(&self.leaves, &self.config, rays, hits, any_hit, coherent)
    }

    /// True when the 8-wide tree is a single node: every lane of a packet meets its few
    /// leaves anyway, so even scattered lanes are traced together (one box test of the node's
    /// children for all lanes, each leaf tested 8 lanes wide), which costs less than 8 walks.
    #[inline(always)]
    fn one_node(&self) -> bool {
        self.bvh8.node_count() <= 1
    }

    /// How a packet is traced: `Some(true)` together, its lanes in one direction octant (the
    /// ordered box test); `Some(false)` together, its lanes in several octants but within a
    /// cone of [`BUNDLE_COS`] around the first active lane (the order-free box test: a light's
    /// shadow rays, a glossy lobe); None lane by lane, scattered rays (together all the same
    /// when the tree is one node).
    #[inline]
    pub fn bundle(rays: &Ray8) -> Option<bool> {
        if Self::coherent(rays) {
            return Some(true);
        }
        Self::within_cone(rays, BUNDLE_COS).then_some(false)
    }

    /// True when every active lane's direction lies within angle acos(`cos`) of the first
    /// active lane's.
    #[inline(always)]
    fn within_cone(rays: &Ray8, cos: f32) -> bool {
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
    pub fn coherent(rays: &Ray8) -> bool {
        let active = rays.active().to_bitmask();
        let same = |c: f32x8| {
            let neg = c.to_bitmask() & active; // sign bits
            neg == 0 || neg == active
        };
        same(rays.dir.x) && same(rays.dir.y) && same(rays.dir.z)
    }

    /// Every active lane through the 8-wide tree alone, from its root.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn each_lane_alone(&self, rays: &mut Ray8, hits: &mut Hit8, any_hit: bool) {
        let active = rays.active().to_bitmask();
        self.bvh8.single_lanes(&self.leaves, self.bvh8.root, rays, hits, active, any_hit);
    }

    /// The closest hits (or, with `any_hit`, the hits that occlude) of a stream of rays, traced
    /// through the 8-wide tree together (`bvh8::stream`), into `hits`: a measurement variant
    /// (feature `variants`), which [`Accel::intersect_stream`](crate::Accel::intersect_stream)
    /// does not use.
    #[cfg(feature = "variants")]
    pub fn trace_stream(&self, rays: &StreamRays, hits: &mut [Option<Hit>], any_hit: bool) {
        thread_local! {
            static SCRATCH: std::cell::RefCell<StreamScratch> = std::cell::RefCell::default();
        }
        crate::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
        SCRATCH.with_borrow_mut(|s| unsafe { self.bvh8.trace_stream(&self.leaves, rays, hits, any_hit, s) });
    }

    /// Closest hit of a single ray (through the 8-wide tree).
    pub fn intersect1(&self, ray: &Ray) -> Option<Hit> {
        if self.leaves.is_empty() {
            return None;
        }
        self.bvh8.intersect(&self.leaves, ray, false)
    }

    /// Any hit of a single ray (through the 8-wide tree).
    pub fn occluded1(&self, ray: &Ray) -> bool {
        !self.leaves.is_empty() && self.bvh8.intersect(&self.leaves, ray, true).is_some()
    }

    /// Closest hit of a single ray through the binary tree (for comparisons, feature
    /// `variants`; the tree must have been kept: [`PacketLayout::keep_binary`]).
    #[cfg(feature = "variants")]
    pub fn intersect1_binary(&self, ray: &Ray) -> Option<Hit> {
        if self.leaves.is_empty() {
            return None;
        }
        assert!(
            self.has_binary(),
            "intersect1_binary needs the binary tree: build with PacketLayout {{ keep_binary: true, .. }}"
        );
        crate::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
        unsafe { binary_intersect1(&self.nodes, &self.leaves, 0, ray, false) }
    }
}

impl super::Aggregate for PacketBvh {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.intersect1(ray)
    }
    fn occluded(&self, ray: &Ray) -> bool {
        self.occluded1(ray)
    }
}
