//! The `octoray` command end to end: exit codes, messages, outputs that are whole or absent.

use super::{octoray, stderr};
use std::path::{Path, PathBuf};
use std::process::Output;

const NFF: &str = "v\nfrom 0 -5 1\nat 0 0 0.5\nup 0 0 1\nangle 40\nhither 0.01\nresolution 32 24\n\
b 0.1 0.2 0.3\nl 3 -3 5\nf 0.9 0.4 0.3 0.7 0.3 20 0 0\ns 0 0 0.5 0.5\n\
f 0.8 0.8 0.8 0.8 0 0 0 0\np 4\n-3 -3 0\n3 -3 0\n3 3 0\n-3 3 0\n";

fn setup() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("ball.nff");
    std::fs::write(&scene, NFF).unwrap();
    (dir, scene)
}

fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".octoray-") || n.starts_with(".tmp"))
        .collect()
}

#[test]
fn render_writes_png_and_stats() {
    let (dir, _) = setup();
    let o = octoray(&["render", "ball.nff", "-o", "out.png", "--stats", "s.json", "--aa", "2", "--quiet"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(dir.path().join("out.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (32, 24));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("s.json")).unwrap()).unwrap();
    assert_eq!(s["rays"]["camera"], 32 * 24 * 4);
    assert_eq!(s["nonfinite_samples"], 0);
    assert_eq!(s["settings"]["aa"], 2);
    let total = ["camera", "shadow", "reflection", "gloss", "refraction", "translucency"]
        .iter()
        .map(|k| s["rays"][k].as_u64().unwrap())
        .sum::<u64>();
    assert_eq!(s["rays"]["total"].as_u64().unwrap(), total);
    assert!(s["rays"]["shadow"].as_u64().unwrap() > 0 && s["rays"]["reflection"].as_u64().unwrap() > 0);
    for k in ["load", "build", "render", "write", "total"] {
        assert!(s["seconds"][k].as_f64().unwrap() >= 0.0);
    }
    // Counts are whole numbers; no preview was rendered, so it has no time.
    assert!(s["estimate"]["rays"]["total"].is_u64(), "{}", s["estimate"]);
    assert!(s["estimate"]["by_depth"][0]["shadow"].is_u64(), "{}", s["estimate"]);
    assert!(s["seconds"]["preview"].is_null(), "{}", s["seconds"]);
    // A job chooses its band from a preview: that one has a time.
    let o = octoray(&["render", "ball.nff", "--job", "0/2", "-o", "p.partial", "--stats", "p.json", "-q"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("p.json")).unwrap()).unwrap();
    assert!(p["seconds"]["preview"].as_f64().unwrap() >= 0.0, "{}", p["seconds"]);
    assert!(s["effects"].as_array().unwrap().iter().any(|e| e == "antialiasing"));
    assert_eq!(s["triangle_test"], "watertight");
    assert_eq!(s["geometry"]["triangles"], 2);
    assert_eq!(s["geometry"]["bytes"], 2 * 40 + 4 * 12 + 20);
    assert_eq!(s["bvh"]["layout"], "fast");
    let b = s["bvh"]["bytes"].as_f64().unwrap();
    assert!(b > 0.0 && s["bvh"]["bytes_per_primitive"].as_f64().unwrap() == b / 3.0);
    assert!(leftovers(dir.path()).is_empty());
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(dir.path().join("out.png")).unwrap().permissions().mode();
        assert_eq!(mode & 0o044, 0o044, "outputs are readable by others like any file: {mode:o}");
    }
}

/// `--accel compact` renders the same image as the default layout in less BVH memory, and says so
/// in the stats.
#[test]
fn accel_flag_picks_the_layout_and_keeps_the_image() {
    let (dir, _) = setup();
    let mut bytes = Vec::new();
    for layout in ["fast", "compact"] {
        let out = format!("{layout}.pfm");
        let stats = format!("{layout}.json");
        let o = octoray(&["render", "ball.nff", "-o", &out, "--stats", &stats, "--accel", layout, "-q"], dir.path());
        assert!(o.status.success(), "{}", stderr(&o));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join(&stats)).unwrap()).unwrap();
        assert_eq!(s["bvh"]["layout"], layout);
        bytes.push(s["bvh"]["bytes"].as_u64().unwrap());
    }
    assert_eq!(
        std::fs::read(dir.path().join("fast.pfm")).unwrap(),
        std::fs::read(dir.path().join("compact.pfm")).unwrap()
    );
    assert!(bytes[1] < bytes[0], "compact takes less: {bytes:?}");
    let o = octoray(&["render", "ball.nff", "-o", "x.png", "--accel", "small", "-q"], dir.path());
    assert!(!o.status.success() && stderr(&o).contains("--accel"), "{}", stderr(&o));
}

#[test]
fn triangle_test_flag_is_reported_in_the_stats() {
    let (dir, _) = setup();
    for t in ["moeller", "watertight"] {
        let o = octoray(
            &["render", "ball.nff", "-o", "t.png", "--stats", "t.json", "--triangle-test", t, "-q"],
            dir.path(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join("t.json")).unwrap()).unwrap();
        assert_eq!(s["triangle_test"], t);
    }
}

#[test]
fn float_outputs_round_trip_through_diff() {
    let (dir, _) = setup();
    for out in ["a.pfm", "a.exr", "a.png"] {
        let o = octoray(&["render", "ball.nff", "-o", out, "-q"], dir.path());
        assert!(o.status.success(), "{out}: {}", stderr(&o));
    }
    let o = octoray(&["diff", "a.pfm", "a.exr"], dir.path());
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "identical images: exit 0");
    assert!(text.contains("differing pixels  0 "), "{text}");
    assert!(text.contains("PSNR              inf"), "{text}");
    // 8-bit quantisation: at most half a level from the float image.
    let o = octoray(&["diff", "a.pfm", "a.png", "--heatmap", "heat.png"], dir.path());
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(1), "8-bit quantisation differs: exit 1 {}", stderr(&o));
    let max: f32 = text
        .lines()
        .find(|l| l.starts_with("max |difference|"))
        .unwrap()
        .split_whitespace()
        .nth(2)
        .unwrap()
        .parse()
        .unwrap();
    assert!(max <= 0.5 / 255.0 + 1e-6, "{text}");
    assert!(dir.path().join("heat.png").exists());
}

