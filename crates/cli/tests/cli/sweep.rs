//! `octoray sweep`, the sampling patterns and `render --target-psnr`: outputs that are whole and
//! valid, errors that say what is wrong, choices that reach what they promise.

use super::{octoray, stderr};
use octoray::SamplePattern;
use octoray::formats::load_scene;
use octoray::sweep::target::preview_of;
use octoray::sweep::{self, CSV_HEADER, TargetConfig, Vary, choose_samples, error, fit_slope};
use octoray::{RenderOptions, render};
use std::path::Path;

/// A floor, a glossy ball and a sphere light: every effect a sweep can vary.
const SCENE: &str = r#"
[camera]
eye = [0, 2.5, 7]
look_at = [0, 0.8, 0]
width = 40
height = 30

[materials.floor]
color = 0.8
diffuse = 0.8

[materials.ball]
color = [0.9, 0.3, 0.2]
diffuse = 0.5
specular = 0.5
shininess = 40
reflectivity = 0.4
gloss = { radius = 0.2, samples = 2 }

[[lights]]
type = "sphere"
position = [-4, 5, 2]
radius = 1.5
samples = 3

[[triangles]]
vertices = [[-8, 0, -8], [8, 0, 8], [8, 0, -8]]
material = "floor"

[[triangles]]
vertices = [[-8, 0, -8], [-8, 0, 8], [8, 0, 8]]
material = "floor"

[[spheres]]
center = [0, 1, 0]
radius = 1
material = "ball"
"#;

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("tiny.toml"), SCENE).unwrap();
    std::fs::write(dir.path().join("plain.toml"), SCENE.replace("gloss = { radius = 0.2, samples = 2 }", "")).unwrap();
    dir
}

