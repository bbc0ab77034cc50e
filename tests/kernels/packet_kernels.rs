//! Packet kernels equal the scalar kernels lane for lane, bit for bit: random rays, inactive
//! lanes, tmax clipping, grazing and axis-parallel rays.

use glam::Vec3;
use octoray::Ray;
use octoray_intersect::geometry::Hit8;
use octoray_intersect::geometry::Ray8;
use octoray_intersect::kernels::Spheres8;
use octoray_intersect::kernels::Triangles8;
use octoray_intersect::kernels::sphere::intersect_sphere;
use octoray_intersect::kernels::triangle_moeller::TriangleEdges;
use octoray_intersect::kernels::triangle_moeller::intersect_triangle;
use octoray_intersect::kernels::triangle_watertight::intersect_triangle_watertight;
use proptest::prelude::*;

fn v3() -> impl Strategy<Value = Vec3> {
    (-4.0f32..4.0, -4.0f32..4.0, -4.0f32..4.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// Directions that include exact axis-parallel ones (zero components, infinite reciprocals).
fn dir() -> impl Strategy<Value = Vec3> {
    prop_oneof![
        3 => v3().prop_filter("non-zero", |d| d.length() > 1e-3).prop_map(|d| d.normalize()),
        1 => (0usize..6).prop_map(|i| [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z][i]),
    ]
}

fn ray() -> impl Strategy<Value = Ray> {
    (v3(), dir(), prop_oneof![Just(f32::INFINITY), 0.1f32..8.0]).prop_map(|(o, d, tmax)| Ray {
        origin: o,
        dir: d,
        tmin: 0.0,
        tmax,
    })
}

/// Scalar closest hit over a list, as the batch loop visits it (in order, tmax shrinking to
/// one float beyond the best hit): of equal t, the lowest id (`ids`) wins, the tie rule.
fn scalar_closest<F: Fn(&Ray, usize) -> Option<(f32, f32, f32)>>(
    r: &Ray,
    ids: &[u32],
    f: F,
) -> Option<(usize, f32, f32, f32)> {
    let mut r = *r;
    let mut best: Option<(usize, f32, f32, f32)> = None;
    for i in 0..ids.len() {
        if let Some((t, u, v)) = f(&r, i)
            && best.is_none_or(|b| t < b.1 || (t == b.1 && ids[i] < ids[b.0]))
        {
            r.tmax = t.next_up();
            best = Some((i, t, u, v));
        }
    }
    best
}

fn check_lanes(rays: &[Ray], packet: &Ray8, hits: &Hit8, expect: &[Option<(usize, f32, f32, f32)>], ids: &[u32]) {
    let hit_bits = hits.mask.to_bitmask();
    for lane in 0..8 {
        if lane >= rays.len() {
            assert_eq!(hit_bits & (1 << lane), 0, "inactive lane {lane} reported a hit");
            continue;
        }
        match expect[lane] {
            None => {
                assert_eq!(hit_bits & (1 << lane), 0, "lane {lane}: packet hit, scalar missed");
                assert_eq!(packet.tmax.as_array()[lane].to_bits(), rays[lane].tmax.to_bits());
            }
            Some((i, t, u, v)) => {
                assert_ne!(hit_bits & (1 << lane), 0, "lane {lane}: scalar hit, packet missed");
                assert_eq!(hits.primitive[lane], ids[i], "lane {lane}: primitive");
                assert_eq!(hits.t.as_array()[lane].to_bits(), t.to_bits(), "lane {lane}: t");
                // The lane goes on to the search limit: beyond t by at most the margin.
                let limit = packet.tmax.as_array()[lane];
                let most = (t + t.abs() * octoray_intersect::geometry::hit::SEARCH_MARGIN).next_up();
                assert!(t < limit && limit <= most, "lane {lane}: tmax {limit} for a hit at {t}");
                assert_eq!(hits.u.as_array()[lane].to_bits(), u.to_bits(), "lane {lane}: u");
                assert_eq!(hits.v.as_array()[lane].to_bits(), v.to_bits(), "lane {lane}: v");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn triangle_batch_equals_scalar(rays in prop::collection::vec(ray(), 1..=8), tris in prop::collection::vec((v3(), v3(), v3()), 1..=8)) {
        let edges: Vec<(u32, TriangleEdges)> = tris.iter().enumerate()
            .map(|(i, &(a, b, c))| (100 + i as u32, TriangleEdges { v0: a, e1: b - a, e2: c - a })).collect();
        let batch = Triangles8::new(&edges);
        let mut packet = Ray8::from_rays(&rays);
        let mut hits = Hit8::default();
        batch.intersect_packet(&mut packet, &mut hits);
        let ids: Vec<u32> = edges.iter().map(|e| e.0).collect();
        let expect: Vec<_> = rays.iter().map(|r| scalar_closest(r, &ids, |r, i| {
            let e = &edges[i].1;
            intersect_triangle(r, 0, e.v0, e.e1, e.e2).map(|h| (h.t, h.u, h.v))
        })).collect();
        check_lanes(&rays, &packet, &hits, &expect, &ids);
        let mut occ = octoray_intersect::simd::f32x8::ZERO;
        batch.occluded_packet(&Ray8::from_rays(&rays), &mut occ);
        for (lane, e) in expect.iter().enumerate() {
            prop_assert_eq!(occ.to_bitmask() & (1 << lane) != 0, e.is_some());
        }
    }

    /// The watertight batch, with some rays aimed exactly at a vertex or an edge midpoint of
    /// the batch (where the f32 edge functions can come out exactly 0 and the f64 fallback
    /// runs for those lanes only) and packets of one ray broadcast (the shared-axis path).
    #[test]
    fn watertight_batch_equals_scalar(
        rays in prop::collection::vec((ray(), 0usize..24), 1..=8),
        tris in prop::collection::vec((v3(), v3(), v3()), 1..=8),
        broadcast in any::<bool>(),
    ) {
        let corners: Vec<(u32, [Vec3; 3])> =
            tris.iter().enumerate().map(|(i, &(a, b, c))| (100 + i as u32, [a, b, c])).collect();
        let mut rays: Vec<Ray> = rays.iter().map(|&(r, k)| {
            // k < 8: aimed at a vertex; 8..16: at an edge midpoint; else as drawn.
            let [a, b, c] = corners[k % corners.len()].1;
            let target = match k / 8 { 0 => [a, b, c][k % 3], 1 => ([a, b, c][k % 3] + [b, c, a][k % 3]) * 0.5, _ => return r };
            let d = target - r.origin;
            if d.length() < 1e-3 { r } else { Ray { dir: d.normalize(), ..r } }
        }).collect();
        if broadcast {
            rays = vec![rays[0]; 8];
        }
        let batch = Triangles8::new_watertight(&corners);
        let mut packet = Ray8::from_rays(&rays);
        let mut hits = Hit8::default();
        batch.intersect_packet(&mut packet, &mut hits);
        let ids: Vec<u32> = corners.iter().map(|e| e.0).collect();
        let expect: Vec<_> = rays.iter().map(|r| scalar_closest(r, &ids, |r, i| {
            let [a, b, c] = corners[i].1;
            intersect_triangle_watertight(r, 0, a, b, c).map(|h| (h.t, h.u, h.v))
        })).collect();
        check_lanes(&rays, &packet, &hits, &expect, &ids);
        let mut occ = octoray_intersect::simd::f32x8::ZERO;
        batch.occluded_packet(&Ray8::from_rays(&rays), &mut occ);
        for (lane, e) in expect.iter().enumerate() {
            prop_assert_eq!(occ.to_bitmask() & (1 << lane) != 0, e.is_some());
        }
    }

    #[test]
    fn sphere_batch_equals_scalar(rays in prop::collection::vec(ray(), 1..=8), spheres in prop::collection::vec((v3(), 0.01f32..2.0), 1..=8)) {
        let list: Vec<(u32, Vec3, f32)> = spheres.iter().enumerate().map(|(i, &(c, r))| (20 - i as u32, c, r)).collect();
        let batch = Spheres8::new(&list);
        let mut packet = Ray8::from_rays(&rays);
        let mut hits = Hit8::default();
        batch.intersect_packet(&mut packet, &mut hits);
        let ids: Vec<u32> = list.iter().map(|s| s.0).collect();
        let expect: Vec<_> = rays.iter().map(|r| scalar_closest(r, &ids, |r, i| {
            intersect_sphere(r, 0, list[i].1, list[i].2).map(|h| h.t).map(|t| (t, 0.0, 0.0))
        })).collect();
        check_lanes(&rays, &packet, &hits, &expect, &ids);
    }
}

#[test]
fn grazing_edges_and_origins_on_surfaces_agree() {
    // Rays aimed exactly at a triangle's vertices and edge midpoints, and rays starting on a
    // sphere's surface and at its centre: the cases where rounding decides.
    let (a, b, c) = (Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0));
    let e = TriangleEdges { v0: a, e1: b - a, e2: c - a };
    let targets = [a, b, c, (a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5, (a + b + c) / 3.0, Vec3::new(0.0, -1.0, 0.0)];
    let eye = Vec3::new(0.3, 0.2, -3.0);
    let rays: Vec<Ray> = targets.iter().map(|&t| Ray::new(eye, (t - eye).normalize())).collect();
    let mut packet = Ray8::from_rays(&rays);
    let mut hits = Hit8::default();
    Triangles8::new(&[(0, e)]).intersect_packet(&mut packet, &mut hits);
    let expect: Vec<_> =
        rays.iter().map(|r| intersect_triangle(r, 0, e.v0, e.e1, e.e2).map(|h| (0, h.t, h.u, h.v))).collect();
    check_lanes(&rays, &packet, &hits, &expect, &[0]);
    // The watertight batch on the same rays, and on axis-parallel rays through the triangle's
    // vertices and edges, where edge functions are exactly 0 in f32 (the f64 fallback lanes).
    let axis: Vec<Ray> = targets.iter().map(|&t| Ray::new(t - Vec3::Z * 2.0, Vec3::Z)).collect();
    for rays in [&rays, &axis] {
        let mut packet = Ray8::from_rays(rays);
        let mut hits = Hit8::default();
        Triangles8::new_watertight(&[(0, [a, b, c])]).intersect_packet(&mut packet, &mut hits);
        let expect: Vec<_> =
            rays.iter().map(|r| intersect_triangle_watertight(r, 0, a, b, c).map(|h| (0, h.t, h.u, h.v))).collect();
        if std::ptr::eq(rays, &axis) {
            assert!(expect.iter().all(Option::is_some), "axis rays exactly through the closed triangle: {expect:?}");
        }
        check_lanes(rays, &packet, &hits, &expect, &[0]);
    }

    let center = Vec3::new(0.5, -0.25, 2.0);
    let rays: Vec<Ray> = (0..8)
        .map(|i| {
            let d = Vec3::new((i as f32 * 0.7).cos(), (i as f32 * 1.3).sin(), 0.4).normalize();
            let o = if i % 2 == 0 { center + d * 1.5 } else { center };
            Ray::new(o, if i % 4 == 0 { -d } else { d })
        })
        .collect();
    let mut packet = Ray8::from_rays(&rays);
    let mut hits = Hit8::default();
    Spheres8::new(&[(3, center, 1.5)]).intersect_packet(&mut packet, &mut hits);
    let expect: Vec<_> =
        rays.iter().map(|r| intersect_sphere(r, 0, center, 1.5).map(|h| h.t).map(|t| (0, t, 0.0, 0.0))).collect();
    check_lanes(&rays, &packet, &hits, &expect, &[3]);
}

/// The fused dot and cross products (Möller–Trumbore's arithmetic) round the same way in one
/// lane and in eight, over magnitudes from 1e-20 to 1e20 where a lost rounding would show.
#[test]
fn fused_products_agree_lane_for_lane() {
    use octoray_intersect::geometry::real::RealVec3;
    use octoray_intersect::geometry::vec3x8::Vec3x8;
    let mut rng = crate::testutil::SceneRng::new(3);
    for _ in 0..2000 {
        let scale = 10f32.powi(rng.below(41) as i32 - 20);
        let mut v = || rng.vec3(-1.0, 1.0);
        let a: [Vec3; 8] = std::array::from_fn(|_| v() * scale);
        let b: [Vec3; 8] = std::array::from_fn(|_| v());
        let pack =
            |p: &[Vec3; 8]| Vec3x8 { x: p.map(|q| q.x).into(), y: p.map(|q| q.y).into(), z: p.map(|q| q.z).into() };
        let (d8, c8) = (pack(&a).dot_fused(pack(&b)), pack(&a).cross_fused(pack(&b)));
        for i in 0..8 {
            assert_eq!(d8.as_array()[i].to_bits(), RealVec3::dot_fused(a[i], b[i]).to_bits(), "dot, lane {i}");
            assert_eq!(
                c8.lane(i).to_array().map(f32::to_bits),
                RealVec3::cross_fused(a[i], b[i]).to_array().map(f32::to_bits)
            );
        }
    }
}

/// `fmadd` rounds once on x86-64 (where the kernels are compiled for FMA, `simd::isa`), twice
/// elsewhere: (1 + 2⁻¹²)² − (1 + 2⁻¹¹) is 2⁻²⁴, which a rounded product loses.
#[test]
fn fmadd_rounds_once_on_fma_targets() {
    use octoray_intersect::geometry::real::fmadd;
    let a = 1.0 + 2f32.powi(-12);
    let r = fmadd(a, a, -(1.0 + 2f32.powi(-11)));
    let fused = cfg!(target_arch = "x86_64");
    assert_eq!(r, if fused { 2f32.powi(-24) } else { 0.0 });
    let r8 = fmadd(
        octoray_intersect::simd::f32x8::splat(a),
        octoray_intersect::simd::f32x8::splat(a),
        octoray_intersect::simd::f32x8::splat(-(1.0 + 2f32.powi(-11))),
    );
    assert_eq!(r8.to_array(), [r; 8]);
}
