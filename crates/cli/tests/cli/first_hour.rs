//! A user's first hour: one name for one thing in every subcommand, one style and one exit
//! code for every error, help that says each flag's default, a README that lists every flag,
//! `diff` that exits as `cmp` does and is honest about NaN and clamping, and small things that
//! printed wrong (f32 noise in `info`, a NaN slope, a missing self-hit count).

use super::{octoray, stderr};
use octoray::Framebuffer;
use octoray::glam::Vec3;
use std::path::Path;
use std::process::{Command, Output};

const SCENE: &str = r#"
[camera]
eye = [0, 2, 6]
look_at = [0, 0.5, 0]
width = 40
height = 30

[materials.floor]
color = 0.9
ambient = 0.1

[materials.ball]
color = [0.9, 0.2, 0.2]
ambient = 0.1
reflectivity = 0.5
gloss = { radius = 0.1, samples = 2 }

[[lights]]
type = "sphere"
position = [3, 5, 3]
radius = 1
samples = 2

[[triangles]]
vertices = [[-5, 0, -5], [5, 0, 5], [5, 0, -5]]
material = "floor"
[[triangles]]
vertices = [[-5, 0, -5], [-5, 0, 5], [5, 0, 5]]
material = "floor"

[[spheres]]
center = [0, 0.7, 0]
radius = 0.7
material = "ball"
"#;

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), SCENE).unwrap();
    dir
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn size_of(dir: &Path, png: &str) -> (u32, u32) {
    image::open(dir.join(png)).unwrap().to_rgb8().dimensions()
}

#[test]
fn width_alone_keeps_the_aspect_ratio_and_sweep_takes_the_same_flags() {
    let dir = setup();
    for (args, want) in [
        (&["--width", "20"][..], (20, 15)),
        (&["--height", "12"][..], (16, 12)),
        (&["--width", "20", "--height", "20"][..], (20, 20)),
    ] {
        let mut a = vec!["render", "s.toml", "-o", "w.png", "-q"];
        a.extend_from_slice(args);
        let o = octoray(&a, dir.path());
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert_eq!(size_of(dir.path(), "w.png"), want, "{args:?}");
    }
    for args in [&["--width", "20"][..], &["--size", "20x15"][..]] {
        let mut a = vec![
            "sweep",
            "s.toml",
            "--vary",
            "light",
            "--values",
            "1,2",
            "--reference",
            "2",
            "--save-images",
            "-o",
            "sw",
        ];
        a.extend_from_slice(args);
        let o = octoray(&a, dir.path());
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert_eq!(size_of(dir.path(), "sw/s_light_reference.png"), (20, 15), "{args:?}");
    }
    let o = octoray(&["sweep", "s.toml", "--vary", "aa", "--size", "20x15", "--width", "10"], dir.path());
    assert_eq!(o.status.code(), Some(2), "--size is --width and --height: not both");
}

#[test]
fn every_error_has_one_style_and_one_exit_code() {
    let dir = setup();
    let cases: &[(&[&str], &str)] = &[
        (
            &["render", "s.toml", "--seed", "-1"],
            "error: --seed -1: expected a whole number from 0 to 9223372036854775807",
        ),
        (&["render", "s.toml", "--aa", "0"], "error: --aa 0: expected a whole number from 1 to 64"),
        (&["render", "s.toml", "--aa", "two"], "error: --aa two: expected a whole number from 1 to 64"),
        (&["render", "s.toml", "--tile-size", "0"], "error: --tile-size 0: expected a whole number from 1 to 4096"),
        (&["render", "s.toml", "--threads", "2000"], "error: --threads 2000: expected a whole number from 1 to 1024"),
        (&["render", "s.toml", "--cutoff", "1.5"], "error: --cutoff 1.5: expected a number in [0, 1)"),
        (&["render", "s.toml", "--target-psnr", "-3"], "error: --target-psnr -3: expected a positive number of dB"),
        (&["render", "s.toml", "--engine", "gpu"], "error: --engine `gpu`: expected `packet`, `scalar` or `scalar64`"),
        (&["render", "s.toml", "--region", "9,9,1,1"], "error: --region `9,9,1,1`: expected x0,y0,x1,y1"),
        (&["render", "s.toml", "--width", "40000"], "error: --width 40000: expected a whole number from 1 to 32768"),
        (
            &["sweep", "s.toml", "--vary", "aa", "--reference", "0"],
            "error: --reference 0: expected a whole number from 1 to 64",
        ),
        (
            &["sweep", "s.toml", "--vary", "aa", "--repeat", "0"],
            "error: --repeat 0: expected a whole number from 1 to 1000",
        ),
        (
            &["sweep", "s.toml", "--vary", "bogus"],
            "error: --vary `bogus`: expected `aa`, `light`, `gloss`, `lens`, `transmission` or `time`",
        ),
        (&["sweep", "s.toml", "--vary", "aa", "--seed", "-5"], "error: --seed -5: expected a whole number"),
        (&["render", "missing.toml"], "error: missing.toml: file not found"),
        (&["render", "s.toml", "--bogus"], "error: unexpected argument '--bogus'"),
    ];
    for (args, want) in cases {
        let o = octoray(args, dir.path());
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).starts_with(want), "{args:?}: expected `{want}` at the start of: {}", stderr(&o));
        assert!(!stderr(&o).contains("tip: to pass '-"), "{args:?}: clap's tip about negative numbers");
    }
}

