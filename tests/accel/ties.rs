//! The tie rule: of primitives hit at exactly the same t, every tree, traversal, node and leaf
//! layout and query form reports the one numbered first (`Hit::precedes`), as brute force's
//! loop does, so a ray's hit never depends on the order its traversal meets primitives in.
//! The scenes are made of exact ties: grids whose triangles share edges and corners, and every
//! triangle and sphere listed a second time after the first copies, in reverse order.

use super::bvh::{check, twice};
use crate::testutil::SceneRng;
use glam::Vec3;
use octoray::{Accel, Coherence, Ray, Ray8};
use octoray_intersect::accel::{Aggregate, BruteForce, PrimitiveSet};
use octoray_intersect::kernels::TriangleTest;

/// An n×n grid of quads, two triangles each, from `origin` along `a` and `b`.
fn grid(n: usize, origin: Vec3, a: Vec3, b: Vec3) -> Vec<[Vec3; 3]> {
    let p = |i: usize, j: usize| origin + a * i as f32 + b * j as f32;
    let mut out = Vec::new();
    for i in 0..n {
        for j in 0..n {
            out.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
            out.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
        }
    }
    out
}

/// One copy of the scene: a grid in the plane z = 0 (its boxes flat, entered exactly at the
/// hit's t), a tilted grid, and three spheres.
fn one_copy() -> (Vec<(Vec3, f32)>, Vec<[Vec3; 3]>) {
    let mut tris = grid(6, Vec3::new(-3.0, -3.0, 0.0), Vec3::X, Vec3::Y);
    tris.extend(grid(5, Vec3::new(-2.0, 1.0, 4.0), Vec3::new(0.8, 0.1, 0.3), Vec3::new(-0.2, 0.7, 0.5)));
    let spheres =
        vec![(Vec3::new(2.5, 2.5, 2.0), 0.7), (Vec3::new(-2.5, -2.0, 1.5), 0.5), (Vec3::new(0.0, -2.0, 8.0), 1.0)];
    (spheres, tris)
}

/// Rays from above and below at every triangle's corners, edge midpoints and centre and at the
/// spheres' centres; each one's hit also as the end of a segment (tmax = t: the interval is
/// open, so that hit is excluded) and a little beyond it.
fn rays_at(prims: &PrimitiveSet, spheres: &[(Vec3, f32)], tris: &[[Vec3; 3]], rng: &mut SceneRng) -> Vec<Ray> {
    let mut targets: Vec<Vec3> = spheres.iter().map(|s| s.0).collect();
    for &[a, b, c] in tris {
        targets.extend([a, (a + b) * 0.5, (b + c) * 0.5, (a + b + c) / 3.0]);
    }
    let brute = BruteForce { prims };
    let mut rays = Vec::new();
    for target in targets {
        let side = if rng.chance(0.5) { 12.0 } else { -12.0 };
        let o = rng.vec3(-6.0, 6.0) + Vec3::new(0.0, 0.0, side);
        let ray = Ray::new(o, (target - o).normalize());
        rays.push(ray);
        if let Some(h) = brute.intersect(&ray) {
            rays.extend([Ray { tmax: h.t, ..ray }, Ray { tmax: h.t * 1.001, ..ray }]);
        }
    }
    rays
}

#[test]
fn every_traversal_reports_the_first_numbered_of_primitives_at_one_distance() {
    let (spheres, tris) = one_copy();
    let (s, n) = (spheres.len() as u32, tris.len() as u32);
    let mut rng = SceneRng::new(30);
    for test in [TriangleTest::Watertight, TriangleTest::Moeller] {
        // Spheres are numbered first (0..2s), then the triangles (2s..2s + 2n).
        let prims = PrimitiveSet::from_corners(twice(spheres.clone(), true), twice(tris.clone(), true), test);
        let rays = rays_at(&prims, &spheres, &tris, &mut rng);
        let (mut hits, mut ties) = (0, 0);
        for ray in &rays {
            let Some(h) = BruteForce { prims: &prims }.intersect(ray) else { continue };
            hits += 1;
            let at_t = (0..prims.len() as u32).filter(|&p| prims.intersect(p, ray).is_some_and(|x| x.t == h.t));
            ties += (at_t.count() > 1) as usize;
            // Every hit is on a first copy: its twin, numbered later, is hit at the same t.
            let first_copy = if h.primitive < 2 * s { h.primitive < s } else { h.primitive - 2 * s < n };
            assert!(first_copy, "{test:?}: {ray:?} hit the later twin {}", h.primitive);
        }
        assert!(hits > rays.len() / 2 && ties == hits, "{test:?}: {hits} hits and {ties} ties of {} rays", rays.len());
        // Both BVH presets, the packet tree one ray at a time and as packets (every traversal
        // and coherence), its packed leaves and quantised nodes: brute force's hits, bit for bit.
        check(&prims, &rays).unwrap_or_else(|e| panic!("{test:?}: {e}"));
    }
}

