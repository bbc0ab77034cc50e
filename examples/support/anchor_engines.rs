//! The engines `embree_anchor_rays` can time (the pluggable traced function), and the anchor's
//! scene arrays read in place as octoray's primitives.

use super::Args;
use super::embree_spec::{SceneData, SpecRay};
use glam::Vec3;
use octoray_intersect::Accel;
use octoray_intersect::accel::bvh8::stream::StreamRays;
use octoray_intersect::accel::config::{LeafLayout, NodeLayout, PacketCull, PacketLayout, PacketTree, TraversalConfig};
use octoray_intersect::accel::{
    Aggregate, BuildOptions, BuildStages, Bvh, Coherence, PacketBvh, PrimitiveSet, Primitives,
};
use octoray_intersect::geometry::vec3x8::Vec3x8;
use octoray_intersect::geometry::{Hit8, Ray, Ray8};
use octoray_intersect::kernels::TriangleTest;
use octoray_intersect::kernels::triangle_moeller::TriangleEdges;
use octoray_intersect::simd::{f32x8, transpose8};

/// primID of a miss (`RTC_INVALID_GEOMETRY_ID`).
pub const MISS: u32 = u32::MAX;

/// One tracing engine. Both calls get a chunk of at most 4096 consecutive rays (the
/// chunk starts at a multiple of 8 in the set; only the set's last chunk may have a length
/// that is not a multiple of 8) and must fill every output slot: t (+inf on a miss) and
/// primID ([`MISS`] on a miss), or the occlusion flag (1 = occluded). A hit counts when
/// `tnear < t < tfar` (Embree: `tnear <= t <= tfar`). Converting the [`SpecRay`]s into the
/// engine's own ray type happens inside these calls: it is part of the timed region.
pub trait Engine: Sync + Send {
    fn intersect(&self, rays: &[SpecRay], t: &mut [f32], prim: &mut [u32]);
    fn occluded(&self, rays: &[SpecRay], occ: &mut [u8]);
    /// Bytes of the acceleration structure and its primitive batches.
    fn bytes(&self) -> usize;
    /// Seconds of each stage of the build (packet engines).
    fn stages(&self) -> Option<BuildStages> {
        None
    }
    /// FNV-1a 64 of the structure's bytes (8-wide nodes and leaf batches): equal hashes, the
    /// same tree (packet engines).
    fn tree_hash(&self) -> Option<u64> {
        None
    }
}

/// FNV-1a 64 of the packet BVH's 8-wide nodes, quantised nodes and leaves, as bytes.
fn packet_tree_hash(bvh: &PacketBvh) -> u64 {
    fn bytes<T: Copy>(v: &[T]) -> &[u8] {
        // SAFETY: called on types of plain 4-byte (or byte) fields without padding (not on
        // the padded quantised nodes); any initialised value may be read as bytes.
        unsafe { std::slice::from_raw_parts(v.as_ptr() as *const u8, std::mem::size_of_val(v)) }
    }
    let fnv = |h: u64, p: &[u8]| p.iter().fold(h, |h, &b| (h ^ b as u64).wrapping_mul(0x100000001b3));
    let (b8, l) = (bvh.bvh8(), bvh.leaves());
    let parts = [bytes(&b8.nodes), bytes(&l.triangles), bytes(&l.packed), bytes(&l.spheres)];
    let h = parts.iter().fold(0xcbf29ce484222325u64, |h, p| fnv(h, p));
    // Quantised nodes field by field: their alignment leaves padding bytes.
    b8.qnodes.iter().fold(h, |h, q| {
        let h = fnv(fnv(fnv(h, bytes(&q.child)), bytes(&q.origin)), bytes(&q.scale));
        fnv(fnv(fnv(h, bytes(&q.lo)), bytes(&q.hi)), &q.exact.to_le_bytes())
    })
}

#[inline]
fn to_ray(r: &SpecRay) -> Ray {
    Ray { origin: Vec3::new(r[0], r[1], r[2]), dir: Vec3::new(r[4], r[5], r[6]), tmin: r[3], tmax: r[7] }
}

/// `--engine scalar`: one ray at a time through the binary BVH.
struct ScalarEngine<'a> {
    bvh: Bvh<'a>,
}

