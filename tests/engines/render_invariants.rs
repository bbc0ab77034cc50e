//! The image is a pure function of the scene and seed: same bits for any thread count, tile
//! size, tile order, BVH or brute force; a region is exactly the crop of the full image.

use crate::testutil::showcase;
use octoray::{AccelKind, AccelLayout, Engine, Region, RenderOptions, TileOrder, render};

fn run(scene: &octoray::scene::Scene, opts: RenderOptions) -> octoray::RenderOutput {
    render(scene, &opts, &|_| {}).unwrap()
}

/// The compact layout (packed leaves) gives the fast layout's image, bit for bit, on the
/// showcase and on random scenes.
#[test]
fn compact_layout_does_not_change_a_bit() {
    let scenes = [showcase(64, 48)].into_iter().chain((0..12).map(|seed| crate::testutil::random_scene(seed, 40, 30)));
    for (i, scene) in scenes.enumerate() {
        let fast = run(&scene, RenderOptions { threads: Some(2), ..Default::default() });
        let compact =
            run(&scene, RenderOptions { threads: Some(2), layout: AccelLayout::Compact, ..Default::default() });
        assert!(fast.image == compact.image, "scene {i}: the compact layout changed the image");
        assert_eq!(fast.stats.trace, compact.stats.trace);
    }
}

#[test]
fn thread_count_tile_size_and_order_do_not_change_a_bit() {
    for engine in [Engine::Packet, Engine::Scalar] {
        invariant_under_scheduling(engine);
    }
}

fn invariant_under_scheduling(engine: Engine) {
    let scene = showcase(64, 48);
    let base = run(&scene, RenderOptions { threads: Some(1), engine, ..Default::default() });
    for (threads, tile_size, tile_order, queue_capacity) in [
        (2, 16, TileOrder::RowMajor, 1024),
        (3, 7, TileOrder::Reversed, 8),
        (4, 5, TileOrder::Shuffled(42), 100),
        (2, 64, TileOrder::Shuffled(7), 4096),
    ] {
        let opts = RenderOptions {
            threads: Some(threads),
            tile_size,
            tile_order,
            queue_capacity,
            engine,
            ..Default::default()
        };
        let other = run(&scene, opts);
        assert!(
            base.image == other.image,
            "{engine:?}: threads {threads}, tile {tile_size}, {tile_order:?}, queues of {queue_capacity} changed the image"
        );
        assert_eq!(base.stats.trace, other.stats.trace);
    }
    assert!(
        base.stats.trace.rays.shadow > 0 && base.stats.trace.rays.gloss > 0 && base.stats.trace.rays.refraction > 0
    );
    assert_eq!(base.stats.trace.nonfinite_samples, 0);
}

#[test]
fn region_is_exactly_the_crop() {
    for engine in [Engine::Packet, Engine::Scalar] {
        region_crop(engine);
    }
}

fn region_crop(engine: Engine) {
    let scene = showcase(64, 48);
    let full = run(&scene, RenderOptions { engine, ..Default::default() });
    for r in [
        Region { x0: 0, y0: 0, x1: 1, y1: 1 },
        Region { x0: 13, y0: 7, x1: 51, y1: 30 },
        Region { x0: 60, y0: 40, x1: 64, y1: 48 },
    ] {
        let part = run(&scene, RenderOptions { region: Some(r), engine, ..Default::default() });
        assert!(part.image == full.image.crop(r.x0, r.y0, r.x1, r.y1), "region {r:?} differs from the crop");
    }
}

#[test]
fn bvh_renders_the_same_image_as_brute_force() {
    let scene = showcase(40, 30);
    let bvh = run(&scene, RenderOptions { engine: Engine::Scalar, ..Default::default() });
    let brute =
        run(&scene, RenderOptions { engine: Engine::Scalar, accel: AccelKind::BruteForce, ..Default::default() });
    assert!(bvh.image == brute.image);
    assert_eq!(bvh.stats.trace, brute.stats.trace);
}

#[test]
fn seed_changes_the_noise_only() {
    let scene = showcase(40, 30);
    let mut other = scene.clone();
    other.settings.seed = 99;
    let a = run(&scene, RenderOptions::default());
    let b = run(&other, RenderOptions::default());
    let d = octoray::metrics::compare(&a.image, &b.image);
    assert!(d.differing_pixels > 0, "a different seed must move some samples");
    assert!(d.mean_abs < 0.02, "but only as noise: mean difference {}", d.mean_abs);
}