/// The options of `octoray SUB --help`: each long flag with its help text (the line, short
/// flag included).
fn options(sub: &str) -> Vec<(String, String)> {
    let o = Command::new(env!("CARGO_BIN_EXE_octoray")).args([sub, "--help"]).output().unwrap();
    assert!(o.status.success());
    let text = stdout(&o);
    let mut out: Vec<(String, String)> = Vec::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with('-') {
            let flag = t.split([' ', ',']).find(|w| w.starts_with("--")).unwrap_or("").to_string();
            out.push((flag, t.to_string()));
        } else if let Some(last) = out.last_mut() {
            last.1.push(' ');
            last.1.push_str(t);
        }
    }
    out.into_iter().filter(|(f, _)| f != "--help" && f != "--version").collect()
}

const SUBCOMMANDS: [&str; 5] = ["render", "merge", "info", "diff", "sweep"];

#[test]
fn every_option_says_its_default_and_the_overrides_say_they_override_the_scene_file() {
    for sub in ["render", "sweep", "diff"] {
        for (flag, help) in options(sub) {
            let takes_value = help.split_whitespace().nth(1).is_some_and(|w| w.starts_with('<'))
                || help.split_whitespace().nth(2).is_some_and(|w| w.starts_with('<'));
            if takes_value {
                assert!(help.contains("default") || help.contains("[required]"), "{sub} {flag}: {help}");
            }
        }
    }
    let overrides =
        ["--aa", "--light-samples", "--gloss-samples", "--max-depth", "--cutoff", "--width", "--height", "--seed"];
    for sub in ["render", "sweep"] {
        let opts = options(sub);
        for flag in overrides {
            let (_, help) = opts.iter().find(|(f, _)| f == flag).unwrap_or_else(|| panic!("{sub} has {flag}"));
            assert!(help.contains("Overrides") && help.contains("scene file"), "{sub} {flag}: {help}");
        }
    }
    // info and diff describe their arguments.
    for sub in ["info", "diff"] {
        let o = Command::new(env!("CARGO_BIN_EXE_octoray")).args([sub, "--help"]).output().unwrap();
        let text = stdout(&o);
        let args: Vec<&str> =
            text.lines().skip_while(|l| !l.starts_with("Arguments:")).skip(1).take_while(|l| !l.is_empty()).collect();
        assert!(!args.is_empty(), "{sub}: {text}");
        for a in args {
            assert!(a.split_whitespace().count() > 2, "{sub}: `{a}` is not described");
        }
    }
}

