use super::*;
use crate::accel::{Bvh, PacketBvh, PrimitiveSet};
use crate::geometry::{Ray, Ray8};
use crate::kernels::TriangleTest;
use crate::test_rng::TestRng;
use glam::Vec3;

/// A few triangles and a sphere around the origin.
fn mesh(rng: &mut TestRng) -> PrimitiveSet {
    let corners = (0..40).map(|_| {
        let c = rng.vec3(-1.0, 1.0);
        [c, c + rng.vec3(-0.3, 0.3), c + rng.vec3(-0.3, 0.3)]
    });
    PrimitiveSet::from_corners(vec![(Vec3::new(0.2, 0.1, 0.0), 0.3)], corners.collect(), TriangleTest::Watertight)
}

fn random_transform(rng: &mut TestRng) -> Transform {
    let (a, b) = (rng.range(0.0, std::f32::consts::TAU), rng.range(0.0, std::f32::consts::TAU));
    let s = rng.vec3(0.5, 2.0);
    let (ca, sa, cb, sb) = (a.cos(), a.sin(), b.cos(), b.sin());
    let t = rng.vec3(-6.0, 6.0);
    Transform::from_rows([
        [ca * s.x, -sa * cb * s.y, sa * sb * s.z, t.x],
        [sa * s.x, ca * cb * s.y, -ca * sb * s.z, t.y],
        [0.0, sb * s.y, cb * s.z, t.z],
    ])
    .expect("invertible")
}

fn rays(rng: &mut TestRng, n: usize) -> Vec<Ray> {
    (0..n)
        .map(|_| {
            let o = rng.vec3(-12.0, 12.0) + Vec3::new(0.0, 0.0, 20.0);
            let target = rng.vec3(-7.0, 7.0);
            Ray::new(o, (target - o).normalize())
        })
        .collect()
}

#[test]
fn a_placement_finds_the_hits_of_the_mesh_moved_into_place() {
    let mut rng = TestRng::new(3);
    let set = mesh(&mut rng);
    let placements: Vec<Transform> = (0..12).map(|_| random_transform(&mut rng)).collect();
    let bvh = Bvh::build(&set);
    let tree = InstanceTree::build(
        placements.iter().map(|&transform| Instance { geometry: 0, transform }).collect(),
        &[(0..set.len() as u32).fold(crate::geometry::Aabb::EMPTY, |b, p| b.union(set.bounds(p)))],
    );
    let geoms = [bvh];
    let mut hits = 0;
    for ray in rays(&mut rng, 2000) {
        // The brute-force answer: every placement's own closest hit, the nearest kept.
        let mut want: Option<(f32, u32)> = None;
        for (k, tr) in placements.iter().enumerate() {
            let q = tr.ray_to_object(&ray);
            let h = (0..set.len() as u32).filter_map(|p| set.intersect(p, &q)).min_by(|a, b| a.t.total_cmp(&b.t));
            if let Some(h) = h
                && want.is_none_or(|(t, _)| h.t < t)
            {
                want = Some((h.t, k as u32));
            }
        }
        let got = tree.intersect(&geoms, &ray);
        assert_eq!(got.map(|h| (h.hit.t, h.instance)), want, "{ray:?}");
        assert_eq!(tree.occluded(&geoms, &ray), want.is_some());
        hits += want.is_some() as usize;
    }
    assert!(hits > 200, "only {hits} rays hit");
}

#[test]
fn packets_and_single_rays_agree_bit_for_bit_and_ties_go_to_the_lower_placement() {
    let mut rng = TestRng::new(8);
    let set = mesh(&mut rng);
    let mut placements: Vec<Transform> = (0..20).map(|_| random_transform(&mut rng)).collect();
    // Two identical placements (exact ties everywhere on them), the later one first.
    placements.push(placements[3]);
    placements.swap(3, 20);
    let bounds = [(0..set.len() as u32).fold(crate::geometry::Aabb::EMPTY, |b, p| b.union(set.bounds(p)))];
    let tree =
        InstanceTree::build(placements.iter().map(|&transform| Instance { geometry: 0, transform }).collect(), &bounds);
    let packet = [PacketBvh::build(&set)];
    let scalar = [Bvh::build(&set)];
    let insts = PacketInstances { tree: &tree, geometries: &packet };
    let all = rays(&mut rng, 4000);
    let mut on_twin = 0;
    for chunk in all.chunks(8) {
        let mut p = Ray8::from_rays(chunk);
        let mut h = crate::geometry::Hit8::NONE;
        let mut inst = [u32::MAX; 8];
        insts.intersect8(&mut p, &mut h, &mut inst, crate::accel::Coherence::Auto);
        let occluded = insts.occluded8(&mut Ray8::from_rays(chunk), crate::accel::Coherence::Auto);
        for (l, ray) in chunk.iter().enumerate() {
            let one = tree.intersect(&scalar, ray);
            let lane = (h.mask.to_bitmask() & (1 << l) != 0)
                .then(|| (p.tmax.to_array()[l], h.u.to_array()[l], h.v.to_array()[l], inst[l]));
            assert_eq!(lane, one.map(|o| (o.hit.t, o.hit.u, o.hit.v, o.instance)), "{ray:?}");
            assert_eq!(occluded & (1 << l) != 0, one.is_some());
            let single = tree.intersect(&packet, ray).map(|o| (o.hit.t, o.instance));
            assert_eq!(single, one.map(|o| (o.hit.t, o.instance)));
            assert_ne!(one.map(|o| o.instance), Some(20), "the twin placed later never wins a tie");
            on_twin += (one.map(|o| o.instance) == Some(3)) as usize;
        }
    }
    assert!(on_twin > 10, "only {on_twin} rays met the doubled placement");
}

#[test]
fn the_identity_is_no_transform_and_singular_matrices_are_refused() {
    let id = Transform::from_rows([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]).unwrap();
    assert!(id.is_identity());
    let flat = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]];
    assert!(Transform::from_rows(flat).is_none());
    assert!(Transform::from_rows([[f32::NAN, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]).is_none());
    let m = Transform::from_rows([[2.0, 0.0, 0.0, 1.0], [0.0, 4.0, 0.0, 0.0], [0.0, 0.0, 0.5, -3.0]]).unwrap();
    let p = Vec3::new(1.0, 2.0, 3.0);
    let back = m.ray_to_object(&Ray::new(m.point_to_world::<f32>(p), Vec3::X)).origin;
    assert_eq!(back, p);
}
