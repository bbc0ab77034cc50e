//! Runaway cost: every run says up front how many rays it will trace and refuses past
//! `--max-rays`; gloss does not multiply without bound; `--target-psnr` and sweeps show their
//! progress, bound their references' cost and keep every effect.

use super::{octoray, stderr};
use std::path::Path;
use std::process::Command;

/// Two facing glossy mirrors (Kr 1: the cutoff never stops them), 64 bounces deep.
const MIRRORS: &str = r#"
[camera]
eye = [0, 0, 0]
look_at = [0, 0, -1]
width = 24
height = 18

[render]
max_depth = 64

[materials.glossy]
diffuse = 0.1
reflectivity = 1
gloss = { radius = 0.02, samples = 3 }

[[lights]]
type = "point"
position = [0, 1, 0]

[[triangles]]
vertices = [[-100, -100, -2], [100, -100, -2], [100, 100, -2]]
material = "glossy"
[[triangles]]
vertices = [[-100, -100, -2], [100, 100, -2], [-100, 100, -2]]
material = "glossy"
[[triangles]]
vertices = [[-100, -100, 2], [100, 100, 2], [100, -100, 2]]
material = "glossy"
[[triangles]]
vertices = [[-100, -100, 2], [-100, 100, 2], [100, 100, 2]]
material = "glossy"
"#;

/// A floor and a glossy ball whose blur covers a small part of the image.
const BALL: &str = r#"
[camera]
eye = [0, 2.5, 7]
look_at = [0, 0.8, 0]
width = 64
height = 48

[materials.floor]
color = [0.9, 0.9, 0.9]
diffuse = 0.8

[materials.stripe]
color = [0.1, 0.1, 0.9]
diffuse = 0.8

[materials.ball]
color = [0.9, 0.3, 0.2]
diffuse = 0.3
reflectivity = 0.6
gloss = { radius = 0.3, samples = 3 }

[[lights]]
type = "point"
position = [-4, 5, 4]

[[triangles]]
vertices = [[-8, 0, -8], [8, 0, 8], [8, 0, -8]]
material = "floor"
[[triangles]]
vertices = [[-8, 0, -8], [-8, 0, 8], [8, 0, 8]]
material = "floor"
[[triangles]]
vertices = [[-0.3, 0.01, -8], [0.3, 0.01, 8], [0.3, 0.01, -8]]
material = "stripe"
[[triangles]]
vertices = [[-0.3, 0.01, -8], [-0.3, 0.01, 8], [0.3, 0.01, 8]]
material = "stripe"

[[spheres]]
center = [0, 1, 0]
radius = 1
material = "ball"
"#;

/// A sphere light of 64×64 samples inside a mirror sphere (Kr 1), 64 bounces deep: 4096 shadow
/// rays at every bounce of every path, 8e8 in all.
const LIT_MIRROR: &str = r#"
[camera]
eye = [0, 0, 0]
look_at = [0, 0, -1]
width = 64
height = 48

[render]
max_depth = 64

[materials.mirror]
diffuse = 0.1
reflectivity = 1

[[lights]]
type = "sphere"
position = [0, 2, 0]
radius = 0.5
samples = 64

[[spheres]]
center = [0, 0, 0]
radius = 10
material = "mirror"
"#;

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("lit_mirror.toml"), LIT_MIRROR).unwrap();
    std::fs::write(dir.path().join("mirrors.toml"), MIRRORS).unwrap();
    std::fs::write(dir.path().join("ball.toml"), BALL).unwrap();
    dir
}

fn json(dir: &Path, name: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
}

