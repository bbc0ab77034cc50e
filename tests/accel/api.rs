//! The library's intersection API (`octoray::Accel`): hits name their geometry and primitive,
//! every query form (one ray, 8 rays, streams; each coherence hint) gives the same answers as
//! brute force over the same buffers, and bad buffers are errors naming what is wrong.

use crate::testutil::SceneRng;
use octoray::glam::Vec3;
use octoray::{Accel, BuildQuality, Coherence, GeometryKind, Ray, Ray8};
use octoray_intersect::kernels::sphere::intersect_sphere;
use octoray_intersect::kernels::triangle_watertight::intersect_triangle_watertight;

/// A triangle mesh's vertex and index buffers.
type Mesh = (Vec<[f32; 3]>, Vec<[u32; 3]>);
/// A mesh as the brute force reads it: vertices, indices and its geometry number.
type MeshRef<'a> = (&'a [[f32; 3]], &'a [[u32; 3]], u32);

/// Two triangle meshes, and sphere centres and radii, placed at random in a box.
fn buffers(rng: &mut SceneRng) -> (Mesh, Mesh, Vec<[f32; 3]>, Vec<f32>) {
    let mut mesh = |n: usize| {
        let v: Vec<[f32; 3]> = (0..3 * n).map(|_| rng.vec3(-4.0, 4.0).to_array()).collect();
        let i: Vec<[u32; 3]> = (0..n as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
        (v, i)
    };
    let (m0, m1) = (mesh(40), mesh(25));
    let centers: Vec<[f32; 3]> = (0..30).map(|_| rng.vec3(-4.0, 4.0).to_array()).collect();
    let radii: Vec<f32> = (0..30).map(|_| rng.range(0.05, 0.6)).collect();
    (m0, m1, centers, radii)
}

/// The closest hit by testing every primitive: (t, geometry, primitive).
fn brute(ray: &Ray, meshes: &[MeshRef], spheres: (&[[f32; 3]], &[f32], u32)) -> Option<(f32, u32, u32)> {
    let mut best: Option<(f32, u32, u32)> = None;
    let mut keep = |t: f32, g: u32, p: u32| {
        if best.is_none_or(|b| t < b.0) {
            best = Some((t, g, p));
        }
    };
    for &(v, idx, g) in meshes {
        for (p, tri) in idx.iter().enumerate() {
            let [a, b, c] = tri.map(|i| Vec3::from_array(v[i as usize]));
            if let Some(h) = intersect_triangle_watertight(ray, 0, a, b, c) {
                keep(h.t, g, p as u32);
            }
        }
    }
    let (centers, radii, g) = spheres;
    for (p, (c, r)) in centers.iter().zip(radii).enumerate() {
        if let Some(t) = intersect_sphere(ray, 0, Vec3::from_array(*c), *r).map(|h| h.t) {
            keep(t, g, p as u32);
        }
    }
    best
}

#[test]
fn every_query_form_names_the_brute_force_hit() {
    let mut rng = SceneRng::new(7);
    let ((v0, i0), (v1, i1), centers, radii) = buffers(&mut rng);
    for quality in [BuildQuality::Fast, BuildQuality::Medium, BuildQuality::High] {
        let mut b = Accel::builder().quality(quality);
        let g0 = b.triangles(&v0, &i0).unwrap();
        let gs = b.spheres(&centers, &radii).unwrap();
        let g1 = b.triangles(&v1, &i1).unwrap();
        assert_eq!((g0, gs, g1), (0, 1, 2));
        let accel = b.build();
        assert_eq!(accel.geometry_count(), 3);
        assert_eq!(accel.primitive_count(), 40 + 25 + 30);
        assert_eq!(accel.geometry_kind(1), Some(GeometryKind::Spheres));
        assert_eq!(accel.geometry_kind(3), None);
        let rays: Vec<Ray> = (0..256)
            .map(|k| {
                let o = rng.vec3(-6.0, 6.0);
                // Half the rays aim into the box, half anywhere.
                let d = if k % 2 == 0 { rng.vec3(-2.0, 2.0) - o } else { rng.vec3(-1.0, 1.0) };
                Ray::new(o, d.normalize())
            })
            .collect();
        let want: Vec<Option<(f32, u32, u32)>> =
            rays.iter().map(|r| brute(r, &[(&v0, &i0, g0), (&v1, &i1, g1)], (&centers, &radii, gs))).collect();
        let name = |h: Option<octoray::Hit>| h.map(|h| (h.t, h.geometry, h.primitive));
        for (r, w) in rays.iter().zip(&want) {
            assert_eq!(name(accel.intersect1(r)), *w, "intersect1 {r:?}");
            assert_eq!(accel.occluded1(r), w.is_some(), "occluded1 {r:?}");
        }
        for coherence in [Coherence::Auto, Coherence::Coherent, Coherence::Incoherent, Coherence::Scattered] {
            for (chunk, want) in rays.chunks(8).zip(want.chunks(8)) {
                let r8 = Ray8::from_rays(chunk);
                // Every other lane valid: the others report nothing.
                let hits = accel.intersect8(&r8, 0b0101_0101, coherence);
                let occluded = accel.occluded8(&r8, 0b0101_0101, coherence);
                for (lane, &want) in want.iter().enumerate() {
                    let w = if lane % 2 == 0 { want } else { None };
                    assert_eq!(name(hits.lane(lane)), w, "intersect8 {coherence:?} lane {lane}");
                    assert_eq!(occluded & (1 << lane) != 0, w.is_some(), "occluded8 {coherence:?} lane {lane}");
                }
            }
            // 253 rays: 31 packets of 8 (made by one transpose) and a last one of 5.
            let (rays, want) = (&rays[..rays.len() - 3], &want[..want.len() - 3]);
            let mut hits = vec![None; rays.len()];
            let mut occluded = vec![false; rays.len()];
            accel.intersect_stream(rays, &mut hits, coherence);
            accel.occluded_stream(rays, &mut occluded, coherence);
            assert_eq!(hits.into_iter().map(name).collect::<Vec<_>>(), want, "intersect_stream {coherence:?}");
            assert_eq!(occluded, want.iter().map(Option::is_some).collect::<Vec<_>>(), "occluded_stream {coherence:?}");
        }
    }
}

#[test]
fn ray8_lanes_round_trip_and_an_empty_structure_hits_nothing() {
    let r = Ray::segment(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 1.0, 0.0), 9.0);
    let mut r8 = Ray8::default();
    r8.set(5, &r);
    assert_eq!(r8.lane(5), r);
    let empty = Accel::builder().build();
    assert_eq!(empty.primitive_count(), 0);
    assert_eq!(empty.intersect1(&r), None);
    assert_eq!(empty.intersect8(&r8, 0xff, Coherence::Auto).lanes(), 0);
    assert_eq!(empty.occluded8(&r8, 0xff, Coherence::Auto), 0);
}

#[test]
fn bad_buffers_are_errors_naming_the_geometry_and_element() {
    let mut b = Accel::builder();
    let msg = |r: Result<u32, octoray::BuildError>| r.unwrap_err().to_string();
    let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    assert_eq!(
        msg(b.triangles(&v, &[[0, 1, 2], [0, 1, 3]])),
        "geometry 0: triangle 1 names vertex 3 of 3 (indices start at 0)"
    );
    assert_eq!(msg(b.triangles(&[[0.0, f32::NAN, 0.0]], &[])), "geometry 0: vertex 0 is not finite: [0.0, NaN, 0.0]");
    assert_eq!(msg(b.spheres(&[[0.0; 3]; 2], &[1.0])), "geometry 0: 2 centres but 1 radii (one radius per sphere)");
    assert_eq!(
        msg(b.spheres(&[[0.0; 3]], &[-1.0])),
        "geometry 0: sphere 0 needs a finite centre and a positive finite radius, found [0.0, 0.0, 0.0], -1"
    );
    // Nothing was added by the failed calls: the next geometry is still number 0.
    assert_eq!(b.triangles(&v, &[[0, 1, 2]]).unwrap(), 0);
}
