//! The rays a render is estimated to trace before it runs (`engine::estimate`), against the
//! rays it then traces, on every scene in scenes/; and the per-path gloss budget that keeps
//! gloss from multiplying at every bounce, the same in both engines.

use glam::Vec3;
use octoray::engine::estimate::{RayEstimate, estimate_scene};
use octoray::formats::load_scene;
use octoray::scene::{
    Camera, DEFAULT_GLOSS_BUDGET, Gloss, Lens, Light, MAX_GLOSS_BUDGET, Material, Scene, SceneBuilder,
};
use octoray::{Engine, RenderOptions, render};
use std::path::{Path, PathBuf};

fn scene_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            scene_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "toml" || e == "nff") {
            out.push(p);
        }
    }
}

/// How far the traced total may be from the estimate: three standard errors or 10%,
/// whichever is more.
fn close(e: &RayEstimate, traced: u64) -> bool {
    let allowed = (3.0 * e.std_error).max(0.1 * e.total());
    (traced as f64 - e.total()).abs() <= allowed
}

#[test]
fn the_estimate_matches_the_traced_rays_on_every_scene() {
    let mut files = Vec::new();
    scene_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"), &mut files);
    assert!(files.len() >= 20, "{files:?}");
    for f in files {
        let mut scene = load_scene(&f).unwrap();
        (scene.camera.width, scene.camera.height) = (80, 60);
        let opts = RenderOptions::default();
        let e = estimate_scene(&scene, &opts);
        let traced = render(&scene, &opts, &|_| {}).unwrap().stats.trace.rays;
        assert_eq!(e.counts().camera, traced.camera, "{}: camera rays are counted, not estimated", f.display());
        assert!(close(&e, traced.total()), "{}: estimated {}, traced {}", f.display(), e.describe(), traced.total());
        assert_eq!(e, estimate_scene(&scene, &opts), "{}: the estimate is a pure function", f.display());
    }
}

/// Two parallel glossy mirrors (Kr 1: the cutoff never stops them) facing each other, seen
/// between them, `depth` bounces deep.
fn facing_mirrors(depth: u32, budget: u32) -> Scene {
    let cam = Camera {
        eye: Vec3::new(0.0, 0.0, 0.0),
        look_at: Vec3::new(0.0, 0.0, -1.0),
        up: Vec3::Y,
        vfov_deg: 30.0,
        width: 12,
        height: 9,
        lens: Lens::PINHOLE,
    };
    let mut b = SceneBuilder::new("mirrors", cam);
    let m = b.add_material(Material {
        diffuse: Vec3::splat(0.1),
        reflectivity: Vec3::ONE,
        gloss: Gloss { radius: 0.02, samples: 3 },
        ..Material::default()
    });
    for z in [-2.0f32, 2.0] {
        let s = 100.0;
        let [a, bb, c, d] = [(-s, -s), (s, -s), (s, s), (-s, s)].map(|(x, y)| Vec3::new(x, y, z));
        b.add_flat_triangle([a, bb, c], m);
        b.add_flat_triangle([a, c, d], m);
    }
    b.add_light(Light::Point { position: Vec3::new(0.0, 1.0, 0.0), color: Vec3::ONE });
    let mut scene = b.finish();
    scene.settings.max_depth = depth;
    scene.settings.gloss_budget = budget;
    scene
}

#[test]
fn the_gloss_budget_bounds_the_rays_of_facing_glossy_mirrors() {
    // Unbounded, 9^(depth - 1) gloss rays per camera ray: 9^63 at depth 64.
    let opts = RenderOptions::default();
    let scene = facing_mirrors(64, DEFAULT_GLOSS_BUDGET);
    let out = render(&scene, &opts, &|_| {}).unwrap();
    let camera = out.stats.trace.rays.camera;
    // 9 rays behind the first lobe's 9, then one per path: at most 81 per depth.
    assert!(out.stats.trace.rays.gloss <= camera * 81 * 63, "{:?}", out.stats.trace.rays);
    assert!(out.stats.trace.rays.gloss > camera * 81 * 50, "the paths do go on bouncing: {:?}", out.stats.trace.rays);
    let e = estimate_scene(&scene, &opts);
    assert!(close(&e, out.stats.trace.rays.total()), "{} vs {:?}", e.describe(), out.stats.trace.rays);
    // With the largest budget (9^7.6 rays per path) the estimate says what the render would
    // cost, thousands of times more (and the command refuses it).
    let huge = estimate_scene(&facing_mirrors(64, MAX_GLOSS_BUDGET), &opts);
    assert!(huge.total() > 1e3 * out.stats.trace.rays.total() as f64, "{}", huge.describe());
    // And at a small depth, where the budget does not apply, nothing changes.
    let shallow = |budget| render(&facing_mirrors(3, budget), &opts, &|_| {}).unwrap();
    let (a, b) = (shallow(DEFAULT_GLOSS_BUDGET), shallow(MAX_GLOSS_BUDGET));
    assert_eq!(a.stats.trace.rays.gloss, camera * (9 + 81));
    assert!(a.image == b.image);
}

#[test]
fn the_budget_is_the_same_in_both_engines_when_it_lowers_a_lobe() {
    for (budget, gloss) in [(1, 3), (20, 3), (81, 4), (81, 9)] {
        let mut scene = facing_mirrors(6, budget);
        scene.materials[0].gloss.samples = gloss;
        let run = |engine| render(&scene, &RenderOptions { engine, ..Default::default() }, &|_| {}).unwrap();
        let (p, s) = (run(Engine::Packet), run(Engine::Scalar));
        assert_eq!(p.stats.trace, s.stats.trace, "budget {budget}, gloss {gloss}");
        assert!(p.image.pixels == s.image.pixels, "budget {budget}, gloss {gloss}: the engines differ");
    }
}