impl Engine for ScalarEngine<'_> {
    fn bytes(&self) -> usize {
        self.bvh.memory_bytes()
            + self.bvh.prims.triangles.len() * std::mem::size_of::<TriangleEdges>()
            + self.bvh.prims.spheres.len() * 16
    }
    fn intersect(&self, rays: &[SpecRay], t: &mut [f32], prim: &mut [u32]) {
        for ((r, t), p) in rays.iter().zip(t).zip(prim) {
            (*t, *p) = match self.bvh.intersect(&to_ray(r)) {
                Some(h) => (h.t, h.primitive),
                None => (f32::INFINITY, MISS),
            };
        }
    }
    fn occluded(&self, rays: &[SpecRay], occ: &mut [u8]) {
        for (r, o) in rays.iter().zip(occ) {
            *o = self.bvh.occluded(&to_ray(r)) as u8;
        }
    }
}

/// `--engine packet`: packets of 8 consecutive rays through the packet BVH (hybrid: lanes
/// finish alone once few stay active); `--engine single`: one ray at a time through the same
/// packet BVH, each leaf's 8 primitives tested at once.
struct PacketEngine {
    bvh: PacketBvh,
    single: bool,
}

impl Engine for PacketEngine {
    fn bytes(&self) -> usize {
        self.bvh.memory_bytes()
    }
    fn stages(&self) -> Option<BuildStages> {
        Some(*self.bvh.build_stages())
    }
    fn tree_hash(&self) -> Option<u64> {
        Some(packet_tree_hash(&self.bvh))
    }
    fn intersect(&self, rays: &[SpecRay], t: &mut [f32], prim: &mut [u32]) {
        if self.single {
            for ((r, t), p) in rays.iter().zip(t).zip(prim) {
                (*t, *p) = match self.bvh.intersect1(&to_ray(r)) {
                    Some(h) => (h.t, h.primitive),
                    None => (f32::INFINITY, MISS),
                };
            }
            return;
        }
        octoray_intersect::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has AVX2 and FMA.
        unsafe { self.packets_intersect(rays, t, prim) }
    }
    fn occluded(&self, rays: &[SpecRay], occ: &mut [u8]) {
        if self.single {
            for (r, o) in rays.iter().zip(occ) {
                *o = self.bvh.occluded1(&to_ray(r)) as u8;
            }
            return;
        }
        octoray_intersect::simd::isa::require();
        // SAFETY: as in `intersect`.
        unsafe { self.packets_occluded(rays, occ) }
    }
}

/// The packet engine's chunk loops, compiled for AVX2 as the renderer's stages are: in a caller
/// compiled for the baseline, every f32x8 operation of the packing and unpacking would be a
/// call (as the crate's documentation says of code that uses its vectors directly).
impl PacketEngine {
    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma"))]
    unsafe fn packets_intersect(&self, rays: &[SpecRay], t: &mut [f32], prim: &mut [u32]) {
        for ((rs, ts), ps) in rays.chunks(8).zip(t.chunks_mut(8)).zip(prim.chunks_mut(8)) {
            let mut packet = packet_of(rs);
            let mut hits = Hit8::default();
            self.bvh.intersect8(&mut packet, &mut hits, Coherence::Auto);
            let bits = hits.mask.to_bitmask();
            let t = hits.mask.select(packet.tmax, f32x8::INFINITY).to_array();
            ts.copy_from_slice(&t[..rs.len()]);
            for (lane, p) in ps.iter_mut().enumerate() {
                *p = if bits & (1 << lane) != 0 { hits.primitive[lane] } else { MISS };
            }
        }
    }

    /// # Safety
    /// The CPU has AVX2 and FMA.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma"))]
    unsafe fn packets_occluded(&self, rays: &[SpecRay], occ: &mut [u8]) {
        for (rs, os) in rays.chunks(8).zip(occ.chunks_mut(8)) {
            let bits = self.bvh.occluded8(&mut packet_of(rs), Coherence::Auto);
            for (lane, o) in os.iter_mut().enumerate() {
                *o = (bits >> lane & 1) as u8;
            }
        }
    }
}

/// `--engine accel`: the library's API, as a user of it casts rays: an [`Accel`] built by
/// `AccelBuilder` from the scene's buffers, each chunk converted to [`Ray`]s (in the timed
/// region) and traced by `Accel::intersect_stream` / `occluded_stream` with `Coherence::Auto`.
struct AccelEngine {
    accel: Accel,
}

/// A chunk's rays, hits and occlusion flags, kept per thread between chunks.
type AccelBuffers = (Vec<Ray>, Vec<Option<octoray_intersect::Hit>>, Vec<bool>);

thread_local! {
    static ACCEL_BUFFERS: std::cell::RefCell<AccelBuffers> = std::cell::RefCell::default();
}

