//! Render-level numerical stability, for every engine (packet, scalar f32, scalar f64): no
//! self-intersection at any scale, concentric spheres closer than any fixed epsilon, a glass
//! slab 1e-4 thick, total internal reflection either side of the critical angle, IOR 1 is
//! invisible, nested and touching glass spheres.

use crate::engine::ScenePrimitiveSet;
use crate::metrics::compare;
use crate::sampling::SampleKey;
use crate::scene::{Light, Material, Scene};
use crate::shading::shade::{PathRay, RayKind, ShadeSink, shade};
use crate::testutil::{add_floor, add_uv_sphere, builder, camera, material};
use crate::{Engine, Framebuffer, RenderOptions, RenderOutput, TraceStats, render};
use glam::Vec3;
use octoray_intersect::accel::{Aggregate, Bvh, PrimitiveSet};
use octoray_intersect::geometry::{Ray, Real, RealVec3};
use octoray_intersect::kernels::TriangleTest;

const ENGINES: [Engine; 3] = [Engine::Packet, Engine::Scalar, Engine::Scalar64];

/// Renders with the self-hit counter on.
fn run(scene: &Scene, engine: Engine) -> RenderOutput {
    run_with(scene, engine, TriangleTest::default())
}

/// [`run`] with a given triangle test (the f64 reference always runs Möller–Trumbore).
fn run_with(scene: &Scene, engine: Engine, triangle_test: TriangleTest) -> RenderOutput {
    let mut scene = scene.clone();
    scene.settings.count_self_hits = true;
    render(&scene, &RenderOptions { engine, triangle_test, ..Default::default() }, &|_| {}).unwrap()
}

fn assert_clean(out: &RenderOutput, what: &str) {
    assert_eq!(out.stats.trace.self_hits, 0, "{what}: secondary rays hit their own surface");
    assert_eq!(out.stats.trace.nonfinite_samples, 0, "{what}: non-finite samples");
}

/// Every position of the scene multiplied by `s` and then moved by `t` (camera, lights,
/// spheres, vertices); directions and colours unchanged.
fn transformed(scene: &Scene, s: f32, t: Vec3) -> Scene {
    let mut out = scene.clone();
    let f = |p: Vec3| p * s + t;
    out.camera.eye = f(scene.camera.eye);
    out.camera.look_at = f(scene.camera.look_at);
    for sp in &mut out.spheres {
        sp.center = f(sp.center);
        sp.radius *= s;
    }
    for p in &mut out.vertices.positions {
        *p = f(*p);
    }
    for l in &mut out.lights {
        match l {
            Light::Point { position, .. } => *position = f(*position),
            Light::Sphere { center, radius, .. } => {
                *center = f(*center);
                *radius *= s;
            }
        }
    }
    out
}

/// Floor, a matte, a mirror, a glossy and a glass sphere, a smooth mesh sphere, a sphere light:
/// every kind of secondary ray.
fn stability_scene(width: u32, height: u32) -> Scene {
    let mut b = builder(width, height);
    let floor = b.add_material(material(Vec3::new(0.8, 0.8, 0.7)));
    let matte = b.add_material(Material { specular: Vec3::splat(0.4), shininess: 30.0, ..material(Vec3::X * 0.9) });
    let mirror = b.add_material(Material { reflectivity: Vec3::splat(0.7), ..material(Vec3::splat(0.2)) });
    let glossy = b.add_material(Material {
        reflectivity: Vec3::splat(0.5),
        gloss: crate::scene::Gloss { radius: 0.1, samples: 2 },
        ..material(Vec3::new(0.2, 0.7, 0.3))
    });
    let glass = b.add_material(Material {
        transmission: Vec3::splat(0.9),
        ior: 1.5,
        reflectivity: Vec3::splat(0.05),
        ..material(Vec3::splat(0.02))
    });
    let mesh = b.add_material(material(Vec3::new(0.2, 0.5, 0.9)));
    add_floor(&mut b, 5.0, 0.0, floor);
    b.add_sphere(Vec3::new(-1.3, 0.6, 0.0), 0.6, matte);
    b.add_sphere(Vec3::new(0.0, 0.5, -1.0), 0.5, mirror);
    b.add_sphere(Vec3::new(1.3, 0.5, 0.3), 0.5, glossy);
    b.add_sphere(Vec3::new(0.2, 0.4, 1.3), 0.4, glass);
    add_uv_sphere(&mut b, Vec3::new(-0.2, 0.45, 0.1), 0.45, 10, 16, mesh);
    b.add_light(Light::Sphere { center: Vec3::new(-3.0, 5.0, 3.0), radius: 0.6, color: Vec3::ONE, samples: 2 });
    b.finish()
}