#[test]
fn region_render_is_the_crop() {
    let (dir, _) = setup();
    assert!(octoray(&["render", "ball.nff", "-o", "full.pfm", "-q"], dir.path()).status.success());
    assert!(
        octoray(&["render", "ball.nff", "-o", "part.pfm", "-q", "--region", "5,3,20,17"], dir.path()).status.success()
    );
    let full = octoray::formats::image_out::read_image(&dir.path().join("full.pfm")).unwrap();
    let part = octoray::formats::image_out::read_image(&dir.path().join("part.pfm")).unwrap();
    assert!(part == full.crop(5, 3, 20, 17));
}

#[test]
fn failed_render_keeps_the_existing_image() {
    let (dir, _) = setup();
    std::fs::write(dir.path().join("keep.png"), b"precious").unwrap();
    std::fs::write(dir.path().join("bad.nff"), format!("{NFF}q 1 2 3\n")).unwrap();
    let o = octoray(&["render", "bad.nff", "-o", "keep.png"], dir.path());
    assert!(!o.status.success());
    let line = NFF.lines().count() + 1;
    assert!(stderr(&o).contains(&format!("bad.nff:{line}:1: unknown NFF entity `q`")), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.path().join("keep.png")).unwrap(), b"precious");
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn bad_command_line_values_are_errors() {
    let (dir, _) = setup();
    let cases: &[(&[&str], &str)] = &[
        (
            &["render", "ball.nff", "-o", "x.bmp"],
            "error: x.bmp: unknown output format: expected .png (8-bit), .pfm or .exr (linear float), or .partial (a \
             share of the frame, with --job or --samples, for octoray merge)",
        ),
        (&["render", "ball.nff", "--aa", "0"], "--aa 0: expected a whole number from 1 to 64"),
        (&["render", "ball.nff", "--light-samples", "65"], "--light-samples 65"),
        (&["render", "ball.nff", "--width", "40000"], "--width 40000"),
        (&["render", "ball.nff", "--region", "10,10,5,20"], "--region `10,10,5,20`"),
        (&["render", "ball.nff", "--region", "0,0,33,10"], "x1 <= 32"),
        (&["render", "ball.nff", "--threads", "0"], "--threads 0"),
        (&["render", "ball.nff", "--tile-size", "0"], "--tile-size"),
        (&["render", "ball.nff", "--queue-capacity", "4"], "--queue-capacity"),
        (
            &["render", "ball.nff", "--triangle-test", "plucker"],
            "--triangle-test `plucker`: expected `moeller` or `watertight`",
        ),
        (&["render", "missing.nff"], "missing.nff: file not found"),
        (
            &["render", "ball.obj"],
            "error: ball.obj: a mesh file, not a scene: a scene places it with a [[meshes]] table (`file = \"ball.obj\"`) \
             beside its camera and lights; expected a .toml or .nff scene file",
        ),
        (&["render", "ball.stl"], "error: ball.stl: unknown scene format: expected a .toml or .nff file"),
        (&["diff", "nope.png", "nope2.png"], "nope.png: file not found"),
    ];
    for (args, want) in cases {
        let o = octoray(args, dir.path());
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(stderr(&o).contains(want), "{args:?}: expected `{want}` in: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?} panicked");
    }
    assert!(!dir.path().join("x.bmp").exists());
}

