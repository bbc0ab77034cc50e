//! The scalar kernels against analytic answers: sphere and triangle hits, the conservative slab
//! test and the ray-origin offset; plus property tests that reported hits lie on the surface.

use glam::Vec3;
use octoray_intersect::geometry::Hit;
use octoray_intersect::geometry::ray::reciprocal;
use octoray_intersect::geometry::{Aabb, Ray, Real, offset_ray_origin};
use octoray_intersect::kernels::sphere::intersect_sphere;
use octoray_intersect::kernels::triangle_moeller::intersect_triangle;
use proptest::prelude::*;

fn ulps(a: f32, b: f32) -> u32 {
    (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32
}

// ---------------------------------------------------------------- sphere

#[test]
fn sphere_head_on_hit_is_exact() {
    let ray = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
    let t = intersect_sphere(&ray, 0, Vec3::ZERO, 1.0).map(|h| h.t).expect("hit");
    assert!(ulps(t, 4.0) <= 1, "t = {t}");
    let n = (ray.at(t) - Vec3::ZERO) / 1.0;
    assert!((n - Vec3::new(0.0, 0.0, -1.0)).abs().max_element() <= 1e-6, "normal {n}");
    // Same with a non-unit direction: t scales by 1/|d|.
    let ray = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z * 2.0);
    let t = intersect_sphere(&ray, 0, Vec3::ZERO, 1.0).map(|h| h.t).expect("hit");
    assert!(ulps(t, 2.0) <= 1, "t = {t}");
    // Off-axis sphere and radius.
    let c = Vec3::new(3.0, -2.0, 7.0);
    let ray = Ray::new(c + Vec3::new(0.0, 10.0, 0.0), -Vec3::Y);
    let t = intersect_sphere(&ray, 0, c, 2.5).map(|h| h.t).expect("hit");
    assert!(ulps(t, 7.5) <= 1, "t = {t}");
}

#[test]
fn sphere_origin_inside_gives_far_root() {
    let t = intersect_sphere(&Ray::new(Vec3::ZERO, Vec3::Z), 0, Vec3::ZERO, 1.0).map(|h| h.t).unwrap();
    assert!(ulps(t, 1.0) <= 1, "t = {t}");
    let t = intersect_sphere(&Ray::new(Vec3::new(0.0, 0.0, 0.5), Vec3::Z), 0, Vec3::ZERO, 1.0).map(|h| h.t).unwrap();
    assert!(ulps(t, 0.5) <= 1, "t = {t}");
    let t = intersect_sphere(&Ray::new(Vec3::new(0.0, 0.0, 0.5), -Vec3::Z), 0, Vec3::ZERO, 1.0).map(|h| h.t).unwrap();
    assert!(ulps(t, 1.5) <= 1, "t = {t}");
}

#[test]
fn sphere_misses() {
    let c = Vec3::ZERO;
    // Pointing away.
    assert_eq!(intersect_sphere(&Ray::new(Vec3::new(0.0, 0.0, -5.0), -Vec3::Z), 0, c, 1.0).map(|h| h.t), None);
    // Passing beside.
    assert_eq!(intersect_sphere(&Ray::new(Vec3::new(1.01, 0.0, -5.0), Vec3::Z), 0, c, 1.0).map(|h| h.t), None);
    assert_eq!(
        intersect_sphere(&Ray::new(Vec3::new(0.0, 2.0, -5.0), Vec3::new(0.0, 0.0, 1.0)), 0, c, 1.0).map(|h| h.t),
        None
    );
    // Sphere entirely behind the origin.
    assert_eq!(intersect_sphere(&Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::Z), 0, c, 1.0).map(|h| h.t), None);
}

