//! octoray's instances on Embree's exact rays: the forest of `scripts/gen_instances.py` built
//! through the library API (one shared `Accel` over the mesh, placed by
//! `AccelBuilder::instance` once per line of the placements file), traced on the rays
//! `benches/anchors/embree_instances.c` wrote, and compared ray for ray with Embree's answers.
//!
//! ```text
//! cargo run --release --example instances_rays -- MESH.obj PLACEMENTS.txt EMBREE_OUT
//!     [--threads N] [--min-time S] [--reps N] [--build-reps N] [--layout fast|compact]
//! ```
//!
//! Output lines as the C program's: `BUILD` (ms: the mesh's structure, the top level over the
//! placements; medians of the build reps after one untimed build), `MEMORY` (bytes each level
//! keeps), `RAYS` (the same checksums, and `mismatch_vs_embree`: rays whose hit, instance or
//! primitive differs; `max_dt`: largest |t − t_embree| of the others), `RESULT` (Mrays/s of
//! `intersect8`/`occluded8`, 8 consecutive rays a packet, chunks of 4096 rays taken from a
//! shared counter by N threads, as the C program does).

use octoray_intersect::accel::instances::Transform;
use octoray_intersect::glam::Vec3;
use octoray_intersect::{Accel, AccelLayout, Coherence, Ray, Ray8};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

const CHUNK: usize = 4096;

struct Args {
    mesh: String,
    placements: String,
    embree: String,
    threads: usize,
    min_time: f64,
    reps: usize,
    build_reps: usize,
    layout: AccelLayout,
}

fn parse_args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let mut pos = Vec::new();
    let mut a = Args {
        mesh: String::new(),
        placements: String::new(),
        embree: String::new(),
        threads: 2,
        min_time: 0.5,
        reps: 5,
        build_reps: 5,
        layout: AccelLayout::Fast,
    };
    while let Some(k) = it.next() {
        if !k.starts_with("--") {
            pos.push(k);
            continue;
        }
        let v = it.next().ok_or(format!("{k}: a value is missing"))?;
        let num = |v: &str| v.parse::<f64>().map_err(|e| format!("{k} {v}: {e}"));
        match k.as_str() {
            "--threads" => a.threads = num(&v)? as usize,
            "--min-time" => a.min_time = num(&v)?,
            "--reps" => a.reps = (num(&v)? as usize).max(1),
            "--build-reps" => a.build_reps = (num(&v)? as usize).max(1),
            "--layout" => {
                a.layout = match v.as_str() {
                    "fast" => AccelLayout::Fast,
                    "compact" => AccelLayout::Compact,
                    _ => return Err(format!("--layout {v}: fast or compact")),
                }
            }
            _ => return Err(format!("unknown option {k}")),
        }
    }
    let [m, p, e] = <[String; 3]>::try_from(pos).map_err(|_| "expected MESH.obj PLACEMENTS.txt EMBREE_OUT")?;
    (a.mesh, a.placements, a.embree) = (m, p, e);
    Ok(a)
}

/// A mesh's vertices and triangles (indices into the vertices).
type Mesh = (Vec<[f32; 3]>, Vec<[u32; 3]>);

/// The OBJ's vertices and triangles (v and f lines; a polygon becomes a fan).
fn load_obj(path: &str) -> Result<Mesh, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let (mut v, mut f) = (Vec::new(), Vec::new());
    for (n, line) in text.lines().enumerate() {
        let bad = || format!("{path}:{}: cannot read {line:?}", n + 1);
        if let Some(rest) = line.strip_prefix("v ") {
            let c: Vec<f32> =
                rest.split_whitespace().map(|x| x.parse().map_err(|_| bad())).collect::<Result<_, _>>()?;
            v.push([*c.first().ok_or_else(bad)?, *c.get(1).ok_or_else(bad)?, *c.get(2).ok_or_else(bad)?]);
        } else if let Some(rest) = line.strip_prefix("f ") {
            let ix: Vec<u32> = rest
                .split_whitespace()
                .map(|w| {
                    let i: i64 = w.split('/').next().unwrap_or("").parse().map_err(|_| bad())?;
                    Ok(if i < 0 { v.len() as i64 + i } else { i - 1 } as u32)
                })
                .collect::<Result<_, String>>()?;
            for j in 2..ix.len() {
                f.push([ix[0], ix[j - 1], ix[j]]);
            }
        }
    }
    Ok((v, f))
}

