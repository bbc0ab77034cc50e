//! octoray on the Embree anchor's exactly specified rays (`../shared/anchors/embree/`).
//!
//! ```text
//! cargo run --release --example embree_anchor_rays -- <scene> <file> [--sets primary,shadow,incoherent]
//!     [--threads 1,2] [--min-time S] [--reps N] [--engine scalar] [--build-reps N] [--build-threads N]
//!     [--embree-dump DIR] [--dump DIR] [--triangle-test watertight|moeller] [--single-below N] [--max-leaf N]
//!     [--vs ENGINE]
//! ```
//!
//! `<scene>` is `bunny`, `sphere1m` or `sphereflake` (it picks the camera and light preset),
//! `<file>` the scene file the anchor reads. The program loads the scene as embree_bench does,
//! generates the ray sets exactly per the anchor's spec (`examples/support/embree_spec.rs`),
//! checks their FNV-1a `ray_hash` against the README's published hashes, builds the engine's
//! acceleration structure (timed: `BUILD`), and times each set with the anchor's rules:
//! warm-up pass, calibration pass, passes per timing so that every timing lasts at least
//! `--min-time`, `--reps` timings, median Mrays/s. The timed region covers loading each 32-byte
//! ray into octoray's `Ray`, tracing it and storing t + primID (or the occlusion flag); ray
//! generation and build are outside. Work is split into items of 4096 consecutive rays,
//! taken by the threads from a shared counter as embree_bench does (a 4096-ray chunk starts at
//! a multiple of 8, so primary chunks hold whole 4×2 tiles).
//!
//! Shadow rays are built from octoray's own 1-thread primary hits, so their hash matches the
//! anchor's only if every primary t is bit-identical to Embree's. `--embree-dump DIR` (the
//! folder of `embree_bench --dump DIR`) adds the set `shadow_embree` (Embree's exact shadow
//! rays) and ray-for-ray comparisons (`mismatch_vs_embree`) with Embree's reference hits.
//!
//! Output: one `key=value` record per line, as embree_bench: `SCENE`, `VIEW`, `RAYS`,
//! `RAYSAMPLE`, `BUILD`, `RESULT`.
//!
//! Engines: `--engine scalar` (the scalar BVH, `Bvh::intersect` / `Bvh::occluded`). Another
//! engine implements [`Engine`] and gets an arm in [`make_engine`]; nothing else changes.

#[path = "support/embree_spec.rs"]
mod embree_spec;

use clap::Parser;
use embree_spec::{SceneData, SpecRay};
use glam::Vec3;
use octoray::accel::config::{PacketCull, PacketTree, TraversalConfig};
use octoray::accel::primitives::TriangleEdges;
use octoray::accel::{Aggregate, BuildOptions, Bvh, Coherence, PacketBvh, PrimitiveSet};
use octoray::geometry::HitPacket;
use octoray::geometry::Ray;
use octoray::geometry::RayPacket;
use octoray::geometry::vec3x8::Vec3x8;
use octoray::kernels::TriangleTest;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use wide::f32x8;

/// Rays per work item (the anchor's `--chunk` default).
const CHUNK: usize = 4096;
/// primID of a miss (`RTC_INVALID_GEOMETRY_ID`).
const MISS: u32 = u32::MAX;

