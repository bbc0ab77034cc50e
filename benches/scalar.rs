//! Scalar reference kernels and traversal: the baseline the packet engine is measured against.
//!
//! cargo bench --bench scalar

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use octoray::engine::ScenePrimitiveSet;
use octoray::formats::load_scene;
use octoray_intersect::accel::{Aggregate, Bvh, PrimitiveSet};
use octoray_intersect::geometry::offset::offset_ray_origin_fixed;
use octoray_intersect::geometry::{Ray, offset_ray_origin};
use octoray_intersect::kernels::sphere::intersect_sphere;
use octoray_intersect::kernels::triangle_moeller::intersect_triangle;
use std::hint::black_box;
use std::path::Path;

fn rays(n: usize) -> Vec<Ray> {
    // A fan of rays from (0, 0, -5) towards the unit square around the origin.
    (0..n)
        .map(|i| {
            let x = (i % 97) as f32 / 48.0 - 1.0;
            let y = (i / 97 % 89) as f32 / 44.0 - 1.0;
            Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::new(x, y, 5.0).normalize())
        })
        .collect()
}

fn kernels(c: &mut Criterion) {
    let rs = rays(64);
    let mut g = c.benchmark_group("scalar_kernels");
    // 8 rays × 8 primitives = 64 tests per iteration, as the packet microbenchmark does.
    g.throughput(Throughput::Elements(64));
    let spheres: Vec<(Vec3, f32)> = (0..8).map(|i| (Vec3::new(i as f32 * 0.2 - 0.7, 0.0, 0.0), 0.3)).collect();
    g.bench_function("8 rays x 8 spheres", |b| {
        b.iter(|| {
            let mut hits = 0;
            for r in &rs[..8] {
                for &(c, rad) in &spheres {
                    hits += intersect_sphere(black_box(r), 0, c, rad).map(|h| h.t).is_some() as u32;
                }
            }
            hits
        })
    });
    let tris: Vec<[Vec3; 3]> = (0..8)
        .map(|i| {
            let x = i as f32 * 0.25 - 1.0;
            [Vec3::new(x, -1.0, 0.0), Vec3::new(x + 0.5, -1.0, 0.0), Vec3::new(x, 1.0, 0.0)]
        })
        .collect();
    g.bench_function("8 rays x 8 triangles", |b| {
        b.iter(|| {
            let mut hits = 0;
            for r in &rs[..8] {
                for t in &tris {
                    hits += intersect_triangle(black_box(r), 0, t[0], t[1] - t[0], t[2] - t[0]).is_some() as u32;
                }
            }
            hits
        })
    });
    g.finish();
}

fn traversal(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sphereflake.nff");
    let scene = load_scene(&path).expect("sphereflake loads");
    let prims = PrimitiveSet::<f32>::from_scene(&scene);
    let frame = scene.camera.frame();
    let (w, h) = (200u32, 150u32);
    let rays: Vec<Ray> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            let d = frame.forward + frame.right * (2.0 * x / w as f32 - 1.0) + frame.up * (1.0 - 2.0 * y / h as f32);
            Ray::new(frame.eye, d.normalize())
        })
        .collect();
    let mut g = c.benchmark_group("scalar_traversal");
    g.throughput(Throughput::Elements(rays.len() as u64));
    g.bench_function("bvh build sphereflake", |b| b.iter(|| Bvh::build(black_box(&prims)).nodes.len()));
    let bvh = Bvh::build(&prims);
    g.bench_function("sphereflake primary closest hit", |b| {
        b.iter(|| rays.iter().filter(|r| bvh.intersect(r).is_some()).count())
    });
    g.finish();
}

/// The cost of the self-intersection offset: Wächter–Binder (integer ULP steps, a branch per
/// coordinate) against a fixed epsilon along the normal (PERF.md section 7).
fn offsets(c: &mut Criterion) {
    let pts: Vec<(Vec3, Vec3)> = (0..1024)
        .map(|i| {
            let t = i as f32 * 0.37;
            let p = Vec3::new(t.sin() * 3.0, (t * 0.7).cos() * 0.01, t * 0.01 - 4.0);
            (p, Vec3::new(t.cos(), 0.5, t.sin()).normalize())
        })
        .collect();
    let mut g = c.benchmark_group("offset");
    g.throughput(Throughput::Elements(pts.len() as u64));
    g.bench_function("error bound f32", |b| {
        b.iter(|| {
            pts.iter().fold(Vec3::ZERO, |acc, &(p, n)| acc + offset_ray_origin(black_box(p), p.abs() * 2.4e-7, n))
        })
    });
    g.bench_function("fixed epsilon f32", |b| {
        b.iter(|| pts.iter().fold(Vec3::ZERO, |acc, &(p, n)| acc + offset_ray_origin_fixed(black_box(p), n, 1e-4)))
    });
    g.finish();
}

criterion_group!(benches, kernels, traversal, offsets);
criterion_main!(benches);
