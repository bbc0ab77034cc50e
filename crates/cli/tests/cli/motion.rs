//! Motion blur on the command line: `info` lists the shutter and the effect, `--stats` reports
//! the shutter and the rays tested against moving primitives, `sweep --vary time` writes the
//! same tables and plots as the other effects, and its error cases.

use super::{octoray, stderr};
use octoray::sweep::CSV_HEADER;

/// A ball rolling over a floor under one light while the shutter is open, 40x30.
const SCENE: &str = r#"
[camera]
eye = [0, 2.5, 7]
look_at = [0, 0.8, 0]
width = 40
height = 30
shutter = [0, 1]

[render]
aa = 3

[materials.floor]
color = 0.8
diffuse = 0.8

[materials.ball]
color = [0.9, 0.3, 0.2]
diffuse = 0.7

[[lights]]
type = "point"
position = [-4, 5, 2]

[[triangles]]
vertices = [[-8, 0, -8], [8, 0, 8], [8, 0, -8]]
material = "floor"

[[triangles]]
vertices = [[-8, 0, -8], [-8, 0, 8], [8, 0, 8]]
material = "floor"

[[spheres]]
center = [-1, 1, 0]
radius = 0.8
material = "ball"
velocity = [2, 0, 0]
"#;

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("moving.toml"), SCENE).unwrap();
    std::fs::write(dir.path().join("still.toml"), SCENE.replace("shutter = [0, 1]\n", "")).unwrap();
    dir
}

#[test]
fn info_lists_the_shutter_and_motion_blur_and_stats_count_the_moving_rays() {
    let dir = setup();
    let o = octoray(&["info", "moving.toml"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let t = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        t.contains(
            "motion      shutter [0, 1]: 1 moving primitives in 1 group (one per velocity); 9 shutter strata a pixel"
        ),
        "{t}"
    );
    assert!(t.contains("primitives  3 (0 spheres, 2 triangles; 1 moving)"), "{t}");
    assert!(t.contains("antialiasing motion-blur spheres triangles"), "{t}");
    // A shutter of no length: the moving ball is frozen at time 0, and info says so.
    let t = String::from_utf8_lossy(&octoray(&["info", "still.toml"], dir.path()).stdout).into_owned();
    assert!(t.contains("the shutter has no length: no blur") && !t.contains("motion-blur"), "{t}");
    let o = octoray(&["render", "moving.toml", "-o", "m.png", "-q", "--stats", "m.json"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("m.json")).unwrap()).unwrap();
    assert_eq!(s["rays"]["camera"], 40 * 30 * 9);
    assert_eq!(s["moving_rays"], s["rays"]["total"], "every ray tests the moving ball");
    assert_eq!(s["settings"]["shutter"]["close"], 1.0);
    assert_eq!(s["settings"]["shutter"]["moving_primitives"], 1);
    assert!(s["effects"].as_array().unwrap().iter().any(|e| e == "motion-blur"), "{s}");
    // Both engines give the same image.
    let o = octoray(&["render", "moving.toml", "-o", "s.png", "-q", "--engine", "scalar"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let (p, q) = (image::open(dir.path().join("m.png")).unwrap(), image::open(dir.path().join("s.png")).unwrap());
    assert!(p.to_rgb8() == q.to_rgb8(), "the engines' images differ");
}

#[test]
fn sweep_varies_the_shutter_times_with_the_same_tables_and_plots() {
    let dir = setup();
    let o = octoray(
        &["sweep", "moving.toml", "--vary", "time", "--values", "1,2,4", "--reference", "8", "-o", "out"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("reference frozen mid-shutter (the effect region)"), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("out/moving_time.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!((lines[0], lines.len()), (CSV_HEADER, 4), "{csv}");
    let cols: Vec<&str> = CSV_HEADER.split(',').collect();
    let col = |row: &str, name: &str| -> f64 {
        let i = cols.iter().position(|c| *c == name).unwrap();
        row.split(',').nth(i).unwrap().parse().unwrap()
    };
    let rmse: Vec<f64> = lines[1..].iter().map(|r| col(r, "rmse_region")).collect();
    assert!(rmse[0] > rmse[1] && rmse[1] > rmse[2], "region error falls with N: {rmse:?}");
    // Time's N is the pixel's: 4x4 camera rays a pixel, each its own shutter stratum.
    assert_eq!(col(lines[3], "rays_camera"), (40 * 30 * 16) as f64);
    for plot in ["time", "samples"] {
        let png = dir.path().join(format!("out/moving_time_{plot}.png"));
        assert_eq!(image::open(&png).unwrap().to_rgb8().dimensions(), (640, 420), "{plot}");
    }
    let o = octoray(&["sweep", "still.toml", "--vary", "time", "-o", "bad"], dir.path());
    assert!(!o.status.success() && stderr(&o).contains("nothing moves while the shutter is open"), "{}", stderr(&o));
    let o = octoray(&["sweep", "moving.toml", "--vary", "time", "--aa", "2", "-o", "bad"], dir.path());
    assert!(stderr(&o).contains("--aa: not with --vary time"), "{}", stderr(&o));
    let o = octoray(&["sweep", "moving.toml", "--vary", "bogus", "-o", "bad"], dir.path());
    assert!(stderr(&o).contains("`lens`, `transmission` or `time`"), "{}", stderr(&o));
}