#[derive(Parser)]
#[command(about = "octoray on the Embree anchor's ray sets")]
struct Args {
    /// bunny | sphere1m | sphereflake
    scene: String,
    /// Scene file (.obj mesh, else one `x y z r` sphere per line).
    file: PathBuf,
    #[arg(long, default_value = "primary,shadow,incoherent", value_delimiter = ',')]
    sets: Vec<String>,
    #[arg(long, default_value = "1,2", value_delimiter = ',')]
    threads: Vec<usize>,
    /// Minimum seconds per timing.
    #[arg(long, default_value_t = 0.5)]
    min_time: f64,
    /// Timings per combination (the median is reported).
    #[arg(long, default_value_t = 5)]
    reps: usize,
    /// Timed builds after one untimed warm-up build.
    #[arg(long, default_value_t = 5)]
    build_reps: usize,
    /// Threads of the BVH build (the tree does not depend on it).
    #[arg(long, default_value_t = 1)]
    build_threads: usize,
    /// Tracing engine: scalar | packet | packet-lanes | packet-nofrustum | packet-noleafcull | packet-binary | single | sorted.
    #[arg(long, default_value = "scalar")]
    engine: String,
    /// Packet engines: subtrees entered by this many lanes or fewer are finished one ray at a
    /// time (the hybrid switch-over; default: the engine's own).
    #[arg(long)]
    single_below: Option<u32>,
    /// Packet engines: most primitives per BVH leaf (1 to 8; default 8, one full batch).
    #[arg(long)]
    max_leaf: Option<u32>,
    /// Ray–triangle test: moeller (the default, as the renderer's) or watertight.
    #[arg(long, default_value = "moeller")]
    triangle_test: String,
    /// Folder of an `embree_bench --dump` run of this scene: Embree's shadow rays and hits.
    #[arg(long)]
    embree_dump: Option<PathBuf>,
    /// A second engine timed against `--engine` in the same process, in alternating timings
    /// (A B A B …, `--reps` pairs of at least `--min-time` each): `VS` records give the median
    /// of the pairs' Mrays/s ratios (B / A); both engines' checksums must agree.
    #[arg(long)]
    vs: Option<String>,
    /// Write octoray's rays and hits here, in the anchor's dump format (`<scene>_<set>_rays.bin`,
    /// `<scene>_<set>_hits.bin`), for ray-for-ray comparisons.
    #[arg(long)]
    dump: Option<PathBuf>,
}

// ------------------------------------------------------------------------------------------
// Engines: the pluggable traced function
// ------------------------------------------------------------------------------------------

/// One tracing engine. Both calls get a chunk of at most [`CHUNK`] consecutive rays (the
/// chunk starts at a multiple of 8 in the set; only the set's last chunk may have a length
/// that is not a multiple of 8) and must fill every output slot: t (+inf on a miss) and
/// primID ([`MISS`] on a miss), or the occlusion flag (1 = occluded). A hit counts when
/// `tnear < t < tfar` (Embree: `tnear <= t <= tfar`). Converting the [`SpecRay`]s into the
/// engine's own ray type happens inside these calls: it is part of the timed region.
trait Engine: Sync + Send {
    fn intersect(&self, rays: &[SpecRay], t: &mut [f32], prim: &mut [u32]);
    fn occluded(&self, rays: &[SpecRay], occ: &mut [u8]);
    /// Bytes of the acceleration structure and its primitive batches.
    fn bytes(&self) -> usize;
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
                Some(h) => (h.t, h.prim),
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
    fn intersect(&self, rays: &[SpecRay], t: &mut [f32], prim: &mut [u32]) {
        if self.single {
            for ((r, t), p) in rays.iter().zip(t).zip(prim) {
                (*t, *p) = match self.bvh.intersect1(&to_ray(r)) {
                    Some(h) => (h.t, h.prim),
                    None => (f32::INFINITY, MISS),
                };
            }
            return;
        }
        for ((rs, ts), ps) in rays.chunks(8).zip(t.chunks_mut(8)).zip(prim.chunks_mut(8)) {
            let mut packet = packet_of(rs);
            let mut hits = HitPacket::default();
            self.bvh.intersect8(&mut packet, &mut hits, Coherence::Auto);
            let bits = hits.hit.to_bitmask();
            let t = hits.hit.select(packet.tmax, f32x8::INFINITY).to_array();
            ts.copy_from_slice(&t[..rs.len()]);
            for (lane, p) in ps.iter_mut().enumerate() {
                *p = if bits & (1 << lane) != 0 { hits.prim[lane] } else { MISS };
            }
        }
    }
    fn occluded(&self, rays: &[SpecRay], occ: &mut [u8]) {
        if self.single {
            for (r, o) in rays.iter().zip(occ) {
                *o = self.bvh.occluded1(&to_ray(r)) as u8;
            }
            return;
        }
        for (rs, os) in rays.chunks(8).zip(occ.chunks_mut(8)) {
            let bits = self.bvh.occluded8(&mut packet_of(rs), Coherence::Auto);
            for (lane, o) in os.iter_mut().enumerate() {
                *o = (bits >> lane & 1) as u8;
            }
        }
    }
}

