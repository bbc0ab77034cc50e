//! Writes the assets of the example scenes in `scenes/` (deterministically: the same bytes on
//! every run):
//!
//! * `scenes/textures/checker.png`: 256×256, an 8×8 two-tone checker with a faint tileable
//!   marble grain in both tones (so bilinear filtering and modulation are visible);
//! * `scenes/textures/marble.png`: 256×256 white marble with grey veins, tileable in u (it
//!   wraps around the columns);
//! * `scenes/meshes/column.obj`: a fluted column on a square plinth under a square abacus,
//!   with per-vertex normals (`vn`) and texture coordinates (`vt`); every part is a closed
//!   mesh, and the surface of revolution has hard edges where its profile has corners.
//!
//! Run from the repository root: `cargo run --release --example make_assets`.

use glam::{Vec2, Vec3};
use std::f32::consts::TAU;
use std::fmt::Write as _;
use std::path::Path;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    std::fs::create_dir_all(root.join("textures")).expect("create scenes/textures");
    std::fs::create_dir_all(root.join("meshes")).expect("create scenes/meshes");

    let checker = root.join("textures/checker.png");
    checker_texture(256).save(&checker).expect("write checker.png");
    println!("wrote {}", checker.display());

    let marble = root.join("textures/marble.png");
    marble_texture(256).save(&marble).expect("write marble.png");
    println!("wrote {}", marble.display());

    let column = root.join("meshes/column.obj");
    let mesh = column_mesh();
    std::fs::write(&column, mesh.to_obj()).expect("write column.obj");
    println!("wrote {} ({} vertices, {} triangles)", column.display(), mesh.positions.len(), mesh.triangles.len());
}

// ---------------------------------------------------------------------------------------------
// Tileable value noise

/// A hash of a lattice point to [0, 1).
fn hash(x: i32, y: i32, seed: u32) -> f32 {
    let mut h =
        (x as u32).wrapping_mul(0x8da6_b343) ^ (y as u32).wrapping_mul(0xd816_3841) ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2c1b_3c6d);
    h ^= h >> 12;
    h = h.wrapping_mul(0x297a_2d39);
    h ^= h >> 15;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// Value noise at (x, y) on a lattice that repeats every `period` cells.
fn value_noise(x: f32, y: f32, period: i32, seed: u32) -> f32 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (s(fx), s(fy));
    let (ix, iy) = (x0 as i32, y0 as i32);
    let at = |dx: i32, dy: i32| hash((ix + dx).rem_euclid(period), (iy + dy).rem_euclid(period), seed);
    let top = at(0, 0) + (at(1, 0) - at(0, 0)) * sx;
    let bottom = at(0, 1) + (at(1, 1) - at(0, 1)) * sx;
    top + (bottom - top) * sy
}

/// Fractal sum of `octaves` octaves at (u, v) in [0, 1)², tileable with period 1; in [0, 1).
fn fbm(u: f32, v: f32, base: i32, octaves: u32, seed: u32) -> f32 {
    let (mut sum, mut amp, mut norm, mut period) = (0.0, 1.0, 0.0, base);
    for o in 0..octaves {
        let p = period as f32;
        sum += amp * value_noise(u * p, v * p, period, seed.wrapping_add(o * 7919));
        norm += amp;
        amp *= 0.5;
        period *= 2;
    }
    sum / norm
}

fn to_rgb(c: Vec3) -> image::Rgb<u8> {
    let q = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    image::Rgb([q(c.x), q(c.y), q(c.z)])
}

// ---------------------------------------------------------------------------------------------
// Textures

/// An 8×8 checker of warm cream and slate, each check with a faint marble grain.
fn checker_texture(size: u32) -> image::RgbImage {
    let light = Vec3::new(0.93, 0.88, 0.78);
    let dark = Vec3::new(0.20, 0.23, 0.30);
    let checks = 8;
    image::RgbImage::from_fn(size, size, |x, y| {
        let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
        let cell = (x * checks / size + y * checks / size) % 2;
        let base = if cell == 0 { light } else { dark };
        // Diagonal veins bent by turbulence, and a fine grain.
        let turb = fbm(u, v, 4, 5, 11);
        let vein = 0.5 + 0.5 * (TAU * (3.0 * (u + v) + 2.5 * turb)).sin();
        let grain = fbm(u, v, 32, 2, 23);
        let f = 0.80 + 0.14 * vein.powf(3.0) + 0.06 * grain;
        // Quantise the variation a little so the PNG stays small.
        let f = (f * 64.0).round() / 64.0;
        to_rgb(base * f)
    })
}