#[test]
fn every_query_form_of_the_api_reports_the_first_geometry_of_coincident_ones() {
    let (spheres, tris) = one_copy();
    let vertices: Vec<[f32; 3]> = tris.iter().flatten().map(|v| v.to_array()).collect();
    let indices: Vec<[u32; 3]> = (0..tris.len() as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    let reversed: Vec<[u32; 3]> = indices.iter().rev().copied().collect();
    let centers: Vec<[f32; 3]> = spheres.iter().map(|s| s.0.to_array()).collect();
    let radii: Vec<f32> = spheres.iter().map(|s| s.1).collect();
    let mut b = Accel::builder();
    // The same triangles and spheres twice, the second copies in reverse order.
    assert_eq!(b.triangles(&vertices, &indices).unwrap(), 0);
    assert_eq!(b.spheres(&centers, &radii).unwrap(), 1);
    assert_eq!(b.triangles(&vertices, &reversed).unwrap(), 2);
    let rev_centers: Vec<[f32; 3]> = centers.iter().rev().copied().collect();
    let rev_radii: Vec<f32> = radii.iter().rev().copied().collect();
    assert_eq!(b.spheres(&rev_centers, &rev_radii).unwrap(), 3);
    let accel = b.build();
    // The first copies alone, for the answers.
    let mut one = Accel::builder();
    one.triangles(&vertices, &indices).unwrap();
    one.spheres(&centers, &radii).unwrap();
    let one = one.build();
    let prims = PrimitiveSet::from_corners(spheres.clone(), tris.clone(), TriangleTest::Watertight);
    let rays = rays_at(&prims, &spheres, &tris, &mut SceneRng::new(31));
    let name =
        |h: Option<octoray::Hit>| h.map(|h| (h.t.to_bits(), h.u.to_bits(), h.v.to_bits(), h.geometry, h.primitive));
    let want: Vec<_> = rays.iter().map(|r| name(one.intersect1(r))).collect();
    assert!(want.iter().filter(|w| w.is_some()).count() > rays.len() / 2);
    for (r, w) in rays.iter().zip(&want) {
        assert_eq!(name(accel.intersect1(r)), *w, "intersect1 {r:?}");
    }
    for coherence in [Coherence::Auto, Coherence::Coherent, Coherence::Incoherent, Coherence::Scattered] {
        for (chunk, want) in rays.chunks(8).zip(want.chunks(8)) {
            let hits = accel.intersect8(&Ray8::from_rays(chunk), 0xff, coherence);
            for (lane, w) in want.iter().enumerate() {
                assert_eq!(name(hits.lane(lane)), *w, "intersect8 {coherence:?} lane {lane} of {chunk:?}");
            }
        }
        let mut hits = vec![None; rays.len()];
        accel.intersect_stream(&rays, &mut hits, coherence);
        assert_eq!(hits.into_iter().map(name).collect::<Vec<_>>(), want, "intersect_stream {coherence:?}");
    }
}

/// A tree of one 8-wide node traces even scattered packets together (`Coherence::Auto`), its
/// leaves met in the lead lane's order rather than each lane's own: each lane still reports
/// brute force's hit, the first numbered of primitives at one distance, and its occlusion.
#[test]
fn a_one_node_tree_traces_scattered_packets_together_with_brute_forces_hits() {
    use octoray_intersect::accel::PacketBvh;
    use octoray_intersect::geometry::{Hit, Hit8};
    let tris = grid(2, Vec3::new(-1.0, -1.0, 0.0), Vec3::X, Vec3::Y);
    let spheres = vec![(Vec3::new(0.5, 0.5, 1.5), 0.6), (Vec3::new(-0.8, 0.4, -1.2), 0.4)];
    let prims =
        PrimitiveSet::from_corners(twice(spheres.clone(), true), twice(tris.clone(), true), TriangleTest::Watertight);
    let pbvh = PacketBvh::build(&prims);
    assert_eq!(pbvh.bvh8().node_count(), 1, "the scene is meant to make one node");
    let rays = rays_at(&prims, &spheres, &tris, &mut SceneRng::new(32));
    let brute = BruteForce { prims: &prims };
    let (mut scattered, mut hit_lanes) = (0, 0);
    for chunk in rays.chunks(8) {
        let mut packet = Ray8::from_rays(chunk);
        scattered += PacketBvh::bundle(&packet).is_none() as u32;
        let mut hits = Hit8::default();
        pbvh.intersect8(&mut packet, &mut hits, Coherence::Auto);
        let occluded = pbvh.occluded8(&mut Ray8::from_rays(chunk), Coherence::Auto);
        for (lane, ray) in chunk.iter().enumerate() {
            let a = hits.mask.to_bitmask() & (1 << lane) != 0;
            let got = a.then(|| {
                let (t, u, v) = (packet.tmax.as_array()[lane], hits.u.as_array()[lane], hits.v.as_array()[lane]);
                Hit::new(t, u, v, hits.primitive[lane])
            });
            super::bvh::same_hit(&prims, ray, got, brute.intersect(ray)).unwrap_or_else(|e| panic!("lane {lane}: {e}"));
            assert_eq!(occluded & (1 << lane) != 0, brute.occluded(ray), "occluded8, lane {lane} of {chunk:?}");
            hit_lanes += a as u32;
        }
    }
    let packets = rays.len().div_ceil(8) as u32;
    assert!(
        scattered * 2 > packets && hit_lanes * 2 > rays.len() as u32,
        "{scattered} of {packets} packets scattered, {hit_lanes} hits"
    );
}