/// Up to 8 of the anchor's 32-byte rays (ox, oy, oz, tnear, dx, dy, dz, tfar) as a packet. A
/// full chunk is one 8×8 transpose of its rows, whose columns are the packet's SoA fields.
#[inline]
fn packet_of(rs: &[SpecRay]) -> RayPacket {
    let Ok(rows) = <&[SpecRay; 8]>::try_from(rs) else {
        return RayPacket::from_rays(&rs.iter().map(to_ray).collect::<Vec<_>>());
    };
    let c = transpose8(rows);
    RayPacket::new(Vec3x8 { x: c[0], y: c[1], z: c[2] }, Vec3x8 { x: c[4], y: c[5], z: c[6] }, c[3], c[7])
}

/// The columns of an 8×8 matrix given by rows.
#[inline]
fn transpose8(r: &[[f32; 8]; 8]) -> [f32x8; 8] {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    // SAFETY: the target has AVX (checked at compile time); loads and stores stay in the arrays.
    unsafe {
        use std::arch::x86_64::*;
        let row = |i: usize| _mm256_loadu_ps(r[i].as_ptr());
        let (a, b) = (_mm256_unpacklo_ps(row(0), row(1)), _mm256_unpackhi_ps(row(0), row(1)));
        let (c, d) = (_mm256_unpacklo_ps(row(2), row(3)), _mm256_unpackhi_ps(row(2), row(3)));
        let (e, f) = (_mm256_unpacklo_ps(row(4), row(5)), _mm256_unpackhi_ps(row(4), row(5)));
        let (g, h) = (_mm256_unpacklo_ps(row(6), row(7)), _mm256_unpackhi_ps(row(6), row(7)));
        let q = [
            _mm256_shuffle_ps::<0x44>(a, c),
            _mm256_shuffle_ps::<0xEE>(a, c),
            _mm256_shuffle_ps::<0x44>(b, d),
            _mm256_shuffle_ps::<0xEE>(b, d),
            _mm256_shuffle_ps::<0x44>(e, g),
            _mm256_shuffle_ps::<0xEE>(e, g),
            _mm256_shuffle_ps::<0x44>(f, h),
            _mm256_shuffle_ps::<0xEE>(f, h),
        ];
        let mut out = [[0.0f32; 8]; 8];
        for k in 0..4 {
            _mm256_storeu_ps(out[k].as_mut_ptr(), _mm256_permute2f128_ps::<0x20>(q[k], q[k + 4]));
            _mm256_storeu_ps(out[k + 4].as_mut_ptr(), _mm256_permute2f128_ps::<0x31>(q[k], q[k + 4]));
        }
        out.map(f32x8::from)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
    {
        std::array::from_fn(|c| f32x8::from(std::array::from_fn::<f32, 8, _>(|i| r[i][c])))
    }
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

/// Builds the named engine's acceleration structure over `prims` (this call is what `BUILD`
/// times).
fn make_engine<'a>(name: &str, prims: &'a PrimitiveSet, args: &Args) -> Result<Box<dyn Engine + 'a>, String> {
    let packet_bvh = |config: TraversalConfig| {
        let max_leaf = args.max_leaf.map_or(BuildOptions::PACKET.max_leaf, |n| n as usize);
        let mut bvh = PacketBvh::build_with(prims, BuildOptions { max_leaf, ..BuildOptions::PACKET });
        let single_ray_threshold = args.single_below.unwrap_or(config.single_ray_threshold);
        bvh.set_config(TraversalConfig { single_ray_threshold, ..config });
        bvh
    };
    let wide = TraversalConfig::default();
    match name {
        "scalar" => Ok(Box::new(ScalarEngine { bvh: Bvh::build(prims) })),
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
        "sorted" => {
            let bounds = (0..prims.len() as u32).fold(octoray::geometry::Aabb::EMPTY, |b, p| b.union(prims.bounds(p)));
            let ext = bounds.extent().max(Vec3::splat(1e-6));
            Ok(Box::new(SortedEngine {
                inner: PacketEngine { bvh: packet_bvh(wide), single: false },
                lo: bounds.min,
                scale: Vec3::splat(1023.0) / ext,
            }))
        }
        _ => Err(format!(
            "unknown --engine {name:?} (known: scalar, packet, packet-lanes, packet-nofrustum, packet-noleafcull, packet-binary, single, sorted)"
        )),
    }
}