/// Share of pixels whose largest channel differs by more than 1/255.
fn visible_share(a: &Framebuffer, b: &Framebuffer) -> f64 {
    let d = compare(a, b);
    d.pixels_over_1_255 as f64 / d.pixels as f64
}

/// No self-intersection at scale 1e-4, 1, 1e4 and translated by 1e5, and the image the same as
/// at scale 1 within a tolerance per case.
///
/// Tolerances (share of pixels off by more than 1/255 against the scale-1 image; the measured
/// figures are printed): the offset is the hit point's own error bound, which scales with the
/// scene, so scaling by 1e-4 or 1e4 changes only the rounding: at most 1% of pixels in every
/// engine (measured 0.000%). Translated by 1e5 the scene's f32 positions are rounded to 2⁻⁷
/// before any ray is traced (a few per cent of silhouette and shadow-edge pixels move: f64
/// measured 2.44%, bound 3%), and f32 then works with ULPs of 2⁻⁷ and offsets of a few of them
/// (measured 6.15%, bound 8%). Before the error-bound offset (Wächter–Binder's 256 ULPs, 2⁻¹⁶
/// near the origin) f32 measured 44.8% at 1e-4 and 57.8% at +1e5.
#[test]
fn no_self_hits_and_the_same_image_at_any_scale() {
    let base = stability_scene(64, 48);
    let cases = ENGINES.into_iter().map(|e| (e, TriangleTest::Moeller));
    let cases = cases.chain([Engine::Packet, Engine::Scalar].map(|e| (e, TriangleTest::Watertight)));
    for (engine, test) in cases {
        let run = |scene: &Scene, engine: Engine| run_with(scene, engine, test);
        let reference = run(&base, engine);
        assert_clean(&reference, &format!("{engine:?} {test:?} scale 1"));
        assert!(reference.stats.trace.rays.refraction > 0 && reference.stats.trace.rays.gloss > 0);
        for (s, t, f32_tolerance) in [(1e-4, Vec3::ZERO, 0.01), (1e4, Vec3::ZERO, 0.01), (1.0, Vec3::splat(1e5), 0.08)]
        {
            let out = run(&transformed(&base, s, t), engine);
            let what = format!("{engine:?} {test:?} scale {s:e} shift {}", t.x);
            assert_clean(&out, &what);
            let share = visible_share(&reference.image, &out.image);
            let tolerance = match engine {
                Engine::Scalar64 if t == Vec3::ZERO => 0.01,
                Engine::Scalar64 => 0.03,
                _ => f32_tolerance,
            };
            println!("{what}: {:.3}% of pixels off by > 1/255 (tolerance {}%)", share * 100.0, tolerance * 100.0);
            assert!(share <= tolerance, "{what}: {:.3}% of pixels differ from scale 1", share * 100.0);
        }
    }
}