impl Engine for AccelEngine {
    fn bytes(&self) -> usize {
        self.accel.memory_bytes()
    }
    fn intersect(&self, rays: &[SpecRay], t: &mut [f32], prim: &mut [u32]) {
        ACCEL_BUFFERS.with_borrow_mut(|(rs, hits, _)| {
            rs.clear();
            rs.extend(rays.iter().map(to_ray));
            hits.resize(rays.len(), None);
            self.accel.intersect_stream(rs, hits, Coherence::Auto);
            for ((h, t), p) in hits.iter().zip(t).zip(prim) {
                (*t, *p) = h.map_or((f32::INFINITY, MISS), |h| (h.t, h.primitive));
            }
        });
    }
    fn occluded(&self, rays: &[SpecRay], occ: &mut [u8]) {
        ACCEL_BUFFERS.with_borrow_mut(|(rs, _, o)| {
            rs.clear();
            rs.extend(rays.iter().map(to_ray));
            o.resize(rays.len(), false);
            self.accel.occluded_stream(rs, o, Coherence::Auto);
            for (o, out) in o.iter().zip(occ) {
                *out = *o as u8;
            }
        });
    }
}

/// The anchor's scene as one geometry of an [`Accel`] (its spheres, or its triangles).
fn accel_of(sd: &SceneData, test: TriangleTest) -> Result<Accel, String> {
    let mut b = Accel::builder().triangle_test(test);
    let added = if sd.is_spheres {
        let centers: Vec<[f32; 3]> = sd.spheres.iter().map(|s| [s[0], s[1], s[2]]).collect();
        let radii: Vec<f32> = sd.spheres.iter().map(|s| s[3]).collect();
        b.spheres(&centers, &radii)
    } else {
        b.triangles(&sd.verts, &sd.tris)
    };
    added.map_err(|e| e.to_string())?;
    Ok(b.build())
}

/// `--engine stream`: each chunk traced as one stream through the 8-wide tree
/// (`PacketBvh::trace_stream`), its rays first copied into columns.
struct StreamEngine {
    bvh: PacketBvh,
}

/// A chunk's ray columns and the stream's hits, kept per thread between chunks.
type StreamBuffers = (Vec<Vec<f32>>, Vec<Option<octoray_intersect::geometry::Hit>>);

impl StreamEngine {
    /// The chunk's columns (ox, oy, oz, tnear, dx, dy, dz, tfar), traced, and the hits to `f`.
    fn trace(&self, rays: &[SpecRay], any_hit: bool, f: impl FnOnce(&[Option<octoray_intersect::geometry::Hit>])) {
        thread_local! {
            static COLUMNS: std::cell::RefCell<StreamBuffers> =
                std::cell::RefCell::new((vec![Vec::new(); 8], Vec::new()));
        }
        COLUMNS.with_borrow_mut(|(cols, hits)| {
            for (k, c) in cols.iter_mut().enumerate() {
                c.clear();
                c.extend(rays.iter().map(|r| r[k]));
            }
            hits.clear();
            hits.resize(rays.len(), None);
            let s = StreamRays {
                origin: [&cols[0], &cols[1], &cols[2]],
                dir: [&cols[4], &cols[5], &cols[6]],
                tmin: &cols[3],
                tmax: &cols[7],
            };
            self.bvh.trace_stream(&s, hits, any_hit);
            f(hits);
        });
    }
}

impl Engine for StreamEngine {
    fn bytes(&self) -> usize {
        self.bvh.memory_bytes()
    }
    fn stages(&self) -> Option<BuildStages> {
        Some(*self.bvh.build_stages())
    }
    fn tree_hash(&self) -> Option<u64> {
        Some(packet_tree_hash(&self.bvh))
    }
    fn intersect(&self, rays: &[SpecRay], t: &mut [f32], prim: &mut [u32]) {
        self.trace(rays, false, |hits| {
            for ((h, t), p) in hits.iter().zip(t).zip(prim) {
                (*t, *p) = h.map_or((f32::INFINITY, MISS), |h| (h.t, h.primitive));
            }
        });
    }
    fn occluded(&self, rays: &[SpecRay], occ: &mut [u8]) {
        self.trace(rays, true, |hits| {
            for (h, o) in hits.iter().zip(occ) {
                *o = h.is_some() as u8;
            }
        });
    }
}

