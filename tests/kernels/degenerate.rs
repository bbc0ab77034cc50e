//! Degenerate geometry and degenerate rays: zero-area and needle triangles, rays parallel to a
//! triangle's plane, axis-parallel rays (infinite reciprocal direction), rays lying exactly in
//! a BVH box's face plane, zero-length normals in OBJ files. No NaN, no false hit, no missed
//! hit, in both triangle tests, scalar and 8-wide, through every aggregate path.
//!
//! (tests/kernels.rs holds the single-kernel cases of Möller–Trumbore and the slab test.)

use glam::Vec3;
use octoray::{Engine, RenderOptions, render};
use octoray_intersect::accel::Coherence;
use octoray_intersect::accel::{Aggregate, BruteForce, Bvh, PacketBvh, PrimitiveSet};
use octoray_intersect::geometry::Hit;
use octoray_intersect::geometry::Hit8;
use octoray_intersect::geometry::Ray;
use octoray_intersect::geometry::Ray8;
use octoray_intersect::kernels::TriangleTest;
use octoray_intersect::kernels::Triangles8;
use octoray_intersect::kernels::triangle_moeller::intersect_triangle;
use octoray_intersect::kernels::triangle_watertight::intersect_triangle_watertight;

const TESTS: [TriangleTest; 2] = [TriangleTest::Moeller, TriangleTest::Watertight];

/// (t, u, v) of a triangle test, scalar, and the same from its 8-wide batch with the ray in
/// every lane; asserts the two agree bit for bit and nothing is NaN.
fn kernels(test: TriangleTest, ray: &Ray, [a, b, c]: [Vec3; 3]) -> Option<(f32, f32, f32)> {
    let scalar = match test {
        TriangleTest::Moeller => intersect_triangle(ray, 0, a, b - a, c - a),
        TriangleTest::Watertight => intersect_triangle_watertight(ray, 0, a, b, c),
    }
    .map(|h| (h.t, h.u, h.v));
    let batch = match test {
        TriangleTest::Moeller => Triangles8::new(&[(
            0,
            octoray_intersect::kernels::triangle_moeller::TriangleEdges { v0: a, e1: b - a, e2: c - a },
        )]),
        TriangleTest::Watertight => Triangles8::new_watertight(&[(0, [a, b, c])]),
    };
    let mut p = Ray8::splat(ray);
    let mut h = Hit8::default();
    batch.intersect_packet(&mut p, &mut h);
    for lane in 0..8 {
        let got = (h.mask.to_bitmask() & (1 << lane) != 0)
            .then(|| (h.t.as_array()[lane], h.u.as_array()[lane], h.v.as_array()[lane]));
        assert_eq!(
            got.map(|(t, u, v)| (t.to_bits(), u.to_bits(), v.to_bits())),
            scalar.map(|(t, u, v)| (t.to_bits(), u.to_bits(), v.to_bits())),
            "{test:?} lane {lane}: packet differs from scalar for {ray:?}"
        );
    }
    if let Some((t, u, v)) = scalar {
        assert!(t.is_finite() && u.is_finite() && v.is_finite(), "{test:?}: non-finite hit {scalar:?} for {ray:?}");
    }
    scalar
}

/// Every aggregate path of both engines on one ray; asserts they agree with brute force.
fn all_paths(prims: &PrimitiveSet, ray: &Ray) -> Option<Hit> {
    let want = BruteForce { prims }.intersect(ray);
    let bvh = Bvh::build(prims);
    let layout = octoray_intersect::accel::config::PacketLayout { keep_binary: true, ..Default::default() };
    let pbvh = PacketBvh::build_layout(prims, octoray_intersect::accel::BuildOptions::PACKET, layout);
    let mut got = vec![("scalar BVH", bvh.intersect(ray)), ("8-wide tree", pbvh.intersect1(ray))];
    got.push(("binary tree, single ray", pbvh.intersect1_binary(ray)));
    let lane = |p: &Ray8, h: &Hit8| {
        (h.mask.to_bitmask() & 1 != 0)
            .then(|| Hit::new(p.tmax.as_array()[0], h.u.as_array()[0], h.v.as_array()[0], h.primitive[0]))
    };
    let (mut p, mut h) = (Ray8::splat(ray), Hit8::default());
    pbvh.intersect8(&mut p, &mut h, Coherence::Coherent);
    got.push(("packet traversal", lane(&p, &h)));
    let (mut p, mut h) = (Ray8::from_rays(&[*ray]), Hit8::default());
    pbvh.intersect8(&mut p, &mut h, Coherence::Auto);
    got.push(("intersect8", lane(&p, &h)));
    for (name, g) in got {
        assert_eq!(g.map(|h| h.t.to_bits()), want.map(|h| h.t.to_bits()), "{name} vs brute force for {ray:?}");
    }
    assert_eq!(bvh.occluded(ray), want.is_some());
    assert_eq!(pbvh.occluded1(ray), want.is_some());
    assert_eq!(pbvh.occluded8(&mut Ray8::from_rays(&[*ray]), Coherence::Auto) & 1 != 0, want.is_some());
    want
}