#[test]
fn sphere_tmin_tmax_clipping() {
    let o = Vec3::new(0.0, 0.0, -5.0);
    let mut r = Ray::new(o, Vec3::Z);
    // tmax before the near root: miss.
    r.tmax = 3.9;
    assert_eq!(intersect_sphere(&r, 0, Vec3::ZERO, 1.0).map(|h| h.t), None);
    // tmax between the roots: near root.
    r.tmax = 5.0;
    assert_eq!(intersect_sphere(&r, 0, Vec3::ZERO, 1.0).map(|h| h.t), Some(4.0));
    // tmin past the near root: the far root.
    r.tmax = f32::INFINITY;
    r.tmin = 4.5;
    let t = intersect_sphere(&r, 0, Vec3::ZERO, 1.0).map(|h| h.t).unwrap();
    assert!(ulps(t, 6.0) <= 1, "t = {t}");
    // tmin past both: miss.
    r.tmin = 6.5;
    assert_eq!(intersect_sphere(&r, 0, Vec3::ZERO, 1.0).map(|h| h.t), None);
    // The interval is open: t == tmax is not a hit.
    let r = Ray::segment(o, Vec3::Z, 4.0);
    assert_eq!(intersect_sphere(&r, 0, Vec3::ZERO, 1.0).map(|h| h.t), None);
}

#[test]
fn sphere_tangent_ray() {
    // The line x = 1 touches the unit sphere at (1, 0, 0): one (double) root at t = 5.
    let t = intersect_sphere(&Ray::new(Vec3::new(1.0, 0.0, -5.0), Vec3::Z), 0, Vec3::ZERO, 1.0)
        .map(|h| h.t)
        .expect("tangent hit");
    assert!((t - 5.0).abs() <= 1e-5, "t = {t}");
    // One ulp further out misses.
    let x = f32::from_bits(1.0f32.to_bits() + 1);
    assert_eq!(intersect_sphere(&Ray::new(Vec3::new(x, 0.0, -5.0), Vec3::Z), 0, Vec3::ZERO, 1.0).map(|h| h.t), None);
}

#[test]
fn sphere_far_away_is_stable() {
    // The stable form keeps a small sphere far from the origin accurate (no cancellation).
    let c = Vec3::new(0.0, 0.0, 1.0e4);
    let t = intersect_sphere(&Ray::new(Vec3::ZERO, Vec3::Z), 0, c, 0.01).map(|h| h.t).expect("hit");
    assert!((t - (1.0e4 - 0.01)).abs() <= 1e-3, "t = {t}");
    // Grazing at 0.999 r from the axis still hits.
    let t = intersect_sphere(&Ray::new(Vec3::new(0.00999, 0.0, 0.0), Vec3::Z), 0, c, 0.01).map(|h| h.t);
    assert!(t.is_some());
}

// ---------------------------------------------------------------- triangle

const V0: Vec3 = Vec3::ZERO;
const E1: Vec3 = Vec3::X;
const E2: Vec3 = Vec3::Y;

fn down_z(x: f32, y: f32) -> Ray {
    Ray::new(Vec3::new(x, y, -1.0), Vec3::Z)
}

#[test]
fn triangle_interior_hit_is_exact() {
    let h = intersect_triangle(&down_z(0.25, 0.5), 0, V0, E1, E2).expect("hit");
    assert_eq!(h, Hit::new(1.0, 0.25, 0.5, 0));
    // From the other side, and a general triangle.
    let h = intersect_triangle(&Ray::new(Vec3::new(0.25, 0.5, 3.0), -Vec3::Z), 0, V0, E1, E2).expect("hit");
    assert_eq!(h, Hit::new(3.0, 0.25, 0.5, 0));
    let (a, b, c) = (Vec3::new(1.0, 2.0, 3.0), Vec3::new(4.0, 2.0, 3.0), Vec3::new(1.0, 6.0, 3.0));
    let target = a + (b - a) * 0.5 + (c - a) * 0.25;
    let h = intersect_triangle(&Ray::new(target - Vec3::Z * 2.0, Vec3::Z), 0, a, b - a, c - a).expect("hit");
    assert!((h.t - 2.0).abs() < 1e-6 && (h.u - 0.5).abs() < 1e-6 && (h.v - 0.25).abs() < 1e-6, "{h:?}");
}

