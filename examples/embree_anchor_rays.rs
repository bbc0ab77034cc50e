//! octoray on the Embree anchor's exactly specified rays (`../shared/anchors/embree/`).
//!
//! ```text
//! cargo run --release --example embree_anchor_rays -- <scene> <file> [--sets primary,shadow,incoherent]
//!     [--threads 1,2] [--min-time S] [--reps N] [--engine scalar] [--build-reps N] [--build-threads N]
//!     [--embree-dump DIR] [--dump DIR] [--triangle-test watertight|moeller] [--single-below N] [--max-leaf N]
//!     [--vs ENGINE] [--build-only]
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
//! `RAYSAMPLE`, `BUILD`, `STAGES` (each build stage's median ms, packet engines), `TREE` (a
//! hash of the tree's bytes, packet engines), `MEMORY`,
//! `RESULT` (and `RSS` with `--build-only`).
//!
//! Engines: `--engine scalar` (the scalar BVH, `Bvh::intersect` / `Bvh::occluded`). Another
//! engine implements [`Engine`] and gets an arm in [`make_engine`]; nothing else changes.

#[path = "support/anchor_engines.rs"]
mod anchor_engines;
#[path = "support/anchor_results.rs"]
mod anchor_results;
#[path = "support/embree_spec.rs"]
mod embree_spec;

