//! Glossy transmission (translucency): a lobe of radius 0 or of one sample is clear glass, bit
//! for bit; a lobe of N×N traces N² rays per transmitting hit, and blurs what is seen through
//! the glass.

use crate::testutil::showcase;
use glam::Vec3;
use octoray::scene::{Gloss, Scene};
use octoray::{Engine, RenderOptions, RenderOutput, render};

fn run(scene: &Scene, engine: Engine) -> RenderOutput {
    render(scene, &RenderOptions { engine, ..Default::default() }, &|_| {}).unwrap()
}

fn translucent(lobe: Gloss) -> Scene {
    let mut s = showcase(40, 30);
    for m in &mut s.materials {
        if m.transmits() {
            m.translucency = lobe;
        }
    }
    s
}

#[test]
fn translucency_zero_is_clear_glass_bit_for_bit() {
    for engine in [Engine::Packet, Engine::Scalar] {
        let clear = run(&translucent(Gloss::NONE), engine);
        assert!(clear.stats.trace.rays.refraction > 0);
        for lobe in [Gloss { radius: 0.0, samples: 4 }, Gloss { radius: 0.2, samples: 1 }] {
            let out = run(&translucent(lobe), engine);
            assert_eq!(out.image.pixels, clear.image.pixels, "{engine:?} {lobe:?}");
            assert_eq!(out.stats.trace, clear.stats.trace, "{engine:?} {lobe:?}");
            assert_eq!(out.stats.trace.rays.translucency, 0);
        }
    }
}

#[test]
fn a_translucent_lobe_replaces_each_refracted_ray_by_n_squared_rays() {
    // One glass triangle facing the camera in front of the background: every camera hit on it
    // refracts once (into nothing), or sends 3×3 translucency rays.
    let glass_pane = |lobe| {
        let mut b = crate::testutil::builder(24, 18);
        let m = b.add_material(octoray::scene::Material {
            transmission: Vec3::splat(0.8),
            ior: 1.3,
            translucency: lobe,
            ..crate::testutil::material(Vec3::splat(0.1))
        });
        b.add_flat_triangle([Vec3::new(-3.0, -2.0, 0.0), Vec3::new(3.0, -2.0, 0.0), Vec3::new(0.0, 4.0, 0.0)], m);
        b.finish()
    };
    let clear = run(&glass_pane(Gloss::NONE), Engine::Packet).stats.trace;
    let lobe = run(&glass_pane(Gloss { radius: 0.2, samples: 3 }), Engine::Packet).stats.trace;
    assert!(clear.camera_hits > 0);
    assert_eq!(clear.rays.refraction, clear.camera_hits);
    assert_eq!((lobe.rays.refraction, lobe.rays.translucency), (0, 9 * lobe.camera_hits));
    assert_eq!(lobe.camera_hits, clear.camera_hits);
}

#[test]
fn translucency_blurs_what_is_seen_through_the_glass() {
    let clear = run(&translucent(Gloss::NONE), Engine::Packet);
    let blurred = run(&translucent(Gloss { radius: 0.3, samples: 3 }), Engine::Packet);
    let differing = clear.image.pixels.iter().zip(&blurred.image.pixels).filter(|(a, b)| a != b).count();
    assert!(differing > 20, "{differing} pixels differ");
    // Only the pixels that see the glass (or its reflections) change.
    assert!(differing < clear.image.pixels.len() / 2, "{differing} pixels differ");
}

#[test]
fn the_estimate_counts_translucency_rays() {
    let scene = translucent(Gloss { radius: 0.2, samples: 3 });
    let opts = RenderOptions::default();
    let e = octoray::engine::estimate::estimate_scene(&scene, &opts).counts();
    let traced = run(&scene, Engine::Packet).stats.trace.rays;
    assert!(traced.translucency > 0);
    let off = (e.translucency as f64 - traced.translucency as f64).abs();
    assert!(off <= 0.15 * traced.translucency as f64, "estimated {e:?}, traced {traced:?}");
}
