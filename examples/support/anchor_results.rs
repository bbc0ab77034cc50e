//! What `examples/embree_anchor_rays.rs` records of a pass over a ray set: the results, the
//! anchor's checksums, Embree's reference hits read from a dump and the comparison with them,
//! octoray's own dumps in the anchor's format, and the process's peak resident set.

use super::anchor_engines::MISS;
use super::embree_spec::SpecRay;
use std::path::Path;

/// Results of one pass over a set.
pub struct Out {
    pub t: Vec<f32>,
    pub primitive: Vec<u32>,
    pub occ: Vec<u8>,
}

impl Out {
    pub fn new(n: usize, occlusion: bool) -> Self {
        if occlusion {
            Out { t: Vec::new(), primitive: Vec::new(), occ: vec![0; n] }
        } else {
            Out { t: vec![0.0; n], primitive: vec![0; n], occ: Vec::new() }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    pub hits: usize,
    pub sum_t: f64,
    pub sum_prim: u64,
}

/// The anchor's checksums, in ray-index order.
pub fn checksum(out: &Out, occlusion: bool) -> Check {
    if occlusion {
        return Check { hits: out.occ.iter().map(|&o| o as usize).sum(), sum_t: 0.0, sum_prim: 0 };
    }
    let mut c = Check { hits: 0, sum_t: 0.0, sum_prim: 0 };
    for (&t, &p) in out.t.iter().zip(&out.primitive) {
        if p != MISS {
            c.hits += 1;
            c.sum_t += t as f64;
            c.sum_prim += p as u64;
        }
    }
    c
}

pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Embree's reference results from a dump: (t, primID) per ray, or the occlusion flags.
pub enum RefHits {
    Hits(Vec<(f32, u32)>),
    Occ(Vec<u8>),
}

pub fn read_ref_hits(dir: &Path, scene: &str, set: &str) -> Option<RefHits> {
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
pub fn compare(out: &Out, r: &RefHits) -> Option<(usize, f64)> {
    match r {
        RefHits::Occ(o) if o.len() == out.occ.len() => {
            Some((o.iter().zip(&out.occ).filter(|(a, b)| (**a != 0) != (**b != 0)).count(), 0.0))
        }
        RefHits::Hits(h) if h.len() == out.t.len() => {
            let (mut m, mut dt) = (0, 0.0f64);
            for ((&(rt, rp), &t), &p) in h.iter().zip(&out.t).zip(&out.primitive) {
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
pub fn write_dump(
    dir: &Path,
    scene: &str,
    set: &str,
    rays: &[SpecRay],
    out: &Out,
    occlusion: bool,
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let rb: Vec<u8> = rays.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    let hb: Vec<u8> = if occlusion {
        out.occ.clone()
    } else {
        out.t.iter().zip(&out.primitive).flat_map(|(t, p)| t.to_le_bytes().into_iter().chain(p.to_le_bytes())).collect()
    };
    for (what, b) in [("rays", rb), ("hits", hb)] {
        let p = dir.join(format!("{scene}_{set}_{what}.bin"));
        std::fs::write(&p, b).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    Ok(())
}

/// Peak resident set of this process so far (VmHWM), in KiB; 0 where /proc is unavailable.
pub fn peak_rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}
