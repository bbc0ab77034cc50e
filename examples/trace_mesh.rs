//! Builds an acceleration structure over a triangle mesh and a sphere, traces a packet of 8
//! rays and a stream of 64, and prints the hits: `cargo run --release --example trace_mesh`.

use octoray::glam::Vec3;
use octoray::{Accel, BuildQuality, Coherence, Ray, Ray8};

fn main() -> octoray::Result<()> {
    // A 16×16 grid of quads in the z = 0 plane, two triangles each.
    let n = 16u32;
    let vertices: Vec<[f32; 3]> = (0..=n * (n + 1) + n)
        .map(|k| [(k % (n + 1)) as f32 / n as f32, (k / (n + 1)) as f32 / n as f32, 0.0])
        .collect();
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let quad = |q: u32| {
        let (i, j) = (q % n, q / n);
        [[at(i, j), at(i + 1, j), at(i + 1, j + 1)], [at(i, j), at(i + 1, j + 1), at(i, j + 1)]]
    };
    let indices: Vec<[u32; 3]> = (0..n * n).flat_map(quad).collect();

    let mut builder = Accel::builder().quality(BuildQuality::High);
    let grid = builder.triangles(&vertices, &indices)?;
    let ball = builder.spheres(&[[0.5, 0.5, 0.5]], &[0.25])?;
    let accel = builder.build();
    let (prims, bytes) = (accel.primitive_count(), accel.memory_bytes());
    println!("{prims} primitives in {} geometries, {bytes} bytes", accel.geometry_count());

    // A packet: 8 parallel rays straight down, across the middle of the grid.
    let down = Vec3::new(0.0, 0.0, -1.0);
    let rays: Vec<Ray> = (0..8).map(|k| Ray::new(Vec3::new(0.05 + 0.12 * k as f32, 0.53, 2.0), down)).collect();
    let hits = accel.intersect8(&Ray8::from_rays(&rays), 0xff, Coherence::Coherent);
    for lane in 0..8 {
        match hits.lane(lane) {
            Some(h) if h.geometry == ball => println!("lane {lane}: the ball at t = {:.4}", h.t),
            Some(h) => println!("lane {lane}: triangle {} at t = {:.4}, u {:.3}, v {:.3}", h.primitive, h.t, h.u, h.v),
            None => println!("lane {lane}: nothing"),
        }
    }

    // A stream: 64 rays from one point in all directions; how many hit, and what.
    let eye = Vec3::new(0.5, 0.5, 1.5);
    let dir = |k: u32| {
        let (a, b) = (k as f32 * 0.7, k as f32 * 0.37);
        Vec3::new(a.cos() * b.sin(), a.sin() * b.sin(), -b.cos().abs()).normalize()
    };
    let stream: Vec<Ray> = (0..64).map(|k| Ray::new(eye, dir(k))).collect();
    let mut found = vec![None; stream.len()];
    accel.intersect_stream(&stream, &mut found, Coherence::Incoherent);
    let on = |g: u32| found.iter().flatten().filter(|h| h.geometry == g).count();
    println!("stream of {}: {} rays hit the grid, {} the ball", stream.len(), on(grid), on(ball));
    Ok(())
}