#[test]
fn triangle_edges_and_vertices_hit() {
    for (x, y, u, v) in [
        (0.0, 0.5, 0.0, 0.5), // edge v0–v2 (u = 0)
        (0.5, 0.0, 0.5, 0.0), // edge v0–v1 (v = 0)
        (0.5, 0.5, 0.5, 0.5), // edge v1–v2 (u + v = 1)
        (0.0, 0.0, 0.0, 0.0), // v0
        (1.0, 0.0, 1.0, 0.0), // v1
        (0.0, 1.0, 0.0, 1.0), // v2
    ] {
        let h = intersect_triangle(&down_z(x, y), 0, V0, E1, E2).unwrap_or_else(|| panic!("({x}, {y}) missed"));
        assert_eq!((h.t, h.u, h.v), (1.0, u, v), "({x}, {y})");
    }
    // Just outside each edge.
    let e = 1e-6;
    for (x, y) in [(-e, 0.5), (0.5, -e), (0.5 + e, 0.5), (1.0 + e, 0.0), (0.0, 1.0 + e), (-e, -e)] {
        assert_eq!(intersect_triangle(&down_z(x, y), 0, V0, E1, E2), None, "({x}, {y}) hit");
    }
}

#[test]
fn triangle_parallel_ray_misses() {
    // In a parallel plane, and in the triangle's own plane.
    assert_eq!(intersect_triangle(&Ray::new(Vec3::new(-1.0, 0.2, -1.0), Vec3::X), 0, V0, E1, E2), None);
    assert_eq!(intersect_triangle(&Ray::new(Vec3::new(-1.0, 0.2, 0.0), Vec3::X), 0, V0, E1, E2), None);
    assert_eq!(intersect_triangle(&Ray::new(Vec3::new(-1.0, 0.2, 0.0), Vec3::new(1.0, 0.3, 0.0)), 0, V0, E1, E2), None);
}

#[test]
fn triangle_clipping_and_behind() {
    assert_eq!(intersect_triangle(&Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::Z), 0, V0, E1, E2), None);
    let r = Ray::segment(Vec3::new(0.2, 0.2, -1.0), Vec3::Z, 1.0);
    assert_eq!(intersect_triangle(&r, 0, V0, E1, E2), None, "t == tmax is outside the open interval");
    let mut r = Ray::new(Vec3::new(0.2, 0.2, -1.0), Vec3::Z);
    r.tmin = 1.0;
    assert_eq!(intersect_triangle(&r, 0, V0, E1, E2), None, "t == tmin is outside the open interval");
}

const COLLINEAR: [(Vec3, Vec3, Vec3); 2] = [
    (Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0), Vec3::new(2.0, 4.0, 6.0)),
    (Vec3::new(0.5, 0.5, 0.0), Vec3::new(-0.3, 0.7, 0.1), Vec3::new(-0.3, 0.7, 0.1)), // repeated corner
];

/// Rays through a degenerate triangle's point or segment, from many directions.
fn degenerate_rays(v0: Vec3, e1: Vec3) -> impl Iterator<Item = Ray> {
    (0..400).map(move |i| {
        let f = i as f32;
        let target = v0 + e1 * ((f * 0.618).fract());
        let dir = Vec3::new((f * 0.37).sin(), (f * 0.71).cos(), (f * 0.13).sin() + 0.01).normalize();
        Ray::new(target - dir * 3.0, dir)
    })
}

#[test]
fn degenerate_triangles_never_hit_or_return_nan() {
    // Cases where det comes out exactly 0.
    let exact = [
        (Vec3::ONE, Vec3::ZERO, Vec3::ZERO),  // a point
        (Vec3::ZERO, Vec3::X, Vec3::X * 2.0), // collinear on an axis
    ];
    for (v0, e1, e2) in exact {
        for ray in degenerate_rays(v0, e1) {
            let h = intersect_triangle(&ray, 0, v0, e1, e2);
            assert_eq!(h, None, "degenerate triangle ({v0}, {e1}, {e2}) hit by {ray:?}");
        }
    }
    // General collinear triangles (det rounds to a tiny non-zero value): never NaN.
    for (v0, e1, e2) in COLLINEAR {
        for ray in degenerate_rays(v0, e1) {
            if let Some(h) = intersect_triangle(&ray, 0, v0, e1, e2) {
                assert!(h.t.is_finite() && h.u.is_finite() && h.v.is_finite(), "NaN hit {h:?}");
            }
        }
    }
}

