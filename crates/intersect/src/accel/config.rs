//! What a tree is built with and how it is traversed: the build presets, the traversal
//! settings of the packet BVH (its defaults are what the renderer runs; the others are kept
//! to measure against), and the coherence hint a query passes.

/// Build quality presets, as Embree's `RTC_BUILD_QUALITY_*`: build time against trace speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BuildQuality {
    /// 8 SAH bins per axis.
    Fast,
    /// 16 bins: the renderer's choice.
    #[default]
    Medium,
    /// 32 bins.
    High,
}

/// How the binned SAH builds a tree; the presets below name the usual choices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildOptions {
    /// SAH bins per axis (1 to 4096).
    pub bins: usize,
    /// Largest leaf the SAH may choose; a range of identical centroids may exceed it.
    pub max_leaf: usize,
    /// Cost of one traversal step relative to one primitive test.
    pub traversal_cost: f32,
    /// Primitives tested together by one SIMD leaf test (1: one at a time). The SAH then
    /// charges a leaf of n primitives ceil(n / leaf_batch) · batch_cost instead of n.
    pub leaf_batch: usize,
    pub batch_cost: f32,
}

impl BuildOptions {
    /// The binary tree's presets (one primitive test at a time), from quick to thorough.
    pub const FAST: BuildOptions =
        BuildOptions { bins: 8, max_leaf: 8, traversal_cost: 1.0, leaf_batch: 1, batch_cost: 1.0 };
    pub const MEDIUM: BuildOptions =
        BuildOptions { bins: 16, max_leaf: 4, traversal_cost: 1.0, leaf_batch: 1, batch_cost: 1.0 };
    pub const HIGH: BuildOptions =
        BuildOptions { bins: 32, max_leaf: 4, traversal_cost: 1.0, leaf_batch: 1, batch_cost: 1.0 };
    /// The packet BVH's tree: leaves of up to 8 primitives, one SoA batch of each kind, the
    /// SAH charging a whole batch as one test of [`BATCH_COST`].
    pub const PACKET: BuildOptions =
        BuildOptions { bins: 16, max_leaf: 8, traversal_cost: 1.0, leaf_batch: 8, batch_cost: BATCH_COST };

    /// The packet tree at a build quality: fewer SAH bins build faster, more find better splits.
    pub const fn packet(quality: BuildQuality) -> BuildOptions {
        let bins = match quality {
            BuildQuality::Fast => 8,
            BuildQuality::Medium => 16,
            BuildQuality::High => 32,
        };
        BuildOptions { bins, ..BuildOptions::PACKET }
    }
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions::MEDIUM
    }
}

/// What the packet BVH keeps besides the 8-wide tree and its leaves. [`Default`] is what the
/// renderer builds; the rest is kept for measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PacketLayout {
    /// How the leaves store their triangles.
    pub leaves: LeafLayout,
    /// How the 8-wide nodes store their child boxes.
    pub nodes: NodeLayout,
    /// Keeps the binary tree the 8-wide one was collapsed from (32 bytes a node, about 10 a
    /// triangle), which [`PacketTree::Binary`] traverses; without it the binary tree is freed
    /// once collapsed (feature `variants`).
    #[cfg(feature = "variants")]
    pub keep_binary: bool,
}

/// How the 8-wide nodes store their children's boxes (both give the same hits: a quantised box
/// contains the exact one, so the traversals meet the same leaves, and some more).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NodeLayout {
    /// f32 planes: 224 bytes a node.
    #[default]
    Exact,
    /// A byte per plane relative to the node's box, rounded outward: 128 bytes a node, the
    /// planes decoded when a ray visits it.
    Quantised,
}

/// How the packet BVH's leaves store their triangles (both give the same hits: a packed leaf
/// unpacks into the batch, bit for bit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LeafLayout {
    /// One SoA batch of 8 triangles per leaf (328 bytes), ready for the kernels.
    #[default]
    Batches,
    /// The leaf's distinct corners stored once and indexed by byte (about 24 bytes a triangle
    /// of a mesh), unpacked into a batch each time a ray reaches the leaf.
    Packed,
}

/// SAH cost of testing one 8-wide leaf batch, relative to a traversal step (PERF.md section 5).
pub const BATCH_COST: f32 = 2.0;

