//! Every kind of bad TOML scene gives one error naming the file, the line (and column) and
//! what was expected.

use octoray::formats::{load_scene, toml_scene};
use std::path::Path;

const CAMERA: &str = "[camera]\neye = [0, 2, 7]\nlook_at = [0, 0, 0]\n";

/// Loads `src` as `scene.toml` in a fresh directory and returns the error's text.
fn error_of(src: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, src).unwrap();
    match toml_scene::load(&path) {
        Ok(_) => panic!("scene unexpectedly loaded:\n{src}"),
        Err(e) => e.to_string(),
    }
}

#[track_caller]
fn check(src: &str, at: &str, words: &[&str]) {
    let msg = error_of(src);
    assert!(msg.contains(&format!("scene.toml:{at}")), "expected scene.toml:{at} in: {msg}");
    for w in words {
        assert!(msg.contains(w), "expected `{w}` in: {msg}");
    }
}

#[test]
fn syntax_error_has_line_and_column() {
    check("[camera]\neye = [0, 2, 7\nlook_at = [0, 0, 0]\n", "3:", &["TOML syntax error"]);
}

#[test]
fn duplicate_key_is_a_syntax_error() {
    check("[camera]\neye = [0, 2, 7]\neye = [0, 0, 0]\n", "3:1:", &["TOML syntax error", "duplicate key"]);
}

#[test]
fn unknown_key_suggests_the_closest() {
    let src = format!(
        "{CAMERA}[materials.red]\ncolor = [1, 0, 0]\n[[spheres]]\ncenter = [0, 1, 0]\nradious = 1\nmaterial = \"red\"\n"
    );
    check(&src, "8:1:", &["unknown key `radious` in [[spheres]], did you mean `radius`?"]);
}

#[test]
fn unknown_key_without_close_match_lists_the_keys() {
    let src = format!("{CAMERA}zoom = 3\n");
    check(&src, "4:1:", &["unknown key `zoom` in [camera]", "expected one of", "`fov`"]);
}

#[test]
fn unknown_table_suggests_the_closest() {
    let src = format!("{CAMERA}[[sphere]]\ncenter = [0, 0, 0]\n");
    check(&src, "4:3:", &["unknown key `sphere`", "did you mean `spheres`?"]);
}

#[test]
fn unknown_material_key() {
    let src = format!("{CAMERA}[materials.red]\nreflectivty = 0.5\n");
    check(&src, "5:1:", &["unknown key `reflectivty` in [materials.red], did you mean `reflectivity`?"]);
}

#[test]
fn missing_key_points_at_the_table() {
    let src = format!("{CAMERA}[materials.red]\n\n[[spheres]]\ncenter = [0, 1, 0]\nmaterial = \"red\"\n");
    check(&src, "6:1:", &["missing key `radius` in [[spheres]]"]);
}

#[test]
fn missing_camera() {
    let msg = error_of("[render]\naa = 2\n");
    assert!(msg.contains("scene.toml: missing table [camera]"), "{msg}");
}

#[test]
fn missing_eye() {
    check("\n[camera]\nlook_at = [0, 0, 0]\n", "2:1:", &["missing key `eye` in [camera]"]);
}

#[test]
fn wrong_type_names_both_types() {
    let src =
        format!("{CAMERA}[materials.red]\n[[spheres]]\ncenter = [0, 1, 0]\nradius = \"big\"\nmaterial = \"red\"\n");
    check(&src, "7:10:", &["expected a number for `spheres[0].radius`, found a string"]);
}

#[test]
fn wrong_array_length() {
    check(
        "[camera]\neye = [0, 2]\nlook_at = [0, 0, 0]\n",
        "2:7:",
        &["expected an array of 3 numbers for `camera.eye`, found 2 elements"],
    );
}

#[test]
fn integer_expected() {
    let src = format!("{CAMERA}width = 800.5\n");
    check(&src, "4:9:", &["expected an integer for `camera.width`, found a float"]);
}

#[test]
fn nan_is_rejected_at_its_value() {
    let src = format!("{CAMERA}[materials.red]\n[[spheres]]\ncenter = [0, 1, 0]\nradius = nan\nmaterial = \"red\"\n");
    check(&src, "7:10:", &["`spheres[0].radius` must be a finite number, found NaN"]);
}

#[test]
fn infinity_in_a_vector_points_at_the_element() {
    check(
        "[camera]\neye = [0, inf, 7]\nlook_at = [0, 0, 0]\n",
        "2:11:",
        &["`camera.eye[1]` must be a finite number, found inf"],
    );
}

#[test]
fn huge_number_overflowing_f32() {
    let src = format!("{CAMERA}[world]\nbackground = 1e300\n");
    check(&src, "5:14:", &["`world.background` must be a finite number, found 1e300"]);
}