#[test]
fn facing_glossy_mirrors_64_deep_finish_under_the_default_gloss_budget() {
    let dir = setup();
    // Without a budget every bounce multiplies the rays by 9 (9^63 a camera sample): such a
    // render never ends, or, estimated first, is refused (as at the largest budget, next test).
    let o = octoray(&["render", "mirrors.toml", "-o", "m.png", "--stats", "m.json"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(dir.path(), "m.json");
    let camera = s["rays"]["camera"].as_u64().unwrap();
    // A 3x3 lobe behind the first 3x3, then one ray per path and bounce: at most 81 a depth.
    assert!(s["rays"]["gloss"].as_u64().unwrap() <= camera * 81 * 63, "{s}");
    assert_eq!(s["settings"]["gloss_budget"], 81);
}

#[test]
fn a_render_past_max_rays_is_refused_with_its_estimate_and_the_flag_that_allows_it() {
    let dir = setup();
    let o = octoray(&["render", "mirrors.toml", "-o", "m.png", "--gloss-budget", "16777216"], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("error: this render is estimated at ") && e.contains("gloss"), "{e}");
    assert!(e.contains("more than --max-rays 1.00e10 allows") && e.contains("or pass --max-rays "), "{e}");
    assert!(!dir.path().join("m.png").exists());
    // A low limit refuses a cheap render too, and the flag it names lets it through.
    let o = octoray(&["render", "ball.toml", "-o", "b.png", "--max-rays", "1000"], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    let flag = e.split("or pass --max-rays ").nth(1).unwrap().split_whitespace().next().unwrap().to_string();
    let o = octoray(&["render", "ball.toml", "-o", "b.png", "--max-rays", &flag], dir.path());
    assert!(o.status.success(), "--max-rays {flag}: {}", stderr(&o));
    // `inf`, which the refusal and the help suggest, is no limit; 0, nan and negatives are refused.
    for cmd in [
        &["render", "ball.toml", "-o", "b.png", "-q"][..],
        &["sweep", "ball.toml", "--vary", "aa", "--values", "1,2", "--reference", "3", "-o", "inf"],
    ] {
        let o = octoray(&[cmd, &["--max-rays", "inf"]].concat(), dir.path());
        assert!(o.status.success(), "{cmd:?} --max-rays inf: {}", stderr(&o));
    }
    for bad in ["0", "nan", "-1"] {
        let o = octoray(&["render", "ball.toml", "-o", "b.png", "--max-rays", bad], dir.path());
        assert_eq!(o.status.code(), Some(2));
        let want = format!("error: --max-rays {bad}: expected a positive number of rays, e.g. 1e10, or inf");
        assert_eq!(stderr(&o).trim_end(), want);
    }
}

#[test]
fn the_estimate_is_printed_before_the_render_and_with_the_summary() {
    let dir = setup();
    let o = octoray(&["render", "ball.toml", "-o", "b.png", "--aa", "2", "--stats", "b.json"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let first = e.lines().next().unwrap();
    assert!(first.starts_with("estimate: ") && first.contains("probe paths"), "{e}");
    assert!(e.contains("estimated before the render: ") && e.contains("x the estimate)"), "{e}");
    let s = json(dir.path(), "b.json");
    let (est, traced) = (s["estimate"]["rays"]["total"].as_f64().unwrap(), s["rays"]["total"].as_f64().unwrap());
    assert!((est - traced).abs() < 0.1 * traced, "estimated {est}, traced {traced}");
    assert_eq!(s["estimate"]["rays"]["camera"], s["rays"]["camera"]);
    assert!(s["estimate"]["by_depth"].as_array().unwrap().len() >= 2, "{s}");
    let q = octoray(&["render", "ball.toml", "-o", "b.png", "-q"], dir.path());
    assert!(q.status.success() && q.stderr.is_empty(), "{}", stderr(&q));
}

#[test]
fn target_psnr_keeps_the_gloss_states_its_reference_cost_and_shows_progress() {
    let dir = setup();
    let o = octoray(
        &["render", "ball.toml", "--target-psnr", "30", "--preview-width", "48", "-o", "t.png", "--stats", "t.json"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("x the rays of the 1-sample preview, at most 1024x)"), "{e}");
    assert!(e.contains("step 1: "), "progress, step by step: {e}");
    let s = json(dir.path(), "t.json");
    let t = &s["target_psnr"];
    // Over the whole preview, aa 1 and gloss 1 reach 30 dB already: measured there alone, the
    // search would stop at N = 1, a mirror, and the blur, the point of the ball, would be gone.
    assert!(t["settings"]["gloss"].as_u64().unwrap() >= 2, "{t}");
    assert!(t["reference_multiple"].as_f64().unwrap() <= 1024.0, "{t}");
    let regions = t["regions"].as_array().unwrap();
    let gloss = regions.iter().find(|r| r["effect"] == "gloss").expect("the gloss region is measured");
    assert!(gloss["pixels"].as_u64().unwrap() > 0);
    for r in regions {
        let db = r["psnr_db"].as_f64().unwrap_or(f64::INFINITY);
        assert!(db >= 30.0, "every region reaches the target: {t}");
    }
}

#[test]
fn a_sweep_states_its_cost_up_front_and_its_progress_as_it_goes() {
    let dir = setup();
    let o = octoray(
        &["sweep", "ball.toml", "--vary", "gloss", "--values", "1,2", "--reference", "4", "-o", "out"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let first = e.lines().next().unwrap();
    assert!(first.starts_with("4 renders of 64x48: estimated ") && first.contains("reference"), "{e}");
    assert!(e.contains("reference gloss=4: ") && e.contains("s left"), "{e}");
    let o = octoray(&["sweep", "ball.toml", "--vary", "gloss", "--max-rays", "1e3", "-o", "out2"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("error: a sweep of 8 renders (gloss reference, 1-sample, 6 rows) is estimated at"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("out2/ball_gloss.csv").exists());
}

#[test]
fn an_estimate_stopped_at_its_budget_refuses_the_render_as_a_lower_bound() {
    let dir = setup();
    // Counted one by one, its 8e8 shadow rays took the estimate 15 to 48 s, and a render under
    // a limit above them started; now the estimate stops at its budget, and says so. A watchdog
    // ends a run that would render instead (minutes).
    let mut child = Command::new(env!("CARGO_BIN_EXE_octoray"))
        .args(["render", "lit_mirror.toml", "-o", "l.png", "--max-rays", "1e12"])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > std::time::Duration::from_secs(120) {
            let _ = child.kill();
            panic!("still running after 120 s: the render started");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let want = "error: this render traces at least 1.89e8 rays (3072 camera, 1.89e8 shadow, 4.61e4 reflection), and \
                perhaps more than --max-rays 1.00e12 allows: its estimate stopped at the work budget of 4.19e6 ray \
                steps after 128 of 3072 probe paths, 128 of them cut short, whose rays further down are not counted; \
                lower the samples (--aa, --light-samples, --gloss-samples, --gloss-budget), --max-depth or the size, \
                or pass --max-rays inf to run it anyway";
    assert_eq!(stderr(&o).trim_end(), want);
    assert!(!dir.path().join("l.png").exists());
}