use anchor_engines::{AnchorMesh, Engine, MISS, Prims, make_engine};
use anchor_results::{Out, RefHits, checksum, compare, median, peak_rss_kb, read_ref_hits, write_dump};
use clap::Parser;
use embree_spec::{SceneData, SpecRay};
use glam::Vec3;
use octoray_intersect::accel::{PrimitiveSet, Primitives};
use octoray_intersect::kernels::TriangleTest;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Rays per work item (the anchor's `--chunk` default).
const CHUNK: usize = 4096;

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
    /// Only load the scene and time the builds (`BUILD`, `MEMORY` and `RSS` records, as
    /// `embree_bench --build-only`): no rays are made or traced.
    #[arg(long)]
    build_only: bool,
    /// Tracing engine: scalar | packet | packet-lanes | packet-nofrustum | packet-noleafcull | packet-binary | single | stream | sorted
    /// | accel (the library API, `Accel::intersect_stream`);
    /// a packet engine + "+packed" packs its leaves (LeafLayout::Packed), + "+quantised" quantises
    /// its nodes (NodeLayout::Quantised), + "+compact" both.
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

/// octoray's primitives for the anchor's scene: primID = index in the file's list (a scene
/// holds only spheres or only triangles, so octoray's ids equal Embree's).
fn primitives(sd: &SceneData, test: TriangleTest) -> PrimitiveSet {
    let spheres = sd.spheres.iter().map(|s| (Vec3::new(s[0], s[1], s[2]), s[3])).collect();
    let corners = sd.tris.iter().map(|t| t.map(|i| Vec3::from(sd.verts[i as usize]))).collect();
    PrimitiveSet::from_corners(spheres, corners, test)
}

/// `passes` passes over `rays` on `pool`; returns the wall time in seconds.
///
/// Scheduled as the anchor's `embree_bench` schedules its threads: the passes' 4096-ray chunks
/// are one list of work items (pass after pass), and every thread of the pool takes the next
/// item from a shared counter until none is left, so no thread waits at the end of a pass
/// (rayon's `par_chunks` per pass would give each thread a few long runs of chunks, and on sets
/// whose chunks cost very different times, as sphere1m's shadow rays, a thread would idle at
/// the end of every pass).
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
        out.t.chunks_mut(CHUNK).zip(out.primitive.chunks_mut(CHUNK)).map(Mutex::new).collect();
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

fn fmt3(a: [f64; 3]) -> String {
    format!("{:.17e},{:.17e},{:.17e}", a[0], a[1], a[2])
}

fn main() {
    let args = Args::parse();
    if let Err(e) = run(&args) {
        eprintln!("embree_anchor_rays: {e}");
        std::process::exit(1);
    }
}

fn run(args: &Args) -> Result<(), String> {
    let (sd, view, name) = describe(args)?;
    let test = match args.triangle_test.as_str() {
        "moeller" => TriangleTest::Moeller,
        "watertight" => TriangleTest::Watertight,
        other => return Err(format!("unknown --triangle-test {other:?} (known: moeller, watertight)")),
    };
    let scalar = args.engine == "scalar" || args.vs.as_deref() == Some("scalar");
    let prims = Prims { mesh: AnchorMesh { sd: &sd, test }, set: scalar.then(|| primitives(&sd, test)) };
    let build_pool =
        rayon::ThreadPoolBuilder::new().num_threads(args.build_threads).build().map_err(|e| e.to_string())?;
    let engine = build_timed(args, &prims, &build_pool, name)?;
    if args.build_only {
        println!("RSS scene={name} engine={} mode=build-only peak_rss_kb={}", args.engine, peak_rss_kb());
        return Ok(());
    }
    let vs = match &args.vs {
        Some(b) => Some(build_pool.install(|| make_engine(b, &prims, args))?),
        None => None,
    };
    let sets = ray_sets(args, &sd, &view, name, engine.as_ref())?;
    for (set, rays, occlusion) in &sets {
        let (set, occlusion) = (*set, *occlusion);
        // The published figures belong to the anchor's own file (the presets also serve other
        // meshes, as the big-scene benchmark's).
        let published = print_set(name, set, rays, is_anchor_file(name, sd.prims()));
        let pub_set = if set == "shadow_embree" { "shadow" } else { set };
        let refs = args.embree_dump.as_ref().and_then(|d| read_ref_hits(d, name, pub_set));
        for &nt in &args.threads {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(nt).build().map_err(|e| e.to_string())?;
            let timed = Timed { pool: &pool, rays, occlusion };
            let (mut out, passes) = time_set(args, &timed, engine.as_ref(), (name, set, nt), published, refs.as_ref())?;
            if let (Some(b), Some(b_name)) = (&vs, &args.vs) {
                time_pairs(args, &timed, (engine.as_ref(), b.as_ref(), b_name), &mut out, passes, (name, set, nt));
            }
        }
    }
    Ok(())
}

/// Whether a scene of `prims` primitives is the anchor's file of preset `name`.
fn is_anchor_file(name: &str, prims: usize) -> bool {
    matches!((name, prims), ("bunny", 3674) | ("sphere1m", 1_046_528) | ("sphereflake", 7381))
}

/// Loads the scene and prints its `SCENE` and `VIEW` records.
fn describe(args: &Args) -> Result<(SceneData, embree_spec::View, &'static str), String> {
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

    Ok((sd, view, name))
}

/// Builds the engine: one untimed warm-up build, then `build_reps` timed ones (each in a pool of
/// `build_threads`); the last is traced. Prints `BUILD` and `MEMORY`.
fn build_timed<'a>(
    args: &Args,
    prims: &'a Prims,
    build_pool: &rayon::ThreadPool,
    name: &str,
) -> Result<Box<dyn Engine + 'a>, String> {
    let mut engine = build_pool.install(|| make_engine(&args.engine, prims, args))?;
    let mut bt = Vec::new();
    let mut stages = Vec::new();
    for _ in 0..args.build_reps.max(1) {
        drop(engine);
        let t0 = Instant::now();
        engine = build_pool.install(|| make_engine(&args.engine, prims, args))?;
        bt.push(t0.elapsed().as_secs_f64() * 1e3);
        stages.extend(engine.stages());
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
    if !stages.is_empty() {
        // Each stage's median over the timed builds, in ms.
        let mut line = format!("STAGES scene={name} engine={} build_threads={}", args.engine, args.build_threads);
        for (k, (stage, _)) in stages[0].stages().iter().enumerate() {
            let mut ms: Vec<f64> = stages.iter().map(|s| s.stages()[k].1 * 1e3).collect();
            line += &format!(" {stage}_ms={:.3}", median(&mut ms));
        }
        let mut total: Vec<f64> = stages.iter().map(|s| s.total() * 1e3).collect();
        println!("{line} total_ms={:.3}", median(&mut total));
    }
    if let Some(h) = engine.tree_hash() {
        println!("TREE scene={name} engine={} hash={h:016x}", args.engine);
    }
    let bytes = engine.bytes();
    println!(
        "MEMORY scene={name} engine={} accel_bytes={bytes} bytes_per_prim={:.1} peak_rss_kb={}",
        args.engine,
        bytes as f64 / prims.mesh.len().max(1) as f64,
        peak_rss_kb()
    );

    Ok(engine)
}

