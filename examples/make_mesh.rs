//! Writes a big triangle mesh for the big-scene benchmarks (deterministically: the same bytes on
//! every run; the angles' sines and cosines come from the platform's libm): a lumpy torus, a U × V grid of quads
//! wrapped around a torus (major radius 1, tube radius 0.35, axis z), each vertex moved along
//! the tube's normal by six octaves of 3D value noise, and each quad split along a diagonal
//! chosen by a hash, so that neither the vertex positions nor the triangulation are regular.
//! The torus is closed (every edge is shared by two triangles) and has 2·U·V triangles on U·V
//! vertices, in grid order (as a scanned mesh is: neighbours in the file are mostly neighbours
//! on the surface).
//!
//! ```text
//! cargo run --release --example make_mesh -- --triangles 10000000 --format ply -o /tmp/torus_10m.ply
//! cargo run --release --example make_mesh -- --triangles 1000000 --format obj -o /tmp/torus_1m.obj
//! ```
//!
//! `--triangles N` must be even: the grid is the pair of divisors U·V = N/2 whose ratio is
//! closest to the torus's 2.5 : 1 (10^6: 1000 × 500, 10^7: 3125 × 1600, 3·10^7: 6250 × 2400).
//! Formats: `ply` (binary little-endian: float x, y, z per vertex, `uchar int` index lists) or
//! `obj` (`v` and `f` lines; every coordinate printed so that it reads back to the same f32).

use rayon::prelude::*;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

const MAJOR: f64 = 1.0;
const MINOR: f64 = 0.35;

struct Args {
    triangles: u64,
    format: String,
    out: PathBuf,
}

fn parse_args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let (mut triangles, mut format, mut out) = (None, None, None);
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--triangles" => triangles = Some(value()?.parse::<u64>().map_err(|e| format!("--triangles: {e}"))?),
            "--format" => format = Some(value()?),
            "-o" | "--out" => out = Some(PathBuf::from(value()?)),
            _ => return Err(format!("unknown argument {a:?}")),
        }
    }
    let triangles = triangles.ok_or("--triangles N is required")?;
    if triangles < 2 || !triangles.is_multiple_of(2) || triangles / 2 > u32::MAX as u64 {
        return Err(format!("--triangles {triangles}: an even number from 2 to 2^33"));
    }
    let format = format.unwrap_or_else(|| "ply".into());
    if format != "ply" && format != "obj" {
        return Err(format!("--format {format:?}: ply or obj"));
    }
    Ok(Args { triangles, format, out: out.ok_or("-o FILE is required")? })
}

fn main() {
    let args = parse_args().unwrap_or_else(|e| {
        eprintln!("make_mesh: {e}\nusage: make_mesh --triangles N [--format ply|obj] -o FILE");
        std::process::exit(2);
    });
    let (u, v) = grid(args.triangles / 2);
    let vertices = vertices(u, v);
    let file = std::fs::File::create(&args.out).unwrap_or_else(|e| {
        eprintln!("make_mesh: cannot create {}: {e}", args.out.display());
        std::process::exit(1);
    });
    let mut w = BufWriter::with_capacity(1 << 20, file);
    let written =
        if args.format == "ply" { write_ply(&mut w, &vertices, u, v) } else { write_obj(&mut w, &vertices, u, v) };
    if let Err(e) = written.and_then(|_| w.flush()) {
        eprintln!("make_mesh: writing {}: {e}", args.out.display());
        std::process::exit(1);
    }
    println!("wrote {} ({u} x {v} grid: {} vertices, {} triangles)", args.out.display(), u * v, 2 * u * v);
}

/// The divisor pair U·V = `quads` with U ≥ V whose ratio is closest to 2.5 (the torus's
/// circumference ratio, so the quads are near square).
fn grid(quads: u64) -> (u64, u64) {
    let score = |v: u64| ((quads / v) as f64 / v as f64 / 2.5).ln().abs();
    let best = (1..=quads.isqrt()).filter(|&v| quads.is_multiple_of(v)).min_by(|&a, &b| score(a).total_cmp(&score(b)));
    let v = best.unwrap_or(1);
    (quads / v, v)
}

/// A 32-bit hash of three lattice coordinates and a seed.
fn hash3(x: i64, y: i64, z: i64, seed: u32) -> u32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343)
        ^ (y as u32).wrapping_mul(0xd816_3841)
        ^ (z as u32).wrapping_mul(0xcb1a_b31f)
        ^ seed.wrapping_mul(0x1656_67b1);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2c1b_3c6d);
    h ^= h >> 12;
    h = h.wrapping_mul(0x297a_2d39);
    h ^= h >> 15;
    h
}