/// Fails, and cannot pass for either triangle test without breaking watertightness: for a
/// collinear triangle whose edges are not axis-aligned, Möller–Trumbore's det = e1·(d×e2)
/// rounds to a tiny non-zero value and rays through the segment report a hit (e.g. t = 2,
/// u = 0.25, v = 0.5). The watertight test (Woop et al.) also reports such rays, with t within
/// the segment's depth span (tests/degenerate.rs), and it has to: rejecting zero-area triangles
/// reopens closed meshes far from the origin, where rounding makes many triangles degenerate
/// (4 and 12 escapes in 5·10^5 rays on the meshes of tests/watertight.rs). Scenes never contain
/// such triangles (SceneBuilder drops every triangle whose (b−a)×(c−a) is zero, the same edges
/// the kernel gets), see the test below.
#[test]
#[ignore = "zero-area triangles are hit through rounding; rejecting them would break watertight meshes"]
fn degenerate_collinear_triangle_never_hits() {
    for (v0, e1, e2) in COLLINEAR {
        for ray in degenerate_rays(v0, e1) {
            assert_eq!(intersect_triangle(&ray, 0, v0, e1, e2), None, "collinear triangle hit by {ray:?}");
        }
    }
}

#[test]
fn scene_builder_drops_the_degenerate_triangles() {
    let mut b = crate::testutil::builder(4, 4);
    let m = b.add_material(octoray::scene::Material::default());
    for p in [
        [Vec3::ONE; 3],
        [Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
        [Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0), Vec3::new(2.0, 4.0, 6.0)],
        [Vec3::new(0.5, 0.5, 0.0), Vec3::new(0.2, 1.2, 0.1), Vec3::new(0.2, 1.2, 0.1)],
    ] {
        assert!(!b.add_flat_triangle(p, m), "{p:?} kept");
    }
    assert!(b.add_flat_triangle([Vec3::ZERO, Vec3::X, Vec3::Y], m));
    assert_eq!(b.finish().triangles.len(), 1);
}

// ---------------------------------------------------------------- slab test

fn unit_box() -> Aabb {
    Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0))
}

fn slab(b: &Aabb, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> Option<f32> {
    b.intersect(o, reciprocal(d), tmin, tmax)
}

#[test]
fn slab_axis_parallel_rays() {
    let b = unit_box();
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut d = Vec3::ZERO;
            d[axis] = sign;
            let inv = reciprocal(d);
            assert!(!inv.is_nan_mask().any() && inv.abs().cmpeq(Vec3::INFINITY).bitmask().count_ones() == 2);
            let o = -d * 5.0 + Vec3::splat(0.3) - Vec3::splat(0.3) * d.abs();
            let t = slab(&b, o, d, 0.0, f32::INFINITY).expect("axis ray hits");
            assert_eq!(t, 4.0);
            assert_eq!(slab(&b, o, d, 0.0, 3.0), None, "tmax before the box");
            // Offset sideways out of the box: miss.
            let side = Vec3::splat(1.5) - Vec3::splat(1.5) * d.abs();
            assert_eq!(slab(&b, o + side, d, 0.0, f32::INFINITY), None);
            // Pointing away: miss.
            assert_eq!(slab(&b, o, -d, 0.0, f32::INFINITY), None);
        }
    }
}

#[test]
fn slab_ray_in_a_face_plane_counts_as_hit() {
    let b = unit_box();
    // Every face plane, both signs of zero in the flat component, finite and infinite tmax.
    for axis in 0..3 {
        let other = (axis + 1) % 3;
        for face in [-1.0f32, 1.0] {
            for zero in [0.0f32, -0.0] {
                for tmax in [f32::INFINITY, 100.0] {
                    let mut o = Vec3::ZERO;
                    o[axis] = face;
                    o[other] = -5.0;
                    let mut d = Vec3::ZERO;
                    d[axis] = zero;
                    d[other] = 1.0;
                    let hit = slab(&b, o, d, 0.0, tmax);
                    assert!(hit.is_some_and(|t| t <= 4.0), "axis {axis} face {face} dir {d:?} tmax {tmax}: {hit:?}");
                }
            }
        }
    }
    // A flat box (a triangle's bounds) and a ray in its plane.
    let flat = Aabb::new(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0));
    assert!(slab(&flat, Vec3::new(-5.0, 0.0, 0.0), Vec3::X, 0.0, 10.0).is_some());
    assert!(slab(&flat, Vec3::new(-5.0, 0.0, 0.0), Vec3::new(1.0, -0.0, 0.0), 0.0, 10.0).is_some());
    assert!(slab(&flat, Vec3::new(-5.0, 1e-3, 0.0), Vec3::X, 0.0, 10.0).is_none());
}