/// White marble with grey-blue veins, tileable.
fn marble_texture(size: u32) -> image::RgbImage {
    let white = Vec3::new(0.95, 0.93, 0.89);
    let vein = Vec3::new(0.42, 0.44, 0.50);
    image::RgbImage::from_fn(size, size, |x, y| {
        let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
        let turb = fbm(u, v, 4, 5, 5);
        let t = (TAU * (2.0 * u + 1.0 * v + 1.4 * turb)).sin().abs();
        // Thin dark veins where t is near 0.
        let k = t.powf(0.35);
        let grain = fbm(u, v, 32, 2, 17);
        let c = vein.lerp(white, k) * (0.94 + 0.06 * grain);
        let c = (c * 64.0).round() / 64.0;
        to_rgb(c)
    })
}

// ---------------------------------------------------------------------------------------------
// The column

#[derive(Default)]
struct Mesh {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    /// Counter-clockwise seen from outside; one index for position, normal and UV.
    triangles: Vec<[u32; 3]>,
}

impl Mesh {
    fn vertex(&mut self, p: Vec3, n: Vec3, uv: Vec2) -> u32 {
        self.positions.push(p);
        self.normals.push(n.normalize());
        self.uvs.push(uv);
        (self.positions.len() - 1) as u32
    }

    fn to_obj(&self) -> String {
        let mut s = String::new();
        s.push_str("# octoray example asset: a fluted column (generated by examples/make_assets.rs;\n");
        s.push_str("# regenerate with `cargo run --release --example make_assets`).\n");
        let _ = writeln!(
            s,
            "# {} vertices, {} triangles; base at y = 0, height 3, footprint 0.84 x 0.84.",
            self.positions.len(),
            self.triangles.len()
        );
        s.push_str("o column\n");
        for p in &self.positions {
            let _ = writeln!(s, "v {:.5} {:.5} {:.5}", p.x, p.y, p.z);
        }
        for t in &self.uvs {
            let _ = writeln!(s, "vt {:.5} {:.5}", t.x, t.y);
        }
        for n in &self.normals {
            let _ = writeln!(s, "vn {:.5} {:.5} {:.5}", n.x, n.y, n.z);
        }
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| i + 1);
            let _ = writeln!(s, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}");
        }
        s
    }

    /// An axis-aligned box with flat faces (4 vertices each) and planar UVs.
    fn add_box(&mut self, lo: Vec3, hi: Vec3) {
        // Each face: outward normal and two in-plane axes (u × v = normal).
        let faces = [
            (Vec3::X, Vec3::NEG_Z, Vec3::Y),
            (Vec3::NEG_X, Vec3::Z, Vec3::Y),
            (Vec3::Y, Vec3::X, Vec3::NEG_Z),
            (Vec3::NEG_Y, Vec3::X, Vec3::Z),
            (Vec3::Z, Vec3::X, Vec3::Y),
            (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
        ];
        let c = (lo + hi) * 0.5;
        let h = (hi - lo) * 0.5;
        for (n, a, b) in faces {
            let corner = |sa: f32, sb: f32| c + (n + a * sa + b * sb) * h;
            let uv = |sa: f32, sb: f32| {
                let ext = Vec2::new((a * h).length(), (b * h).length());
                Vec2::new(0.5 + 0.5 * sa * ext.x, 0.5 + 0.5 * sb * ext.y)
            };
            let q = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                .map(|(sa, sb)| self.vertex(corner(sa, sb), n, uv(sa, sb)));
            self.triangles.push([q[0], q[1], q[2]]);
            self.triangles.push([q[0], q[2], q[3]]);
        }
    }

    /// A surface of revolution about the y axis: `profile` is a list of smooth sections of
    /// (radius, y) points, running from the bottom to the top on the outside; where one section
    /// ends and the next starts the edge is hard (the ring is duplicated). `flute(radius, y,
    /// angle)` returns the radius actually used. `segments` around, seam duplicated for UVs;
    /// vertex normals are the area-weighted averages of the face normals within a section.
    fn add_lathe(&mut self, profile: &[Vec<Vec2>], segments: u32, height: f32, flute: impl Fn(f32, f32, f32) -> f32) {
        let s = segments as usize;
        for section in profile {
            let rings = section.len();
            let point = |i: usize, j: usize| {
                let theta = TAU * (j % s) as f32 / s as f32;
                let q = section[i];
                let r = flute(q.x, q.y, theta);
                Vec3::new(r * theta.cos(), q.y, -r * theta.sin())
            };
            // Faces of the grid (i, j) - (i + 1, j + 1), two triangles per quad, skipping
            // the degenerate one at a pole (radius 0).
            let mut faces: Vec<[(usize, usize); 3]> = Vec::new();
            for i in 0..rings - 1 {
                for j in 0..s {
                    let a = (i, j);
                    let b = (i, j + 1);
                    let c = (i + 1, j + 1);
                    let d = (i + 1, j);
                    if section[i].x > 0.0 {
                        faces.push([a, b, c]);
                    }
                    if section[i + 1].x > 0.0 {
                        faces.push([a, c, d]);
                    }
                }
            }
            let mut acc = vec![Vec3::ZERO; rings * s];
            for f in &faces {
                let [p0, p1, p2] = f.map(|(i, j)| point(i, j));
                let n = (p1 - p0).cross(p2 - p0);
                for &(i, j) in f {
                    acc[i * s + j % s] += n;
                }
            }
            let base = self.positions.len() as u32;
            for i in 0..rings {
                for j in 0..=s {
                    let uv = Vec2::new(j as f32 / s as f32, section[i].y / height);
                    let mut n = acc[i * s + j % s];
                    if section[i].x == 0.0 {
                        // A pole: every face there shares the axis; use their mean direction.
                        n = (0..s).map(|k| acc[i * s + k]).sum();
                    }
                    self.vertex(point(i, j), n, uv);
                }
            }
            let index = |(i, j): (usize, usize)| base + (i * (s + 1) + j) as u32;
            for f in &faces {
                self.triangles.push(f.map(index));
            }
        }
    }
}

