//! The motion blur keys: `camera.shutter` and `velocity` on spheres, triangles and meshes
//! load into the scene's moving groups (one per velocity; a zero velocity is static), and
//! every bad value gives an error naming the file, the line and column, and the key.

use octoray::formats::toml_scene;
use std::path::Path;

const CAMERA: &str = "[camera]\neye = [0, 2, 7]\nlook_at = [0, 0, 0]\n";
const MATERIAL: &str = "[materials.m]\n";

fn parse(src: &str) -> octoray::Result<octoray::scene::Scene> {
    toml_scene::parse(src, Path::new("scene.toml"))
}

#[track_caller]
fn check(src: &str, at: &str, words: &[&str]) {
    let msg = match parse(src) {
        Ok(_) => panic!("scene unexpectedly loaded:\n{src}"),
        Err(e) => e.to_string(),
    };
    assert!(msg.contains(&format!("scene.toml:{at}")), "expected scene.toml:{at} in: {msg}");
    for w in words {
        assert!(msg.contains(w), "expected `{w}` in: {msg}");
    }
}

#[test]
fn moving_primitives_go_to_one_group_per_velocity() {
    let src = format!(
        "{CAMERA}shutter = [0.25, 1.5]\n{MATERIAL}\
         [[spheres]]\ncenter = [0, 1, 0]\nradius = 1\nmaterial = \"m\"\nvelocity = [1, 0, 0]\n\
         [[spheres]]\ncenter = [3, 1, 0]\nradius = 1\nmaterial = \"m\"\n\
         [[spheres]]\ncenter = [-3, 1, 0]\nradius = 1\nmaterial = \"m\"\nvelocity = [0, 0, 0]\n\
         [[triangles]]\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nmaterial = \"m\"\nvelocity = [1, 0, 0]\n\
         [[triangles]]\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nmaterial = \"m\"\nvelocity = [0, 2, 0]\n"
    );
    let s = parse(&src).unwrap();
    assert_eq!((s.motion.shutter.open, s.motion.shutter.close), (0.25, 1.5));
    // The still spheres (one without velocity, one with a zero velocity) are static.
    assert_eq!((s.spheres.len(), s.triangles.len()), (2, 0));
    let groups: Vec<_> =
        s.motion.groups.iter().map(|g| (g.velocity.to_array(), g.spheres.len(), g.triangles.len())).collect();
    assert_eq!(groups, [([1.0, 0.0, 0.0], 1, 1), ([0.0, 2.0, 0.0], 0, 1)]);
    assert!(s.effects().motion_blur == (s.settings.aa > 1), "one sample a pixel sees the middle of the shutter");
    assert_eq!(s.primitive_count(), 5);
}

#[test]
fn no_shutter_is_an_instant_and_no_velocity_is_no_motion() {
    let s =
        parse(&format!("{CAMERA}{MATERIAL}[[spheres]]\ncenter = [0, 1, 0]\nradius = 1\nmaterial = \"m\"\n")).unwrap();
    assert_eq!((s.motion.shutter.open, s.motion.shutter.close), (0.0, 0.0));
    assert!(s.motion.groups.is_empty());
}

#[test]
fn shutter_closing_before_it_opens() {
    check(
        &format!("{CAMERA}shutter = [1, 0.5]\n"),
        "4:11:",
        &["`camera.shutter` = [open, close] must close at or after it opens, found [1, 0.5]"],
    );
}

#[test]
fn shutter_not_finite_or_too_long_or_not_a_pair() {
    check(&format!("{CAMERA}shutter = [0, nan]\n"), "4:", &["`camera.shutter[1]` must be a finite number"]);
    check(&format!("{CAMERA}shutter = [0, 1e7]\n"), "4:11:", &["`camera.shutter` close time must be within ±1e6"]);
    check(&format!("{CAMERA}shutter = [-2e6, 0]\n"), "4:11:", &["`camera.shutter` open time must be within ±1e6"]);
    check(
        &format!("{CAMERA}shutter = [0, 1, 2]\n"),
        "4:11:",
        &["expected an array of 2 numbers for `camera.shutter`, found 3 elements"],
    );
    check(&format!("{CAMERA}shutter = 1\n"), "4:11:", &["expected an array of 2 numbers for `camera.shutter`"]);
}