/// Directions around the sphere, including the axes.
fn directions() -> Vec<Vec3> {
    let mut d = vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    d.extend((0..200).map(|i| {
        let f = i as f32;
        Vec3::new((f * 0.37).sin(), (f * 0.71).cos(), (f * 0.13).sin() + 0.01).normalize()
    }));
    d
}

#[test]
fn zero_area_triangles_hit_only_within_their_depth_span() {
    // A point, a collinear triple along an axis and off-axis, a repeated corner. A zero-area
    // triangle has no inside, but the watertight test may report a ray that passes through
    // its segment: its edge functions are then pure rounding, so t lands somewhere between the
    // depths of its nearest and farthest corner (measured along the ray's dominant axis, the
    // kernel's depth). It must not be stricter: far from the origin
    // rounding to f32 leaves many triangles of a closed mesh degenerate, and dropping them
    // opens the mesh (measured on the meshes of tests/watertight.rs at (148376, 1234,
    // −223423): 4 and 12 escapes in 5·10^5 rays). Scenes never hold such triangles
    // (SceneBuilder drops them, tests/kernels.rs). Rays passing beside the segment never hit.
    let cases = [
        [Vec3::ONE; 3],
        [Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
        [Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0), Vec3::new(2.0, 4.0, 6.0)],
        [Vec3::new(0.5, 0.5, 0.0), Vec3::new(0.2, 1.2, 0.1), Vec3::new(0.2, 1.2, 0.1)],
    ];
    for tri in cases {
        for (i, d) in directions().into_iter().enumerate() {
            let target = tri[0] + (tri[2] - tri[0]) * (i as f32 * 0.618).fract();
            let ray = Ray::new(target - d * 3.0, d);
            // Depth as the kernel measures it: along the direction's dominant axis.
            let k = octoray_intersect::kernels::triangle_watertight::dominant_axis(d);
            let depth = tri.map(|v| (v - ray.origin)[k] / d[k]);
            let (near, far) =
                (depth.iter().copied().fold(f32::INFINITY, f32::min), depth.iter().copied().fold(0.0, f32::max));
            for test in TESTS {
                let h = kernels(test, &ray, tri);
                if test == TriangleTest::Watertight
                    && let Some((t, _, _)) = h
                {
                    assert!(t >= near - 1e-5 && t <= far + 1e-5, "{test:?} {tri:?}: t = {t} outside [{near}, {far}]");
                }
                // Where det is exactly 0 (a point, an axis-aligned segment) Möller–Trumbore
                // never hits; off-axis it can hit anywhere (tests/kernels.rs, ignored test).
                if test == TriangleTest::Moeller && (tri[0] == tri[1] || tri[2] == Vec3::X * 2.0) {
                    assert_eq!(h, None, "{test:?} {tri:?} hit by {ray:?}");
                }
            }
            // Beside the segment: no hit at all.
            let side = d.any_orthogonal_vector().normalize() * 1e-3;
            let ray = Ray::new(target + side - d * 3.0, d);
            for test in TESTS {
                assert_eq!(kernels(test, &ray, tri), None, "{test:?} {tri:?}: hit beside it, {ray:?}");
            }
        }
    }
}

#[test]
fn needle_triangles_hit_inside_and_miss_outside() {
    // 10 units long, 1e-5 wide: rays down the middle hit at the exact depth, rays just beside
    // miss, and the two needles sharing the long edge leave no gap along it.
    let (a, b) = (Vec3::new(-5.0, 0.0, 0.0), Vec3::new(5.0, 0.0, 0.0));
    let up = [a, b, Vec3::new(0.0, 1e-5, 0.0)];
    let down = [b, a, Vec3::new(0.0, -1e-5, 0.0)];
    for i in 0..=200 {
        let x = -4.0 + 8.0 * i as f32 / 200.0;
        let half = 1e-5 * (1.0 - x.abs() / 5.0);
        for test in TESTS {
            let hit = kernels(test, &Ray::new(Vec3::new(x, half * 0.5, -2.0), Vec3::Z), up);
            assert!(hit.is_some_and(|(t, _, _)| t == 2.0), "{test:?} x {x}: {hit:?}");
            let miss = Ray::new(Vec3::new(x, half * 1.5 + 1e-9, -2.0), Vec3::Z);
            assert_eq!(kernels(test, &miss, up), None, "{test:?} x {x}: hit beside the needle");
        }
        // Exactly on the shared edge, from a tilted direction: the watertight test hits one of
        // the two (both, when the edge function is exactly 0).
        let d = Vec3::new(0.3, 0.2, 1.0).normalize();
        let ray = Ray::new(Vec3::new(x, 0.0, 0.0) - d * 2.0, d);
        let h = [up, down].map(|tri| kernels(TriangleTest::Watertight, &ray, tri));
        assert!(h.iter().any(Option::is_some), "x {x}: the ray slipped between the needles");
    }
}

