//! Jittered grids, the concentric disk map, light and gloss sampling, and sampling keys.

use crate::sampling::gloss::gloss_direction;
use crate::sampling::jitter::jittered_cell;
use crate::sampling::jitter::sin_cos_quarter;
use crate::sampling::light::light_point;
use crate::sampling::{Branch, SampleKey, concentric_disk, concentric_disk8, light_dim};
use crate::scene::{Light, SamplePattern};
use glam::{Vec2, Vec3};
use octoray_intersect::simd::f32x8;
use std::collections::HashSet;

/// Deterministic test jitter in [0, 1) including both extremes.
fn xis(count: usize) -> Vec<(f32, f32)> {
    let top = 1.0 - f32::EPSILON / 2.0;
    let mut v = vec![(0.0, 0.0), (top, top), (0.0, top), (top, 0.0)];
    let key = SampleKey::camera(7, 0, 0);
    v.extend((0..count as u32).map(|i| key.uniform2(i)));
    v
}

#[test]
fn jittered_cell_puts_one_sample_in_each_cell() {
    for n in 1..=8u32 {
        for xi in xis(50) {
            let mut seen = vec![0u32; (n * n) as usize];
            for k in 0..n * n {
                let p = jittered_cell(k, n, xi);
                assert!(p.x >= 0.0 && p.x < 1.0 && p.y >= 0.0 && p.y < 1.0, "n {n} k {k} xi {xi:?}: {p}");
                // In the closed cell (i, j) = (k mod n, k / n), up to one rounding of the
                // coordinate: for xi next to 1, (i + xi)/n rounds onto the next cell's edge
                // (only the top cell is clamped), which is harmless.
                let (i, j) = (k % n, k / n);
                let inside = |c: f32, i: u32| {
                    let (lo, hi) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
                    (c as f64) >= lo - 1e-7 && (c as f64) <= hi + 1e-7
                };
                assert!(inside(p.x, i) && inside(p.y, j), "n {n} xi {xi:?}: sample {k} at {p} not in cell ({i}, {j})");
                seen[k as usize] += 1;
            }
            assert!(seen.iter().all(|&c| c == 1));
        }
    }
    for xi in xis(10) {
        assert_eq!(jittered_cell(0, 1, xi), Vec2::splat(0.5));
    }
}

#[test]
fn concentric_disk_stays_in_the_unit_disk() {
    let top = 1.0 - f32::EPSILON / 2.0;
    for p in [Vec2::ZERO, Vec2::splat(top), Vec2::new(0.0, top), Vec2::new(top, 0.0), Vec2::splat(0.5)] {
        assert!(concentric_disk(p).length() <= 1.0 + 1e-6, "{p}");
    }
    assert_eq!(concentric_disk(Vec2::splat(0.5)), Vec2::ZERO);
    // The square's boundary maps to the circle.
    for i in 0..=100 {
        let s = i as f32 / 100.0;
        for p in [Vec2::new(s, 0.0), Vec2::new(0.0, s), Vec2::new(s, 1.0), Vec2::new(1.0, s)] {
            assert!((concentric_disk(p).length() - 1.0).abs() < 1e-5, "{p} -> {}", concentric_disk(p));
        }
    }
}

/// The disk map's own sin and cos (shared by the scalar and the 8-wide map) against f64 on
/// their whole domain [−π/4, π/4].
#[test]
fn sin_cos_quarter_is_within_two_ulp_of_f64() {
    let q = std::f32::consts::FRAC_PI_4;
    for i in 0..=20_000 {
        let x = -q + 2.0 * q * i as f32 / 20_000.0;
        let (s, c) = sin_cos_quarter(x);
        let (es, ec) = ((x as f64).sin(), (x as f64).cos());
        // Two ulp of the result, and no less than 2^-25 absolute near sin's zero.
        let ulp = |v: f64| (v.abs() as f32).max(1.0 / 16_777_216.0) as f64 * f32::EPSILON as f64;
        assert!((s as f64 - es).abs() <= 2.0 * ulp(es), "sin {x}: {s} vs {es}");
        assert!((c as f64 - ec).abs() <= 2.0 * ulp(ec), "cos {x}: {c} vs {ec}");
    }
    assert_eq!(sin_cos_quarter(0.0), (0.0, 1.0));
}

