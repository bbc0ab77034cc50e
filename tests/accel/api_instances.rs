//! `AccelBuilder::instance`: built structures placed under transforms answer every query form
//! as brute force does over each placement in its object space (the ray moved by the
//! placement's own transform), ties at equal t to the earlier placement; hits name the
//! instance's geometry and the primitive's number in the structure placed.

use crate::testutil::SceneRng;
use octoray::glam::Vec3;
use octoray::{Accel, Coherence, GeometryKind, Ray, Ray8};
use octoray_intersect::accel::instances::Transform;
use octoray_intersect::kernels::sphere::intersect_sphere;
use octoray_intersect::kernels::triangle_watertight::intersect_triangle_watertight;
use std::sync::Arc;

type Mesh = (Vec<[f32; 3]>, Vec<[u32; 3]>);

fn mesh(rng: &mut SceneRng, n: usize) -> Mesh {
    let v: Vec<[f32; 3]> = (0..3 * n).map(|_| rng.vec3(-2.0, 2.0).to_array()).collect();
    (v, (0..n as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect())
}

/// The closest (t, primitive) of `ray` over spheres (numbered first) and a mesh.
fn brute(ray: &Ray, centers: &[[f32; 3]], radii: &[f32], (v, idx): &Mesh) -> Option<(f32, u32)> {
    let mut best: Option<(f32, u32)> = None;
    let mut keep = |t: f32, p: u32| {
        if best.is_none_or(|b| t < b.0) {
            best = Some((t, p));
        }
    };
    for (p, (c, r)) in centers.iter().zip(radii).enumerate() {
        if let Some(h) = intersect_sphere(ray, 0, Vec3::from_array(*c), *r) {
            keep(h.t, p as u32);
        }
    }
    for (p, tri) in idx.iter().enumerate() {
        let [a, b, c] = tri.map(|i| Vec3::from_array(v[i as usize]));
        if let Some(h) = intersect_triangle_watertight(ray, 0, a, b, c) {
            keep(h.t, (centers.len() + p) as u32);
        }
    }
    best
}

#[test]
fn instances_answer_as_brute_force_in_each_placements_space() {
    let mut rng = SceneRng::new(34);
    let (m0, own) = (mesh(&mut rng, 30), mesh(&mut rng, 12));
    let centers: Vec<[f32; 3]> = (0..10).map(|_| rng.vec3(-2.0, 2.0).to_array()).collect();
    let radii: Vec<f32> = (0..10).map(|_| rng.range(0.05, 0.4)).collect();
    let mut b = Accel::builder();
    b.spheres(&centers, &radii).unwrap();
    b.triangles(&m0.0, &m0.1).unwrap();
    let shared = Arc::new(b.build());
    let rot = |a: f32| [a.cos(), 0.0, a.sin()];
    let t1 = Transform::from_rows([
        [rot(0.7)[0], 0.0, rot(0.7)[2], 3.0],
        [0.0, 1.0, 0.0, 0.5],
        [-rot(0.7)[2], 0.0, rot(0.7)[0], 0.0],
    ])
    .unwrap();
    let t2 = Transform::from_rows([[-0.6, 0.2, 0.0, -3.0], [0.0, 1.4, 0.0, 0.0], [0.1, 0.0, 0.8, 1.0]]).unwrap();
    let mut b = Accel::builder();
    let gi1 = b.instance(&shared, t1).unwrap();
    let go = b.triangles(&own.0, &own.1).unwrap();
    let gi2 = b.instance(&shared, t2).unwrap();
    let gi3 = b.instance(&shared, Transform::IDENTITY).unwrap();
    assert_eq!((gi1, go, gi2, gi3), (0, 1, 2, 3));
    let accel = b.build();
    assert!(accel.has_instances());
    assert_eq!(accel.geometry_kind(0), Some(GeometryKind::Instance));
    assert_eq!(accel.geometry_kind(1), Some(GeometryKind::Triangles));
    assert_eq!(accel.primitive_count(), 12 + 3 * 40);
    assert_eq!(shared.locate(12), (1, 2), "the shared structure's primitive 12 is its triangle 2");
    let rays: Vec<Ray> = (0..512)
        .map(|k| {
            let o = rng.vec3(-8.0, 8.0);
            let d = if k % 2 == 0 { rng.vec3(-3.0, 3.0) - o } else { rng.vec3(-1.0, 1.0) };
            Ray::new(o, d.normalize())
        })
        .collect();
    // Placements in the top level's order: the own geometries first, then the instances.
    let want: Vec<Option<(f32, u32, u32)>> = rays
        .iter()
        .map(|r| {
            let mut best = brute(r, &[], &[], &own).map(|(t, p)| (t, go, p));
            for (g, tr) in [(gi1, t1), (gi2, t2), (gi3, Transform::IDENTITY)] {
                let q = if tr.is_identity() { *r } else { tr.ray_to_object(r) };
                if let Some((t, p)) = brute(&q, &centers, &radii, &m0)
                    && best.is_none_or(|b| t < b.0)
                {
                    best = Some((t, g, p));
                }
            }
            best
        })
        .collect();
    let name = |h: Option<octoray::Hit>| h.map(|h| (h.t, h.geometry, h.primitive));
    assert!(want.iter().filter(|w| w.is_some_and(|w| w.1 != go)).count() > 50, "rays meet the instances");
    for (r, w) in rays.iter().zip(&want) {
        assert_eq!(name(accel.intersect1(r)), *w, "intersect1 {r:?}");
        assert_eq!(accel.occluded1(r), w.is_some(), "occluded1 {r:?}");
    }
    for coherence in [Coherence::Auto, Coherence::Coherent, Coherence::Incoherent, Coherence::Scattered] {
        for (chunk, want) in rays.chunks(8).zip(want.chunks(8)) {
            let r8 = Ray8::from_rays(chunk);
            let hits = accel.intersect8(&r8, 0b1011_0111, coherence);
            let occluded = accel.occluded8(&r8, 0b1011_0111, coherence);
            for (lane, &w) in want.iter().enumerate() {
                let w = if 0b1011_0111 & (1 << lane) != 0 { w } else { None };
                assert_eq!(name(hits.lane(lane)), w, "intersect8 {coherence:?} lane {lane}");
                assert_eq!(occluded & (1 << lane) != 0, w.is_some(), "occluded8 {coherence:?} lane {lane}");
            }
        }
        let mut hits = vec![None; rays.len()];
        accel.intersect_stream(&rays, &mut hits, coherence);
        assert_eq!(hits.into_iter().map(name).collect::<Vec<_>>(), want, "intersect_stream {coherence:?}");
    }
    // Placing a structure that has instances is refused.
    let nested = Arc::new(accel);
    let e = Accel::builder().instance(&nested, Transform::IDENTITY).unwrap_err().to_string();
    assert_eq!(e, "geometry 0: the structure placed has instances itself (instances nest one level deep)");
}
