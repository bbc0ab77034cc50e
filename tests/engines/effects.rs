//! Only the effects a scene calls for are simulated: exact ray counts from the scene, for both
//! engines; zero-weight effects trace nothing and change nothing; stages and kernels that a
//! scene does not need are not built.

use crate::testutil::{add_floor, builder, material};
use glam::Vec3;
use octoray::engine::ScenePrimitiveSet;
use octoray::scene::{Gloss, Light, Material, Scene, SceneBuilder};
use octoray::{Engine, RenderOptions, RenderOutput, render};
use octoray_intersect::accel::{PacketBvh, PrimitiveSet};

const W: u32 = 24;
const H: u32 = 18;

fn run(scene: &Scene, engine: Engine) -> RenderOutput {
    render(scene, &RenderOptions { engine, ..Default::default() }, &|_| {}).unwrap()
}

/// Both engines, which must agree on every counter; returns the packet engine's output.
fn run_both(scene: &Scene) -> RenderOutput {
    let p = run(scene, Engine::Packet);
    let s = run(scene, Engine::Scalar);
    assert_eq!(p.stats.trace, s.stats.trace, "both engines count the same rays");
    assert_eq!(p.image.pixels, s.image.pixels);
    p
}

/// A floor facing +y (and a small table top above it, also facing +y) under lights high above
/// it, seen from above: every hit faces every light, so every light sample sends its ray.
fn floor_scene(lights: &[Light], floor: Material) -> SceneBuilder {
    let mut b = builder(W, H);
    let m = b.add_material(floor);
    add_floor(&mut b, 3.0, 0.0, m);
    let top = b.add_material(material(Vec3::new(0.3, 0.7, 0.2)));
    b.add_flat_triangle([Vec3::new(-0.5, 0.6, 0.5), Vec3::new(0.5, 0.6, 0.5), Vec3::new(0.0, 0.6, -0.5)], top);
    for l in lights {
        b.add_light(l.clone());
    }
    b
}

fn point(x: f32) -> Light {
    Light::Point { position: Vec3::new(x, 6.0, 1.0), color: Vec3::splat(0.4) }
}

#[test]
fn point_lights_cost_one_shadow_ray_per_light_per_camera_hit() {
    for l in 0..4 {
        let lights: Vec<Light> = (0..l).map(|i| point(i as f32 - 1.5)).collect();
        let scene = floor_scene(&lights, material(Vec3::splat(0.8))).finish();
        let out = run_both(&scene);
        let t = out.stats.trace;
        assert_eq!(t.rays.camera, (W * H) as u64);
        assert!(t.camera_hits > 0 && t.camera_hits < t.rays.camera, "some pixels see the background");
        assert_eq!(t.rays.shadow, l as u64 * t.camera_hits, "{l} point lights");
        assert_eq!((t.rays.reflection, t.rays.gloss, t.rays.refraction), (0, 0, 0));
        assert_eq!(out.stats.queues.ray_queues, 1, "no secondary queue without reflection or refraction");
    }
}

#[test]
fn aa_multiplies_camera_rays_and_hits_drive_shadow_rays() {
    let mut scene = floor_scene(&[point(0.0), point(1.0)], material(Vec3::splat(0.8))).finish();
    scene.settings.aa = 3;
    let t = run_both(&scene).stats.trace;
    assert_eq!(t.rays.camera, 9 * (W * H) as u64);
    assert_eq!(t.rays.shadow, 2 * t.camera_hits);
}

#[test]
fn sphere_lights_cost_n_squared_shadow_rays_and_radius_0_costs_one() {
    let area = |radius, samples| Light::Sphere { center: Vec3::new(0.0, 6.0, 1.0), radius, color: Vec3::ONE, samples };
    for (light, per_hit) in [(area(1.0, 3), 9), (area(1.0, 1), 1), (area(0.0, 8), 1), (area(0.5, 5), 25)] {
        let scene = floor_scene(std::slice::from_ref(&light), material(Vec3::splat(0.8))).finish();
        let t = run_both(&scene).stats.trace;
        assert_eq!(t.rays.shadow, per_hit * t.camera_hits, "{light:?}");
    }
}

#[test]
fn materials_that_are_not_lit_and_black_lights_send_no_shadow_rays() {
    let black = Light::Point { position: Vec3::new(0.0, 5.0, 0.0), color: Vec3::ZERO };
    let scene = floor_scene(&[point(0.0), black], material(Vec3::splat(0.8))).finish();
    let t = run_both(&scene).stats.trace;
    assert_eq!(t.rays.shadow, t.camera_hits, "the black light sends none");
    // Kd = Ks = 0 everywhere: nothing to light.
    let mut scene = floor_scene(&[point(0.0)], Material { diffuse: Vec3::ZERO, ..material(Vec3::ZERO) }).finish();
    scene.materials[1].diffuse = Vec3::ZERO;
    assert_eq!(run_both(&scene).stats.trace.rays.shadow, 0);
}