/// Up to 8 of the anchor's 32-byte rays (ox, oy, oz, tnear, dx, dy, dz, tfar) as a packet. A
/// full chunk is one 8×8 transpose of its rows, whose columns are the packet's SoA fields.
#[inline(always)]
fn packet_of(rs: &[SpecRay]) -> Ray8 {
    let Ok(rows) = <&[SpecRay; 8]>::try_from(rs) else {
        return Ray8::from_rays(&rs.iter().map(to_ray).collect::<Vec<_>>());
    };
    let c = transpose8(rows.map(f32x8::from));
    Ray8::new(Vec3x8 { x: c[0], y: c[1], z: c[2] }, Vec3x8 { x: c[4], y: c[5], z: c[6] }, c[3], c[7])
}

/// `--engine sorted`: the packet engine after sorting each chunk of rays by direction octant,
/// then by the Morton code of the origin (in the scene's bounds), so that packets of
/// scattered rays become coherent; the sort and the scatter back are timed with the tracing.
struct SortedEngine {
    inner: PacketEngine,
    lo: Vec3,
    scale: Vec3,
}

/// Spreads the low 10 bits of x to every third bit (for 30-bit Morton codes).
fn spread10(mut x: u32) -> u32 {
    x &= 0x3ff;
    x = (x | (x << 16)) & 0x030000ff;
    x = (x | (x << 8)) & 0x0300f00f;
    x = (x | (x << 4)) & 0x030c30c3;
    (x | (x << 2)) & 0x09249249
}

impl SortedEngine {
    fn key(&self, r: &SpecRay) -> u64 {
        let oct = ((r[4] < 0.0) as u64) | ((r[5] < 0.0) as u64) << 1 | ((r[6] < 0.0) as u64) << 2;
        let q = |v: f32, lo: f32, s: f32| ((v - lo) * s).clamp(0.0, 1023.0) as u32;
        let m = spread10(q(r[0], self.lo.x, self.scale.x))
            | spread10(q(r[1], self.lo.y, self.scale.y)) << 1
            | spread10(q(r[2], self.lo.z, self.scale.z)) << 2;
        oct << 32 | m as u64
    }
    fn sorted(&self, rays: &[SpecRay]) -> (Vec<u32>, Vec<SpecRay>) {
        let mut idx: Vec<(u64, u32)> = rays.iter().enumerate().map(|(i, r)| (self.key(r), i as u32)).collect();
        idx.sort_unstable();
        let order: Vec<u32> = idx.iter().map(|x| x.1).collect();
        let sorted = order.iter().map(|&i| rays[i as usize]).collect();
        (order, sorted)
    }
}

impl Engine for SortedEngine {
    fn bytes(&self) -> usize {
        self.inner.bytes()
    }
    fn stages(&self) -> Option<BuildStages> {
        self.inner.stages()
    }
    fn tree_hash(&self) -> Option<u64> {
        self.inner.tree_hash()
    }
    fn intersect(&self, rays: &[SpecRay], t: &mut [f32], prim: &mut [u32]) {
        let (order, sorted) = self.sorted(rays);
        let mut st = vec![0.0; rays.len()];
        let mut sp = vec![0u32; rays.len()];
        self.inner.intersect(&sorted, &mut st, &mut sp);
        for (k, &i) in order.iter().enumerate() {
            t[i as usize] = st[k];
            prim[i as usize] = sp[k];
        }
    }
    fn occluded(&self, rays: &[SpecRay], occ: &mut [u8]) {
        let (order, sorted) = self.sorted(rays);
        let mut so = vec![0u8; rays.len()];
        self.inner.occluded(&sorted, &mut so);
        for (k, &i) in order.iter().enumerate() {
            occ[i as usize] = so[k];
        }
    }
}

/// The scene's primitives for the engines: the anchor's arrays read in place (as Embree reads
/// its shared buffers), and the scalar reference's copy only where a scalar engine runs.
pub struct Prims<'a> {
    pub mesh: AnchorMesh<'a>,
    pub set: Option<PrimitiveSet>,
}

/// The anchor's scene arrays as octoray's primitives, without a copy.
pub struct AnchorMesh<'a> {
    pub sd: &'a SceneData,
    pub test: TriangleTest,
}