/// 8 points through the vector map give the scalar map's bits in every lane: the centre, the
/// diagonals |a| = |b| (where the branch flips), the square's edges and random points.
#[test]
fn concentric_disk8_is_the_scalar_map_lane_for_lane() {
    let top = 1.0 - f32::EPSILON / 2.0;
    let mut pts = vec![
        Vec2::splat(0.5),
        Vec2::ZERO,
        Vec2::splat(top),
        Vec2::new(0.0, top),
        Vec2::new(top, 0.0),
        Vec2::new(0.5, 0.0),
        Vec2::new(0.0, 0.5),
        Vec2::new(0.25, 0.75),
        Vec2::new(0.75, 0.25),
        Vec2::new(0.5, 0.5f32.next_up()),
        Vec2::new(0.5f32.next_down(), 0.5),
    ];
    pts.extend((0..4000u32).map(|i| {
        let (x, y) = SampleKey::camera(11, i, 0).uniform2(0);
        Vec2::new(x, y)
    }));
    for chunk in pts.chunks(8) {
        let mut xs = [0.5f32; 8];
        let mut ys = [0.5f32; 8];
        for (i, p) in chunk.iter().enumerate() {
            xs[i] = p.x;
            ys[i] = p.y;
        }
        let (dx, dy) = concentric_disk8(f32x8::from(xs), f32x8::from(ys));
        for (i, p) in chunk.iter().enumerate() {
            let d = concentric_disk(*p);
            assert_eq!(
                (dx.as_array()[i].to_bits(), dy.as_array()[i].to_bits()),
                (d.x.to_bits(), d.y.to_bits()),
                "{p}: lane {i}"
            );
        }
    }
}

#[test]
fn concentric_disk_preserves_area() {
    // A fine uniform grid on the square: the fraction landing within radius r is r², and in an
    // angular sector of width w it is w / 2π.
    let m = 400;
    let pts: Vec<Vec2> = (0..m * m)
        .map(|i| concentric_disk(Vec2::new(((i % m) as f32 + 0.5) / m as f32, ((i / m) as f32 + 0.5) / m as f32)))
        .collect();
    assert!(pts.iter().all(|p| p.length() <= 1.0 + 1e-6));
    let total = pts.len() as f32;
    for r in [0.1f32, 0.25, 0.5, 0.7, 0.9] {
        let frac = pts.iter().filter(|p| p.length() <= r).count() as f32 / total;
        assert!((frac - r * r).abs() < 3e-3, "radius {r}: fraction {frac} vs {}", r * r);
    }
    for (a, b) in [(0.0f32, 0.3), (0.5, 1.7), (-3.0, -2.0), (2.0, 3.1)] {
        let frac = pts.iter().filter(|p| (a..b).contains(&p.y.atan2(p.x))).count() as f32 / total;
        let want = (b - a) / std::f32::consts::TAU;
        assert!((frac - want).abs() < 3e-3, "sector [{a}, {b}): {frac} vs {want}");
    }
    // Cells of an N×N grid map to regions of equal area: count grid points per cell image by
    // mapping back which cell they came from is trivial, so instead check the Jacobian is π
    // (area of the disk / area of the square) at points away from the diagonals.
    let h = 1e-3f32;
    for i in 0..2000u32 {
        let (x, y) = SampleKey::camera(3, i, 0).uniform2(0);
        let (a, b) = (2.0 * x - 1.0, 2.0 * y - 1.0);
        if (a.abs() - b.abs()).abs() < 4.0 * h || a.abs().max(b.abs()) < 4.0 * h || a.abs().max(b.abs()) > 1.0 - 4.0 * h
        {
            continue;
        }
        let p = Vec2::new(x, y);
        let dx = (concentric_disk(p + Vec2::new(h, 0.0)) - concentric_disk(p - Vec2::new(h, 0.0))) / (2.0 * h);
        let dy = (concentric_disk(p + Vec2::new(0.0, h)) - concentric_disk(p - Vec2::new(0.0, h))) / (2.0 * h);
        let jac = dx.x * dy.y - dx.y * dy.x;
        assert!((jac - std::f32::consts::PI).abs() < 2e-2, "Jacobian {jac} at {p}");
    }
}