/// How the rays of one packet relate, which decides how the packet BVH traces them (one flag
/// argument, as Embree's ray-query context carries, rather than a method per case).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Coherence {
    /// Decided from the rays: traced together when the active lanes' directions share an
    /// octant, or lie within the cone of `BUNDLE_COS` (cosine 0.9), or when the tree is a
    /// single node; lane by lane otherwise.
    #[default]
    Auto,
    /// Rays whose origins may lie far apart (the shadow rays of secondary hits, landing all
    /// over the scene): together only when their directions lie within the cone of
    /// `SCATTERED_SHADOW_COS` (cosine 0.99), or when the tree is a single node; lane by lane
    /// otherwise.
    Scattered,
    /// Always together as one packet, without the coherence test (camera rays, a light's
    /// shadow rays; and measurements).
    Coherent,
    /// Every lane alone through the 8-wide tree (the single-ray path).
    Incoherent,
}

/// The cone, as its cosine, within which a packet of rays in several octants is still traced
/// together ([`Coherence::Auto`]; PERF.md section 5).
pub const BUNDLE_COS: f32 = 0.9;

/// The cone (cosine of its half angle) within which [`Coherence::Scattered`] still traces a
/// packet together (PERF.md section 5).
pub const SCATTERED_SHADOW_COS: f32 = 0.99;

/// How one-octant packets on the 8-wide tree decide which children of a node they enter
/// (PERF.md section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PacketCull {
    /// Every child box is tested for all 8 lanes (feature `variants`).
    #[cfg(feature = "variants")]
    Lanes,
    /// One interval-frustum test of the 8 child boxes first; the children that pass get the
    /// per-lane test (`bvh8::traversal8`; feature `variants`).
    #[cfg(feature = "variants")]
    FrustumThenLanes,
    /// The frustum test alone decides at inner nodes and the lanes meet only the leaves
    /// (`bvh8::coherent8`).
    Frustum,
}

/// The tree a coherent packet walks (feature `variants`): the binary tree (2 child boxes per step) or the 8-wide
/// one (8 child boxes per step, a third of the steps; PERF.md section 5).
#[cfg(feature = "variants")]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PacketTree {
    Binary,
    Wide,
}

/// The packet BVH's traversal settings. [`Default`] is what the renderer runs; the others
/// exist to be measured against it and are tested to give the same hits (set with
/// `PacketBvh::set_config`, feature `variants`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraversalConfig {
    /// Which tree coherent packets traverse.
    #[cfg(feature = "variants")]
    pub packet_tree: PacketTree,
    /// How one-octant packets on the 8-wide tree choose a node's children.
    pub cull: PacketCull,
    /// Packets with a frustum test the boxes of a leaf's primitives (8 triangles, 8 spheres)
    /// against it and skip those it misses.
    pub cull_leaves: bool,
    /// Subtrees entered by this many active lanes or fewer are traversed one ray at a time.
    pub single_ray_threshold: u32,
}

impl TraversalConfig {
    /// Whether one-octant packets test the frustum before the lanes at inner nodes
    /// (`PacketCull::FrustumThenLanes`, a measurement variant; never without it).
    #[inline(always)]
    pub(crate) fn frustum_then_lanes(&self) -> bool {
        #[cfg(feature = "variants")]
        return self.cull == PacketCull::FrustumThenLanes;
        #[cfg(not(feature = "variants"))]
        false
    }
}

impl Default for TraversalConfig {
    fn default() -> Self {
        TraversalConfig {
            #[cfg(feature = "variants")]
            packet_tree: PacketTree::Wide,
            cull: PacketCull::Frustum,
            cull_leaves: true,
            single_ray_threshold: 2,
        }
    }
}

/// How the packet BVH stores its nodes and leaves, as the renderer's `--accel` names them. Both
/// give the same hits, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AccelLayout {
    /// Leaves of SoA batches of 8 triangles, ready for the SIMD kernels: the faster.
    #[default]
    Fast,
    /// Leaves with their triangles' shared corners stored once ([`LeafLayout::Packed`]),
    /// unpacked when a ray reaches them, and 8-wide nodes with their child boxes quantised to
    /// bytes ([`NodeLayout::Quantised`]): less memory, slower tracing and build (PERF.md
    /// section 5.1 has the figures).
    Compact,
}

impl AccelLayout {
    pub fn name(self) -> &'static str {
        match self {
            AccelLayout::Fast => "fast",
            AccelLayout::Compact => "compact",
        }
    }

    /// The packet BVH's layout settings for this choice.
    // `..default()` fills `keep_binary`, which only the feature `variants` has.
    #[allow(clippy::needless_update)]
    pub fn packet_layout(self) -> PacketLayout {
        match self {
            AccelLayout::Fast => PacketLayout::default(),
            AccelLayout::Compact => {
                PacketLayout { leaves: LeafLayout::Packed, nodes: NodeLayout::Quantised, ..PacketLayout::default() }
            }
        }
    }
}
