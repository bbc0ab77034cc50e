//! The Embree anchor's ray-generation specification (`../shared/anchors/embree/README.md`,
//! "Ray-generation specification (exact)"), re-implemented in Rust: scene files, bounding box,
//! camera and light presets, the primary / shadow / incoherent ray sets and their FNV-1a 64
//! `ray_hash`.
//!
//! All ray arithmetic is binary64, left to right as the spec writes it, without `mul_add` (Rust
//! never contracts `a * b + c` into an FMA), and rounded to binary32 with `as f32`
//! (round-to-nearest-even). Shared by `examples/embree_anchor_rays.rs` and `tests/embree_spec.rs`
//! through `#[path]`, so that it stays out of the library.

// Each includer uses a different subset; the spec's per-component formulas read best indexed.
#![allow(dead_code, clippy::needless_range_loop)]

use std::path::Path;

/// Image size of the primary rays.
pub const W: usize = 1024;
pub const H: usize = 1024;
/// Rays in the incoherent set.
pub const N_INCOHERENT: usize = 1 << 20;

/// One ray as the anchor stores and hashes it: `ox oy oz tnear dx dy dz tfar` (32 bytes).
pub type SpecRay = [f32; 8];

/// A scene file as embree_bench reads it. Exactly one of `tris` / `spheres` is non-empty
/// (or both empty for an empty file); primID = index in that list.
#[derive(Debug, Clone, Default)]
pub struct SceneData {
    pub verts: Vec<[f32; 3]>,
    pub tris: Vec<[u32; 3]>,
    /// `x y z r` per sphere.
    pub spheres: Vec<[f32; 4]>,
    pub is_spheres: bool,
    pub lo: [f64; 3],
    pub hi: [f64; 3],
}

impl SceneData {
    pub fn prims(&self) -> usize {
        if self.is_spheres { self.spheres.len() } else { self.tris.len() }
    }
}

/// Loads a scene as embree_bench does: a file whose name ends in `.obj` is a Wavefront mesh
/// (`v` and `f` lines, 1-based or negative indices, `/vt/vn` ignored, polygons fan-triangulated
/// from their first vertex), anything else one sphere `x y z r` per non-empty, non-`#` line.
pub fn load_scene(path: &Path) -> Result<SceneData, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let is_obj = path.to_string_lossy().ends_with(".obj");
    let mut sd = SceneData { is_spheres: !is_obj, ..Default::default() };
    for line in text.lines() {
        let line = line.trim_start_matches([' ', '\t']);
        if is_obj {
            let mut tok = line.split_ascii_whitespace();
            match tok.next() {
                Some("v") => {
                    let mut v = [0.0f32; 3];
                    for x in v.iter_mut() {
                        *x = parse_f32(tok.next())?;
                    }
                    sd.verts.push(v);
                }
                Some("f") => {
                    let nv = sd.verts.len() as i64;
                    let mut idx = Vec::with_capacity(4);
                    for t in tok {
                        let num = t.split('/').next().unwrap_or("");
                        let Ok(i) = num.parse::<i64>() else { break };
                        let i = if i < 0 { nv + i } else { i - 1 };
                        if i < 0 || i >= nv {
                            return Err(format!("{}: bad index in {line:?}", path.display()));
                        }
                        idx.push(i as u32);
                    }
                    for k in 1..idx.len().saturating_sub(1) {
                        sd.tris.push([idx[0], idx[k], idx[k + 1]]);
                    }
                }
                _ => {}
            }
        } else {
            if line.trim().is_empty() || line.starts_with('#') {
                continue;
            }
            let mut tok = line.split_ascii_whitespace();
            let mut s = [0.0f32; 4];
            for x in s.iter_mut() {
                *x = parse_f32(tok.next())?;
            }
            sd.spheres.push(s);
        }
    }
    sd.lo = [f64::INFINITY; 3];
    sd.hi = [f64::NEG_INFINITY; 3];
    if sd.is_spheres {
        for s in &sd.spheres {
            let r = s[3] as f64;
            for k in 0..3 {
                let c = s[k] as f64;
                sd.lo[k] = sd.lo[k].min(c - r);
                sd.hi[k] = sd.hi[k].max(c + r);
            }
        }
    } else {
        for v in &sd.verts {
            for k in 0..3 {
                sd.lo[k] = sd.lo[k].min(v[k] as f64);
                sd.hi[k] = sd.hi[k].max(v[k] as f64);
            }
        }
    }
    Ok(sd)
}

fn parse_f32(t: Option<&str>) -> Result<f32, String> {
    let t = t.ok_or("missing number")?;
    t.parse::<f32>().map_err(|e| format!("bad number {t:?}: {e}"))
}

/// Per-scene camera and light preset: (v_eye, up, v_light).
pub struct Preset {
    pub name: &'static str,
    pub v_eye: [f64; 3],
    pub up: [f64; 3],
    pub v_light: [f64; 3],
}