// ------------------------------------------------------------------------------------------

/// octoray's primitives for the anchor's scene: primID = index in the file's list (a scene
/// holds only spheres or only triangles, so octoray's ids equal Embree's).
fn primitives(sd: &SceneData, test: TriangleTest) -> PrimitiveSet {
    let spheres = sd.spheres.iter().map(|s| (Vec3::new(s[0], s[1], s[2]), s[3])).collect();
    let corners = sd.tris.iter().map(|t| t.map(|i| Vec3::from(sd.verts[i as usize]))).collect();
    PrimitiveSet::from_corners(spheres, corners, test)
}

/// Results of one pass over a set.
struct Out {
    t: Vec<f32>,
    prim: Vec<u32>,
    occ: Vec<u8>,
}

impl Out {
    fn new(n: usize, occlusion: bool) -> Self {
        if occlusion {
            Out { t: Vec::new(), prim: Vec::new(), occ: vec![0; n] }
        } else {
            Out { t: vec![0.0; n], prim: vec![0; n], occ: Vec::new() }
        }
    }
}

/// `passes` passes over `rays` on `pool`; returns the wall time in seconds.
///
/// Scheduled as the anchor's `embree_bench` schedules its threads: the passes' 4096-ray chunks
/// are one list of work items (pass after pass), and every thread of the pool takes the next
/// item from a shared counter until none is left, so no thread waits at the end of a pass.
/// (This used to be rayon's `par_chunks` per pass, whose adaptive splitting gives each thread
/// a few long runs of chunks: on sets whose chunks cost very different times, sphere1m's
/// shadow rays, one of 2 threads idled at the end of every pass.)
fn run_passes(
    pool: &rayon::ThreadPool,
    engine: &dyn Engine,
    rays: &[SpecRay],
    occlusion: bool,
    passes: usize,
    out: &mut Out,
) -> f64 {
    let chunks: Vec<&[SpecRay]> = rays.chunks(CHUNK).collect();
    // An item's outputs, locked while it is traced: two threads meet on one only where the same
    // chunk of two passes runs at once (never fewer chunks than threads here, so in practice
    // never; the lock costs nothing measurable against 4096 rays).
    let occ: Vec<Mutex<&mut [u8]>> = out.occ.chunks_mut(CHUNK).map(Mutex::new).collect();
    let hits: Vec<Mutex<(&mut [f32], &mut [u32])>> =
        out.t.chunks_mut(CHUNK).zip(out.prim.chunks_mut(CHUNK)).map(Mutex::new).collect();
    let next = AtomicUsize::new(0);
    let items = chunks.len() * passes;
    let t0 = Instant::now();
    pool.broadcast(|_| {
        loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            if k >= items {
                break;
            }
            let c = k % chunks.len();
            if occlusion {
                engine.occluded(chunks[c], &mut occ[c].lock().expect("no panics while tracing"));
            } else {
                let mut g = hits[c].lock().expect("no panics while tracing");
                let (t, p) = &mut *g;
                engine.intersect(chunks[c], t, p);
            }
        }
    });
    t0.elapsed().as_secs_f64()
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Check {
    hits: usize,
    sum_t: f64,
    sum_prim: u64,
}