#[test]
fn negative_sphere_radius() {
    let src = format!("{CAMERA}[materials.red]\n[[spheres]]\ncenter = [0, 1, 0]\nradius = -1\nmaterial = \"red\"\n");
    check(&src, "7:10:", &["`spheres[0].radius` must be > 0, found -1"]);
}

#[test]
fn second_sphere_is_named_by_index() {
    let src = format!(
        "{CAMERA}[materials.red]\n[[spheres]]\ncenter = [0, 1, 0]\nradius = 1\nmaterial = \"red\"\n[[spheres]]\ncenter = [0, 1, 0]\nradius = 0\nmaterial = \"red\"\n"
    );
    check(&src, "11:10:", &["`spheres[1].radius` must be > 0, found 0"]);
}

#[test]
fn fov_out_of_range() {
    let src = format!("{CAMERA}fov = 180\n");
    check(&src, "4:7:", &["`camera.fov` must be in (0, 180) degrees, found 180"]);
    let src = format!("{CAMERA}fov = 0\n");
    check(&src, "4:7:", &["`camera.fov` must be in (0, 180)"]);
}

#[test]
fn width_zero() {
    let src = format!("{CAMERA}width = 0\n");
    check(&src, "4:9:", &["`camera.width` must be in 1..=32768, found 0"]);
}

#[test]
fn height_too_large() {
    let src = format!("{CAMERA}height = 40000\n");
    check(&src, "4:10:", &["`camera.height` must be in 1..=32768, found 40000"]);
}

#[test]
fn aa_zero_and_too_large() {
    let src = format!("{CAMERA}[render]\naa = 0\n");
    check(&src, "5:6:", &["`render.aa` must be in 1..=64, found 0"]);
    let src = format!("{CAMERA}[render]\naa = 65\n");
    check(&src, "5:6:", &["`render.aa` must be in 1..=64, found 65"]);
}

#[test]
fn max_depth_zero() {
    let src = format!("{CAMERA}[render]\nmax_depth = 0\n");
    check(&src, "5:13:", &["`render.max_depth` must be in 1..=64, found 0"]);
}

#[test]
fn cutoff_one() {
    let src = format!("{CAMERA}[render]\ncutoff = 1\n");
    check(&src, "5:10:", &["`render.cutoff` must be in [0, 1), found 1"]);
}

#[test]
fn negative_seed() {
    let src = format!("{CAMERA}[render]\nseed = -3\n");
    check(&src, "5:8:", &["`render.seed` must be >= 0, found -3"]);
}

#[test]
fn light_samples_zero() {
    let src = format!("{CAMERA}[[lights]]\ntype = \"sphere\"\nposition = [0, 5, 0]\nradius = 1\nsamples = 0\n");
    check(&src, "8:11:", &["`lights[0].samples` must be in 1..=64, found 0"]);
}

#[test]
fn gloss_samples_too_many() {
    let src = format!("{CAMERA}[materials.m]\nreflectivity = 0.5\ngloss = {{ radius = 0.1, samples = 65 }}\n");
    check(&src, "6:35:", &["`materials.m.gloss.samples` must be in 1..=64, found 65"]);
}

#[test]
fn gloss_unknown_key() {
    let src = format!("{CAMERA}[materials.m]\ngloss = {{ radius = 0.1, sample = 3 }}\n");
    check(&src, "5:25:", &["unknown key `sample` in `materials.m.gloss`, did you mean `samples`?"]);
}

#[test]
fn ior_not_positive() {
    let src = format!("{CAMERA}[materials.glass]\ntransmission = 0.9\nior = 0\n");
    check(&src, "6:7:", &["`materials.glass.ior` must be > 0, found 0"]);
}

#[test]
fn negative_colour() {
    let src = format!("{CAMERA}[materials.m]\ncolor = [1, -0.5, 0]\n");
    check(&src, "5:9:", &["`materials.m.color` must be >= 0 in every component"]);
}

#[test]
fn colour_of_wrong_type() {
    let src = format!("{CAMERA}[world]\nambient = \"white\"\n");
    check(
        &src,
        "5:11:",
        &["expected a colour (a number or an array of 3 numbers) for `world.ambient`, found a string"],
    );
}

#[test]
fn unknown_material_suggests() {
    let src = format!("{CAMERA}[materials.blue]\n[[spheres]]\ncenter = [0, 1, 0]\nradius = 1\nmaterial = \"bleu\"\n");
    check(&src, "8:12:", &["unknown material `bleu` for `spheres[0].material`, did you mean `blue`?"]);
}

#[test]
fn unknown_material_with_no_materials() {
    let src = format!("{CAMERA}[[triangles]]\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nmaterial = \"x\"\n");
    check(&src, "6:12:", &["unknown material `x`", "defines no [materials.NAME]"]);
}