fn load_placements(path: &str) -> Result<Vec<Transform>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let x: Vec<f32> = line.split_whitespace().filter_map(|w| w.parse().ok()).collect();
        let m: [f32; 12] = x.try_into().map_err(|_| format!("{path}:{}: 12 numbers expected", n + 1))?;
        let rows = [[m[0], m[1], m[2], m[3]], [m[4], m[5], m[6], m[7]], [m[8], m[9], m[10], m[11]]];
        out.push(Transform::from_rows(rows).ok_or(format!("{path}:{}: not an invertible transform", n + 1))?);
    }
    Ok(out)
}

fn read_bytes(dir: &str, name: &str) -> Result<Vec<u8>, String> {
    std::fs::read(format!("{dir}/{name}")).map_err(|e| format!("{dir}/{name}: {e}"))
}

fn words(b: &[u8]) -> impl Iterator<Item = u32> + '_ {
    b.chunks_exact(4).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
}

fn rays_of(b: &[u8]) -> Vec<Ray> {
    let f: Vec<f32> = words(b).map(f32::from_bits).collect();
    f.chunks_exact(8)
        .map(|r| Ray { origin: Vec3::new(r[0], r[1], r[2]), tmin: r[3], dir: Vec3::new(r[4], r[5], r[6]), tmax: r[7] })
        .collect()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// One pass over `rays` on the current pool: closest hits (t, instance, primitive) into `out`,
/// or occlusion flags.
fn trace(accel: &Accel, rays: &[Ray], hits: &mut [(f32, u32, u32)], occ: &mut [u8], occlusion: bool) {
    let next = AtomicUsize::new(0);
    let hits = SyncSlice(hits.as_mut_ptr());
    let occ = SyncSlice(occ.as_mut_ptr());
    rayon::broadcast(|_| {
        loop {
            let b = next.fetch_add(CHUNK, Ordering::Relaxed);
            if b >= rays.len() {
                break;
            }
            for (p, packet) in rays[b..(b + CHUNK).min(rays.len())].chunks(8).enumerate() {
                let at = b + 8 * p;
                let valid = (1u16 << packet.len()) as u8 - 1;
                let valid = if packet.len() == 8 { 0xff } else { valid };
                let r8 = Ray8::from_rays(packet);
                if occlusion {
                    let m = accel.occluded8(&r8, valid, Coherence::Auto);
                    for k in 0..packet.len() {
                        // SAFETY: each chunk's slots belong to the thread that took the chunk.
                        unsafe { *occ.ptr().add(at + k) = (m >> k) & 1 };
                    }
                } else {
                    let h = accel.intersect8(&r8, valid, Coherence::Auto);
                    let lanes = h.lanes();
                    for k in 0..packet.len() {
                        let v = if lanes & (1 << k) != 0 {
                            (h.t.as_array()[k], h.geometry[k], h.primitive[k])
                        } else {
                            (f32::INFINITY, u32::MAX, u32::MAX)
                        };
                        // SAFETY: as above.
                        unsafe { *hits.ptr().add(at + k) = v };
                    }
                }
            }
        }
    });
}

/// A slice's start shared by the tracing threads, which write disjoint chunks of it.
struct SyncSlice<T>(*mut T);
// SAFETY: the threads write disjoint elements (each chunk is taken by one thread).
unsafe impl<T> Sync for SyncSlice<T> {}

impl<T> SyncSlice<T> {
    fn ptr(&self) -> *mut T {
        self.0
    }
}

fn time_set(set: &str, accel: &Accel, rays: &[Ray], occlusion: bool, a: &Args) {
    let mut hits = vec![(0.0, 0, 0); rays.len()];
    let mut occ = vec![0u8; rays.len()];
    trace(accel, rays, &mut hits, &mut occ, occlusion);
    let t0 = Instant::now();
    trace(accel, rays, &mut hits, &mut occ, occlusion);
    let passes = ((a.min_time / t0.elapsed().as_secs_f64().max(1e-9)).ceil() as usize).max(1);
    let mut mr: Vec<f64> = (0..a.reps)
        .map(|_| {
            let s = Instant::now();
            for _ in 0..passes {
                trace(accel, rays, &mut hits, &mut occ, occlusion);
            }
            (rays.len() * passes) as f64 / s.elapsed().as_secs_f64() / 1e6
        })
        .collect();
    let (lo, hi) = mr.iter().fold((f64::MAX, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
    println!(
        "RESULT set={set} api=8 threads={} rays={} passes={passes} median={:.3} min={lo:.3} max={hi:.3}",
        a.threads,
        rays.len(),
        median(&mut mr)
    );
}

fn main() {
    let a = parse_args().unwrap_or_else(|e| {
        eprintln!("instances_rays: {e}");
        std::process::exit(2)
    });
    if let Err(e) = run(&a) {
        eprintln!("instances_rays: {e}");
        std::process::exit(1);
    }
}

fn run(a: &Args) -> Result<(), String> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(a.threads).build().map_err(|e| e.to_string())?;
    let (vertices, indices) = load_obj(&a.mesh)?;
    let places = load_placements(&a.placements)?;
    println!(
        "SCENE mesh={} triangles={} vertices={} placements={} placed_triangles={}",
        a.mesh,
        indices.len(),
        vertices.len(),
        places.len(),
        indices.len() * places.len()
    );
    let build = || -> Result<(Arc<Accel>, Accel, f64, f64), String> {
        let t0 = Instant::now();
        let mut b = Accel::builder().layout(a.layout);
        b.triangles(&vertices, &indices).map_err(|e| e.to_string())?;
        let mesh = Arc::new(b.build());
        let t1 = Instant::now();
        let mut top = Accel::builder().layout(a.layout);
        for &t in &places {
            top.instance(&mesh, t).map_err(|e| e.to_string())?;
        }
        let top = top.build();
        Ok((mesh, top, (t1 - t0).as_secs_f64() * 1e3, t1.elapsed().as_secs_f64() * 1e3))
    };
    let mut built = pool.install(build)?;
    let (mut mesh_ms, mut top_ms) = (Vec::new(), Vec::new());
    for _ in 0..a.build_reps {
        drop(built);
        built = pool.install(build)?;
        mesh_ms.push(built.2);
        top_ms.push(built.3);
    }
    let (mesh, top) = (built.0, built.1);
    let range = |v: &[f64]| v.iter().fold((f64::MAX, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
    let ((ml, mh), (tl, th)) = (range(&mesh_ms), range(&top_ms));
    println!(
        "BUILD layout={:?} threads={} reps={} mesh_median_ms={:.3} mesh_min_ms={ml:.3} mesh_max_ms={mh:.3} \
         top_median_ms={:.3} top_min_ms={tl:.3} top_max_ms={th:.3}",
        a.layout,
        a.threads,
        a.build_reps,
        median(&mut mesh_ms),
        median(&mut top_ms)
    );
    let top_bytes = top.memory_bytes();
    println!(
        "MEMORY mesh_bytes={} top_bytes={top_bytes} total_bytes={}",
        mesh.memory_bytes(),
        mesh.memory_bytes() + top_bytes
    );
    let primary = rays_of(&read_bytes(&a.embree, "primary.rays")?);
    let shadow = rays_of(&read_bytes(&a.embree, "shadow.rays")?);
    let eh: Vec<u32> = words(&read_bytes(&a.embree, "primary.hits")?).collect();
    let eocc = read_bytes(&a.embree, "shadow.occ")?;
    if eh.len() != 3 * primary.len() || eocc.len() != shadow.len() {
        return Err(format!("{}: the hit files do not match the ray files", a.embree));
    }
    let mut hits = vec![(0.0f32, 0u32, 0u32); primary.len()];
    let mut occ = vec![0u8; shadow.len()];
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().map_err(|e| e.to_string())?;
    one.install(|| trace(&top, &primary, &mut hits, &mut [], false));
    one.install(|| trace(&top, &shadow, &mut [], &mut occ, true));
    let (mut n_hit, mut sum_t, mut sum_id, mut mismatch, mut max_dt) = (0usize, 0f64, 0f64, 0usize, 0f32);
    for (k, &(t, inst, prim)) in hits.iter().enumerate() {
        let (et, ep, ei) = (f32::from_bits(eh[3 * k]), eh[3 * k + 1], eh[3 * k + 2]);
        if prim != u32::MAX {
            n_hit += 1;
            sum_t += t as f64;
            sum_id += inst as f64 * 1e-3 + prim as f64 * 1e-6;
        }
        if (prim, inst) != (ep, ei) {
            mismatch += 1;
        } else if prim != u32::MAX {
            max_dt = max_dt.max((t - et).abs());
        }
    }
    println!(
        "RAYS set=primary n={} hits={n_hit} sum_t={sum_t:.6} sum_ids={sum_id:.6} mismatch_vs_embree={mismatch} max_dt={max_dt:e}",
        primary.len()
    );
    let occluded: usize = occ.iter().map(|&o| o as usize).sum();
    let occ_mismatch = occ.iter().zip(&eocc).filter(|(x, y)| x != y).count();
    println!("RAYS set=shadow n={} occluded={occluded} mismatch_vs_embree={occ_mismatch}", shadow.len());
    pool.install(|| {
        time_set("primary", &top, &primary, false, a);
        time_set("shadow", &top, &shadow, true, a);
    });
    Ok(())
}
