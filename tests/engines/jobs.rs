//! Sample ranges and job bands: a render of AA samples A..B sums exactly those samples of the
//! whole render, bit for bit the same in both engines, so ranges that partition the grid add
//! up to the whole render's sums; the bands of a split partition the rows, are the same for
//! every thread count, and their renders add up too.

use crate::testutil::random_scene;
use octoray::distributed::jobs::{Job, bands, job_band, job_samples, row_costs};
use octoray::engine::{PacketScene, render_planned};
use octoray::film::{PixelSum, SampleRange};
use octoray::formats::load_scene;
use octoray::scene::Scene;
use octoray::{Engine, RenderOptions, render};
use std::path::Path;

fn sums(scene: &Scene, opts: RenderOptions) -> Vec<PixelSum> {
    render(scene, &RenderOptions { keep_sums: true, ..opts }, &|_| {}).unwrap().sums.unwrap()
}

fn small(name: &str) -> Scene {
    let mut s = load_scene(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap();
    (s.camera.width, s.camera.height) = (40, 30);
    s
}

/// Renders of `ranges` (a partition of the grid) with each engine: each range is the same in
/// both engines, and their sums add up to the whole render's.
fn ranges_add_up(scene: &Scene, ranges: &[(u32, u32)], what: &str) {
    let whole = sums(scene, RenderOptions::default());
    let mut added = vec![PixelSum::default(); whole.len()];
    for &(start, end) in ranges {
        let samples = Some(SampleRange { start, end });
        let packet = sums(scene, RenderOptions { samples, ..Default::default() });
        let scalar = sums(scene, RenderOptions { samples, engine: Engine::Scalar, ..Default::default() });
        assert!(packet == scalar, "{what}: samples {start}..{end} differ between the engines");
        for (a, p) in added.iter_mut().zip(&packet) {
            a.add_sum(*p);
        }
    }
    assert!(added == whole, "{what}: the ranges {ranges:?} do not add up to the whole render");
}

#[test]
fn sample_ranges_add_up_to_the_whole_render_on_every_main_scene() {
    for name in ["cols238.toml", "glossy_balls.toml", "soft_shadow.toml", "sphereflake.nff", "bench/balls_glossy.toml"]
    {
        let mut scene = small(name);
        scene.settings.aa = 3;
        ranges_add_up(&scene, &[(0, 1), (1, 5), (5, 9)], name);
    }
}

#[test]
fn sample_ranges_add_up_on_random_scenes() {
    for seed in 0..12u64 {
        let mut scene = random_scene(seed, 24, 16);
        scene.settings.aa = 2 + (seed % 3) as u32;
        let n = scene.settings.aa * scene.settings.aa;
        ranges_add_up(&scene, &[(0, n / 2), (n / 2, n - 1), (n - 1, n)], &format!("random scene {seed}"));
    }
}

#[test]
fn job_sample_ranges_partition_the_grid() {
    for aa in 1..=8 {
        for n in 1..=aa * aa {
            let ranges: Vec<SampleRange> = (0..n).map(|k| job_samples(Job { k, n }, aa).unwrap()).collect();
            assert_eq!(ranges[0].start, 0);
            assert_eq!(ranges[n as usize - 1].end, aa * aa);
            for w in ranges.windows(2) {
                assert_eq!(w[0].end, w[1].start);
            }
            assert!(ranges.iter().all(|r| r.len() >= (aa * aa) / n && r.len() <= (aa * aa).div_ceil(n)));
        }
        assert!(job_samples(Job { k: 0, n: aa * aa + 1 }, aa).is_err());
    }
}

#[test]
fn bands_partition_the_rows_for_any_costs() {
    for height in [1u32, 2, 7, 48, 100, 601] {
        for n in [1u32, 2, 3, 5, 16, 40] {
            if n > height {
                continue;
            }
            let costs: Vec<f64> = (0..height).map(|y| ((y * 7919) % 13) as f64).collect();
            for tile in [1, 16] {
                let b = bands(&costs, tile, n);
                assert_eq!(b.len(), n as usize);
                assert_eq!((b[0].0, b[n as usize - 1].1), (0, height));
                for w in b.windows(2) {
                    assert_eq!(w[0].1, w[1].0);
                }
                assert!(b.iter().all(|(a, z)| a < z), "{height} rows, {n} bands: {b:?}");
            }
        }
    }
}

#[test]
fn band_costs_are_the_same_for_any_thread_count() {
    let scene = small("soft_shadow.toml");
    let costs = |threads| {
        octoray::with_threads(Some(threads), || {
            row_costs(&PacketScene::build(&scene, Default::default()), &Default::default(), 3)
        })
        .unwrap()
    };
    let one = costs(1);
    assert_eq!(one.len(), 30);
    assert!(one.iter().any(|&c| c > 0.0));
    assert_eq!(costs(2), one);
    assert_eq!(costs(3), one);
}

#[test]
fn job_bands_add_up_to_the_whole_render() {
    let scene = small("glossy_balls.toml");
    let whole = sums(&scene, RenderOptions::default());
    for engine in [Engine::Packet, Engine::Scalar] {
        let n = 4;
        let mut rows = 0;
        let mut added = Vec::new();
        for k in 0..n {
            let opts = RenderOptions { engine, keep_sums: true, ..Default::default() };
            let (chosen, out) = render_planned(&scene, &opts, &|_| {}, &|built| {
                let band = job_band(Job { k, n }, scene.camera.width, &row_costs(built, &opts, n))?;
                Ok(RenderOptions { region: Some(band), ..opts })
            })
            .unwrap();
            let r = chosen.region.unwrap();
            assert_eq!((r.x0, r.x1, r.y0), (0, 40, rows));
            rows = r.y1;
            added.extend(out.sums.unwrap());
        }
        assert_eq!(rows, 30);
        assert!(added == whole, "{engine:?}: the bands do not make the whole render");
    }
}