/// Trilinear value noise in [0, 1) with smoothstep weights.
fn value_noise(p: [f64; 3], seed: u32) -> f64 {
    let f = p.map(f64::floor);
    let i = f.map(|x| x as i64);
    let s = |t: f64| t * t * (3.0 - 2.0 * t);
    let w = [s(p[0] - f[0]), s(p[1] - f[1]), s(p[2] - f[2])];
    let at = |dx, dy, dz| (hash3(i[0] + dx, i[1] + dy, i[2] + dz, seed) >> 8) as f64 / (1u64 << 24) as f64;
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let x00 = lerp(at(0, 0, 0), at(1, 0, 0), w[0]);
    let x10 = lerp(at(0, 1, 0), at(1, 1, 0), w[0]);
    let x01 = lerp(at(0, 0, 1), at(1, 0, 1), w[0]);
    let x11 = lerp(at(0, 1, 1), at(1, 1, 1), w[0]);
    lerp(lerp(x00, x10, w[1]), lerp(x01, x11, w[1]), w[2])
}

/// Six octaves of value noise, in about [-0.5, 0.5].
fn fbm(p: [f64; 3]) -> f64 {
    let (mut sum, mut amp, mut freq) = (0.0, 0.5, 3.0);
    for octave in 0..6 {
        sum += amp * (value_noise(p.map(|x| x * freq), octave) - 0.5);
        amp *= 0.5;
        freq *= 2.03;
    }
    sum
}

/// The displaced torus's vertices, row u (around the axis) by row, v (around the tube) within.
fn vertices(u: u64, v: u64) -> Vec<[f32; 3]> {
    let mut out = vec![[0.0f32; 3]; (u * v) as usize];
    out.par_chunks_mut(v as usize).enumerate().for_each(|(i, row)| {
        let a = std::f64::consts::TAU * i as f64 / u as f64;
        let (sa, ca) = a.sin_cos();
        for (j, p) in row.iter_mut().enumerate() {
            let b = std::f64::consts::TAU * j as f64 / v as f64;
            let (sb, cb) = b.sin_cos();
            // The tube's outward normal, and the undisplaced point.
            let n = [ca * cb, sa * cb, sb];
            let q = [ca * (MAJOR + MINOR * cb), sa * (MAJOR + MINOR * cb), MINOR * sb];
            let r = MINOR * (0.3 + 0.7 * (1.0 + 1.2 * fbm(q)));
            let c = [ca * MAJOR, sa * MAJOR, 0.0];
            *p = [(c[0] + r * n[0]) as f32, (c[1] + r * n[1]) as f32, (c[2] + r * n[2]) as f32];
        }
    });
    out
}

/// The two triangles of quad (i, j) (0-based vertex indices, counter-clockwise seen from
/// outside), split along the diagonal a hash picks.
fn quad(u: u64, v: u64, i: u64, j: u64) -> [[u32; 3]; 2] {
    let at = |i: u64, j: u64| ((i % u) * v + (j % v)) as u32;
    let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
    if hash3(i as i64, j as i64, 0, 99) & 1 == 0 { [[a, b, c], [a, c, d]] } else { [[a, b, d], [b, c, d]] }
}

fn write_ply(w: &mut impl Write, verts: &[[f32; 3]], u: u64, v: u64) -> std::io::Result<()> {
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment octoray make_mesh: lumpy torus {u} x {v}\n\
         element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        verts.len(),
        2 * u * v
    )?;
    for p in verts {
        for c in p {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    for i in 0..u {
        for j in 0..v {
            for t in quad(u, v, i, j) {
                w.write_all(&[3])?;
                for k in t {
                    w.write_all(&(k as i32).to_le_bytes())?;
                }
            }
        }
    }
    Ok(())
}

fn write_obj(w: &mut impl Write, verts: &[[f32; 3]], u: u64, v: u64) -> std::io::Result<()> {
    writeln!(w, "# octoray make_mesh: lumpy torus {u} x {v}, {} triangles", 2 * u * v)?;
    // Rust prints the shortest decimal that reads back to the same f32.
    for p in verts {
        writeln!(w, "v {} {} {}", p[0], p[1], p[2])?;
    }
    for i in 0..u {
        for j in 0..v {
            for t in quad(u, v, i, j) {
                writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
            }
        }
    }
    Ok(())
}