#[test]
fn unknown_texture() {
    let src = format!("{CAMERA}[materials.m]\ntexture = \"checker\"\n");
    check(&src, "5:11:", &["unknown texture `checker` for `materials.m.texture`"]);
}

#[test]
fn blend_without_blend_color() {
    let src = format!("{CAMERA}[textures.t]\nfile = \"t.png\"\nmode = \"blend\"\n");
    check(&src, "4:1:", &["missing key `blend_color` in [textures.t]"]);
}

#[test]
fn blend_color_with_modulate() {
    let src = format!("{CAMERA}[textures.t]\nfile = \"t.png\"\nblend_color = [1, 0, 0]\n");
    check(&src, "6:15:", &["`textures.t.blend_color` is only used with mode = \"blend\""]);
}

#[test]
fn bad_texture_mode() {
    let src = format!("{CAMERA}[textures.t]\nfile = \"t.png\"\nmode = \"add\"\n");
    check(&src, "6:8:", &["expected \"modulate\" or \"blend\" for `textures.t.mode`, found \"add\""]);
}

#[test]
fn missing_texture_file_names_scene_line_and_path() {
    let src = format!("{CAMERA}[textures.t]\nfile = \"textures/nope.png\"\n");
    let msg = error_of(&src);
    assert!(msg.contains("scene.toml:5:8:"), "{msg}");
    assert!(msg.contains("textures/nope.png"), "{msg}");
    assert!(msg.contains("file not found"), "{msg}");
}

#[test]
fn missing_mesh_file_names_scene_line_and_path() {
    let src = format!("{CAMERA}\n[[meshes]]\nfile = \"meshes/column.obj\"\n");
    let msg = error_of(&src);
    assert!(msg.contains("scene.toml:6:8:"), "{msg}");
    assert!(msg.contains("meshes/column.obj"), "{msg}");
    assert!(msg.contains("file not found"), "{msg}");
}

#[test]
fn light_type_invalid() {
    let src = format!("{CAMERA}[[lights]]\ntype = \"spot\"\nposition = [0, 5, 0]\n");
    check(&src, "5:8:", &["expected \"point\" or \"sphere\" for `lights[0].type`, found \"spot\""]);
}

#[test]
fn light_type_missing() {
    let src = format!("{CAMERA}[[lights]]\nposition = [0, 5, 0]\n");
    check(&src, "4:1:", &["missing key `type` in [[lights]]"]);
}

#[test]
fn light_type_misspelt() {
    let src = format!("{CAMERA}[[lights]]\ntyp = \"point\"\nposition = [0, 5, 0]\n");
    check(&src, "5:1:", &["unknown key `typ` in [[lights]], did you mean `type`?"]);
}

#[test]
fn radius_on_point_light() {
    let src = format!("{CAMERA}[[lights]]\ntype = \"point\"\nposition = [0, 5, 0]\nradius = 1\n");
    check(&src, "7:1:", &["key `radius` in [[lights]] is only for type = \"sphere\""]);
}

#[test]
fn sphere_light_needs_radius() {
    let src = format!("{CAMERA}[[lights]]\ntype = \"sphere\"\nposition = [0, 5, 0]\n");
    check(&src, "4:1:", &["missing key `radius` in [[lights]]"]);
}

#[test]
fn lights_as_a_table() {
    let src = format!("{CAMERA}[lights]\ntype = \"point\"\n");
    check(&src, "4:1:", &["expected an array of tables ([[lights]]) for `lights`, found a table"]);
}

#[test]
fn inline_light_that_is_not_a_table() {
    let src = format!("{CAMERA}lights = [1]\n");
    // `lights` after [camera] belongs to [camera]: an unknown key there.
    check(&src, "4:1:", &["unknown key `lights` in [camera]"]);
    let src = format!("lights = [1]\n{CAMERA}");
    check(&src, "1:11:", &["expected a table for `lights[0]`, found an integer"]);
}

#[test]
fn mesh_scale_zero() {
    let src = format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\nscale = [1, 0, 1]\n");
    check(&src, "6:9:", &["`meshes[0].scale` must be nonzero in every component"]);
}

#[test]
fn eye_equals_look_at() {
    check(
        "[camera]\neye = [1, 2, 3]\nlook_at = [1, 2, 3]\n",
        "3:11:",
        &["`camera.look_at` must differ from `camera.eye`"],
    );
}

#[test]
fn up_parallel_to_view() {
    check(
        "[camera]\neye = [0, 5, 0]\nlook_at = [0, 0, 0]\nup = [0, 2, 0]\n",
        "4:6:",
        &["`camera.up` must be nonzero and not parallel"],
    );
}