#[test]
fn rays_parallel_to_the_plane_never_hit_off_it_and_never_return_nan() {
    let tri = [Vec3::new(-1.0, -1.0, 0.5), Vec3::new(2.0, -1.0, 0.5), Vec3::new(0.0, 2.0, 0.5)];
    for (i, &z) in [0.5f32, 0.5 + 1e-6, 0.49, -3.0].iter().enumerate() {
        for k in 0..64 {
            let a = k as f32 * 0.1;
            let d = Vec3::new(a.cos(), a.sin(), if i % 2 == 0 { 0.0 } else { -0.0 });
            let ray = Ray::new(Vec3::new(0.1, 0.2, z) - d * 4.0, d);
            for test in TESTS {
                let h = kernels(test, &ray, tri);
                if z != 0.5 {
                    assert_eq!(h, None, "{test:?}: parallel ray at z = {z} hit");
                } else if let Some((t, _, _)) = h {
                    // In the plane: the ray does touch the triangle; any hit lies on it.
                    let p = ray.at(t);
                    assert!(p.z == 0.5 && p.x >= -1.5 && p.x <= 2.5 && p.y >= -1.5 && p.y <= 2.5, "{test:?}: {p}");
                }
            }
        }
    }
}

/// A unit grid of 2·n² triangles in the plane z = 0, x and y from 0 to n (shared vertices).
fn grid(n: u32, z: f32) -> Vec<[Vec3; 3]> {
    let p = |i: u32, j: u32| Vec3::new(i as f32, j as f32, z);
    let mut t = Vec::new();
    for i in 0..n {
        for j in 0..n {
            t.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
            t.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
        }
    }
    t
}

#[test]
fn axis_parallel_rays_through_vertices_and_edges_hit() {
    // Rays along ±z (two infinite reciprocals) exactly through the grid's vertices, edge
    // midpoints and diagonals: every one hits, at the exact distance, on every path.
    for test in TESTS {
        let prims = PrimitiveSet::from_corners(vec![], grid(8, 0.0), test);
        for i in 0..=16 {
            for j in 0..=16 {
                let (x, y) = (i as f32 * 0.5, j as f32 * 0.5);
                for s in [1.0f32, -1.0] {
                    let ray = Ray::new(Vec3::new(x, y, -3.0 * s), Vec3::Z * s);
                    let h = all_paths(&prims, &ray);
                    assert!(h.is_some_and(|h| h.t == 3.0), "{test:?} ({x}, {y}) dir {s}: {h:?}");
                }
            }
        }
        // Along ±x and ±y above and below the plane: no hit.
        for d in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y] {
            for z in [1e-6f32, -1e-6] {
                let ray = Ray::new(Vec3::new(4.0, 4.0, z) - d * 10.0, d);
                assert_eq!(all_paths(&prims, &ray), None, "{test:?} {ray:?}");
            }
        }
    }
}