/// Two concentric spheres of radius 1 and 1 + 4e-5: a clear glass shell (Kt 1, no reflection,
/// black) around a red sphere lit by ambient light only (its shadow rays all end on the shell).
/// Every pixel whose ray passes within 1 − 1e-3 of the centre must show exactly the red
/// sphere's ambient colour (the shell bends the ray by less than 1e-4), every pixel missing
/// the shell by 1e-3 the background.
#[test]
fn concentric_spheres_closer_than_any_epsilon() {
    let (w, h) = (48, 48);
    let mut b = crate::scene::SceneBuilder::new("<concentric>", camera(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, w, h));
    b.scene_mut().background = Vec3::new(0.0, 0.0, 0.5);
    let glass = b.add_material(Material {
        ambient: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        transmission: Vec3::ONE,
        ior: 1.5,
        ..Material::default()
    });
    let red = Vec3::new(0.8, 0.1, 0.05);
    let inner = b.add_material(Material { ambient: red, diffuse: Vec3::splat(0.5), ..Material::default() });
    b.add_sphere(Vec3::ZERO, 1.0 + 4e-5, glass);
    b.add_sphere(Vec3::ZERO, 1.0, inner);
    b.add_light(Light::Point { position: Vec3::new(2.0, 3.0, 5.0), color: Vec3::ONE });
    let scene = b.finish();
    let frame = scene.camera.frame();
    for engine in ENGINES {
        let out = run(&scene, engine);
        assert_clean(&out, &format!("{engine:?}"));
        let (mut inside, mut outside) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                // Distance of the pixel-centre ray's line from the centre (aa = 1: the centre).
                let d = frame.direction(x as f32 + 0.5, y as f32 + 0.5).normalize();
                let miss = frame.eye.cross(d).length();
                let px = out.image.get(x, y);
                if miss < 1.0 - 1e-3 {
                    inside += 1;
                    assert!((px - red).abs().max_element() < 1e-5, "{engine:?} ({x}, {y}): {px} is not the red sphere");
                } else if miss > 1.0 + 1e-3 {
                    outside += 1;
                    assert_eq!(px, scene.background, "{engine:?} ({x}, {y})");
                }
            }
        }
        assert!(inside > 300 && outside > 300, "{inside} {outside}");
    }
}

/// A recording sink: what shade() asked for.
#[derive(Default)]
struct Record<R: Real> {
    spawned: Vec<PathRay<R>>,
    shadows: Vec<Ray<R>>,
}

impl<R: Real> ShadeSink<R> for Record<R> {
    fn add(&mut self, _: R::V3) {}
    fn shadow(&mut self, ray: Ray<R>, _: R::V3) {
        self.shadows.push(ray);
    }
    fn spawn(&mut self, child: PathRay<R>) {
        self.spawned.push(child);
    }
}

/// Traces `ray` through the scene, following the refraction branch only, and returns the rays
/// after each hit (the last one escaped), with the hits' primitives.
fn refraction_path<R: Real>(scene: &Scene, ray: Ray<R>, max: usize) -> Vec<(Ray<R>, Option<u32>)> {
    let prims = PrimitiveSet::<R>::from_scene_in(scene, TriangleTest::default());
    let bvh = Bvh::build(&prims);
    let mut pr = PathRay {
        ray,
        key: SampleKey::camera(0, 0, 0),
        kind: RayKind::Camera,
        depth: 1,
        throughput: R::V3::ONE,
        split: R::ONE,
    };
    let mut path = Vec::new();
    for _ in 0..max {
        let hit = bvh.intersect(&pr.ray);
        path.push((pr.ray, hit.map(|h| h.primitive)));
        let Some(hit) = hit else { break };
        let mut rec = Record::<R>::default();
        let mut stats = TraceStats::default();
        let mut scene = scene.clone();
        scene.settings.count_self_hits = true;
        shade(&scene, &prims, &pr, Some(hit), R::ONE, &mut rec, &mut stats);
        assert_eq!(stats.self_hits, 0);
        match rec.spawned.into_iter().find(|c| c.kind == RayKind::Refraction) {
            Some(c) => pr = c,
            None => break,
        }
    }
    path
}

fn glass(ior: f32) -> Material {
    Material { ambient: Vec3::ZERO, diffuse: Vec3::ZERO, transmission: Vec3::ONE, ior, ..Material::default() }
}

/// The 18×18 wall at z = −3 facing the camera, behind the glass of the optics scenes.
fn add_back_wall(b: &mut crate::scene::SceneBuilder, wall: u32) {
    let z = Vec3::Z * -3.0;
    let corners = [(-9.0, -9.0), (9.0, -9.0), (9.0, 9.0), (-9.0, 9.0)].map(|(x, y)| z + Vec3::new(x, y, 0.0));
    add_quad(b, corners, wall);
}