/// A floor (mirror kr 0.3) and one sphere of material `ball`, max depth 2: each camera hit on
/// a reflective surface spawns its rays, which spawn nothing more.
fn mirror_scene(ball: Material) -> Scene {
    let mut b = floor_scene(&[point(0.5)], Material { reflectivity: Vec3::splat(0.3), ..material(Vec3::splat(0.8)) });
    let m = b.add_material(ball);
    b.add_sphere(Vec3::new(0.8, 0.7, 0.3), 0.7, m);
    let mut s = b.finish();
    s.settings.max_depth = 2;
    s
}

#[test]
fn gloss_3x3_on_one_material_multiplies_its_reflection_rays_by_9() {
    let ball = Material { reflectivity: Vec3::splat(0.5), ..material(Vec3::new(0.8, 0.2, 0.2)) };
    let floor_only = run_both(&mirror_scene(Material { reflectivity: Vec3::ZERO, ..ball.clone() })).stats.trace;
    let mirror = run_both(&mirror_scene(ball.clone())).stats.trace;
    let glossy = run_both(&mirror_scene(Material { gloss: Gloss { radius: 0.1, samples: 3 }, ..ball.clone() }));
    let g = glossy.stats.trace;
    let floor_rays = floor_only.rays.reflection;
    let ball_rays = mirror.rays.reflection - floor_rays;
    assert!(floor_rays > 0 && ball_rays > 0);
    assert_eq!(mirror.rays.gloss, 0);
    assert_eq!(g.rays.reflection, floor_rays, "the floor's mirror rays do not change");
    assert_eq!(g.rays.gloss, 9 * ball_rays, "3x3 gloss: 9 rays per mirror ray of the ball");
    assert_eq!(g.rays.camera, mirror.rays.camera);
    assert_eq!(g.camera_hits, mirror.camera_hits);
    assert_eq!(glossy.stats.queues.ray_queues, 2, "camera queue and one secondary depth");
}

#[test]
fn declared_effects_with_zero_weight_trace_nothing_and_change_nothing() {
    let ball = material(Vec3::new(0.8, 0.2, 0.2));
    let plain = mirror_scene(ball.clone());
    // The same scene declaring gloss without reflectivity, an index of refraction without
    // transmission, a radius-0 sphere light with 8×8 samples, a black sphere light, gloss of
    // radius 0 with 5×5 samples on the floor's mirror.
    let mut zero =
        mirror_scene(Material { gloss: Gloss { radius: 0.2, samples: 4 }, ior: 1.5, transmission: Vec3::ZERO, ..ball });
    zero.materials[0].gloss = Gloss { radius: 0.0, samples: 5 };
    zero.lights[0] = match zero.lights[0] {
        Light::Point { position, color } => Light::Sphere { center: position, radius: 0.0, color, samples: 8 },
        _ => unreachable!(),
    };
    zero.lights.push(Light::Sphere { center: Vec3::new(1.0, 4.0, 0.0), radius: 1.0, color: Vec3::ZERO, samples: 4 });
    assert!(!zero.effects().gloss && !zero.effects().refraction && !zero.effects().area_lights);
    let a = run_both(&plain);
    let b = run_both(&zero);
    assert_eq!(a.stats.trace, b.stats.trace);
    assert_eq!(a.image.pixels, b.image.pixels);
    assert_eq!(a.stats.queues.ray_queues, b.stats.queues.ray_queues);
}

#[test]
fn refraction_rays_only_from_transmissive_materials() {
    let glass = Material { transmission: Vec3::splat(0.9), ior: 1.5, ..material(Vec3::splat(0.05)) };
    let t = run_both(&mirror_scene(glass)).stats.trace;
    assert!(t.rays.refraction > 0);
    let t = run_both(&mirror_scene(material(Vec3::splat(0.5)))).stats.trace;
    assert_eq!(t.rays.refraction, 0);
}

#[test]
fn no_sphere_batches_without_spheres_and_no_triangle_batches_without_triangles() {
    let tris = floor_scene(&[point(0.0)], material(Vec3::ONE)).finish();
    let bvh = PacketBvh::build(&PrimitiveSet::<f32>::from_scene(&tris));
    assert!(bvh.leaves().spheres.is_empty() && !bvh.leaves().triangles.is_empty());
    let mut b = builder(W, H);
    let m = b.add_material(material(Vec3::ONE));
    b.add_sphere(Vec3::ZERO, 1.0, m);
    let spheres = b.finish();
    let bvh = PacketBvh::build(&PrimitiveSet::<f32>::from_scene(&spheres));
    assert!(bvh.leaves().triangles.is_empty() && !bvh.leaves().spheres.is_empty());
    assert_eq!(spheres.effects().names(), ["spheres"]);
}

#[test]
fn the_packet_engine_reports_time_per_stage() {
    let scene = mirror_scene(Material { reflectivity: Vec3::splat(0.5), ..material(Vec3::ONE) });
    let p = run(&scene, Engine::Packet).stats.stages;
    let a = p.as_array();
    assert!(a.iter().all(|t| *t >= 0.0), "{p:?}");
    assert!(p.shading > 0.0 && p.closest_hit > 0.0 && p.secondary > 0.0, "{p:?}");
    let s = run(&scene, Engine::Scalar).stats.stages;
    assert_eq!(s.total(), 0.0, "the scalar engine has no stages");
}