#[test]
fn rays_in_a_box_face_plane_hit_what_the_box_holds() {
    // Walls x = k (k = 1..8) spanning y in [-1, 1], z in [0, 1], and a floor grid at z = 0:
    // the BVH's boxes have faces in the planes z = 0 and z = 1, y = ±1. Rays lying in those
    // planes (direction component +0 or −0, origin exactly in the plane) along +x must hit
    // the first wall's bottom/top edge, or its side edge, at t = 1 + 5 = 6.
    let mut tris = Vec::new();
    for k in 1..=8 {
        let x = k as f32;
        let q = [Vec3::new(x, -1.0, 0.0), Vec3::new(x, 1.0, 0.0), Vec3::new(x, 1.0, 1.0), Vec3::new(x, -1.0, 1.0)];
        tris.push([q[0], q[1], q[2]]);
        tris.push([q[0], q[2], q[3]]);
    }
    tris.extend(grid(4, -2.0));
    for test in TESTS {
        let prims = PrimitiveSet::from_corners(vec![], tris.clone(), test);
        for (y, z) in [(0.3f32, 0.0f32), (0.3, 1.0), (1.0, 0.5), (-1.0, 0.5), (1.0, 1.0), (-1.0, 0.0)] {
            for zero in [0.0f32, -0.0] {
                for dir in [Vec3::new(1.0, zero, zero), Vec3::new(1.0, zero, 0.0), Vec3::new(1.0, 0.0, zero)] {
                    let ray = Ray::new(Vec3::new(-5.0, y, z), dir);
                    let h = all_paths(&prims, &ray);
                    assert!(h.is_some_and(|h| h.t == 6.0), "{test:?} y {y} z {z} dir {dir:?}: {h:?}");
                }
            }
        }
        // A direction component so small that its reciprocal overflows to ±inf (1/1e-39), with
        // the origin in the face plane y = ±1, heading (by a hair) into the walls: the slab
        // gives 0·inf = NaN there too.
        for s in [1.0f32, -1.0] {
            let ray = Ray::new(Vec3::new(-5.0, s, 0.5), Vec3::new(1.0, -s * 1e-39, 1e-3));
            assert!(!octoray_intersect::geometry::ray::reciprocal(ray.dir).is_finite());
            let h = all_paths(&prims, &ray);
            assert!(h.is_some_and(|h| (h.t - 6.0).abs() < 1e-5), "{test:?} {ray:?}: {h:?}");
        }
        // In the planes z = 1 and y = 1, slanted within the plane: still a hit on some wall.
        for k in 0..16 {
            let a = -0.6 + 1.2 * k as f32 / 15.0;
            let ray = Ray::new(Vec3::new(-5.0, 0.0, 1.0), Vec3::new(a.cos(), a.sin() * 0.1, 0.0));
            assert!(all_paths(&prims, &ray).is_some(), "{test:?} {ray:?}");
            let ray = Ray::new(Vec3::new(-5.0, 1.0, 0.5), Vec3::new(a.cos(), 0.0, a.sin() * 0.05));
            assert!(all_paths(&prims, &ray).is_some(), "{test:?} {ray:?}");
        }
    }
}

#[test]
fn zero_length_obj_normals_shade_with_the_geometric_normal() {
    // The same two triangles with zero-length (and cancelling) vertex normals and without
    // normals: identical images in both engines, every pixel finite, no non-finite sample.
    let dir = tempfile::tempdir().unwrap();
    let obj = |name: &str, text: &str| std::fs::write(dir.path().join(name), text).unwrap();
    obj(
        "zero.obj",
        "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvn 0 0 0\nvn 0 1 0\nvn 0 -1 0\nf 1//1 2//1 3//1\nf 1//2 3//3 4//1\n",
    );
    obj("flat.obj", "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nf 1 2 3\nf 1 3 4\n");
    let scene = |mesh: &str| {
        let toml = format!(
            "[camera]\neye = [0.3, 2, 3]\nlook_at = [0, 0, 0]\nwidth = 24\nheight = 16\n\
             [[lights]]\ntype = \"point\"\nposition = [1, 4, 2]\n[[meshes]]\nfile = \"{mesh}\"\n"
        );
        let p = dir.path().join(format!("{mesh}.toml"));
        std::fs::write(&p, toml).unwrap();
        octoray::formats::load_scene(&p).unwrap_or_else(|e| panic!("{e}"))
    };
    let (zero, flat) = (scene("zero.obj"), scene("flat.obj"));
    assert!(zero.triangles.iter().all(|t| t.has_normals()), "the normals were kept");
    for engine in [Engine::Packet, Engine::Scalar] {
        let opts = RenderOptions { engine, threads: Some(1), ..Default::default() };
        let a = render(&zero, &opts, &|_| {}).unwrap();
        let b = render(&flat, &opts, &|_| {}).unwrap();
        assert_eq!(a.stats.trace.nonfinite_samples, 0);
        assert!(a.image.pixels.iter().all(|p| p.is_finite()), "{engine:?}: non-finite pixel");
        assert!(a.stats.trace.camera_hits > 0);
        // The same shading up to the last bits (the interpolated normal takes other float
        // operations to the same unit vector).
        for (p, q) in a.image.pixels.iter().zip(&b.image.pixels) {
            assert!((*p - *q).abs().max_element() < 1e-5, "{engine:?}: zero normals shade unlike the geometric normal");
        }
    }
}