#[test]
fn triangle_with_two_vertices() {
    let src = format!("{CAMERA}[materials.m]\n[[triangles]]\nvertices = [[0, 0, 0], [1, 0, 0]]\nmaterial = \"m\"\n");
    check(&src, "6:12:", &["expected an array of 3 arrays for `triangles[0].vertices`, found 2 elements"]);
}

#[test]
fn triangle_uv_of_wrong_length() {
    let src = format!(
        "{CAMERA}[materials.m]\n[[triangles]]\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nuvs = [[0, 0], [1, 0, 0], [0, 1]]\nmaterial = \"m\"\n"
    );
    check(&src, "7:16:", &["expected an array of 2 numbers for `triangles[0].uvs[1]`, found 3 elements"]);
}

#[test]
fn obj_face_index_out_of_range_names_obj_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 3\nf 1 2 9\n").unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\n")).unwrap();
    let msg = load_scene(&scene).unwrap_err().to_string();
    assert!(msg.contains("m.obj:6:"), "{msg}");
    assert!(msg.contains("face vertex index 9 out of range in `9`: the file has 3 `v` lines"), "{msg}");
    assert!(msg.contains("scene.toml:5"), "{msg}");
}

#[test]
fn load_scene_reports_missing_scene_file() {
    let msg = load_scene(Path::new("/nonexistent/dir/scene.toml")).unwrap_err().to_string();
    assert!(msg.contains("/nonexistent/dir/scene.toml"), "{msg}");
    assert!(msg.contains("file not found"), "{msg}");
}

mod never_panics {
    use octoray::formats::toml_scene;
    use proptest::prelude::*;
    use std::path::Path;

    const SCENE: &str = "[camera]\neye = [0, 2.5, 7]\nlook_at = [0, 0.8, 0]\nfov = 45\nwidth = 64\nheight = 48\n\
        [render]\naa = 2\nseed = 3\n[world]\nbackground = 0.1\n[materials.m]\ncolor = [1, 0, 0]\nior = 1.5\n\
        gloss = { radius = 0.1, samples = 3 }\n[[lights]]\ntype = \"sphere\"\nposition = [0, 5, 0]\nradius = 1\n\
        [[spheres]]\ncenter = [0, 1, 0]\nradius = 1\nmaterial = \"m\"\n[[triangles]]\n\
        vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nuvs = [[0, 0], [1, 0], [0, 1]]\nmaterial = \"m\"\n";

    proptest! {
        /// Replacing any character by one of a few troublesome ones gives a scene or an error
        /// that names the file, never a panic.
        #[test]
        fn mutated_scene(pos in 0usize..SCENE.len(), with in prop::sample::select(vec![
            "", "-", "0", "nan", "inf", "\"", "[", "]", "{", "=", "\n", "x", "1e40", ",", "."
        ])) {
            let mut src = SCENE.to_string();
            src.replace_range(pos..pos + 1, with);
            match toml_scene::parse(&src, Path::new("scene.toml")) {
                Ok(s) => prop_assert!(s.camera.width >= 1),
                Err(e) => prop_assert!(e.to_string().starts_with("scene.toml"), "{}", e),
            }
        }
    }
}

#[test]
fn negative_aperture() {
    let src = format!("{CAMERA}aperture = -0.1\n");
    check(&src, "4:12:", &["`camera.aperture` (the lens radius) must be >= 0, found -0.1"]);
}

#[test]
fn focus_distance_not_positive() {
    for v in ["0", "-2"] {
        let src = format!("{CAMERA}aperture = 0.1\nfocus_distance = {v}\n");
        check(&src, "5:18:", &[&format!("`camera.focus_distance` must be > 0, found {v}")]);
    }
}

#[test]
fn focus_point_behind_the_eye() {
    let src = format!("{CAMERA}aperture = 0.1\nfocus_point = [0, 2, 9]\n");
    check(&src, "5:15:", &["`camera.focus_point` must lie in front of the eye"]);
}

#[test]
fn focus_point_and_focus_distance_together() {
    let src = format!("{CAMERA}aperture = 0.1\nfocus_distance = 3\nfocus_point = [0, 0, 0]\n");
    check(&src, "6:", &["`camera.focus_point` and `camera.focus_distance` both place the plane of focus"]);
}

#[test]
fn translucency_radius_negative() {
    let src = format!("{CAMERA}[materials.m]\ntransmission = 0.9\ntranslucency = {{ radius = -0.1, samples = 3 }}\n");
    check(&src, "6:", &["`materials.m.translucency.radius` must be >= 0, found -0.1"]);
}

#[test]
fn translucency_samples_too_many() {
    let src = format!("{CAMERA}[materials.m]\ntransmission = 0.9\ntranslucency = {{ radius = 0.1, samples = 65 }}\n");
    check(&src, "6:", &["`materials.m.translucency.samples` must be in 1..=64, found 65"]);
}