impl Primitives for AnchorMesh<'_> {
    fn sphere_count(&self) -> usize {
        self.sd.spheres.len()
    }
    fn triangle_count(&self) -> usize {
        self.sd.tris.len()
    }
    fn sphere(&self, i: usize) -> (Vec3, f32) {
        let s = self.sd.spheres[i];
        (Vec3::new(s[0], s[1], s[2]), s[3])
    }
    fn triangle(&self, j: usize) -> TriangleEdges {
        let [a, b, c] = self.corners(j);
        TriangleEdges { v0: a, e1: b - a, e2: c - a }
    }
    fn corners(&self, j: usize) -> [Vec3; 3] {
        self.sd.tris[j].map(|i| Vec3::from(self.sd.verts[i as usize]))
    }
    fn triangle_test(&self) -> TriangleTest {
        self.test
    }
}

/// A packet engine's name + "+packed": its leaves packed (LeafLayout::Packed); +quantised: its
/// nodes quantised (NodeLayout::Quantised); +compact: both (AccelLayout::Compact). Returns the
/// base name and the layouts.
fn layout_of(name: &str) -> Result<(&str, LeafLayout, NodeLayout), String> {
    let mut parts = name.split('+');
    let base = parts.next().unwrap_or_default();
    let (mut leaves, mut nodes) = (LeafLayout::Batches, NodeLayout::Exact);
    for p in parts {
        match p {
            "packed" => leaves = LeafLayout::Packed,
            "quantised" => nodes = NodeLayout::Quantised,
            "compact" => (leaves, nodes) = (LeafLayout::Packed, NodeLayout::Quantised),
            _ => return Err(format!("unknown engine option +{p} (+packed, +quantised, +compact)")),
        }
    }
    Ok((base, leaves, nodes))
}

/// Builds the named engine's acceleration structure over `all` (this call is what `BUILD`
/// times).
pub fn make_engine<'a>(name: &str, all: &'a Prims, args: &Args) -> Result<Box<dyn Engine + 'a>, String> {
    let prims = &all.mesh;
    let (name, leaves, nodes) = layout_of(name)?;
    let packet_bvh = |config: TraversalConfig| {
        let max_leaf = args.max_leaf.map_or(BuildOptions::PACKET.max_leaf, |n| n as usize);
        // The binary tree is kept only where the engine traverses it.
        let layout = PacketLayout { leaves, nodes, keep_binary: config.packet_tree == PacketTree::Binary };
        let mut bvh = PacketBvh::build_layout(prims, BuildOptions { max_leaf, ..BuildOptions::PACKET }, layout);
        let single_ray_threshold = args.single_below.unwrap_or(config.single_ray_threshold);
        bvh.set_config(TraversalConfig { single_ray_threshold, ..config });
        bvh
    };
    let wide = TraversalConfig::default();
    match name {
        "scalar" => Ok(Box::new(ScalarEngine { bvh: Bvh::build(all.set.as_ref().expect("made for scalar engines")) })),
        "packet" => Ok(Box::new(PacketEngine { bvh: packet_bvh(wide), single: false })),
        "packet-noleafcull" => Ok(Box::new(PacketEngine {
            bvh: packet_bvh(TraversalConfig { cull_leaves: false, ..wide }),
            single: false,
        })),
        "packet-nofrustum" | "packet-lanes" => {
            let cull = if name == "packet-lanes" { PacketCull::FrustumThenLanes } else { PacketCull::Lanes };
            Ok(Box::new(PacketEngine { bvh: packet_bvh(TraversalConfig { cull, ..wide }), single: false }))
        }
        "packet-binary" => Ok(Box::new(PacketEngine {
            bvh: packet_bvh(TraversalConfig { packet_tree: PacketTree::Binary, ..wide }),
            single: false,
        })),
        "single" => Ok(Box::new(PacketEngine { bvh: packet_bvh(wide), single: true })),
        "stream" => Ok(Box::new(StreamEngine { bvh: packet_bvh(wide) })),
        "accel" => Ok(Box::new(AccelEngine { accel: accel_of(all.mesh.sd, all.mesh.test)? })),
        "sorted" => {
            let bounds =
                (0..prims.len() as u32).fold(octoray_intersect::geometry::Aabb::EMPTY, |b, p| b.union(prims.bounds(p)));
            let ext = bounds.extent().max(Vec3::splat(1e-6));
            Ok(Box::new(SortedEngine {
                inner: PacketEngine { bvh: packet_bvh(wide), single: false },
                lo: bounds.min,
                scale: Vec3::splat(1023.0) / ext,
            }))
        }
        _ => Err(format!(
            "unknown --engine {name:?} (known: scalar, packet, packet-lanes, packet-nofrustum, packet-noleafcull, packet-binary, single, stream, sorted, accel; each but scalar and accel also +packed, +quantised or +compact)"
        )),
    }
}
