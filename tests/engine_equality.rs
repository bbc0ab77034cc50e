//! The packet engine renders the scalar reference's image: for every scene in scenes/ and for
//! 200 random scenes using every effect, at least 99.9% of 8-bit pixels identical and no
//! channel off by more than 1/255. The figures are printed; exact equality is the aim.

use octoray::formats::load_scene;
use octoray::render::diff::{compare, compare_8bit};
use octoray::render::{Engine, RenderOptions, render};
use octoray::scene::Scene;
use octoray::testutil::random_scene;
use std::path::Path;

struct Agreement {
    pixels: usize,
    differing_8bit: usize,
    max_8bit: f32,
    max_float: f32,
}

fn agree(scene: &Scene) -> Agreement {
    let run = |engine| render(scene, &RenderOptions { engine, ..Default::default() }, &|_| {}).unwrap();
    let p = run(Engine::Packet);
    let s = run(Engine::Scalar);
    assert_eq!(p.stats.trace, s.stats.trace, "{}: both engines trace the same rays", scene.source.display());
    assert_eq!(p.stats.trace.nonfinite_samples, 0);
    let q = compare_8bit(&p.image, &s.image);
    let f = compare(&p.image, &s.image);
    Agreement { pixels: q.pixels, differing_8bit: q.differing_pixels, max_8bit: q.max_abs, max_float: f.max_abs }
}

fn check(name: &str, a: &Agreement) {
    let identical = 1.0 - a.differing_8bit as f64 / a.pixels as f64;
    println!(
        "{name}: {:.4}% identical 8-bit pixels, max {:.0}/255, max float difference {:.2e}",
        100.0 * identical,
        a.max_8bit * 255.0,
        a.max_float
    );
    assert!(identical >= 0.999, "{name}: only {:.4}% identical", 100.0 * identical);
    assert!(a.max_8bit <= 1.0 / 255.0 + 1e-6, "{name}: a channel is off by {}/255", a.max_8bit * 255.0);
}

#[test]
fn every_scene_in_scenes_renders_the_same_with_both_engines() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if !matches!(path.extension().and_then(|e| e.to_str()), Some("toml" | "nff")) {
            continue;
        }
        let mut scene = load_scene(&path).unwrap();
        // A quarter of the size in each direction keeps CI quick; same framing.
        scene.camera.width /= 4;
        scene.camera.height /= 4;
        check(&path.display().to_string(), &agree(&scene));
        seen += 1;
    }
    assert!(seen >= 4, "expected the four scenes, found {seen}");
}

#[test]
fn two_hundred_random_scenes_render_the_same_with_both_engines() {
    let (mut pixels, mut differing, mut max) = (0, 0, 0.0f32);
    for seed in 0..200 {
        let scene = random_scene(seed, 24, 18);
        let a = agree(&scene);
        check(&format!("random scene {seed}"), &a);
        pixels += a.pixels;
        differing += a.differing_8bit;
        max = max.max(a.max_8bit);
    }
    println!(
        "200 random scenes: {differing} of {pixels} 8-bit pixels differ ({:.5}%), max {:.0}/255",
        100.0 * differing as f64 / pixels as f64,
        max * 255.0
    );
}

#[test]
fn queues_stay_bounded_whatever_the_sample_counts() {
    use octoray::render::wavefront::{QUEUE_CAPACITY, arena_bound};
    // 8×8 AA, 8×8 sphere-light samples and 8×8 gloss: 64 camera rays per pixel, 64 shadow rays
    // per light per hit, 64 gloss rays per glossy hit.
    let mut scene = octoray::testutil::showcase(32, 32);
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
    let bound = arena_bound(scene.settings.max_depth, QUEUE_CAPACITY, 16 * 16);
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

/// The packet engine makes a whole 4×2 block's camera rays 8 lanes at once; each lane must be
/// the scalar engine's camera ray, bit for bit, for any camera, pixel, sample and pattern.
#[test]
fn camera_rays_made_8_at_once_are_the_scalar_camera_rays() {
    use glam::Vec3;
    use octoray::render::shading::{camera_ray, camera_rays8};
    use octoray::sampling::SamplePattern;
    use octoray::scene::Camera;
    let cameras = [
        Camera {
            eye: Vec3::new(0.0, 2.5, 7.0),
            look_at: Vec3::new(0.0, 0.8, 0.0),
            up: Vec3::Y,
            vfov_deg: 45.0,
            width: 800,
            height: 600,
        },
        Camera {
            eye: Vec3::new(1e4, -3.0, 0.5),
            look_at: Vec3::new(1e4 + 1.0, -3.0, 0.2),
            up: Vec3::Z,
            vfov_deg: 120.0,
            width: 37,
            height: 1001,
        },
        Camera {
            eye: Vec3::new(-0.3, 0.1, 1e-3),
            look_at: Vec3::ZERO,
            up: Vec3::new(0.3, 1.0, 0.0),
            vfov_deg: 5.0,
            width: 4096,
            height: 2,
        },
    ];
    let mut checked = 0;
    for cam in &cameras {
        let frame = cam.frame();
        for pattern in SamplePattern::ALL {
            for aa in [1, 3, 8] {
                for (bx, by) in [(0, 0), (cam.width - 4, cam.height - 2), (cam.width / 2, cam.height / 3)] {
                    for s in [0, aa * aa - 1, aa * aa / 2] {
                        let xs = std::array::from_fn(|i| bx + (i as u32 % 4));
                        let ys = std::array::from_fn(|i| by + (i as u32 / 4));
                        let rays = camera_rays8(&frame, 99, cam.width, &xs, &ys, s, aa, pattern);
                        for i in 0..8 {
                            let pr = camera_ray::<f32>(&frame, 99, cam.width, xs[i], ys[i], s, aa, pattern);
                            assert_eq!(rays.keys[i], pr.key);
                            let d = rays.dir.lane(i);
                            assert_eq!(d.to_array().map(f32::to_bits), pr.ray.dir.to_array().map(f32::to_bits));
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    assert_eq!(checked, 3 * 3 * 3 * 3 * 3 * 8);
}