#[test]
fn the_readme_synopsis_lists_every_flag_of_every_subcommand() {
    let readme = std::fs::read_to_string(crate::repo().join("README.md")).unwrap();
    let start = readme.find("## Command line").expect("a Command line section");
    let block = &readme[start..];
    let block = &block[block.find("```text").unwrap()..];
    let block = &block[..block[7..].find("```").unwrap() + 7];
    for sub in SUBCOMMANDS {
        // The synopsis lines of `octoray SUB`, with their continuation lines.
        let mut mine = String::new();
        let mut inside = false;
        for line in block.lines() {
            if line.starts_with("octoray ") {
                inside = line.starts_with(&format!("octoray {sub} "));
            }
            if inside {
                mine.push_str(line);
                mine.push('\n');
            }
        }
        assert!(!mine.is_empty(), "the README has no `octoray {sub}` synopsis");
        let word = |c: char| c.is_alphanumeric() || c == '-';
        let has = |f: &str| mine.match_indices(f).any(|(i, _)| !mine[i + f.len()..].starts_with(word));
        for (flag, help) in options(sub) {
            // A short flag (`-o, --output`) may stand for its long one.
            let short =
                help.split_whitespace().next().filter(|w| !w.starts_with("--")).map(|w| w.trim_end_matches(','));
            assert!(has(&flag) || short.is_some_and(has), "README synopsis of `octoray {sub}` lacks {flag}");
        }
    }
}

/// The README's first render writes where git ignores it: a newcomer's clone stays clean.
#[test]
fn the_readme_first_render_writes_into_an_ignored_path() {
    let readme = std::fs::read_to_string(crate::repo().join("README.md")).unwrap();
    let render = readme.lines().find(|l| l.contains("-- render ")).expect("a first render in the README");
    let out = render.split_whitespace().skip_while(|w| *w != "-o").nth(1).expect("an -o path");
    let ignore = std::fs::read_to_string(crate::repo().join(".gitignore")).unwrap();
    let ext = Path::new(out).extension().map(|e| format!("/*.{}", e.to_string_lossy()));
    let top = format!("/{}", out.split('/').next().unwrap());
    let ignored =
        ignore.lines().any(|l| l == top && out.contains('/') || Some(l) == ext.as_deref() && !out.contains('/'));
    assert!(ignored, "`{render}` writes {out}, which .gitignore does not cover");
    // And an image written at the root by hand is ignored too.
    assert!(ignore.lines().any(|l| l == "/*.png"), "{ignore}");
}

fn write_pfm(dir: &Path, name: &str, pixels: &[Vec3]) {
    let fb = Framebuffer { width: pixels.len() as u32, height: 1, pixels: pixels.to_vec() };
    octoray::write_image(&dir.join(name), &fb).unwrap();
}

