//! The packet engine renders the scalar reference's image bit for bit: every scene in scenes/
//! (and its subfolders) and 200 random scenes using every effect, every pixel's three floats
//! identical, and both engines tracing the same rays. Then the 8-wide stages against the
//! reference's one-ray code, lane for lane.

use crate::testutil::random_scene;
use octoray::formats::load_scene;
use octoray::scene::Scene;
use octoray::{Engine, RenderOptions, render};
use std::path::{Path, PathBuf};

/// Renders `scene` with both engines and asserts the images are identical to the bit.
fn assert_engines_agree(name: &str, scene: &Scene) {
    let run = |engine| render(scene, &RenderOptions { engine, ..Default::default() }, &|_| {}).unwrap();
    let p = run(Engine::Packet);
    let s = run(Engine::Scalar);
    assert_eq!(p.stats.trace, s.stats.trace, "{name}: both engines trace the same rays");
    assert_eq!(p.stats.trace.nonfinite_samples, 0, "{name}");
    let bits = |v: glam::Vec3| v.to_array().map(f32::to_bits);
    let differing = p.image.pixels.iter().zip(&s.image.pixels).filter(|(a, b)| bits(**a) != bits(**b)).count();
    assert_eq!(differing, 0, "{name}: {differing} of {} pixels differ between the engines", p.image.pixels.len());
}

/// Every scene file under `dir`, subfolders included, in name order.
fn scene_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(scene_files(&path));
        } else if matches!(path.extension().and_then(|e| e.to_str()), Some("toml" | "nff")) {
            out.push(path);
        }
    }
    out.sort();
    out
}

#[test]
fn every_scene_in_scenes_renders_the_same_bits_with_both_engines() {
    let files = scene_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"));
    for path in &files {
        let mut scene = load_scene(path).unwrap();
        // A quarter of the size in each direction keeps CI quick; same framing.
        scene.camera.width = (scene.camera.width / 4).max(1);
        scene.camera.height = (scene.camera.height / 4).max(1);
        assert_engines_agree(&path.display().to_string(), &scene);
    }
    assert!(files.len() >= 20, "expected the scenes of scenes/, scenes/bench and scenes/hard, found {}", files.len());
}

#[test]
fn two_hundred_random_scenes_render_the_same_bits_with_both_engines() {
    for seed in 0..200 {
        assert_engines_agree(&format!("random scene {seed}"), &random_scene(seed, 24, 18));
    }
}

/// Each new effect on its own and together, in scenes made for them: a thin lens (in front of,
/// at and behind the scene), translucent glass, both, and a lens with one sample a pixel.
#[test]
fn depth_of_field_and_translucency_render_the_same_bits_with_both_engines() {
    use octoray::scene::{Gloss, Lens};
    for (name, radius, focus, lobe, aa) in [
        ("lens near focus", 0.3, 2.0, 0.0, 3),
        ("lens", 0.2, 5.5, 0.0, 2),
        ("lens far focus", 0.5, 20.0, 0.0, 4),
        ("translucency", 0.0, 1.0, 0.2, 2),
        ("lens and translucency", 0.25, 6.0, 0.3, 3),
        ("lens, aa 1", 0.3, 4.0, 0.1, 1),
    ] {
        let mut scene = crate::testutil::showcase(37, 23);
        scene.settings.aa = aa;
        scene.camera.lens = if radius > 0.0 { Lens { radius, focus_distance: focus } } else { Lens::PINHOLE };
        for m in &mut scene.materials {
            m.translucency = Gloss { radius: lobe, samples: 3 };
        }
        assert_engines_agree(name, &scene);
    }
}

/// Motion blur: moving spheres, triangles and mesh spheres with every other effect (the random
/// scenes' lenses, gloss, glass, translucency, area lights), packet against scalar.
#[test]
fn a_hundred_random_scenes_with_motion_render_the_same_bits_with_both_engines() {
    for seed in 0..100 {
        let mut scene = crate::testutil::random_motion_scene(seed, 24, 18);
        assert!(scene.motion.has_moving());
        assert_engines_agree(&format!("random motion scene {seed}"), &scene);
        // Counting self hits shades a ray at a time in the packet engine: that path too.
        if seed % 10 == 0 {
            scene.settings.count_self_hits = true;
            assert_engines_agree(&format!("random motion scene {seed}, self hits counted"), &scene);
        }
    }
}