#[test]
fn corrupt_image_in_diff_is_an_error() {
    let (dir, _) = setup();
    std::fs::write(dir.path().join("junk.png"), b"\x89PNG\r\n\x1a\nnot really").unwrap();
    assert!(octoray(&["render", "ball.nff", "-o", "a.png", "-q"], dir.path()).status.success());
    let o = octoray(&["diff", "a.png", "junk.png"], dir.path());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("junk.png: cannot decode image"), "{}", stderr(&o));
}

#[test]
fn info_lists_scene_contents_and_effects() {
    let (dir, _) = setup();
    let o = octoray(&["info", "ball.nff"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let t = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(t.contains("primitives  3 (1 sphere, 2 triangles)"), "{t}");
    assert!(t.contains("lights      1"), "{t}");
    assert!(t.contains("effects     reflection spheres triangles"), "{t}");
    assert!(t.contains("bounds"), "{t}");
    // The geometry (2 triangles of 40 bytes, 4 corners of 12, a sphere of 20) and the packet
    // BVH's memory in both layouts.
    assert!(t.contains("geometry    2 triangles, 4 positions, 0 normals, 0 uvs, 1 sphere: 0.0 MB"), "{t}");
    assert!(t.contains("accel       fast ") && t.contains("accel       compact "), "{t}");
}

#[test]
fn info_lists_the_lens_and_translucency() {
    let (dir, _) = setup();
    let src = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\naperture = 0.2\nfocus_distance = 4\n\
               [render]\naa = 3\n[materials.frosted]\ntransmission = 0.9\nior = 1.5\n\
               translucency = { radius = 0.1, samples = 3 }\n\
               [[spheres]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"frosted\"\n";
    std::fs::write(dir.path().join("fx.toml"), src).unwrap();
    let o = octoray(&["info", "fx.toml"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let t = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(t.contains("lens        aperture (radius) 0.2 focus_distance 4: 9 lens strata a pixel"), "{t}");
    assert!(t.contains("translucency 3x3 radius 0.1"), "{t}");
    assert!(t.contains("refraction translucency depth-of-field"), "{t}");
    // With one sample a pixel the lens is its centre: info says so, and lists no depth of field.
    std::fs::write(dir.path().join("one.toml"), src.replace("aa = 3", "aa = 1")).unwrap();
    let t = String::from_utf8_lossy(&octoray(&["info", "one.toml"], dir.path()).stdout).into_owned();
    assert!(t.contains("aa 1 samples the lens's centre, a pinhole") && !t.contains("depth-of-field"), "{t}");
    // --stats counts the rays through the lens and the translucency rays.
    let o = octoray(
        &["render", "fx.toml", "--width", "16", "--height", "12", "-o", "fx.png", "-q", "--stats", "fx.json"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("fx.json")).unwrap()).unwrap();
    assert_eq!(s["rays"]["camera"], 16 * 12 * 9);
    assert_eq!(s["lens_rays"], s["rays"]["camera"]);
    assert!(s["rays"]["translucency"].as_u64().unwrap() > 0 && s["rays"]["refraction"] == 0, "{s}");
    assert_eq!(s["settings"]["lens"]["aperture"], 0.2);
}

#[test]
fn check_reference_reports_identical_engines() {
    let (dir, _) = setup();
    let o = octoray(&["render", "ball.nff", "-o", "p.png", "-q", "--aa", "2", "--check-reference"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let t = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(t.contains("packet vs scalar"), "{t}");
    assert!(t.contains("identical pixels (8-bit)  100.0000% (0 of 768 differ)"), "{t}");
    assert!(t.contains("float pixels differing    0"), "{t}");
    // And the scalar engine alone writes the same image.
    assert!(
        octoray(&["render", "ball.nff", "-o", "s.png", "-q", "--aa", "2", "--engine", "scalar"], dir.path())
            .status
            .success()
    );
    let o = octoray(&["diff", "p.png", "s.png"], dir.path());
    assert!(String::from_utf8_lossy(&o.stdout).contains("differing pixels  0 "));
    let o = octoray(&["render", "ball.nff", "--engine", "gpu"], dir.path());
    assert!(!o.status.success() && stderr(&o).contains("--engine `gpu`"), "{}", stderr(&o));
}

#[test]
fn scenes_without_lights_or_primitives_are_warned_about() {
    let (dir, _) = setup();
    let warned = |o: &Output, w: &str, name: &str| stderr(o).contains(&format!("warning: {name}: {w}"));
    let (dark, empty) = ("no lights: the surfaces get only the ambient term", "no spheres or triangles: the image");
    // The whole scene: neither warning.
    let o = octoray(&["render", "ball.nff", "-o", "a.png", "-q"], dir.path());
    assert!(o.status.success() && !warned(&o, dark, "ball.nff") && !warned(&o, empty, "ball.nff"), "{}", stderr(&o));
    std::fs::write(dir.path().join("dark.nff"), NFF.replace("l 3 -3 5\n", "")).unwrap();
    let o = octoray(&["render", "dark.nff", "-o", "a.png", "-q"], dir.path());
    assert!(o.status.success() && warned(&o, dark, "dark.nff") && !warned(&o, empty, "dark.nff"), "{}", stderr(&o));
    let camera = NFF.split("b 0.1").next().unwrap();
    std::fs::write(dir.path().join("empty.nff"), format!("{camera}l 3 -3 5\n")).unwrap();
    let o = octoray(&["info", "empty.nff"], dir.path());
    assert!(o.status.success() && warned(&o, empty, "empty.nff") && !warned(&o, dark, "empty.nff"), "{}", stderr(&o));
}

#[test]
fn info_names_the_instruction_set_and_octoray_isa_lowers_it_or_is_refused() {
    use octoray_intersect::simd::isa::{self, Isa};
    let (dir, _) = setup();
    let with = |value: Option<&str>| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_octoray"));
        c.args(["info", "ball.nff", "--no-accel"]).current_dir(dir.path()).env_remove(isa::ISA_VAR);
        if let Some(v) = value {
            c.env(isa::ISA_VAR, v);
        }
        c.output().expect("octoray runs")
    };
    let kernels = |o: &std::process::Output| {
        let t = String::from_utf8_lossy(&o.stdout).into_owned();
        t.lines().find_map(|l| l.strip_prefix("kernels     ").map(str::to_string)).unwrap_or_else(|| panic!("{t}"))
    };
    let native = with(None);
    assert!(native.status.success(), "{}", stderr(&native));
    match isa::detected() {
        Isa::Avx512 => assert_eq!(kernels(&native), "avx512 (one-ray traversal; the other kernels avx2)"),
        Isa::Avx2 => assert_eq!(kernels(&native), "avx2"),
        other => assert_eq!(kernels(&native), other.name()),
    }
    if isa::detected() < Isa::Avx2 || isa::detected() == Isa::Portable {
        return;
    }
    let forced = with(Some("avx2"));
    assert!(forced.status.success(), "{}", stderr(&forced));
    let want =
        if isa::detected() == Isa::Avx512 { "avx2 (this CPU also has avx512; OCTORAY_ISA lowers it)" } else { "avx2" };
    assert_eq!(kernels(&forced), want);
    let bad = with(Some("sse2"));
    assert!(!bad.status.success());
    assert_eq!(stderr(&bad), "error: OCTORAY_ISA: unknown instruction set 'sse2': expected avx2 or avx512\n");
    let wide = with(Some("avx512"));
    if isa::detected() == Isa::Avx512 {
        assert!(wide.status.success(), "{}", stderr(&wide));
    } else {
        assert!(!wide.status.success());
        assert!(
            stderr(&wide).starts_with(
                "error: OCTORAY_ISA: instruction set 'avx512' asked for, but this CPU has only avx2 (it lacks avx512f"
            ),
            "{}",
            stderr(&wide)
        );
    }
}