/// The anchor's checksums, in ray-index order.
fn checksum(out: &Out, occlusion: bool) -> Check {
    if occlusion {
        return Check { hits: out.occ.iter().map(|&o| o as usize).sum(), sum_t: 0.0, sum_prim: 0 };
    }
    let mut c = Check { hits: 0, sum_t: 0.0, sum_prim: 0 };
    for (&t, &p) in out.t.iter().zip(&out.prim) {
        if p != MISS {
            c.hits += 1;
            c.sum_t += t as f64;
            c.sum_prim += p as u64;
        }
    }
    c
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn fmt3(a: [f64; 3]) -> String {
    format!("{:.17e},{:.17e},{:.17e}", a[0], a[1], a[2])
}

/// Embree's reference results from a dump: (t, primID) per ray, or the occlusion flags.
enum RefHits {
    Hits(Vec<(f32, u32)>),
    Occ(Vec<u8>),
}

fn read_ref_hits(dir: &Path, scene: &str, set: &str) -> Option<RefHits> {
    let b = std::fs::read(dir.join(format!("{scene}_{set}_hits.bin"))).ok()?;
    if set.starts_with("shadow") {
        return Some(RefHits::Occ(b));
    }
    Some(RefHits::Hits(
        b.chunks_exact(8)
            .map(|h| (f32::from_le_bytes(h[0..4].try_into().unwrap()), u32::from_le_bytes(h[4..8].try_into().unwrap())))
            .collect(),
    ))
}

/// Rays whose primID / occlusion differs from Embree's, and the largest |Δt| among the others.
fn compare(out: &Out, r: &RefHits) -> Option<(usize, f64)> {
    match r {
        RefHits::Occ(o) if o.len() == out.occ.len() => {
            Some((o.iter().zip(&out.occ).filter(|(a, b)| (**a != 0) != (**b != 0)).count(), 0.0))
        }
        RefHits::Hits(h) if h.len() == out.t.len() => {
            let (mut m, mut dt) = (0, 0.0f64);
            for ((&(rt, rp), &t), &p) in h.iter().zip(&out.t).zip(&out.prim) {
                if rp != p {
                    m += 1;
                } else if p != MISS {
                    dt = dt.max((t as f64 - rt as f64).abs());
                }
            }
            Some((m, dt))
        }
        _ => None,
    }
}

/// Rays and results in the anchor's dump format.
fn write_dump(dir: &Path, scene: &str, set: &str, rays: &[SpecRay], out: &Out, occlusion: bool) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let rb: Vec<u8> = rays.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    let hb: Vec<u8> = if occlusion {
        out.occ.clone()
    } else {
        out.t.iter().zip(&out.prim).flat_map(|(t, p)| t.to_le_bytes().into_iter().chain(p.to_le_bytes())).collect()
    };
    for (what, b) in [("rays", rb), ("hits", hb)] {
        let p = dir.join(format!("{scene}_{set}_{what}.bin"));
        std::fs::write(&p, b).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    Ok(())
}

fn main() {
    let args = Args::parse();
    if let Err(e) = run(&args) {
        eprintln!("embree_anchor_rays: {e}");
        std::process::exit(1);
    }
}

fn run(args: &Args) -> Result<(), String> {
    let preset = embree_spec::preset(&args.scene)
        .ok_or_else(|| format!("unknown scene {:?} (bunny, sphere1m, sphereflake)", args.scene))?;
    let name = preset.name;
    for s in &args.sets {
        if !["primary", "shadow", "incoherent"].contains(&s.as_str()) {
            return Err(format!("unknown set {s:?}"));
        }
    }
    let sd = embree_spec::load_scene(&args.file)?;
    let view = embree_spec::make_view(&sd, preset);
    println!(
        "SCENE scene={name} type={} prims={} verts={} bbox_lo={:.9},{:.9},{:.9} bbox_hi={:.9},{:.9},{:.9} D={:.6}",
        if sd.is_spheres { "spheres" } else { "triangles" },
        sd.prims(),
        if sd.is_spheres { sd.spheres.len() } else { sd.verts.len() },
        sd.lo[0],
        sd.lo[1],
        sd.lo[2],
        sd.hi[0],
        sd.hi[1],
        sd.hi[2],
        view.d
    );
    println!(
        "VIEW scene={name} E={} c={} up={} L={} fov_deg=45 width={} height={}",
        fmt3(view.eye),
        fmt3(view.c),
        fmt3(view.up),
        fmt3(view.light),
        embree_spec::W,
        embree_spec::H
    );

    let test = match args.triangle_test.as_str() {
        "moeller" => TriangleTest::Moeller,
        "watertight" => TriangleTest::Watertight,
        other => return Err(format!("unknown --triangle-test {other:?} (known: moeller, watertight)")),
    };
    let prims = primitives(&sd, test);
    // Build timing: one untimed warm-up build, then `build_reps` timed ones (each in a pool of
    // `build_threads`); the last is traced.
    let build_pool =
        rayon::ThreadPoolBuilder::new().num_threads(args.build_threads).build().map_err(|e| e.to_string())?;
    let mut engine = build_pool.install(|| make_engine(&args.engine, &prims, args))?;
    let mut bt = Vec::new();
    for _ in 0..args.build_reps.max(1) {
        drop(engine);
        let t0 = Instant::now();
        engine = build_pool.install(|| make_engine(&args.engine, &prims, args))?;
        bt.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let (bmin, bmax) = bt.iter().fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    println!(
        "BUILD scene={name} engine={} build_threads={} reps={} median_ms={:.3} min_ms={:.3} max_ms={:.3}",
        args.engine,
        args.build_threads,
        bt.len(),
        median(&mut bt),
        bmin,
        bmax
    );
    let bytes = engine.bytes();
    println!(
        "MEMORY scene={name} engine={} accel_bytes={bytes} bytes_per_prim={:.1} peak_rss_kb={}",
        args.engine,
        bytes as f64 / prims.len().max(1) as f64,
        peak_rss_kb()
    );

    let vs = match &args.vs {
        Some(b) => Some(build_pool.install(|| make_engine(b, &prims, args))?),
        None => None,
    };

    let pool1 = rayon::ThreadPoolBuilder::new().num_threads(1).build().map_err(|e| e.to_string())?;
    let primary = embree_spec::gen_primary(&view);
    let want = |s: &str| args.sets.iter().any(|x| x == s);
    let mut sets: Vec<(&str, Vec<SpecRay>, bool)> = Vec::new();
    // Shadow rays come from octoray's own 1-thread primary hits (spec (ii)).
    let mut shadow = Vec::new();
    if want("shadow") {
        let mut out = Out::new(primary.len(), false);
        run_passes(&pool1, engine.as_ref(), &primary, false, 1, &mut out);
        shadow = embree_spec::gen_shadow(&view, &primary, &out.t, |i| out.prim[i] != MISS);
    }
    if want("primary") {
        sets.push(("primary", primary, false));
    }
    if want("shadow") {
        sets.push(("shadow", shadow, true));
        if let Some(dir) = &args.embree_dump {
            let p = dir.join(format!("{name}_shadow_rays.bin"));
            match embree_spec::read_rays(&p) {
                Ok(r) => sets.push(("shadow_embree", r, true)),
                Err(e) => eprintln!("embree_anchor_rays: no Embree shadow rays: {e}"),
            }
        }
    }
    if want("incoherent") {
        sets.push(("incoherent", embree_spec::gen_incoherent(&sd), false));
    }

    for (set, rays, occlusion) in &sets {
        let (set, occlusion) = (*set, *occlusion);
        let hash = embree_spec::ray_hash(rays);
        let pub_set = if set == "shadow_embree" { "shadow" } else { set };
        let published = embree_spec::published(name, pub_set);
        let check = match published {
            Some(p) if p.ray_hash == hash => "match",
            Some(_) if set == "shadow" => "differs(depends_on_hits)",
            Some(_) => "MISMATCH",
            None => "n/a",
        };
        println!(
            "RAYS scene={name} set={set} n={} ray_hash={hash:016x} published_hash={} hash_check={check}",
            rays.len(),
            published.map_or("-".to_string(), |p| format!("{:016x}", p.ray_hash)),
        );
        if let (Some(a), Some(b)) = (rays.first(), rays.last()) {
            let f = |r: &SpecRay| r.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",");
            println!("RAYSAMPLE scene={name} set={set} first={} last={} (ox,oy,oz,tnear,dx,dy,dz,tfar)", f(a), f(b));
        }
        let refs = args.embree_dump.as_ref().and_then(|d| read_ref_hits(d, name, pub_set));
        for &nt in &args.threads {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(nt).build().map_err(|e| e.to_string())?;
            let mut out = Out::new(rays.len(), occlusion);
            let e = engine.as_ref();
            run_passes(&pool, e, rays, occlusion, 1, &mut out);
            let t1 = run_passes(&pool, e, rays, occlusion, 1, &mut out);
            let mut passes = ((args.min_time * 1.1 / t1.max(1e-6)).ceil() as usize).max(1);
            let reps = args.reps.max(1);
            let mut mr = vec![0.0; reps];
            let mut tmin = f64::MAX;
            for _attempt in 0..4 {
                tmin = f64::MAX;
                for m in mr.iter_mut() {
                    let s = run_passes(&pool, e, rays, occlusion, passes, &mut out);
                    tmin = tmin.min(s);
                    *m = (rays.len() * passes) as f64 / s * 1e-6;
                }
                if tmin >= args.min_time {
                    break;
                }
                passes = (passes as f64 * args.min_time * 1.1 / tmin).ceil() as usize;
            }
            let (lo, hi) = mr.iter().fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
            let med = median(&mut mr);
            let c = checksum(&out, occlusion);
            let mut extra = String::new();
            if let Some(p) = published {
                let d_hits = c.hits as i64 - p.hits as i64;
                extra += &format!(" ref_hits={} d_hits={d_hits}", p.hits);
                if let (Some(st), Some(sp)) = (p.sum_t, p.sum_prim) {
                    extra += &format!(" ref_sum_t={st:.6} sum_t_rel={:.3e} ref_sum_prim={sp}", (c.sum_t - st) / st);
                }
            }
            if let Some(dir) = &args.dump {
                write_dump(dir, name, set, rays, &out, occlusion)?;
            }
            if let Some((m, dt)) = refs.as_ref().and_then(|r| compare(&out, r)) {
                extra += &format!(" mismatch_vs_embree={m} max_dt_vs_embree={dt:.3e}");
            }
            println!(
                "RESULT scene={name} engine={} set={set} threads={nt} rays={} passes={passes} min_timing_s={tmin:.3} \
                 mrays_median={med:.3} mrays_min={lo:.3} mrays_max={hi:.3} hits={} sum_t={:.6} sum_prim={}{extra}",
                args.engine,
                rays.len(),
                c.hits,
                c.sum_t,
                c.sum_prim
            );
            if let (Some(b), Some(b_name)) = (&vs, &args.vs) {
                // Alternating timings of the same passes: the machine's drift hits both alike.
                let mut out_b = Out::new(rays.len(), occlusion);
                run_passes(&pool, b.as_ref(), rays, occlusion, 1, &mut out_b);
                let (mut ma, mut mb, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
                for _ in 0..reps {
                    let ta = run_passes(&pool, e, rays, occlusion, passes, &mut out);
                    let tb = run_passes(&pool, b.as_ref(), rays, occlusion, passes, &mut out_b);
                    ma.push((rays.len() * passes) as f64 / ta * 1e-6);
                    mb.push((rays.len() * passes) as f64 / tb * 1e-6);
                    ratio.push(ta / tb);
                }
                let cb = checksum(&out_b, occlusion);
                let (rlo, rhi) = ratio.iter().fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
                println!(
                    "VS scene={name} set={set} threads={nt} a={} b={b_name} pairs={reps} a_mrays_median={:.3} \
                     b_mrays_median={:.3} ratio_median={:.3} ratio_min={rlo:.3} ratio_max={rhi:.3} same_checksum={}",
                    args.engine,
                    median(&mut ma),
                    median(&mut mb),
                    median(&mut ratio),
                    c == cb
                );
            }
        }
    }
    Ok(())
}

/// Peak resident set of this process so far (VmHWM), in KiB; 0 where /proc is unavailable.
fn peak_rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}