#[test]
fn sweep_writes_a_csv_and_plots_with_error_falling_towards_the_reference() {
    let dir = setup();
    let o = octoray(
        &["sweep", "tiny.toml", "--vary", "light", "--values", "4,1,2", "--reference", "8", "-o", "out"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("out/tiny_light.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], CSV_HEADER);
    assert_eq!(lines.len(), 4, "header and one row per value:\n{csv}");
    let cols: Vec<&str> = CSV_HEADER.split(',').collect();
    let col = |row: &str, name: &str| -> String {
        let i = cols.iter().position(|c| *c == name).unwrap();
        row.split(',').nth(i).unwrap().to_string()
    };
    let mut last = f64::INFINITY;
    for (row, n) in lines[1..].iter().zip([1, 2, 4]) {
        assert_eq!(row.split(',').count(), cols.len());
        assert_eq!(col(row, "value"), n.to_string(), "rows sorted by N");
        assert_eq!(col(row, "samples"), (n * n).to_string());
        assert_eq!(col(row, "rays_camera"), (40 * 30).to_string());
        let rmse: f64 = col(row, "rmse_region").parse().unwrap();
        assert!(rmse < last, "region error falls with N: {rmse} after {last}");
        last = rmse;
        let shadow: u64 = col(row, "rays_shadow").parse().unwrap();
        assert!(shadow > 0);
    }
    for png in ["out/tiny_light_time.png", "out/tiny_light_samples.png"] {
        let img = image::open(dir.path().join(png)).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (640, 420), "{png}");
        // Something was drawn in colour, not only the white page and grey grid.
        assert!(img.pixels().any(|p| p.0[0].abs_diff(p.0[2]) > 100), "{png} has coloured series");
    }
}

#[test]
fn sweep_rejects_bad_input_clearly() {
    let dir = setup();
    let cases: &[(&[&str], &str)] = &[
        (
            &["--vary", "bogus", "--values", "1,2"],
            "--vary `bogus`: expected `aa`, `light`, `gloss`, `lens`, `transmission` or `time`",
        ),
        (&["--vary", "aa", "--values", ""], "no values"),
        (&["--vary", "aa", "--values", ","], "no values"),
        (&["--vary", "aa", "--values", "0,2"], "0 is out of range"),
        (&["--vary", "aa", "--values", "1,two"], "`two` is not a whole number"),
        (&["--vary", "aa", "--reference", "0"], "--reference 0"),
        (&["--vary", "aa", "--pattern", "sobol"], "--pattern `sobol`"),
        (&["--vary", "aa", "--size", "40by30"], "--size `40by30`"),
    ];
    for (args, msg) in cases {
        let mut a = vec!["sweep", "tiny.toml", "-o", "bad"];
        a.extend_from_slice(args);
        let o = octoray(&a, dir.path());
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(stderr(&o).contains(msg), "{args:?}: expected `{msg}` in: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
    }
    let o = octoray(&["sweep", "plain.toml", "--vary", "gloss", "-o", "bad"], dir.path());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("plain.toml") && stderr(&o).contains("nothing to vary"), "{}", stderr(&o));
}

/// `tiny.toml` through a thin lens focused on the ball, the ball frosted glass.
fn lens_and_frosted(dir: &Path) {
    let src = SCENE.replace("height = 30\n", "height = 30\naperture = 0.3\nfocus_distance = 6.9\n").replace(
        "reflectivity = 0.4\ngloss = { radius = 0.2, samples = 2 }",
        "reflectivity = 0.1\ntransmission = 0.8\nior = 1.4\ntranslucency = { radius = 0.2, samples = 2 }",
    );
    std::fs::write(dir.join("fx.toml"), src).unwrap();
}

#[test]
fn sweep_varies_the_lens_and_the_transmission_with_the_same_tables_and_plots() {
    let dir = setup();
    lens_and_frosted(dir.path());
    for vary in ["lens", "transmission"] {
        let o = octoray(
            &["sweep", "fx.toml", "--vary", vary, "--values", "1,2,4", "--reference", "8", "-o", "out"],
            dir.path(),
        );
        assert!(o.status.success(), "{vary}: {}", stderr(&o));
        let csv = std::fs::read_to_string(dir.path().join(format!("out/fx_{vary}.csv"))).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!((lines[0], lines.len()), (CSV_HEADER, 4), "{vary}:\n{csv}");
        let cols: Vec<&str> = CSV_HEADER.split(',').collect();
        let col = |row: &str, name: &str| -> f64 {
            let i = cols.iter().position(|c| *c == name).unwrap();
            row.split(',').nth(i).unwrap().parse().unwrap()
        };
        let rmse: Vec<f64> = lines[1..].iter().map(|r| col(r, "rmse_region")).collect();
        assert!(rmse[0] > rmse[1] && rmse[1] > rmse[2], "{vary}: region error falls with N: {rmse:?}");
        let (camera, translucency) = (col(lines[3], "rays_camera"), col(lines[3], "rays_translucency"));
        match vary {
            // The lens's N is the pixel's: 4x4 camera rays a pixel, each its own lens stratum.
            "lens" => assert_eq!(camera, (40 * 30 * 16) as f64),
            _ => assert!(camera == (40 * 30) as f64 && translucency > 0.0, "{vary}: {}", lines[3]),
        }
        for plot in ["time", "samples"] {
            let png = dir.path().join(format!("out/fx_{vary}_{plot}.png"));
            assert_eq!(image::open(&png).unwrap().to_rgb8().dimensions(), (640, 420), "{vary} {plot}");
        }
    }
    for (vary, what) in [("lens", "no lens"), ("transmission", "no transmitting material with a translucency")] {
        let o = octoray(&["sweep", "tiny.toml", "--vary", vary, "-o", "bad"], dir.path());
        assert!(!o.status.success() && stderr(&o).contains(what), "{vary}: {}", stderr(&o));
    }
    let o = octoray(&["sweep", "fx.toml", "--vary", "lens", "--aa", "2", "-o", "bad"], dir.path());
    assert!(stderr(&o).contains("--aa: not with --vary lens"), "{}", stderr(&o));
}

#[test]
fn the_pattern_flag_keeps_jittered_bit_identical_and_changes_the_others() {
    let dir = setup();
    let run = |out: &str, extra: &[&str]| {
        let mut a = vec!["render", "tiny.toml", "--aa", "2", "-o", out, "--quiet"];
        a.extend_from_slice(extra);
        let o = octoray(&a, dir.path());
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(dir.path().join(out)).unwrap()
    };
    let default = run("d.pfm", &[]);
    assert_eq!(run("j.pfm", &["--pattern", "jittered"]), default);
    let u = run("u.pfm", &["--pattern", "uniform"]);
    let r = run("r.pfm", &["--pattern", "regular"]);
    assert_ne!(u, default);
    assert_ne!(r, default);
    assert_ne!(u, r);
    let o = octoray(&["render", "tiny.toml", "--pattern", "halton", "-o", "x.png"], dir.path());
    assert!(!o.status.success() && stderr(&o).contains("halton"));
}

#[test]
fn sweep_library_fits_slopes_and_measures_regions() {
    // y = 3 x^-0.75 exactly.
    let pts: Vec<(f64, f64)> = [1.0, 4.0, 9.0, 16.0].iter().map(|&x: &f64| (x, 3.0 * x.powf(-0.75))).collect();
    assert!((fit_slope(&pts) + 0.75).abs() < 1e-12);
    assert!(fit_slope(&pts[..1]).is_nan());
    // No gloss and aa 1: the light is the only sampled effect (the pattern applies to all).
    let scene = load_scene(&setup().path().join("plain.toml")).unwrap();
    let cfg = sweep::SweepConfig {
        vary: Vary::Light,
        values: vec![1, 3],
        reference: 6,
        patterns: vec![SamplePattern::Jittered, SamplePattern::Regular],
        repeat: 1,
        threads: Some(1),
        engine: octoray::Engine::Packet,
        max_rays: f64::INFINITY,
    };
    let s = sweep::run(&scene, &cfg, &mut |_| {}).unwrap();
    assert_eq!(s.rows.len(), 4);
    assert!(s.region_pixels > 0 && s.region_pixels < s.pixels, "the penumbra is part of the image");
    // The region is where the reference differs from the 1-sample render: outside it the
    // 1-sample render is (to 1/255) the reference, so the region error is the larger one.
    let one = &s.rows[0];
    assert!(one.region.rmse > one.image.rmse);
    assert_eq!(error(&s.reference, &s.reference, None).psnr, f64::INFINITY);
    assert_eq!(s.rows[0].image, s.rows[2].image, "N = 1 is the same for every pattern");
}

#[test]
fn target_psnr_picks_counts_that_reach_it_on_the_preview() {
    let scene = load_scene(&setup().path().join("tiny.toml")).unwrap();
    for target in [25.0, 38.0] {
        let cfg = TargetConfig { target_psnr: target, preview_width: 24, reference: 6, threads: Some(1) };
        let c = choose_samples(&scene, &cfg, &mut |_| {}).unwrap();
        assert!(c.reached && c.psnr >= target, "{c:?}");
        assert_eq!(c.settings.iter().map(|s| s.0).collect::<Vec<_>>(), ["aa", "light", "gloss"]);
        // Check the claim independently: the chosen counts on the preview against the reference.
        let preview = preview_of(&scene, 24);
        assert_eq!((preview.camera.width, preview.camera.height), (24, 18));
        let mut reference = preview.clone();
        assert!(c.reference.iter().all(|(_, n)| *n <= 6) && c.reference_multiple <= 1024.0, "{c:?}");
        for (name, n) in &c.reference {
            Vary::parse(name).unwrap().apply(&mut reference, *n);
        }
        let mut chosen = preview.clone();
        c.apply(&mut chosen);
        let opts = RenderOptions::default();
        let a = render(&chosen, &opts, &|_| {}).unwrap().image;
        let b = render(&reference, &opts, &|_| {}).unwrap().image;
        assert!(error(&a, &b, None).psnr >= target);
    }
    let nan = TargetConfig { target_psnr: f64::NAN, preview_width: 24, reference: 6, threads: None };
    assert!(choose_samples(&scene, &nan, &mut |_| {}).is_err());
}

#[test]
fn render_target_psnr_reports_its_choice() {
    let dir = setup();
    let o = octoray(
        &[
            "render",
            "tiny.toml",
            "--target-psnr",
            "30",
            "--preview-width",
            "20",
            "--preview-reference",
            "4",
            "-o",
            "t.png",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("target PSNR 30 dB: aa ") && e.contains("reaches it"), "{e}");
    assert!(e.contains("light region") && e.contains("gloss region"), "each effect's region is measured: {e}");
    let o = octoray(&["render", "tiny.toml", "--target-psnr", "30", "--aa", "2", "-o", "t.png"], dir.path());
    assert!(!o.status.success(), "--target-psnr picks aa itself");
}

#[test]
fn render_stats_show_time_per_stage() {
    let dir = setup();
    let o = octoray(&["render", "tiny.toml", "-o", "s.png", "--stats", "s.json"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("stages (worker-seconds): camera "), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("s.json")).unwrap()).unwrap();
    for k in ["camera", "closest_hit", "shading", "shadow", "secondary", "total"] {
        assert!(s["stage_seconds"][k].as_f64().unwrap() >= 0.0, "{k}");
    }
    // The build's stages lie within the build's time.
    let build = &s["build_stage_seconds"];
    for k in ["references", "sah", "layout", "leaves", "collapse", "quantise"] {
        assert!(build[k].as_f64().unwrap() >= 0.0, "{k}: {build}");
    }
    assert!(build["total"].as_f64().unwrap() <= s["seconds"]["build"].as_f64().unwrap(), "{s}");
    assert_eq!(s["settings"]["pattern"], "jittered");
}

#[test]
fn sweep_outputs_never_replace_one_another_nor_a_file_named_as_the_folder() {
    let dir = setup();
    let d = dir.path();
    let args = ["sweep", "tiny.toml", "--vary", "aa", "--values", "1,2", "--reference", "3", "-o"];
    // A file where the folder should be.
    std::fs::write(d.join("file"), "kept").unwrap();
    let o = octoray(&[&args[..], &["file"]].concat(), d);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o).trim_end(),
        "error: file: -o names a file: sweep writes its CSV and plots into a folder (made if missing)"
    );
    assert_eq!(std::fs::read_to_string(d.join("file")).unwrap(), "kept");
    #[cfg(unix)]
    {
        // One output a symlink to another: refused before anything is rendered.
        std::fs::create_dir(d.join("out")).unwrap();
        std::os::unix::fs::symlink("tiny_aa.csv", d.join("out/tiny_aa_time.svg")).unwrap();
        let o = octoray(&[&args[..], &["out"]].concat(), d);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert_eq!(
            stderr(&o).trim_end(),
            "error: out/tiny_aa_time.svg: -o would replace out/tiny_aa.csv (through the symlink to out/tiny_aa.csv), \
             one of the scene's input files and the sweep's other outputs: refusing (choose another output file)"
        );
        assert!(!d.join("out/tiny_aa.csv").exists() && !d.join("out/tiny_aa_time.png").exists());
    }
}

#[test]
fn sweep_quiet_prints_nothing_and_writes_its_files() {
    let dir = setup();
    let args = ["sweep", "tiny.toml", "--vary", "aa", "--values", "1,2", "--reference", "3", "-o", "q", "-q"];
    let o = octoray(&args, dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty() && o.stderr.is_empty(), "{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    for f in ["tiny_aa.csv", "tiny_aa_time.png", "tiny_aa_samples.svg"] {
        assert!(dir.path().join("q").join(f).exists(), "{f}");
    }
    // Without it, the table and the progress.
    let o = octoray(&args[..args.len() - 1], dir.path());
    assert!(String::from_utf8_lossy(&o.stdout).contains("| pattern | N |") && !o.stderr.is_empty());
}