#[test]
fn light_points_lie_on_the_disk_facing_the_shaded_point() {
    let c = Vec3::new(1.0, 5.0, -2.0);
    for (radius, samples) in [(0.5f32, 3u32), (2.0, 4), (1e-3, 2)] {
        let light = Light::Sphere { center: c, radius, color: Vec3::ONE, samples };
        for (i, p) in [Vec3::ZERO, Vec3::new(10.0, -3.0, 4.0), Vec3::new(1.0, -20.0, -2.0), Vec3::new(1.0, 5.0, 30.0)]
            .into_iter()
            .enumerate()
        {
            let axis = (c - p).normalize();
            let mut far = 0.0f32;
            for k in 0..samples * samples {
                let q = light_point(&light, k, SampleKey::camera(1, i as u32, k).uniform2(0), p);
                assert!((q - c).length() <= radius * (1.0 + 1e-5), "r {radius}: |q - c| = {}", (q - c).length());
                assert!(
                    (q - c).dot(axis).abs() <= radius * 1e-5 + c.length() * 2e-7,
                    "r {radius}: q not on the facing disk"
                );
                far = far.max((q - c).length());
            }
            assert!(far > radius * 0.3, "samples bunched at the centre");
        }
        // Radius 0 or one sample: the centre.
        let p = Vec3::ZERO;
        let one = Light::Sphere { center: c, radius, color: Vec3::ONE, samples: 1 };
        assert_eq!(light_point(&one, 0, (0.3, 0.9), p), c);
        let zero = Light::Sphere { center: c, radius: 0.0, color: Vec3::ONE, samples };
        assert_eq!(light_point(&zero, 1, (0.3, 0.9), p), c);
    }
    let point = Light::Point { position: c, color: Vec3::ONE };
    assert_eq!(light_point(&point, 0, (0.3, 0.9), Vec3::ZERO), c);
}

#[test]
fn gloss_directions_stay_in_the_perturbation_square() {
    for r in [Vec3::Y, Vec3::new(0.3, 0.9, -0.2), Vec3::new(-2.0, 0.5, 1.0), Vec3::new(0.0, 0.0, -0.5)] {
        let rn = r.normalize();
        let (u, v) = rn.any_orthonormal_pair();
        for radius in [0.01f32, 0.1, 0.5] {
            for n in 2..=4u32 {
                let mut extent = 0.0f32;
                for k in 0..n * n {
                    let xi = SampleKey::camera(5, k, n).uniform2(1);
                    let d = gloss_direction(r, radius, k, n, xi);
                    assert!((d.length() - 1.0).abs() < 1e-5, "not unit: {d}");
                    // Back onto the plane at distance 1 along r̂: the offset in (u, v) units.
                    let along = d.dot(rn);
                    assert!(along > 0.0);
                    let w = d / along - rn;
                    let (a, b) = (w.dot(u), w.dot(v));
                    assert!(a.abs() <= radius * (1.0 + 1e-4) + 1e-6 && b.abs() <= radius * (1.0 + 1e-4) + 1e-6);
                    // In that cell of the grid on [−radius, radius]².
                    let cell = |s: f32| (((s / radius + 1.0) * 0.5 * n as f32).clamp(0.0, n as f32 - 1.0)) as u32;
                    let (ci, cj) = (cell(a), cell(b));
                    let (ki, kj) = (k % n, k / n);
                    assert!(ci.abs_diff(ki) <= 1 && cj.abs_diff(kj) <= 1);
                    // The angle bound that follows: tan θ ≤ radius·√2.
                    let angle = along.clamp(-1.0, 1.0).acos();
                    assert!(angle <= (radius * std::f32::consts::SQRT_2).atan() + 1e-4);
                    extent = extent.max(a.abs().max(b.abs()));
                }
                assert!(extent > radius * 0.25, "gloss samples bunched at the mirror direction");
            }
            assert_eq!(gloss_direction(r, radius, 0, 1, (0.2, 0.7)), r);
        }
    }
}