/// Quarter/half circle points: centre c, radius r, from angle a0 to a1 (radians, 0 = +radius
/// direction, π/2 = up), `n` steps.
fn arc(c: Vec2, r: f32, a0: f32, a1: f32, n: u32) -> Vec<Vec2> {
    (0..=n)
        .map(|k| {
            let a = a0 + (a1 - a0) * k as f32 / n as f32;
            c + Vec2::new(a.cos(), a.sin()) * r
        })
        .collect()
}

fn column_mesh() -> Mesh {
    use std::f32::consts::FRAC_PI_2 as HALF;
    let height = 3.0;
    let plinth_top = 0.16;
    let abacus_bottom = 2.82;
    let mut m = Mesh::default();
    m.add_box(Vec3::new(-0.42, 0.0, -0.42), Vec3::new(0.42, plinth_top, 0.42));
    m.add_box(Vec3::new(-0.40, abacus_bottom, -0.40), Vec3::new(0.40, height, 0.40));

    // The turned part starts just inside the plinth and ends just inside the abacus, so its
    // flat end caps are hidden.
    let y0 = plinth_top - 0.005;
    let y1 = abacus_bottom + 0.005;
    let (shaft_r0, shaft_r1) = (0.28, 0.245);
    let (shaft_y0, shaft_y1) = (0.40, 2.56);
    let entasis = |t: f32| shaft_r0 + (shaft_r1 - shaft_r0) * t * t * 0.3 + (shaft_r1 - shaft_r0) * 0.7 * t;

    let (torus_r, torus_w) = (0.33, 0.07);
    let bottom_cap = vec![Vec2::new(0.0, y0), Vec2::new(torus_r, y0)];
    // A half-round torus on the plinth, then a concave flare (apophyge) up into the shaft.
    let base = arc(Vec2::new(torus_r, y0 + torus_w), torus_w, -HALF, HALF, 6);
    let base_top = y0 + 2.0 * torus_w;
    let apophyge: Vec<Vec2> = (0..=3)
        .map(|k| {
            let s = k as f32 / 3.0;
            Vec2::new(shaft_r0 + (torus_r - shaft_r0) * (1.0 - s) * (1.0 - s), base_top + (shaft_y0 - base_top) * s)
        })
        .collect();
    // Shaft with entasis (slight taper), 8 rings.
    let shaft: Vec<Vec2> = (0..=8)
        .map(|k| {
            let t = k as f32 / 8.0;
            Vec2::new(entasis(t), shaft_y0 + (shaft_y1 - shaft_y0) * t)
        })
        .collect();
    // A bead (astragal) at the neck, then the echinus flaring out under the abacus.
    let bead_w = 0.035;
    let bead = arc(Vec2::new(shaft_r1, shaft_y1 + bead_w), bead_w, -HALF, HALF, 4);
    let neck_top = shaft_y1 + 2.0 * bead_w;
    let echinus: Vec<Vec2> = (0..=4)
        .map(|k| {
            let t = k as f32 / 4.0;
            let r = shaft_r1 + (0.37 - shaft_r1) * t.powf(1.6);
            Vec2::new(r, neck_top + (y1 - neck_top) * t.sqrt())
        })
        .collect();
    let top_cap = vec![Vec2::new(0.37, y1), Vec2::new(0.0, y1)];

    // Each section is smooth; the edges between sections are hard.
    let profile = vec![bottom_cap, base, apophyge, shaft, bead, echinus, top_cap];

    // 10 flutes on the shaft, fading out over its first and last 0.15 units.
    let flutes = 10.0;
    let depth = 0.03;
    let flute = move |r: f32, y: f32, theta: f32| {
        if y < shaft_y0 - 1e-4 || y > shaft_y1 + 1e-4 {
            return r;
        }
        let fade = ((y - shaft_y0).min(shaft_y1 - y) / 0.15).clamp(0.0, 1.0);
        let fade = fade * fade * (3.0 - 2.0 * fade);
        r - depth * fade * (0.5 + 0.5 * (flutes * theta).cos())
    };
    m.add_lathe(&profile, 40, height, flute);
    m
}