#[test]
fn diff_exits_as_cmp_does_and_counts_non_finite_pixels() {
    let dir = setup();
    let (a, b) = (Vec3::new(0.2, 0.4, 0.6), Vec3::new(0.25, 0.4, 0.6));
    write_pfm(dir.path(), "a.pfm", &[a, a, Vec3::splat(f32::NAN), a]);
    write_pfm(dir.path(), "same.pfm", &[a, a, Vec3::splat(f32::NAN), a]);
    write_pfm(dir.path(), "b.pfm", &[b, a, a, Vec3::new(f32::INFINITY, 0.0, 0.0)]);
    let o = octoray(&["diff", "a.pfm", "same.pfm"], dir.path());
    assert_eq!(o.status.code(), Some(0), "identical (NaN matching NaN): {}", stdout(&o));
    let o = octoray(&["diff", "a.pfm", "b.pfm", "--heatmap", "h.png"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let t = stdout(&o);
    assert!(t.contains("differing pixels  3 "), "{t}");
    assert!(t.contains("non-finite pixels 2 (50.0000%: 1 in a.pfm, 1 in b.pfm)"), "{t}");
    assert!(t.contains("mean |difference| 0.008333"), "the mean is over the 2 finite pixels' channels: {t}");
    assert!(t.contains("max |difference|  0.050000"), "{t}");
    assert!(!t.contains("NaN") && !t.contains("inf "), "{t}");
    assert!(t.contains("heat map          h.png: black 0, red 0.0167, yellow 0.0333, white 0.05"), "{t}");
    assert!(t.contains("magenta non-finite; slate blue beside the image, where it has no pixels"), "{t}");
    // The heat map has the scale's strip below the image (widened to be readable).
    let heat = image::open(dir.path().join("h.png")).unwrap().to_rgb8();
    assert_eq!(heat.dimensions(), (360, 1 + 40));
    assert_eq!(heat.get_pixel(2, 0).0, [255, 0, 255], "non-finite pixels are magenta");
    assert_eq!(heat.get_pixel(1, 0).0, [0, 0, 0], "equal pixels are black");
    assert_eq!(heat.get_pixel(0, 0).0, [255, 255, 255], "the largest difference is white");
    assert!(heat.get_pixel(245, 10).0[2] > 200, "the scale ends in white");
    // Beside the 4-pixel image there are no pixels: a colour off the scale (blue above red),
    // never the black of "no difference".
    for x in [4, 100, 359] {
        let [r, _, b] = heat.get_pixel(x, 0).0;
        assert!(b > r, "pixel {x} beside the image is off the scale: {:?}", heat.get_pixel(x, 0).0);
    }
    // Errors are exit 2, and a bad heat-map name is refused before any image is read.
    let o = octoray(&["diff", "missing.pfm", "b.pfm", "--heatmap", "h.bmp"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("h.bmp: unknown image format"), "{}", stderr(&o));
    let o = octoray(&["diff", "a.pfm", "missing.pfm"], dir.path());
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn diff_says_when_a_float_image_is_clamped_against_a_png() {
    let dir = setup();
    write_pfm(dir.path(), "bright.pfm", &[Vec3::new(1.5, 0.5, 0.2), Vec3::new(0.5, 0.5, 0.5)]);
    let o = octoray(&["render", "s.toml", "-o", "x.png", "-q"], dir.path());
    assert!(o.status.success());
    octoray::write_image(
        &dir.path().join("bright.png"),
        &Framebuffer { width: 2, height: 1, pixels: vec![Vec3::new(1.5, 0.5, 0.2), Vec3::new(0.5, 0.5, 0.5)] },
    )
    .unwrap();
    let o = octoray(&["diff", "bright.pfm", "bright.png"], dir.path());
    let t = stdout(&o);
    assert!(t.contains("clamped           1 pixels of bright.pfm had values outside [0, 1]"), "{t}");
    assert!(t.contains("max |difference|  0.00"), "only quantisation is left: {t}");
    // The PNG is known by its bytes, not its name: images without the extension are compared.
    std::fs::copy(dir.path().join("bright.png"), dir.path().join("bright_png")).unwrap();
    let o = octoray(&["diff", "bright.pfm", "bright_png"], dir.path());
    assert!(stdout(&o).contains("clamped           1 pixels of bright.pfm"), "{}{}", stdout(&o), stderr(&o));
}

#[test]
fn info_prints_the_values_as_written_and_stats_list_every_sample_count() {
    let dir = setup();
    let o = octoray(&["info", "s.toml"], dir.path());
    let t = stdout(&o);
    // ambient 0.1 × color 0.9 is 0.089999996 in f32.
    assert!(t.contains("ka (0.09, 0.02, 0.02)"), "{t}");
    assert!(!t.contains("99999") && !t.contains("00001"), "{t}");
    let o = octoray(&["render", "s.toml", "-o", "x.png", "--stats", "x.json", "--self-hits"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("self hits: 0 secondary rays hit their own surface"), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("x.json")).unwrap()).unwrap();
    assert_eq!(s["settings"]["light_samples"], serde_json::json!([2]));
    assert_eq!(s["settings"]["gloss_samples"], serde_json::json!({"ball": 2}));
    assert_eq!(s["settings"]["cutoff"].to_string(), "0.003921569", "the f32's shortest form");
    assert_eq!(s["self_hits"], 0);
}

#[test]
fn a_sweep_with_one_value_above_1_prints_no_nan_slope_and_writes_svg_plots() {
    let dir = setup();
    let o =
        octoray(&["sweep", "s.toml", "--vary", "light", "--values", "2,1", "--reference", "3", "-o", "sw"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let t = stdout(&o);
    assert!(!t.contains("NaN"), "{t}");
    assert!(t.contains("jittered: n/a: needs two values of N above 1"), "{t}");
    let svg = std::fs::read_to_string(dir.path().join("sw/s_light_samples.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("region RMSE (log)") && svg.contains("samples N×N (log)"), "{svg}");
    assert!(svg.contains("jittered (slope n/a"), "the legend: {svg}");
    let svg = std::fs::read_to_string(dir.path().join("sw/s_light_time.svg")).unwrap();
    assert!(svg.contains("seconds (build + render, log)") && svg.contains(">\nregion\n<"), "{svg}");
}