/// Adds the quad a, b, c, d (counter-clockwise seen from the side its normal faces).
fn add_quad(b: &mut crate::scene::SceneBuilder, q: [Vec3; 4], material: u32) {
    b.add_flat_triangle([q[0], q[1], q[2]], material);
    b.add_flat_triangle([q[0], q[2], q[3]], material);
}

/// A glass slab between the planes n·p = ±thickness/2 (4 wide, faces only), n in the xz plane
/// at `tilt` radians from +z, in front of an ambient-lit wall at z = −3.
fn slab_scene(thickness: f32, tilt: f32, width: u32, height: u32) -> (Scene, Vec3) {
    let mut b = crate::scene::SceneBuilder::new("<slab>", camera(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, width, height));
    let wall_colour = Vec3::new(0.2, 0.5, 0.9);
    let wall = b.add_material(Material { ambient: wall_colour, diffuse: Vec3::ZERO, ..Material::default() });
    let g = b.add_material(glass(1.5));
    let n = Vec3::new(tilt.sin(), 0.0, tilt.cos());
    let u = Vec3::Y.cross(n).normalize() * 4.0;
    let v = Vec3::Y * 4.0;
    let front = n * (thickness * 0.5);
    add_quad(&mut b, [front - u - v, front + u - v, front + u + v, front - u + v], g);
    add_quad(&mut b, [-front - u - v, -front - u + v, -front + u + v, -front + u - v], g);
    add_back_wall(&mut b, wall);
    (b.finish(), wall_colour)
}

/// Distance between the line of `ray` and the point `p`.
fn line_distance<R: Real>(ray: &Ray<R>, p: R::V3) -> f64 {
    let d = ray.dir.normalize();
    (p - ray.origin).cross(d).length().to_f64()
}

fn slab_path<R: Real>(scene: &Scene, tilt: f32, thickness: f32) {
    let d = R::V3::from_vec3(-Vec3::Z);
    let ray = Ray::up_to(R::V3::from_vec3(Vec3::new(0.0, 0.1, 4.0)), d, R::INFINITY);
    let path = refraction_path::<R>(scene, ray, 8);
    // Front face, back face, the wall (no refraction there): three hits.
    let prims: Vec<_> = path.iter().map(|(_, p)| p.map(|p| p / 2)).collect();
    assert_eq!(prims, [Some(0), Some(1), Some(2)], "{}: front face, back face, wall", R::NAME);
    let out = path[2].0;
    // Parallel to the incoming ray, shifted sideways by Snell's t·sin(θi − θt)/cos θt.
    assert!((out.dir - d).length().to_f64() < 1e-6, "{}: leaves along {:?}", R::NAME, out.dir);
    let (ti, tt) = (tilt as f64, ((tilt as f64).sin() / 1.5).asin());
    let predicted = thickness as f64 * (ti - tt).sin() / tt.cos();
    let shift = line_distance(&out, ray.origin);
    // Each of the two faces moves its ray's origin by up to one offset: the hit point's error
    // bound γ(4)·(|v0| + |e1·u| + |e2·v|) (the quads' vertices within 6 of the origin, their
    // edges within 12: a box of norm at most 32·γ(4)) plus one ULP per coordinate of a point
    // within 4 of the origin (f32: 8.6e-6; f64: 1.6e-14); that moves the ray's line by as much.
    let step = 32.0 * R::gamma(4).to_f64() + 8.0 * R::EPSILON.to_f64();
    let tolerance = 2.0 * step + 1e-3 * predicted;
    println!("{}: sideways shift {shift:e}, Snell {predicted:e}, tolerance {tolerance:e}", R::NAME);
    assert!((shift - predicted).abs() <= tolerance, "{}: shift {shift:e}, Snell {predicted:e}", R::NAME);
}