pub const PRESETS: [Preset; 3] = [
    Preset { name: "bunny", v_eye: [0.25, 0.25, 1.0], up: [0.0, 1.0, 0.0], v_light: [0.5, 1.0, 0.75] },
    Preset { name: "sphere1m", v_eye: [0.6, 0.6, 0.6], up: [0.0, 0.0, 1.0], v_light: [-0.5, 0.75, 1.0] },
    Preset { name: "sphereflake", v_eye: [0.7, 0.43, 0.57], up: [0.0, 0.0, 1.0], v_light: [1.3, 1.0, 0.65] },
];

pub fn preset(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

/// Derived camera and light (binary64).
#[derive(Debug, Clone, Copy)]
pub struct View {
    pub c: [f64; 3],
    pub d: f64,
    pub eye: [f64; 3],
    pub light: [f64; 3],
    pub up: [f64; 3],
    pub f: [f64; 3],
    pub r: [f64; 3],
    pub u: [f64; 3],
}

fn dot3(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1]) + a[2] * a[2]
}
fn normalize(a: [f64; 3]) -> [f64; 3] {
    let l = dot3(a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

pub fn make_view(sd: &SceneData, p: &Preset) -> View {
    let c: [f64; 3] = std::array::from_fn(|k| 0.5 * (sd.lo[k] + sd.hi[k]));
    let e: [f64; 3] = std::array::from_fn(|k| sd.hi[k] - sd.lo[k]);
    let d = dot3(e).sqrt();
    let eye: [f64; 3] = std::array::from_fn(|k| c[k] + d * p.v_eye[k]);
    let light: [f64; 3] = std::array::from_fn(|k| c[k] + d * p.v_light[k]);
    let f = normalize(std::array::from_fn(|k| c[k] - eye[k]));
    let r = normalize(cross(f, p.up));
    let u = cross(r, f);
    View { c, d, eye, light, up: p.up, f, r, u }
}

/// Pixel of primary ray `i` (4×2-tile order; py = 0 is the top row).
pub fn primary_pixel(i: usize) -> (usize, usize) {
    let (t, l) = (i >> 3, i & 7);
    let (tx, ty) = (t % (W / 4), t / (W / 4));
    (4 * tx + (l & 3), 2 * ty + (l >> 2))
}

/// Spec (i): W·H primary rays from the eye, in 4×2-tile order.
pub fn gen_primary(v: &View) -> Vec<SpecRay> {
    let th = 2.0f64.sqrt() - 1.0;
    let (w, h) = (W as f64, H as f64);
    let o = v.eye.map(|x| x as f32);
    (0..W * H)
        .map(|i| {
            let (px, py) = primary_pixel(i);
            let sx = (2.0 * (px as f64 + 0.5) / w - 1.0) * th * (w / h);
            let sy = (1.0 - 2.0 * (py as f64 + 0.5) / h) * th;
            let d: [f64; 3] = std::array::from_fn(|k| (v.f[k] + sx * v.r[k]) + sy * v.u[k]);
            let dn = normalize(d);
            [o[0], o[1], o[2], 0.0, dn[0] as f32, dn[1] as f32, dn[2] as f32, f32::INFINITY]
        })
        .collect()
}

/// O'Neill's `pcg32_random_r` with `pcg32_srandom_r` seeding.
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    pub fn new(initstate: u64, initseq: u64) -> Self {
        let mut p = Pcg32 { state: 0, inc: (initseq << 1) | 1 };
        p.next_u32();
        p.state = p.state.wrapping_add(initstate);
        p.next_u32();
        p
    }
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(6364136223846793005).wrapping_add(self.inc);
        let xs = (((old >> 18) ^ old) >> 27) as u32;
        xs.rotate_right((old >> 59) as u32)
    }
    /// [0, 1) with 24 bits, exact in binary32.
    pub fn unit(&mut self) -> f64 {
        (self.next_u32() >> 8) as f64 * (1.0 / 16777216.0)
    }
}

/// Spec (iii): 2^20 rays with uniform origins in the bbox and uniform directions.
pub fn gen_incoherent(sd: &SceneData) -> Vec<SpecRay> {
    let mut rng = Pcg32::new(42, 54);
    (0..N_INCOHERENT)
        .map(|_| {
            let mut o = [0.0f64; 3];
            for k in 0..3 {
                o[k] = sd.lo[k] + rng.unit() * (sd.hi[k] - sd.lo[k]);
            }
            let (x, y, z, s) = loop {
                let x = 2.0 * rng.unit() - 1.0;
                let y = 2.0 * rng.unit() - 1.0;
                let z = 2.0 * rng.unit() - 1.0;
                let s = (x * x + y * y) + z * z;
                if 1e-6 < s && s <= 1.0 {
                    break (x, y, z, s);
                }
            };
            let l = s.sqrt();
            [o[0] as f32, o[1] as f32, o[2] as f32, 0.0, (x / l) as f32, (y / l) as f32, (z / l) as f32, f32::INFINITY]
        })
        .collect()
}