/// The ray sets asked for: (name, rays, occlusion). Shadow rays come from octoray's own 1-thread
/// primary hits (spec (ii)).
fn ray_sets(
    args: &Args,
    sd: &SceneData,
    view: &embree_spec::View,
    name: &str,
    engine: &dyn Engine,
) -> Result<Vec<RaySet>, String> {
    let pool1 = rayon::ThreadPoolBuilder::new().num_threads(1).build().map_err(|e| e.to_string())?;
    let primary = embree_spec::gen_primary(view);
    let want = |s: &str| args.sets.iter().any(|x| x == s);
    let mut sets: Vec<(&str, Vec<SpecRay>, bool)> = Vec::new();
    // Shadow rays come from octoray's own 1-thread primary hits (spec (ii)).
    let mut shadow = Vec::new();
    if want("shadow") {
        let mut out = Out::new(primary.len(), false);
        run_passes(&pool1, engine, &primary, false, 1, &mut out);
        shadow = embree_spec::gen_shadow(view, &primary, &out.t, |i| out.primitive[i] != MISS);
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
        sets.push(("incoherent", embree_spec::gen_incoherent(sd), false));
    }

    Ok(sets)
}

/// Prints a set's `RAYS` and `RAYSAMPLE` records; returns the anchor's published figures for it
/// (none unless `anchor_file`).
fn print_set(name: &str, set: &str, rays: &[SpecRay], anchor_file: bool) -> Option<&'static embree_spec::Published> {
    let hash = embree_spec::ray_hash(rays);
    let pub_set = if set == "shadow_embree" { "shadow" } else { set };
    let published = embree_spec::published(name, pub_set).filter(|_| anchor_file);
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
    published
}

/// A ray set: its name, its rays, and whether it asks for occlusion.
type RaySet = (&'static str, Vec<SpecRay>, bool);

/// One set's rays on one pool.
struct Timed<'a> {
    pool: &'a rayon::ThreadPool,
    rays: &'a [SpecRay],
    occlusion: bool,
}

/// Times a set with the anchor's rules and prints its `RESULT`; returns the last pass's
/// results and the passes per timing.
fn time_set(
    args: &Args,
    timed: &Timed,
    e: &dyn Engine,
    (name, set, nt): (&str, &str, usize),
    published: Option<&embree_spec::Published>,
    refs: Option<&RefHits>,
) -> Result<(Out, usize), String> {
    let Timed { pool, rays, occlusion } = *timed;
    let mut out = Out::new(rays.len(), occlusion);
    run_passes(pool, e, rays, occlusion, 1, &mut out);
    let t1 = run_passes(pool, e, rays, occlusion, 1, &mut out);
    let mut passes = ((args.min_time * 1.1 / t1.max(1e-6)).ceil() as usize).max(1);
    let reps = args.reps.max(1);
    let mut mr = vec![0.0; reps];
    let mut tmin = f64::MAX;
    for _attempt in 0..4 {
        tmin = f64::MAX;
        for m in mr.iter_mut() {
            let s = run_passes(pool, e, rays, occlusion, passes, &mut out);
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
    if let Some((m, dt)) = refs.and_then(|r| compare(&out, r)) {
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
    Ok((out, passes))
}

/// `--vs`: alternating timings of the same passes with the second engine (the machine's drift
/// hits both alike); prints `VS`.
fn time_pairs(
    args: &Args,
    timed: &Timed,
    (e, b, b_name): (&dyn Engine, &dyn Engine, &str),
    out: &mut Out,
    passes: usize,
    (name, set, nt): (&str, &str, usize),
) {
    let Timed { pool, rays, occlusion } = *timed;
    let reps = args.reps.max(1);
    // Alternating timings of the same passes: the machine's drift hits both alike.
    let mut out_b = Out::new(rays.len(), occlusion);
    run_passes(pool, b, rays, occlusion, 1, &mut out_b);
    let (mut ma, mut mb, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..reps {
        let ta = run_passes(pool, e, rays, occlusion, passes, out);
        let tb = run_passes(pool, b, rays, occlusion, passes, &mut out_b);
        ma.push((rays.len() * passes) as f64 / ta * 1e-6);
        mb.push((rays.len() * passes) as f64 / tb * 1e-6);
        ratio.push(ta / tb);
    }
    let (c, cb) = (checksum(out, occlusion), checksum(&out_b, occlusion));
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