#[test]
fn slab_edge_and_corner_grazing_is_conservative() {
    let b = unit_box();
    // Along an edge of the box and through a corner diagonal touching only a corner.
    assert!(slab(&b, Vec3::new(1.0, 1.0, -5.0), Vec3::Z, 0.0, 10.0).is_some());
    assert!(slab(&b, Vec3::new(-1.0, -1.0, -5.0), Vec3::Z, 0.0, 10.0).is_some());
    let d = Vec3::new(1.0, 1.0, 0.0).normalize();
    assert!(
        slab(&b, Vec3::new(-1.0, 1.0, 0.0) - Vec3::new(1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), 0.0, 10.0).is_some()
    );
    assert!(slab(&b, Vec3::new(0.0, 3.0, 0.0), d, 0.0, 10.0).is_none());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// A point strictly inside the box: every ray from outside aimed at it hits the box, with the
    /// entry distance no later than the point.
    #[test]
    fn slab_never_misses_a_contained_point(
        lo in prop::array::uniform3(-10.0f32..10.0), ext in prop::array::uniform3(0.0f32..5.0),
        f in prop::array::uniform3(0.0f32..=1.0), o in prop::array::uniform3(-30.0f32..30.0),
    ) {
        let lo = Vec3::from(lo);
        let b = Aabb::new(lo, lo + Vec3::from(ext));
        let p = (b.min + (b.max - b.min) * Vec3::from(f)).clamp(b.min, b.max);
        let o = Vec3::from(o);
        let d = p - o;
        prop_assume!(d.length() > 1e-3);
        let t = slab(&b, o, d, 0.0, f32::INFINITY);
        prop_assert!(t.is_some_and(|t| t <= 1.0 + 1e-5), "{b:?} {o} -> {p}: {t:?}");
        // And as a segment ending exactly at the point.
        prop_assert!(slab(&b, o, d, 0.0, 1.0).is_some());
    }
}

// ---------------------------------------------------------------- origin offset

fn normals() -> Vec<Vec3> {
    let mut n = vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    for i in 0..40 {
        let f = i as f32;
        n.push(Vec3::new((f * 1.3).sin(), (f * 0.7).cos(), (f * 2.1).sin() - 0.2).normalize());
    }
    n
}

#[test]
fn offset_moves_strictly_to_the_normal_side() {
    let dirs = normals();
    for scale in [0.0f32, 1e-30, 1e-7, 1e-4, 0.03, 0.03125, 0.04, 1.0, 1e4, 1e5, 1e6] {
        for &pd in &dirs {
            let p = pd * scale;
            for &n in &dirs {
                // The error bound of a point built from its own coordinates (as a triangle's
                // vertex is): γ(4)·|p|.
                let err = p.abs() * <f32 as Real>::gamma(4);
                let q = offset_ray_origin(p, err, n);
                let moved = q - p;
                assert!(q.is_finite(), "p {p} n {n}: {q}");
                // Never toward the back side in any coordinate.
                for i in 0..3 {
                    assert!(moved[i] * n[i] >= 0.0, "scale {scale}: p {p} n {n} coordinate {i} moved by {moved}");
                }
                // The plane through p with normal n, evaluated in f64, is strictly behind q.
                let dist: f64 = (0..3).map(|i| (q[i] as f64 - p[i] as f64) * n[i] as f64).sum();
                assert!(dist > 0.0, "scale {scale}: p {p} n {n} moved by {moved} (not to the normal side)");
                // Beyond the error box: the plane through any point of p ± err is behind q.
                let slack: f64 = (0..3).map(|i| err[i] as f64 * (n[i] as f64).abs()).sum();
                assert!(dist > slack, "scale {scale}: p {p} n {n}: {dist:e} not beyond the error box {slack:e}");
                // And the move is the error bound plus one ULP per coordinate: at most 2⁻²⁰ of |p|.
                let ulp = p.abs().max_element() * f32::EPSILON;
                assert!(moved.length() <= err.length() + 3.0 * ulp + 1e-44, "p {p}: moved {moved}");
            }
        }
    }
}