#[test]
fn sample_keys_are_deterministic_and_distinct() {
    let k = SampleKey::camera(42, 1234, 3);
    assert_eq!(k.uniform2(0), SampleKey::camera(42, 1234, 3).uniform2(0));
    assert_eq!(k.child(Branch::Reflect), SampleKey::camera(42, 1234, 3).child(Branch::Reflect));
    let others = [
        SampleKey::camera(43, 1234, 3),
        SampleKey::camera(42, 1235, 3),
        SampleKey::camera(42, 1234, 4),
        k.child(Branch::Reflect),
        k.child(Branch::Refract),
        k.child(Branch::Gloss(0)),
        k.child(Branch::Reflect).child(Branch::Reflect),
    ];
    let mut all: HashSet<u64> = HashSet::new();
    assert!(all.insert(k.bits(0)));
    for o in others {
        assert!(all.insert(o.bits(0)), "{o:?} collides");
    }
    // Light samples are dimensions of the shading point's key: distinct from each other, from
    // the key's own dimension 0 and from its children's.
    let stream = k.stream_after(k.prefix());
    for (light, sample) in [(0, 0), (1, 0), (0, 1), (3, 63)] {
        let (a, b) = SampleKey::uniform2_in(stream, light_dim(light, sample));
        let bits = ((a * 16_777_216.0) as u64) << 24 | (b * 16_777_216.0) as u64;
        let own = k.uniform2(0);
        assert_ne!((a, b), own, "light {light} sample {sample} reuses the key's dimension 0");
        assert!(all.insert(bits ^ (1 << 63)), "light {light} sample {sample} collides");
    }
    assert_ne!(k.bits(0), k.bits(1));
    // Branch order matters.
    assert_ne!(
        k.child(Branch::Reflect).child(Branch::Refract).bits(0),
        k.child(Branch::Refract).child(Branch::Reflect).bits(0)
    );
    // Every gloss sample, and every pixel and sample index, gets its own numbers.
    let gloss: HashSet<u64> = (0..1024).map(|i| k.child(Branch::Gloss(i)).bits(0)).collect();
    assert_eq!(gloss.len(), 1024);
    let pixels: HashSet<u64> = (0..4096).map(|p| SampleKey::camera(42, p, 0).bits(0)).collect();
    assert_eq!(pixels.len(), 4096);
    let samples: HashSet<u64> = (0..4096).map(|s| SampleKey::camera(42, 0, s).bits(0)).collect();
    assert_eq!(samples.len(), 4096);
}

#[test]
fn uniform2_is_in_the_unit_square_and_roughly_uniform() {
    let n = 10_000u32;
    let (mut sx, mut sy, mut sxy) = (0.0f64, 0.0f64, 0.0f64);
    let mut hist = [0u32; 10];
    for p in 0..n {
        let (x, y) = SampleKey::camera(0, p, 0).child(Branch::Gloss(p % 7)).uniform2(p % 3);
        assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y), "{x}, {y}");
        assert_eq!((x * 16_777_216.0).fract(), 0.0, "24-bit grid");
        sx += x as f64;
        sy += y as f64;
        sxy += (x as f64 - 0.5) * (y as f64 - 0.5);
        hist[(x * 10.0) as usize] += 1;
    }
    let n = n as f64;
    assert!((sx / n - 0.5).abs() < 0.01 && (sy / n - 0.5).abs() < 0.01, "means {} {}", sx / n, sy / n);
    // Covariance of independent U(0,1): 0 (sd ≈ 1/12/√n ≈ 8e-4).
    assert!((sxy / n).abs() < 4e-3, "x and y correlated: {}", sxy / n);
    for (i, &c) in hist.iter().enumerate() {
        assert!((850..1150).contains(&c), "decile {i}: {c}");
    }
}

/// Shading hashes (seed, pixel, sample) once per shading point and reuses it for every child
/// key's numbers: that is only right while `child` keeps those three fields.
#[test]
fn a_parent_key_prefix_serves_all_its_descendants() {
    for (seed, pixel, sample) in [(0u64, 0u32, 0u32), (7, 123_456, 3), (u64::MAX, u32::MAX, 63)] {
        let camera = SampleKey::camera(seed, pixel, sample);
        let prefix = camera.prefix();
        let mut key = camera;
        for branch in [Branch::Gloss(4), Branch::Reflect, Branch::Refract] {
            key = key.child(branch);
            assert_eq!(key.prefix(), prefix);
            for dim in [0, 1, 5] {
                assert_eq!(key.uniform2_after(prefix, dim), key.uniform2(dim));
                assert_eq!(key.bits_after(prefix, dim), key.bits(dim));
                assert_eq!(SampleKey::uniform2_in(key.stream_after(prefix), dim as u64), key.uniform2(dim));
            }
        }
        // A different pixel or sample has a different prefix.
        assert_ne!(SampleKey::camera(seed, pixel ^ 1, sample).prefix(), prefix);
        assert_ne!(SampleKey::camera(seed, pixel, sample ^ 1).prefix(), prefix);
    }
}