/// A camera inside a mirror sphere (Kr 1: the cutoff never stops it) around a sphere light of
/// 64×64 samples, `depth` bounces deep: 4096 shadow rays at every bounce of every path.
fn lit_mirror_sphere(depth: u32) -> Scene {
    let cam = Camera {
        eye: Vec3::ZERO,
        look_at: Vec3::NEG_Z,
        up: Vec3::Y,
        vfov_deg: 45.0,
        width: 64,
        height: 48,
        lens: Lens::PINHOLE,
    };
    let mut b = SceneBuilder::new("mirror", cam);
    let m = b.add_material(Material { diffuse: Vec3::splat(0.1), reflectivity: Vec3::ONE, ..Material::default() });
    b.add_sphere(Vec3::ZERO, 10.0, m);
    b.add_light(Light::Sphere { center: Vec3::new(0.0, 2.0, 0.0), radius: 0.5, color: Vec3::ONE, samples: 64 });
    let mut scene = b.finish();
    scene.settings.max_depth = depth;
    scene
}

#[test]
fn the_estimate_stops_within_its_work_budget_and_says_it_is_a_lower_bound() {
    use octoray::engine::estimate::{WORK_BUDGET, check_max_rays};
    // 3072 camera samples of 64 bounces of 4096 shadow rays: 8e8 rays to count, one by one.
    let opts = RenderOptions::default();
    let e = estimate_scene(&lit_mirror_sphere(64), &opts);
    assert!(e.work <= 2 * WORK_BUDGET, "work {}", e.work);
    assert!(e.is_lower_bound() && e.cut > 0 && e.probes < e.planned, "{e:?}");
    assert!(e.total() > 1e8, "what it saw is counted: {}", e.describe());
    assert!(e.describe().starts_with("at least "), "{}", e.describe());
    // A lower bound is refused whatever the limit, unless there is none.
    let refused = check_max_rays("this render", &e, 1e15).unwrap_err().to_string();
    assert!(refused.starts_with("this render traces at least "), "{refused}");
    assert!(
        refused.contains(", and perhaps more than --max-rays 1.00e15 allows: its estimate stopped at the work budget")
    );
    assert!(refused.ends_with("or pass --max-rays inf to run it anyway"), "{refused}");
    assert!(check_max_rays("this render", &e, f64::INFINITY).is_ok());
    // At 3 bounces every path fits in its share: the budget stops the estimate after fewer
    // probes (12291 ray steps each), whose counts are whole, not a lower bound.
    let shallow = lit_mirror_sphere(3);
    let e = estimate_scene(&shallow, &opts);
    assert!(!e.is_lower_bound() && e.probes < e.planned && e.work <= 2 * WORK_BUDGET, "{e:?}");
    let traced = render(&shallow, &opts, &|_| {}).unwrap().stats.trace.rays.total();
    assert!(close(&e, traced), "{} vs {traced}", e.describe());
}

/// Glass spheres (Kr 0.3, Kt 1: both children of every hit go on) in a mirror sphere, 64
/// bounces deep: a tree that branches in twos, whose subtrees are of very unequal size.
fn glass_in_a_mirror(width: u32, height: u32) -> Scene {
    let cam = Camera {
        eye: Vec3::new(0.0, 0.0, 6.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        vfov_deg: 45.0,
        width,
        height,
        lens: Lens::PINHOLE,
    };
    let mut b = SceneBuilder::new("glass", cam);
    let mirror = Material { diffuse: Vec3::splat(0.05), reflectivity: Vec3::splat(0.95), ..Material::default() };
    let glass = Material {
        diffuse: Vec3::ZERO,
        reflectivity: Vec3::splat(0.3),
        transmission: Vec3::ONE,
        ior: 1.5,
        ..Material::default()
    };
    let (mirror, glass) = (b.add_material(mirror), b.add_material(glass));
    b.add_sphere(Vec3::ZERO, 20.0, mirror);
    b.add_sphere(Vec3::ZERO, 1.5, glass);
    b.add_sphere(Vec3::new(1.8, 0.5, 0.0), 0.8, glass);
    b.add_sphere(Vec3::new(-1.8, -0.5, 0.5), 0.8, glass);
    b.add_light(Light::Point { position: Vec3::new(0.0, 3.0, 3.0), color: Vec3::ONE });
    let mut scene = b.finish();
    scene.settings.max_depth = 64;
    scene.settings.cutoff = 0.05;
    scene
}

#[test]
fn the_error_bar_holds_on_deep_glass_and_mirror_recursion() {
    // One path a probe, weighted by the children's number at each hit, estimated 5.5e5 rays
    // (± 16%) here, and the render traced 2.4e6.
    let scene = glass_in_a_mirror(32, 24);
    let opts = RenderOptions::default();
    let e = estimate_scene(&scene, &opts);
    let traced = render(&scene, &opts, &|_| {}).unwrap().stats.trace.rays.total();
    let off = (traced as f64 - e.total()).abs();
    assert!(off <= 3.0 * e.std_error && off <= 0.25 * traced as f64, "{} vs {traced}", e.describe());
}