// ---------------------------------------------------------------- property tests

fn vec3(range: f32) -> impl Strategy<Value = Vec3> {
    prop::array::uniform3(-range..range).prop_map(Vec3::from)
}

fn unit_dir() -> impl Strategy<Value = Vec3> {
    vec3(1.0).prop_filter("non-zero", |d| d.length() > 1e-3).prop_map(|d| d.normalize())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn sphere_hit_points_lie_on_the_sphere(
        c in vec3(50.0), r in 0.01f32..20.0, o in vec3(60.0), d in unit_dir(), aim in any::<bool>(),
        target in vec3(1.0),
    ) {
        // Half the rays are aimed at a point inside the sphere so that most of them hit.
        let d = if aim { (c + target / target.length().max(1.0) * r * 0.9 - o).normalize_or(d) } else { d };
        let ray = Ray::new(o, d);
        if let Some(t) = intersect_sphere(&ray, 0, c, r).map(|h| h.t) {
            prop_assert!(t > 0.0 && t.is_finite());
            let p = ray.at(t);
            let dist = (p - c).length();
            // Error of o + t·d is about ε·(|o| + t); of the distance, about ε·|c|.
            let tol = 1e-5 * (r + o.length() + c.length() + t);
            prop_assert!((dist - r).abs() <= tol, "|p - c| = {dist}, r = {r}, t = {t}");
        } else if aim {
            prop_assert!(false, "ray aimed inside the sphere missed");
        }
    }

    #[test]
    fn triangle_hits_are_consistent(
        v0 in vec3(20.0), e1 in vec3(10.0), e2 in vec3(10.0), o in vec3(30.0), d in unit_dir(),
        aim in any::<bool>(), bu in 0.0f32..1.0, bv in 0.0f32..1.0,
    ) {
        let (bu, bv) = if bu + bv > 1.0 { (1.0 - bu, 1.0 - bv) } else { (bu, bv) };
        let d = if aim { (v0 + e1 * bu + e2 * bv - o).normalize_or(d) } else { d };
        let ray = Ray::new(o, d);
        let area = e1.cross(e2).length();
        if let Some(h) = intersect_triangle(&ray, 0, v0, e1, e2) {
            prop_assert!((0.0..=1.0).contains(&h.u) && (0.0..=1.0).contains(&h.v) && h.u + h.v <= 1.0, "{h:?}");
            prop_assert!(h.t > 0.0 && h.t.is_finite());
            let on_tri = v0 + e1 * h.u + e2 * h.v;
            let on_ray = ray.at(h.t);
            let scale = v0.length() + e1.length() + e2.length() + o.length() + h.t;
            // Relative to how well-conditioned the hit is (grazing hits and slivers lose digits).
            let cos = (e1.cross(e2) / area).dot(d).abs();
            let tol = 1e-5 * scale / cos.max(1e-3);
            prop_assert!((on_tri - on_ray).length() <= tol, "{on_tri} vs {on_ray} ({h:?})");
        } else if aim && area > 1e-2 {
            // Aimed at an interior point of a well-shaped triangle, well away from the edges.
            let margin = 1e-3;
            let interior = bu > margin && bv > margin && bu + bv < 1.0 - margin;
            let cos = (e1.cross(e2) / area).dot(d).abs();
            let sliver = area / (e1.length() * e2.length()).max(1e-6);
            let dist = (v0 + e1 * bu + e2 * bv - o).length();
            prop_assert!(!(interior && cos > 0.1 && sliver > 0.1 && dist > 1e-2), "aimed ray missed");
        }
    }
}