/// A refracted ray leaves a glass slab 1e-4 thick: it meets the far face, leaves parallel to
/// its incoming direction shifted sideways as Snell predicts (within two offsets: for f32 the
/// error bound of points on quads of size 8 allows 1.7e-5, against the 1.9e-5 shift itself
/// (measured: off by 2.3e-6); for f64 the
/// prediction holds to 1e-3), and the wall behind the slab shows unchanged in
/// every engine's image.
#[test]
fn a_refracted_ray_leaves_a_thin_glass_slab() {
    let (thickness, tilt) = (1e-4f32, 30f32.to_radians());
    let (scene, wall) = slab_scene(thickness, tilt, 40, 30);
    slab_path::<f64>(&scene, tilt, thickness);
    slab_path::<f32>(&scene, tilt, thickness);
    for engine in ENGINES {
        let out = run(&scene, engine);
        assert_clean(&out, &format!("{engine:?}"));
        for (i, px) in out.image.pixels.iter().enumerate() {
            assert!((*px - wall).abs().max_element() < 1e-6, "{engine:?}: pixel {i} is {px}, not the wall behind");
        }
    }
}

/// Total internal reflection just above the critical angle asin(1/ior) and refraction just
/// below it, through the shading every engine runs: a ray inside a glass slab meets its face
/// at θc ± δ; below, it leaves through the face (origin beyond the face, Snell's direction);
/// above, it is reflected back in (origin inside, mirror direction).
#[test]
fn total_internal_reflection_either_side_of_the_critical_angle() {
    fn check<R: Real>(scene: &Scene, ior: f64, delta: f64) {
        let critical = (1.0 / ior).asin();
        for (theta, tir) in [(critical - delta, false), (critical + delta, true)] {
            let dir = Vec3::new(theta.sin() as f32, 0.0, -theta.cos() as f32);
            let ray = Ray::up_to(R::V3::ZERO, R::V3::from_vec3(dir), R::INFINITY);
            let path = refraction_path::<R>(scene, ray, 2);
            let next = path[1].0;
            let z = next.origin.to_array()[2].to_f64();
            let (dx, dz) = (next.dir.to_array()[0].to_f64(), next.dir.to_array()[2].to_f64());
            let what = format!("{} ior {ior} θc {} δ {delta:e}", R::NAME, if tir { "+" } else { "-" });
            if tir {
                assert!(z > -0.5 && dz > 0.0, "{what}: not reflected back in (z {z}, dir z {dz})");
                assert!((dx - theta.sin()).abs() < 1e-5, "{what}: not the mirror direction");
            } else {
                assert!(z < -0.5 && dz < 0.0, "{what}: did not leave (z {z}, dir z {dz})");
                let sin_t = ior * theta.sin();
                assert!((dx - sin_t).abs() < 1e-3, "{what}: sin θt {dx}, Snell {sin_t}");
            }
        }
    }
    for ior in [1.33f32, 1.5, 2.4] {
        let mut b = crate::scene::SceneBuilder::new("<block>", camera(Vec3::Z * 4.0, Vec3::ZERO, 8, 8));
        let g = b.add_material(glass(ior));
        let (u, v) = (Vec3::X * 9.0, Vec3::Y * 9.0);
        let (f, k) = (Vec3::Z * 0.5, -Vec3::Z * 0.5);
        add_quad(&mut b, [f - u - v, f + u - v, f + u + v, f - u + v], g);
        add_quad(&mut b, [k - u - v, k - u + v, k + u + v, k + u - v], g);
        let scene = b.finish();
        for delta in [1e-2, 1e-3] {
            check::<f32>(&scene, ior as f64, delta);
            check::<f64>(&scene, ior as f64, delta);
        }
        check::<f64>(&scene, ior as f64, 1e-6);
    }
}

/// Coloured spheres lit by ambient light only (no shadow rays: a transparent object still casts
/// shadows in this model), and the same with a clear sphere of IOR 1 in front of them.
fn ior_one_scene(with_glass: bool) -> Scene {
    let mut b = builder(48, 36);
    for (i, c) in [Vec3::new(0.9, 0.2, 0.1), Vec3::new(0.1, 0.8, 0.2), Vec3::new(0.2, 0.3, 0.9)].iter().enumerate() {
        let m = b.add_material(Material { ambient: *c, diffuse: Vec3::ZERO, ..Material::default() });
        b.add_sphere(Vec3::new(-1.2 + 1.2 * i as f32, 0.5, -1.0), 0.5, m);
    }
    let floor = b.add_material(Material { ambient: Vec3::splat(0.4), diffuse: Vec3::ZERO, ..Material::default() });
    add_floor(&mut b, 5.0, 0.0, floor);
    if with_glass {
        let g = b.add_material(glass(1.0));
        b.add_sphere(Vec3::new(0.0, 0.7, 1.0), 0.7, g);
        add_uv_sphere(&mut b, Vec3::new(-1.3, 0.4, 1.2), 0.4, 8, 12, g);
    }
    b.scene_mut().settings.aa = 2;
    b.finish()
}