/// Spec (ii): one occlusion ray towards the light per primary ray that hits (`t[i]` finite
/// where `hit[i]`), in primary-index order.
pub fn gen_shadow(v: &View, primary: &[SpecRay], t: &[f32], hit: impl Fn(usize) -> bool) -> Vec<SpecRay> {
    let eps = 1e-4 * v.d;
    (0..primary.len())
        .filter(|&i| hit(i))
        .map(|i| {
            let p = &primary[i];
            let th = t[i] as f64;
            let pt = [p[0] as f64 + th * p[4] as f64, p[1] as f64 + th * p[5] as f64, p[2] as f64 + th * p[6] as f64];
            let w: [f64; 3] = std::array::from_fn(|k| v.light[k] - pt[k]);
            let len = dot3(w).sqrt();
            [
                pt[0] as f32,
                pt[1] as f32,
                pt[2] as f32,
                eps as f32,
                (w[0] / len) as f32,
                (w[1] / len) as f32,
                (w[2] / len) as f32,
                (len - eps) as f32,
            ]
        })
        .collect()
}

/// FNV-1a 64 over the little-endian bytes of every ray, in index order.
pub fn ray_hash(rays: &[SpecRay]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for r in rays {
        for x in r {
            for b in x.to_le_bytes() {
                h = (h ^ b as u64).wrapping_mul(0x100000001b3);
            }
        }
    }
    h
}

/// Rays from a `<scene>_<set>_rays.bin` dump (n × 32 bytes).
pub fn read_rays(path: &Path) -> Result<Vec<SpecRay>, String> {
    let b = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if b.len() % 32 != 0 {
        return Err(format!("{}: size {} is not a multiple of 32", path.display(), b.len()));
    }
    Ok(b.chunks_exact(32)
        .map(|r| std::array::from_fn(|k| f32::from_le_bytes(r[4 * k..4 * k + 4].try_into().unwrap())))
        .collect())
}

/// What the anchor's README publishes for the default (AVX-512) device and the MEDIUM BVH:
/// ray hashes and the rtcIntersect1 / rtcOccluded1 reference checksums.
pub struct Published {
    pub scene: &'static str,
    pub set: &'static str,
    pub rays: usize,
    pub ray_hash: u64,
    pub hits: usize,
    /// None for shadow rays (only the occluded count is published).
    pub sum_t: Option<f64>,
    pub sum_prim: Option<u64>,
}

pub const PUBLISHED: [Published; 9] = [
    Published {
        scene: "bunny",
        set: "primary",
        rays: 1048576,
        ray_hash: 0x8607b3c4ad7e6f7f,
        hits: 374171,
        sum_t: Some(5614913.608518),
        sum_prim: Some(348940424),
    },
    Published {
        scene: "bunny",
        set: "shadow",
        rays: 374171,
        ray_hash: 0x5781e09676ee35e6,
        hits: 32309,
        sum_t: None,
        sum_prim: None,
    },
    Published {
        scene: "bunny",
        set: "incoherent",
        rays: 1048576,
        ray_hash: 0x8fcfbdc55a122a3a,
        hits: 458367,
        sum_t: Some(1008412.944855),
        sum_prim: Some(836880419),
    },
    Published {
        scene: "sphere1m",
        set: "primary",
        rays: 1048576,
        ray_hash: 0xafef61e5b57fcae9,
        hits: 401324,
        sum_t: Some(1152543.551620),
        sum_prim: Some(139622484641),
    },
    Published {
        scene: "sphere1m",
        set: "shadow",
        rays: 401324,
        ray_hash: 0x8ac3ea18962e1c33,
        hits: 114820,
        sum_t: None,
        sum_prim: None,
    },
    Published {
        scene: "sphere1m",
        set: "incoherent",
        rays: 1048576,
        ray_hash: 0x138ef94a65803eb9,
        hits: 676487,
        sum_t: Some(441911.494400),
        sum_prim: Some(354144951562),
    },
    Published {
        scene: "sphereflake",
        set: "primary",
        rays: 1048576,
        ray_hash: 0xfabff8af72711df9,
        hits: 322458,
        sum_t: Some(873517.095690),
        sum_prim: Some(703013886),
    },
    Published {
        scene: "sphereflake",
        set: "shadow",
        rays: 322458,
        ray_hash: 0xc22f1a84623da7c8,
        hits: 67308,
        sum_t: None,
        sum_prim: None,
    },
    Published {
        scene: "sphereflake",
        set: "incoherent",
        rays: 1048576,
        ray_hash: 0x41df7ce250716189,
        hits: 433756,
        sum_t: Some(131048.045113),
        sum_prim: Some(865756423),
    },
];

pub fn published(scene: &str, set: &str) -> Option<&'static Published> {
    PUBLISHED.iter().find(|p| p.scene == scene && p.set == set)
}
