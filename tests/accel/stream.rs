//! Ray streams through the 8-wide tree (`PacketBvh::trace_stream`) find each ray's closest hit
//! and occlusion as that ray alone does: random scenes and rays (proptest), empty and full
//! streams, rays starting inside the scene's boxes, rays along an axis (which the stream hands
//! to the guarded single-ray test), and rays whose interval is empty.

use super::bvh::{aimed, ray, same_hit, sphere, triangle};
use crate::testutil::SceneRng;
use glam::Vec3;
use octoray_intersect::accel::bvh8::stream::StreamRays;
use octoray_intersect::accel::config::{LeafLayout, NodeLayout, PacketLayout};
use octoray_intersect::accel::{BuildOptions, PacketBvh, PrimitiveSet};
use octoray_intersect::geometry::Ray;
use octoray_intersect::kernels::TriangleTest;
use proptest::prelude::*;

/// The stream's columns of `rays`.
fn columns(rays: &[Ray]) -> [Vec<f32>; 8] {
    let col = |f: &dyn Fn(&Ray) -> f32| rays.iter().map(f).collect::<Vec<f32>>();
    [
        col(&|r| r.origin.x),
        col(&|r| r.origin.y),
        col(&|r| r.origin.z),
        col(&|r| r.dir.x),
        col(&|r| r.dir.y),
        col(&|r| r.dir.z),
        col(&|r| r.tmin),
        col(&|r| r.tmax),
    ]
}

/// Traces `rays` as one stream, for closest hits and for occlusion, and compares each ray with
/// its single-ray traversal, in the fast layout and the compact one (packed leaves, quantised
/// nodes).
fn check(prims: &PrimitiveSet, rays: &[Ray]) -> Result<(), String> {
    let compact = PacketLayout { leaves: LeafLayout::Packed, nodes: NodeLayout::Quantised, keep_binary: false };
    for layout in [PacketLayout::default(), compact] {
        check_layout(prims, rays, layout).map_err(|e| format!("{layout:?}: {e}"))?;
    }
    Ok(())
}

fn check_layout(prims: &PrimitiveSet, rays: &[Ray], layout: PacketLayout) -> Result<(), String> {
    let bvh = PacketBvh::build_layout(prims, BuildOptions::PACKET, layout);
    let c = columns(rays);
    let stream = StreamRays { origin: [&c[0], &c[1], &c[2]], dir: [&c[3], &c[4], &c[5]], tmin: &c[6], tmax: &c[7] };
    let mut hits = vec![None; rays.len()];
    bvh.trace_stream(&stream, &mut hits, false);
    let mut occluded = vec![None; rays.len()];
    bvh.trace_stream(&stream, &mut occluded, true);
    for (i, ray) in rays.iter().enumerate() {
        same_hit(prims, ray, hits[i], bvh.intersect1(ray)).map_err(|e| format!("ray {i} of the stream: {e}"))?;
        if occluded[i].is_some() != bvh.occluded1(ray) {
            return Err(format!(
                "ray {i} of the stream: occlusion {} alone, {} in the stream",
                bvh.occluded1(ray),
                occluded[i].is_some()
            ));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn a_stream_finds_what_each_ray_finds_alone(
        spheres in prop::collection::vec(sphere(), 0..40),
        triangles in prop::collection::vec(triangle(), 0..200),
        rays in prop::collection::vec(ray(), 0..300),
        watertight in any::<bool>(),
    ) {
        let test = if watertight { TriangleTest::Watertight } else { TriangleTest::Moeller };
        let prims = PrimitiveSet::from_edges(spheres, triangles, test);
        let rays = aimed(&prims, &rays);
        if let Err(e) = check(&prims, &rays) {
            return Err(TestCaseError::fail(e));
        }
    }
}

/// A few thousand random triangles and spheres in a box of side 20.
fn busy_scene(rng: &mut SceneRng) -> PrimitiveSet {
    let spheres = (0..300).map(|_| (rng.vec3(-10.0, 10.0), rng.range(0.05, 0.6))).collect();
    let corners = (0..3000)
        .map(|_| {
            let a = rng.vec3(-10.0, 10.0);
            [a, a + rng.vec3(-0.8, 0.8), a + rng.vec3(-0.8, 0.8)]
        })
        .collect();
    PrimitiveSet::from_corners(spheres, corners, TriangleTest::Watertight)
}

#[test]
fn empty_and_full_streams_and_rays_inside_the_boxes() {
    let mut rng = SceneRng::new(23);
    let prims = busy_scene(&mut rng);
    check(&prims, &[]).unwrap();
    // 4096 rays starting inside the scene (inside most of the tree's boxes), all directions.
    let inside: Vec<Ray> =
        (0..4096).map(|_| Ray::new(rng.vec3(-9.0, 9.0), rng.vec3(-1.0, 1.0).normalize_or(Vec3::X))).collect();
    check(&prims, &inside).unwrap();
    // Rays along an axis, from inside and outside; empty and reversed intervals; one ray alone.
    let mut odd: Vec<Ray> = (0..64)
        .map(|i| {
            let mut d = Vec3::ZERO;
            d[i % 3] = if i % 2 == 0 { 1.0 } else { -1.0 };
            Ray::new(rng.vec3(-12.0, 12.0), d)
        })
        .collect();
    odd.extend((0..32).map(|i| Ray { tmin: 3.0, tmax: [3.0, 1.0][i % 2], ..Ray::new(rng.vec3(-9.0, 9.0), Vec3::Y) }));
    check(&prims, &odd).unwrap();
    check(&prims, &odd[..1]).unwrap();
    // No primitive at all.
    check(&PrimitiveSet::default(), &inside[..100]).unwrap();
}
