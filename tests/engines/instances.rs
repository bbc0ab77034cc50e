//! Instanced scenes: both engines render the same bits, a placement under the identity renders
//! the plain mesh's bits, and an instanced scene equals its flattened copy within float
//! rounding.

use crate::testutil::{
    add_floor, add_uv_sphere, builder, flatten, instanced_scene, material, pixel_bits as bits, placement,
};
use glam::Vec3;
use octoray::metrics::compare;
use octoray::scene::{Light, Scene, Transform};
use octoray::{Engine, RenderOptions, render};

fn run(scene: &Scene, engine: Engine) -> octoray::RenderOutput {
    render(scene, &RenderOptions { engine, ..Default::default() }, &|_| {}).unwrap()
}

#[test]
fn random_instanced_scenes_render_the_same_bits_with_both_engines() {
    for seed in 0..60 {
        let scene = instanced_scene(seed, 24, 18);
        assert!(scene.is_instanced());
        let (p, s) = (run(&scene, Engine::Packet), run(&scene, Engine::Scalar));
        assert_eq!(p.stats.trace, s.stats.trace, "seed {seed}: both engines trace the same rays");
        assert_eq!(bits(&p), bits(&s), "seed {seed}: the engines' images differ");
    }
}

/// A floor, a mirror ball and a smooth mesh sphere, the mesh sphere either the scene's own
/// or a prototype placed by `place`.
fn ball_scene(place: Option<&[Transform]>) -> Scene {
    let mut b = builder(96, 72);
    b.scene_mut().settings.aa = 2;
    let floor = b.add_material(material(Vec3::new(0.7, 0.6, 0.5)));
    let mirror =
        b.add_material(octoray::scene::Material { reflectivity: Vec3::splat(0.6), ..material(Vec3::splat(0.3)) });
    let glass = b.add_material(octoray::scene::Material {
        transmission: Vec3::splat(0.8),
        ior: 1.4,
        ..material(Vec3::new(0.2, 0.5, 0.8))
    });
    add_floor(&mut b, 5.0, 0.0, floor);
    b.add_sphere(Vec3::new(1.4, 0.6, -0.5), 0.6, mirror);
    b.add_light(Light::Point { position: Vec3::new(2.0, 6.0, 3.0), color: Vec3::splat(0.9) });
    match place {
        None => add_uv_sphere(&mut b, Vec3::new(-0.6, 0.8, 0.3), 0.8, 12, 18, glass),
        Some(ts) => {
            let proto = b.begin_prototype("ball");
            add_uv_sphere(&mut b, Vec3::new(-0.6, 0.8, 0.3), 0.8, 12, 18, glass);
            b.end_prototype();
            for &t in ts {
                b.add_instance(proto, t);
            }
        }
    }
    b.finish()
}

#[test]
fn a_placement_under_the_identity_renders_the_plain_meshs_bits() {
    let plain = ball_scene(None);
    let placed = ball_scene(Some(&[Transform::IDENTITY]));
    for engine in [Engine::Packet, Engine::Scalar, Engine::Scalar64] {
        let (a, b) = (run(&plain, engine), run(&placed, engine));
        assert_eq!(bits(&a), bits(&b), "{engine:?}");
        assert_eq!(a.stats.trace, b.stats.trace, "{engine:?}");
    }
}

#[test]
fn an_instanced_scene_equals_its_flattened_copy_within_rounding() {
    let ts = [
        placement(Vec3::Y, 0.7, Vec3::splat(0.9), Vec3::new(1.5, 0.1, 0.6)),
        placement(Vec3::new(1.0, 1.0, 0.0).normalize(), 2.1, Vec3::new(0.6, 1.3, 0.8), Vec3::new(-0.8, 0.3, -1.2)),
        placement(Vec3::X, -0.4, Vec3::new(-0.7, 0.7, 0.7), Vec3::new(0.3, 0.2, 1.4)),
    ];
    let placed = ball_scene(Some(&ts));
    let flat = flatten(&placed);
    assert!(!flat.is_instanced() && flat.triangles.len() == placed.instanced_triangle_count() as usize);
    for engine in [Engine::Packet, Engine::Scalar] {
        let d = compare(&run(&placed, engine).image, &run(&flat, engine).image);
        assert!(d.psnr >= 60.0, "{engine:?}: PSNR {} dB against the flattened scene", d.psnr);
    }
}

/// What the packet engine's structures and the scene model hold for `scene`, in bytes.
fn held_bytes(scene: &Scene) -> usize {
    let built = octoray::engine::PacketScene::build_layout(scene, Default::default(), Default::default());
    built.geometry().memory_bytes() + scene.geometry_sizes().bytes
}

#[test]
fn memory_follows_the_unique_geometry_not_the_placements() {
    let at = |k: usize| {
        placement(Vec3::Y, k as f32, Vec3::splat(0.2), Vec3::new((k % 40) as f32 * 0.3, 0.0, (k / 40) as f32 * 0.3))
    };
    let few: Vec<Transform> = (0..10).map(at).collect();
    let many: Vec<Transform> = (0..1000).map(at).collect();
    let (a, b) = (ball_scene(Some(&few)), ball_scene(Some(&many)));
    let tris = b.prototypes[0].triangles.len() as u64;
    assert_eq!(b.instanced_triangle_count() - a.instanced_triangle_count(), 990 * tris);
    let (ma, mb) = (held_bytes(&a), held_bytes(&b));
    // Each further placement costs its transform and its share of the top-level tree, not
    // the mesh's triangles (about 20 KB of structures per copy once flattened).
    let per_placement = (mb - ma) as f64 / 990.0;
    assert!(per_placement < 256.0, "{per_placement} bytes per placement ({ma} -> {mb})");
    let flat = held_bytes(&flatten(&b));
    assert!(mb * 20 < flat, "instanced {mb} bytes, flattened {flat}");
}

#[test]
fn more_placed_primitives_than_32_bit_numbers_is_an_error_naming_the_count() {
    let mut b = builder(8, 6);
    let m = b.add_material(material(Vec3::ONE));
    let proto = b.begin_prototype("grid");
    add_floor(&mut b, 1.0, 0.0, m);
    for k in 0..50_000 {
        b.add_sphere(Vec3::new(k as f32, 0.0, 0.0), 0.1, m);
    }
    b.end_prototype();
    let per = b.scene().prototypes[0].primitive_count() as u64;
    let n = u32::MAX as u64 / per + 1;
    for k in 0..n {
        b.add_instance(proto, placement(Vec3::Y, 0.0, Vec3::ONE, Vec3::new(0.0, k as f32, 0.0)));
    }
    let scene = b.finish();
    let placed = scene.instanced_primitive_count();
    assert!(placed > u32::MAX as u64 - 1);
    for engine in [Engine::Packet, Engine::Scalar] {
        let Err(e) = render(&scene, &RenderOptions { engine, ..Default::default() }, &|_| {}) else {
            panic!("{engine:?}: rendered");
        };
        let e = e.to_string();
        assert_eq!(
            e,
            format!(
                "<test>: {placed} primitives once every placement is counted: at most 4294967294 fit (fewer placements or smaller meshes)"
            ),
            "{engine:?}"
        );
    }
}