/// The packet engine places 8 samples of a pattern's grid at once; each lane must be the
/// scalar point's bits, for every pattern, grid size, cell and random numbers (the extremes 0
/// and the largest float below 1 included).
#[test]
fn points8_is_the_scalar_point_in_every_lane() {
    use crate::sampling::{SampleKey, SamplePattern, mix64};
    use octoray_intersect::simd::f32x8;
    let mut z = 1u64;
    let mut next = || {
        z = mix64(z);
        z
    };
    let mut checked = 0;
    for pattern in SamplePattern::ALL {
        for n in [1, 2, 3, 7, 8, 33, 1000] {
            for round in 0..50 {
                let i: [u32; 8] = std::array::from_fn(|_| (next() % n as u64) as u32);
                let j: [u32; 8] = std::array::from_fn(|_| (next() % n as u64) as u32);
                let xi: [(f32, f32); 8] = std::array::from_fn(|_| match round {
                    0 => (0.0, 1.0f32.next_down()),
                    1 => (1.0f32.next_down(), 0.0),
                    _ => SampleKey::uniform2_in(next(), 0),
                });
                let (x, y) = pattern.points8(i, j, n, (f32x8::from(xi.map(|v| v.0)), f32x8::from(xi.map(|v| v.1))));
                for l in 0..8 {
                    let want = pattern.cell_at(i[l], j[l], n).point(xi[l]);
                    let got = (x.as_array()[l], y.as_array()[l]);
                    assert_eq!(
                        (got.0.to_bits(), got.1.to_bits()),
                        (want.x.to_bits(), want.y.to_bits()),
                        "{pattern:?}, N {n}, cell ({}, {}), xi {:?}",
                        i[l],
                        j[l],
                        xi[l]
                    );
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 3 * 7 * 50 * 8);
}

/// The 8-at-a-time grid walk (no division) visits every cell of the N×N grid once, row by row,
/// with the unused lanes of the last batch 0.
#[test]
fn grid_cells8_walks_the_grid_row_by_row() {
    use crate::sampling::grid_cells8;
    for n in (1..=300).chain([1023, 1024, 2047, 2048, 2049]) {
        let mut k = 0u32;
        for (k0, lanes, ci, cj) in grid_cells8(n) {
            assert_eq!(k0, k, "N = {n}");
            assert_eq!(lanes, (n * n - k0).min(8), "N = {n}, k0 = {k0}");
            for l in 0..8 {
                let want = if l < lanes { ((k0 + l) % n, (k0 + l) / n) } else { (0, 0) };
                assert_eq!((ci[l as usize], cj[l as usize]), want, "N = {n}, cell {}", k0 + l);
            }
            k += lanes;
        }
        assert_eq!(k, n * n, "N = {n}: every cell once");
    }
}

#[test]
fn patterns_put_their_points_where_they_say() {
    for n in [1u32, 2, 3, 5, 8] {
        for k in 0..n * n {
            for xi in [(0.0, 0.0), (0.3, 0.9), (0.999_999_94, 0.5)] {
                let j = SamplePattern::Jittered.point(k, n, xi);
                assert_eq!(j, jittered_cell(k, n, xi), "jittered is the old grid, bit for bit");
                let r = SamplePattern::Regular.point(k, n, xi);
                let u = SamplePattern::Uniform.point(k, n, xi);
                if n == 1 {
                    assert_eq!((r, u), (Vec2::splat(0.5), Vec2::splat(0.5)), "N = 1 is the centre");
                } else {
                    let (i, jj) = ((k % n) as f32, (k / n) as f32);
                    assert_eq!(r, Vec2::new((i + 0.5) / n as f32, (jj + 0.5) / n as f32));
                    assert_eq!(u, Vec2::new(xi.0, xi.1));
                }
            }
        }
    }
    for p in SamplePattern::ALL {
        assert_eq!(SamplePattern::parse(p.name()), Some(p));
    }
}