/// IOR 1 makes an object invisible: the image equals the scene without it. Tolerance: mean
/// absolute difference 1e-4 and at most 1% of pixels off by more than 1/255 (the offsets
/// move each straight-through ray by a few ULPs, which can move a sample across a silhouette);
/// the measured figures are printed.
#[test]
fn ior_one_is_invisible() {
    for engine in ENGINES {
        let without = run(&ior_one_scene(false), engine);
        let with = run(&ior_one_scene(true), engine);
        assert_clean(&with, &format!("{engine:?}"));
        assert!(with.stats.trace.rays.refraction > 0);
        let d = compare(&without.image, &with.image);
        let share = d.pixels_over_1_255 as f64 / d.pixels as f64;
        println!("{engine:?}: mean |diff| {:.2e}, {:.2}% pixels off by > 1/255", d.mean_abs, share * 100.0);
        assert!(d.mean_abs < 1e-4 && share <= 0.01, "{engine:?}: {d:?}");
    }
}

/// Rays through nested glass spheres (radius 1 around radius 0.5) and touching ones (two of
/// radius 0.5 meeting at the origin) along the axis: every surface is met at normal incidence,
/// so the ray goes straight through and out (no self hit, no trapped ray), and in every
/// engine's image the pixel on the axis shows the wall behind.
#[test]
fn rays_through_nested_and_touching_glass_spheres() {
    for (name, spheres, crossings) in [
        ("nested", vec![(Vec3::ZERO, 1.0f32), (Vec3::ZERO, 0.5)], 4),
        ("touching", vec![(Vec3::Z * 0.5, 0.5), (-Vec3::Z * 0.5, 0.5)], 3),
    ] {
        let (w, h) = (33, 33);
        let mut b = crate::scene::SceneBuilder::new(name, camera(Vec3::Z * 5.0, Vec3::ZERO, w, h));
        let wall_colour = Vec3::new(0.2, 0.5, 0.9);
        let wall = b.add_material(Material { ambient: wall_colour, diffuse: Vec3::ZERO, ..Material::default() });
        let g = b.add_material(glass(1.5));
        for (c, r) in spheres {
            b.add_sphere(c, r, g);
        }
        add_back_wall(&mut b, wall);
        b.scene_mut().settings.max_depth = 12;
        let scene = b.finish();
        fn axis<R: Real>(scene: &Scene, name: &str, crossings: usize) {
            let ray = Ray::up_to(R::V3::from_vec3(Vec3::Z * 5.0), R::V3::from_vec3(-Vec3::Z), R::INFINITY);
            let path = refraction_path::<R>(scene, ray, 16);
            // The sphere surfaces, then the wall (triangles 2 and 3).
            let n_spheres = path.iter().take_while(|(_, p)| p.is_some_and(|p| p < 2)).count();
            let last = path.last().unwrap();
            assert_eq!(n_spheres, crossings, "{} {name}: {path:?}", R::NAME);
            assert!(last.1.is_some_and(|p| p >= 2), "{} {name}: ends on {:?}", R::NAME, last.1);
            assert!((last.0.dir - R::V3::from_vec3(-Vec3::Z)).length().to_f64() < 1e-6, "{} {name}", R::NAME);
            assert!(line_distance(&last.0, R::V3::ZERO) < 1e-4, "{} {name}: off the axis", R::NAME);
        }
        axis::<f32>(&scene, name, crossings);
        axis::<f64>(&scene, name, crossings);
        for engine in ENGINES {
            let out = run(&scene, engine);
            assert_clean(&out, &format!("{engine:?} {name}"));
            let centre = out.image.get(w / 2, h / 2);
            assert!((centre - wall_colour).abs().max_element() < 1e-5, "{engine:?} {name}: centre {centre}");
        }
    }
}