/// A floor, a smooth mesh sphere and a mirror ball, then the same three again with another
/// material (`twice`): every hit on them is an exact tie between a primitive and its later twin.
fn coincident_scene(twice: bool) -> Scene {
    use crate::testutil::{add_floor, add_uv_sphere, builder, material};
    use glam::Vec3;
    let mut b = builder(40, 30);
    b.scene_mut().settings.aa = 2;
    let first = b.add_material(octoray::scene::Material { reflectivity: Vec3::splat(0.3), ..material(Vec3::X) });
    let second = b.add_material(material(Vec3::Y));
    b.add_light(octoray::scene::Light::Point { position: Vec3::new(2.0, 6.0, 3.0), color: Vec3::splat(0.9) });
    for m in if twice { vec![first, second] } else { vec![first] } {
        add_floor(&mut b, 4.0, 0.0, m);
        add_uv_sphere(&mut b, Vec3::new(-0.7, 0.8, 0.2), 0.8, 10, 14, m);
        b.add_sphere(Vec3::new(1.2, 0.6, -0.4), 0.6, m);
    }
    b.finish()
}

/// The tie rule in images: of coincident surfaces, the one listed first is what every engine
/// shows, so the scene with the later twins renders the scene without them, bit for bit.
#[test]
fn coincident_surfaces_show_the_one_listed_first_in_every_engine() {
    let (once, twice) = (coincident_scene(false), coincident_scene(true));
    assert_engines_agree("coincident surfaces", &twice);
    for engine in [Engine::Packet, Engine::Scalar, Engine::Scalar64] {
        let run = |scene: &Scene| render(scene, &RenderOptions { engine, ..Default::default() }, &|_| {}).unwrap();
        let (a, b) = (run(&once), run(&twice));
        let bits = crate::testutil::pixel_bits;
        assert_eq!(bits(&a), bits(&b), "{engine:?}: the later twins changed the image");
        assert_eq!(a.stats.trace.rays, b.stats.trace.rays, "{engine:?}");
    }
}

#[test]
fn queues_stay_bounded_whatever_the_sample_counts() {
    use octoray::engine::wavefront::{QUEUE_CAPACITY, arena_bound, shadow_queues};
    // 8×8 AA, 8×8 sphere-light samples and 8×8 gloss: 64 camera rays per pixel, 64 shadow rays
    // per light per hit, 64 gloss rays per glossy hit.
    let mut scene = crate::testutil::showcase(32, 32);
    scene.settings.aa = 8;
    for l in &mut scene.lights {
        if let octoray::scene::Light::Sphere { samples, .. } = l {
            *samples = 8;
        }
    }
    for m in &mut scene.materials {
        m.gloss.samples = 8;
    }
    let out = render(&scene, &RenderOptions { tile_size: 16, ..Default::default() }, &|_| {}).unwrap();
    let q = out.stats.queues;
    let bound = arena_bound(scene.settings.max_depth, QUEUE_CAPACITY, 16 * 16, shadow_queues(&scene));
    println!(
        "{} rays traced; peak queue {} rays (capacity {QUEUE_CAPACITY}); arena {} bytes (bound {bound})",
        out.stats.trace.rays.total(),
        q.peak_queue_rays,
        q.arena_bytes
    );
    assert!(out.stats.trace.rays.gloss > 0 && out.stats.trace.rays.shadow > 0);
    assert!(q.peak_queue_rays <= QUEUE_CAPACITY, "a queue grew to {}", q.peak_queue_rays);
    // The arena starts as one chunk of `bound` bytes (rounded up by bumpalo): it never grew.
    let first_chunk = bumpalo::Bump::with_capacity(bound).allocated_bytes();
    assert!(q.arena_bytes <= first_chunk, "arena grew to {} bytes past its {first_chunk}-byte chunk", q.arena_bytes);
    // The tile's rays far outnumber what the queues hold at once.
    assert!(out.stats.trace.rays.total() as usize > 16 * QUEUE_CAPACITY);
}
