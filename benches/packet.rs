//! 8 rays against an 8-triangle and an 8-sphere SoA batch (64 tests), beside the scalar loop
//! doing the same 64 tests.
//!
//! cargo bench --bench packet

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use octoray::Ray;
use octoray_intersect::geometry::Hit8;
use octoray_intersect::geometry::Ray8;
use octoray_intersect::kernels::Spheres8;
use octoray_intersect::kernels::Triangles8;
use octoray_intersect::kernels::sphere::intersect_sphere;
use octoray_intersect::kernels::triangle_moeller::TriangleEdges;
use octoray_intersect::kernels::triangle_moeller::intersect_triangle;
use std::hint::black_box;

fn rays() -> Vec<Ray> {
    (0..8)
        .map(|i| {
            let x = (i % 4) as f32 * 0.5 - 0.75;
            let y = (i / 4) as f32 * 0.5 - 0.25;
            Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::new(x, y, 5.0).normalize())
        })
        .collect()
}

fn batches(c: &mut Criterion) {
    let rs = rays();
    let tris: Vec<(u32, TriangleEdges)> = (0..8)
        .map(|i| {
            let x = i as f32 * 0.25 - 1.0;
            let (a, b, c) = (Vec3::new(x, -1.0, i as f32 * 0.1), Vec3::new(x + 0.5, -1.0, 0.0), Vec3::new(x, 1.0, 0.0));
            (i, TriangleEdges { v0: a, e1: b - a, e2: c - a })
        })
        .collect();
    let spheres: Vec<(u32, Vec3, f32)> =
        (0..8).map(|i| (i, Vec3::new(i as f32 * 0.2 - 0.7, 0.0, i as f32 * 0.3), 0.3)).collect();
    let tb = Triangles8::new(&tris);

    let mut g = c.benchmark_group("8 rays x 8 triangles");
    g.throughput(Throughput::Elements(64));
    g.bench_function("packet", |b| {
        b.iter(|| {
            let mut p = Ray8::from_rays(black_box(&rs));
            let mut h = Hit8::default();
            tb.intersect_packet(&mut p, &mut h);
            h.mask.to_bitmask()
        })
    });
    g.bench_function("scalar", |b| {
        b.iter(|| {
            let mut hits = 0u32;
            for r in black_box(&rs) {
                let mut r = *r;
                for (_, t) in &tris {
                    if let Some(h) = intersect_triangle(&r, 0, t.v0, t.e1, t.e2) {
                        r.tmax = h.t;
                        hits += 1;
                    }
                }
            }
            hits
        })
    });
    g.finish();

    sphere_group(c, "8 rays x 8 spheres", &rs, &spheres);
    // The same rays against the spheres moved off their path: every test misses (most of a
    // leaf's tests do), where the 8-wide kernel stops after the discriminant.
    let far: Vec<(u32, Vec3, f32)> = spheres.iter().map(|&(i, c, r)| (i, c + Vec3::new(0.0, 4.0, 0.0), r)).collect();
    sphere_group(c, "8 rays x 8 spheres, all missed", &rs, &far);
}

/// The 8 rays `rs` against `spheres` as one SoA batch, beside the scalar loop.
fn sphere_group(c: &mut Criterion, name: &str, rs: &[Ray], spheres: &[(u32, Vec3, f32)]) {
    let sb = Spheres8::new(spheres);
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(64));
    g.bench_function("packet", |b| {
        b.iter(|| {
            let mut p = Ray8::from_rays(black_box(rs));
            let mut h = Hit8::default();
            sb.intersect_packet(&mut p, &mut h);
            h.mask.to_bitmask()
        })
    });
    g.bench_function("scalar", |b| {
        b.iter(|| {
            let mut hits = 0u32;
            for r in black_box(rs) {
                let mut r = *r;
                for &(_, c, rad) in spheres {
                    if let Some(t) = intersect_sphere(&r, 0, c, rad).map(|h| h.t) {
                        r.tmax = t;
                        hits += 1;
                    }
                }
            }
            hits
        })
    });
    g.finish();
}

criterion_group!(benches, batches);
criterion_main!(benches);