#[test]
fn motion_on_a_light() {
    for kind in ["point", "sphere\"\nradius = \"0.5"] {
        let src = format!("{CAMERA}[[lights]]\ntype = \"{kind}\"\nposition = [0, 5, 0]\nvelocity = [1, 0, 0]\n");
        let line = if kind == "point" { 7 } else { 8 };
        check(&src, &format!("{line}:1:"), &["`lights[0].velocity`: lights do not move"]);
    }
}

#[test]
fn velocity_not_finite_or_beyond_the_coordinate_limit() {
    let sphere = |v: &str| {
        format!("{CAMERA}{MATERIAL}[[spheres]]\ncenter = [0, 1, 0]\nradius = 1\nmaterial = \"m\"\nvelocity = {v}\n")
    };
    check(&sphere("[1, inf, 0]"), "9:", &["`spheres[0].velocity[1]` must be a finite number"]);
    check(&sphere("[1e12, 0, 0]"), "9:", &["`spheres[0].velocity[0]` is 1e12, beyond the largest coordinate"]);
    check(&sphere("[1, 0]"), "9:", &["expected an array of 3 numbers for `spheres[0].velocity`, found 2 elements"]);
    let tri = format!(
        "{CAMERA}{MATERIAL}[[triangles]]\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nmaterial = \"m\"\nvelocity = \"fast\"\n"
    );
    check(&tri, "8:12:", &["expected an array of 3 numbers for `triangles[0].velocity`, found a string"]);
}

#[test]
fn displacement_over_the_shutter_beyond_the_coordinate_limit() {
    let src = format!(
        "{CAMERA}shutter = [0, 1e5]\n{MATERIAL}[[spheres]]\ncenter = [0, 1, 0]\nradius = 1\nmaterial = \"m\"\nvelocity = [1e10, 0, 0]\n"
    );
    check(
        &src,
        " ",
        &["displacement velocity·t", "at time 100000 of `camera.shutter`", "beyond the largest coordinate"],
    );
}

#[test]
fn a_moving_mesh_is_not_placed_and_motion_is_not_instanced() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let load = |src: String| {
        let path = dir.path().join("scene.toml");
        std::fs::write(&path, src).unwrap();
        toml_scene::load(&path)
    };
    let placed = format!(
        "{CAMERA}[[meshes]]\nfile = \"m.obj\"\nvelocity = [1, 0, 0]\nplacements = [{{ translate = [1, 0, 0] }}]\n"
    );
    let msg = load(placed).unwrap_err().to_string();
    assert!(msg.contains("scene.toml:7:1:"), "{msg}");
    assert!(
        msg.contains("`meshes[0].placements`: a moving mesh (`velocity`) is placed once: give no placements"),
        "{msg}"
    );
    let mixed = format!(
        "{CAMERA}{MATERIAL}[[spheres]]\ncenter = [0, 1, 0]\nradius = 1\nmaterial = \"m\"\nvelocity = [1, 0, 0]\n\
         [[meshes]]\nfile = \"m.obj\"\nplacements = [{{ translate = [1, 0, 0] }}, {{ translate = [3, 0, 0] }}]\n"
    );
    let msg = load(mixed).unwrap_err().to_string();
    assert!(msg.contains("scene.toml: a scene with moving primitives (`velocity`) cannot also share meshes"), "{msg}");
    // A moving mesh loads into its group, where the file put it (after the entry's transform).
    let moving = format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\ntranslate = [0, 0, 2]\nvelocity = [0, 1, 0]\n");
    let s = load(moving).unwrap();
    assert_eq!((s.triangles.len(), s.motion.groups[0].triangles.len()), (0, 1));
    let t = &s.motion.groups[0].triangles[0];
    assert_eq!(s.vertices.corners(t)[1].to_array(), [1.0, 0.0, 2.0]);
}