/// The guarantee of the error-bound offset, checked against the exact surface (in f64, where
/// the f32 data and the f32 origins are exact): for hits on a triangle and on a sphere at scale
/// 1e-4, 1 and 1e4, and at scales 1 and 1e4 moved to 1e5 and to Embree's far corner (f32 has
/// no 1e-4-sized triangle at 1e5), the origin offset along the
/// geometric normal lies strictly on that side of the exact surface, and offset along its
/// negation strictly on the other; and the move is small: at most 2⁻¹⁸ of the magnitudes
/// involved.
#[test]
fn offset_origins_lie_strictly_on_their_side_of_the_exact_surface() {
    use crate::shading::surface::surface_point;
    use octoray_intersect::geometry::offset_ray_origin;
    let mut seed = 0x2545f4914f6cdd1du64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 40) as f32 / (1u64 << 24) as f32
    };
    let exact = |v: Vec3| glam::DVec3::new(v.x as f64, v.y as f64, v.z as f64);
    let mut checked = 0;
    let far = [Vec3::ZERO, Vec3::splat(1e5), Vec3::new(148376.0, 1234.0, -223423.0)];
    for (s, shifts) in [(1e-4f32, &far[..1]), (1.0, &far[..]), (1e4, &far[..])] {
        for &t in shifts {
            let tri =
                [Vec3::new(-1.0, -0.3, 0.2), Vec3::new(1.3, -0.8, -0.4), Vec3::new(0.1, 1.1, 0.5)].map(|p| p * s + t);
            let (center, radius) = (Vec3::new(0.3, 0.2, -3.0) * s + t, 0.7 * s);
            let mut b = crate::scene::SceneBuilder::new("<offsets>", camera(Vec3::Z * 4.0, Vec3::ZERO, 4, 4));
            let m = b.add_material(material(Vec3::ONE));
            b.add_sphere(center, radius, m);
            assert!(b.add_flat_triangle(tri, m));
            let scene = b.finish();
            let prims = PrimitiveSet::<f32>::from_scene_in(&scene, TriangleTest::default());
            let n_exact = (exact(tri[1]) - exact(tri[0])).cross(exact(tri[2]) - exact(tri[0]));
            for _ in 0..300 {
                // A ray from a random point around the scene to a random point of the primitive.
                let o = (Vec3::new(uniform(), uniform(), uniform()) * 8.0 - 4.0) * s + t;
                let (u, v) = (uniform(), uniform());
                let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
                let on_triangle = tri[0] + (tri[1] - tri[0]) * u + (tri[2] - tri[0]) * v;
                let dir = Vec3::new(uniform(), uniform(), uniform()) * 2.0 - 1.0;
                let on_sphere = center + dir.normalize() * radius;
                for (prim, target) in [(0u32, on_sphere), (1, on_triangle)] {
                    let ray = Ray::new(o, (target - o).normalize());
                    let Some(hit) = prims.intersect(prim, &ray) else { continue };
                    let sp = surface_point(&scene, &prims, &hit, &ray);
                    let magnitude = sp.p.abs().max_element().max(center.abs().max_element());
                    for side in [1.0f32, -1.0] {
                        let q = offset_ray_origin(sp.p, sp.p_error, sp.ng * side);
                        let what = format!("scale {s:e} shift {t} prim {prim} side {side}: p {} q {q}", sp.p);
                        assert!((q - sp.p).length() <= magnitude * 2f32.powi(-18), "{what}: moved too far");
                        // Signed distance of q from the exact surface, positive on ng's side.
                        let dist = if prim == 0 {
                            let outward = if sp.entering { 1.0 } else { -1.0 };
                            ((exact(q) - exact(center)).length() - radius as f64) * outward
                        } else {
                            (exact(q) - exact(tri[0])).dot(n_exact) * exact(sp.ng).dot(n_exact).signum()
                        };
                        assert!(dist * side as f64 > 0.0, "{what}: on the wrong side ({dist:e})");
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 5000, "{checked}");
}
