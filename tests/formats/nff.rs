//! NFF (SPD) loader: every construct maps to exact model values, every error names
//! `file.nff:LINE:COL` and says what was expected, and the benchmark sphereflake loads.

use glam::Vec3;
use octoray::formats::nff::{self, CONE_SEGMENTS};
use octoray::scene::{Light, Material, NO_INDEX, Scene};
use std::path::Path;

const VIEW: &str = "v\nfrom 1 2 3\nat 0 0 0\nup 0 0 1\nangle 45\nhither 0.01\nresolution 64 48\n";

fn parse(src: &str) -> Scene {
    nff::parse(src, Path::new("file.nff")).unwrap_or_else(|e| panic!("unexpected error: {e}"))
}

/// The view block plus `body` (so `body`'s first line is line 8).
fn with_view(body: &str) -> Scene {
    parse(&format!("{VIEW}{body}"))
}

fn err(src: &str) -> String {
    match nff::parse(src, Path::new("file.nff")) {
        Ok(_) => panic!("expected an error for:\n{src}"),
        Err(e) => e.to_string(),
    }
}

fn err_body(body: &str) -> String {
    err(&format!("{VIEW}{body}"))
}

#[track_caller]
fn assert_has(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
}

#[track_caller]
fn close(a: Vec3, b: Vec3) {
    assert!((a - b).abs().max_element() < 1e-5, "{a} != {b}");
}

// ---- constructs ------------------------------------------------------------------------

#[test]
fn view_block_maps_to_camera() {
    let s = with_view("");
    let c = &s.camera;
    assert_eq!(c.eye, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(c.look_at, Vec3::ZERO);
    assert_eq!(c.up, Vec3::Z);
    assert_eq!(c.vfov_deg, 45.0);
    assert_eq!((c.width, c.height), (64, 48));
    assert_eq!(s.source, Path::new("file.nff"));
    assert_eq!(s.settings, octoray::scene::RenderSettings::default());
    assert_eq!(s.ambient, Vec3::ONE);
    assert_eq!(s.background, Vec3::ZERO);
    assert!(s.warnings.is_empty());
    assert_eq!(s.primitive_count(), 0);
}

#[test]
fn view_keywords_in_any_order_without_hither() {
    let s = parse("# comment\n\nv\nresolution 10 20\nangle 30\n  up 0 1 0\nat 0 0 -1\nfrom 0 0 5\n");
    assert_eq!(s.camera.eye, Vec3::new(0.0, 0.0, 5.0));
    assert_eq!(s.camera.look_at, Vec3::NEG_Z);
    assert_eq!(s.camera.up, Vec3::Y);
    assert_eq!(s.camera.vfov_deg, 30.0);
    assert_eq!((s.camera.width, s.camera.height), (10, 20));
}

#[test]
fn crlf_tabs_and_comments_are_accepted() {
    let src = "v\r\nfrom 1 2 3\r\nat 0 0 0\r\nup 0 0 1\r\nangle 45\r\nresolution 4 4\r\n# a ball\r\ns\t0 0 0\t1\r\n";
    let s = parse(src);
    assert_eq!(s.spheres.len(), 1);
}

#[test]
fn background() {
    let s = with_view("b 0.078 0.361 0.753\n");
    assert_eq!(s.background, Vec3::new(0.078, 0.361, 0.753));
}

#[test]
fn one_light_is_white_and_unscaled() {
    let s = with_view("l 4 3 2\n");
    assert_eq!(s.lights, vec![Light::Point { position: Vec3::new(4.0, 3.0, 2.0), color: Vec3::ONE }]);
}

#[test]
fn lights_are_scaled_by_one_over_sqrt_count() {
    let s = with_view("l 1 0 0\nl 0 1 0 0.5 1 2\ns 0 0 0 1\nl 0 0 1\nl 0 0 2 1 1 1\n");
    assert_eq!(s.lights.len(), 4);
    let k = 0.5; // 1/sqrt(4)
    let colors: Vec<Vec3> = s.lights.iter().map(|l| l.color()).collect();
    assert_eq!(colors, vec![Vec3::splat(k), Vec3::new(0.5, 1.0, 2.0) * k, Vec3::splat(k), Vec3::splat(k)]);
    assert_eq!(s.lights[1].position(), Vec3::Y);
    assert_eq!(s.lights[2].position(), Vec3::Z);
}

#[test]
fn fill_maps_to_material() {
    let s = with_view("f 1 0.9 0.7 0.5 0.25 3.0827 0.3 1.5\ns 0 0 0 1\n");
    assert_eq!(s.materials.len(), 1);
    let m = &s.materials[0];
    let c = Vec3::new(1.0, 0.9, 0.7);
    let want = Material {
        name: "nff0".into(),
        ambient: 0.1 * c,
        diffuse: 0.5 * c,
        specular: Vec3::splat(0.25),
        shininess: 3.0827,
        reflectivity: Vec3::splat(0.25),
        transmission: Vec3::splat(0.3),
        ior: 1.5,
        ..Material::default()
    };
    assert_eq!(*m, want);
    assert_eq!(s.spheres[0].material, 0);
}

#[test]
fn opaque_fill_with_ior_zero_keeps_ior_one() {
    let s = with_view("f 1 0.75 0.33 0.8 0 0 0 0\n");
    assert_eq!(s.materials[0].ior, 1.0);
    assert_eq!(s.materials[0].transmission, Vec3::ZERO);
    assert!(!s.materials[0].reflects());
}

#[test]
fn materials_are_numbered_and_apply_to_following_primitives() {
    let s = with_view("s 0 0 0 1\nf 1 0 0 1 0 1 0 0\ns 1 0 0 1\nf 0 1 0 1 0 1 0 0\ns 2 0 0 1\ns 3 0 0 1\n");
    let names: Vec<&str> = s.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["default", "nff0", "nff1"]);
    assert_eq!(s.materials[0], Material::default());
    let mats: Vec<u32> = s.spheres.iter().map(|s| s.material).collect();
    assert_eq!(mats, [0, 1, 2, 2]);
}

#[test]
fn no_default_material_when_every_primitive_has_a_fill() {
    let s = with_view("f 1 0 0 1 0 1 0 0\ns 1 0 0 1\n");
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.materials[0].name, "nff0");
}

#[test]
fn sphere() {
    let s = with_view("s 1.5 -2 3e-1 0.25\n");
    assert_eq!(s.spheres.len(), 1);
    assert_eq!(s.spheres[0].center, Vec3::new(1.5, -2.0, 0.3));
    assert_eq!(s.spheres[0].radius, 0.25);
    assert_eq!(s.spheres[0].material, 0);
    assert_eq!(s.materials[0].name, "default");
}

#[test]
fn polygon_is_fan_triangulated() {
    let s = with_view("p 5\n1 0 0\n0.309 0.951 0\n-0.809 0.588 0\n-0.809 -0.588 0\n0.309 -0.951 0\n");
    assert_eq!(s.triangles.len(), 3);
    let pos = &s.vertices.positions;
    assert_eq!(pos.len(), 5);
    for (k, t) in s.triangles.iter().enumerate() {
        let k = k as u32;
        assert_eq!(t.p, [0, k + 1, k + 2]);
        assert!(!t.has_normals());
        assert_eq!(t.uv, [NO_INDEX; 3]);
    }
    assert_eq!(pos[2], Vec3::new(-0.809, 0.588, 0.0));
    assert!(s.warnings.is_empty());
}

#[test]
fn triangle_polygon() {
    let s = with_view("p 3\n0 0 0\n1 0 0\n0 1 0\n");
    assert_eq!(s.triangles.len(), 1);
    assert_eq!(s.vertices.corners(&s.triangles[0]), [Vec3::ZERO, Vec3::X, Vec3::Y]);
}

#[test]
fn patch_has_vertex_normals() {
    let s = with_view("pp 4\n0 0 0 0 0 2\n1 0 0 0 0.6 0.8\n1 1 0 0 0 1\n0 1 0 1 0 0\n");
    assert_eq!(s.triangles.len(), 2);
    let t = &s.triangles;
    assert!(t[0].has_normals() && t[1].has_normals());
    let n = &s.vertices.normals;
    let got: Vec<[Vec3; 3]> = t.iter().map(|t| t.n.map(|i| n[i as usize])).collect();
    // Normals are stored normalized.
    let want = [[Vec3::Z, Vec3::new(0.0, 0.6, 0.8), Vec3::Z], [Vec3::Z, Vec3::Z, Vec3::X]];
    for (g, w) in got.iter().flatten().zip(want.iter().flatten()) {
        close(*g, *w);
    }
    assert_eq!(t[1].p, [0, 2, 3]);
    assert!(s.effects().vertex_normals);
}

#[test]
fn zero_area_polygon_is_skipped_with_a_warning() {
    let s = with_view("p 3\n0 0 0\n1 1 1\n2 2 2\np 4\n0 0 0\n1 0 0\n1 0 0\n0 1 0\n");
    // The collinear triangle and the fan triangle over the repeated vertex are skipped.
    assert_eq!(s.triangles.len(), 1);
    assert_eq!(s.warnings, vec!["skipped 2 zero-area triangles".to_string()]);
}

/// Frame along the cone's axis for checking normals: the outward radial direction at `p`.
fn radial(p: Vec3, base: Vec3, a: Vec3, n: Vec3) -> Vec3 {
    let d = p - base;
    let r = d - d.dot(a) * a;
    if r.length() > 1e-4 { r.normalize() } else { (n - n.dot(a) * a).normalize() }
}

#[track_caller]
fn check_cone(s: &Scene, base: Vec3, r0: f32, apex: Vec3, r1: f32, triangles: usize) {
    assert_eq!(s.triangles.len(), triangles);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let axis = apex - base;
    let (h, a) = (axis.length(), axis.normalize());
    for t in &s.triangles {
        assert!(t.has_normals());
        let corners = s.vertices.corners(t);
        // Winding agrees with the outward normals.
        let g = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
        for (p, ni) in corners.iter().zip(t.n) {
            let n = s.vertices.normals[ni as usize];
            assert!((n.length() - 1.0).abs() < 1e-5, "normal {n} is not unit");
            let u = radial(*p, base, a, n);
            // On the surface: distance from the axis interpolates the radii.
            let along = (*p - base).dot(a) / h;
            let dist = ((*p - base) - (*p - base).dot(a) * a).length();
            assert!((dist - (r0 + (r1 - r0) * along)).abs() < 1e-4);
            let slant = h * a + (r1 - r0) * u;
            assert!(n.dot(slant).abs() < 1e-4 * slant.length(), "normal {n} not perpendicular to slant {slant}");
            assert!(n.dot(u) > 0.0, "normal {n} points inward");
            assert!(n.dot(g) > 0.0, "winding disagrees with normal");
        }
    }
}

#[test]
fn cylinder_is_tessellated() {
    let s = with_view("c\n0 0 0 1\n0 0 2 1\n");
    check_cone(&s, Vec3::ZERO, 1.0, Vec3::new(0.0, 0.0, 2.0), 1.0, 2 * CONE_SEGMENTS);
    // A cylinder's normals are horizontal.
    assert!(s.vertices.normals.iter().all(|n| n.z.abs() < 1e-6));
}

#[test]
fn tilted_frustum_normals_follow_the_slant() {
    let base = Vec3::new(1.0, 2.0, 3.0);
    let apex = Vec3::new(2.0, 0.5, 4.0);
    let s = with_view("c\n1 2 3 0.8\n2 0.5 4 0.3\n");
    check_cone(&s, base, 0.8, apex, 0.3, 2 * CONE_SEGMENTS);
}

#[test]
fn cone_with_apex_radius_zero() {
    let s = with_view("c\n0 0 0 1\n0 0 1 0\n");
    check_cone(&s, Vec3::ZERO, 1.0, Vec3::Z, 0.0, CONE_SEGMENTS);
    // 45° cone: every normal has z = sqrt(1/2).
    assert!(s.vertices.normals.iter().all(|n| (n.z - 0.5f32.sqrt()).abs() < 1e-5));
}

#[test]
fn cone_with_base_radius_zero_and_negative_radii() {
    let s = with_view("c\n0 0 0 0\n0 0 -2 -1\n");
    check_cone(&s, Vec3::ZERO, 0.0, Vec3::new(0.0, 0.0, -2.0), 1.0, CONE_SEGMENTS);
    let s = with_view("c\n0 0 0 -1\n0 0 2 -0.5\n");
    check_cone(&s, Vec3::ZERO, 1.0, Vec3::new(0.0, 0.0, 2.0), 0.5, 2 * CONE_SEGMENTS);
}

// ---- errors ----------------------------------------------------------------------------

#[test]
fn unknown_entity() {
    let e = err_body("s 0 0 0 1\n  q 1 2\n");
    assert_has(&e, &["file.nff:9:3:", "unknown NFF entity `q`", "expected one of v, b, l, f, c, s, p, pp, #"]);
    // A view keyword after the `v` block has ended (here by `s`).
    let e = err_body("s 0 0 0 1\nfrom 0 0 0\n");
    assert_has(&e, &["file.nff:9:1:", "unknown NFF entity `from`", "`v`"]);
}

#[test]
fn wrong_number_of_values() {
    let e = err_body("s 0 0 1\n");
    assert_has(&e, &["file.nff:8:1:", "`s` expects 4 numbers (x y z radius), found 3"]);
    let e = err_body("s 0 0 1 1 7\n");
    assert_has(&e, &["file.nff:8:11:", "`s` expects 4 numbers (x y z radius), found 5"]);
    let e = err_body("b 1 1\n");
    assert_has(&e, &["file.nff:8:1:", "`b` expects 3 numbers", "found 2"]);
    let e = err_body("l 1 1 1 1\n");
    assert_has(&e, &["file.nff:8:9:", "`l` expects 3 or 6 numbers", "found 4"]);
    let e = err_body("f 1 1 1 1 1 1 1\n");
    assert_has(&e, &["file.nff:8:1:", "`f` expects 8 numbers (r g b Kd Ks Shine T ior), found 7"]);
    let e = err_body("p 3\n0 0 0\n1 0\n0 1 0\n");
    assert_has(&e, &["file.nff:10:1:", "`p` line 2 of 3 expects 3 numbers (x y z), found 2"]);
    let e = err_body("pp 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0\n");
    assert_has(&e, &["file.nff:11:1:", "`pp` line 3 of 3 expects 6 numbers", "found 5"]);
    let e = err_body("c\n0 0 0 1\n0 0 1 1 1\n");
    assert_has(&e, &["file.nff:10:9:", "`c` line 2 of 2 expects 4 numbers", "found 5"]);
    let e = err("v\nfrom 1 2\nat 0 0 0\nup 0 0 1\nangle 45\nresolution 4 4\n");
    assert_has(&e, &["file.nff:2:1:", "`from` expects 3 numbers", "found 2"]);
    let e = err("v\nfrom 1 2 3\nat 0 0 0\nup 0 0 1\nangle 45\nresolution 4\n");
    assert_has(&e, &["file.nff:6:1:", "`resolution` expects 2 numbers", "found 1"]);
}

#[test]
fn not_a_number() {
    let e = err_body("s 0 zero 0 1\n");
    assert_has(&e, &["file.nff:8:5:", "expected a number", "`s` y", "`zero`"]);
    let e = err_body("p three\n");
    assert_has(&e, &["file.nff:8:3:", "expected a whole number", "`three`"]);
    let e = err_body("p 3.5\n");
    assert_has(&e, &["file.nff:8:3:", "whole number", "`3.5`"]);
    let e = err("v\nfrom 1 2 3\nat 0 0 0\nup 0 0 1\nangle 45\nresolution 800.5 600\n");
    assert_has(&e, &["file.nff:6:12:", "whole number", "`800.5`"]);
}

#[test]
fn nan_and_infinity() {
    for bad in ["nan", "NaN", "inf", "-infinity", "1e39"] {
        let e = err_body(&format!("s 0 0 {bad} 1\n"));
        assert_has(&e, &["file.nff:8:7:", "finite", bad]);
    }
    let e = err_body("l 0 0 0 1 inf 1\n");
    assert_has(&e, &["file.nff:8:11:", "finite"]);
}

#[test]
fn polygon_with_too_few_vertices() {
    let e = err_body("p 2\n0 0 0\n1 0 0\n");
    assert_has(&e, &["file.nff:8:3:", "at least 3 vertices", "found 2"]);
    let e = err_body("pp -1\n");
    assert_has(&e, &["file.nff:8:4:", "at least 3 vertices"]);
    let e = err_body("p\n");
    assert_has(&e, &["file.nff:8:1:", "`p` expects 1 number (vertex count), found 0"]);
}

#[test]
fn unexpected_end_of_file() {
    let e = err_body("p 4\n0 0 0\n1 0 0\n");
    assert_has(&e, &["file.nff:11:1:", "unexpected end of file", "`p` at line 8 expects 4 lines", "found 2"]);
    let e = err_body("c\n0 0 0 1");
    assert_has(&e, &["file.nff:9:8:", "unexpected end of file", "`c` at line 8 expects 2 lines", "found 1"]);
    let e = err("v\nfrom 1 2 3\nat 0 0 0\n");
    assert_has(&e, &["file.nff:4:1:", "unexpected end of file", "`up`", "`angle`", "`resolution`"]);
}

#[test]
fn view_block_errors() {
    let e = err("v\nfrom 1 2 3\nat 0 0 0\nup 0 0 1\nangle 45\ns 0 0 0 1\n");
    assert_has(&e, &["file.nff:1:1:", "lacks `resolution`"]);
    let e = err("s 0 0 0 1\n");
    assert_has(&e, &["file.nff:", "no `v` view block"]);
    let e = err(&format!("{VIEW}{VIEW}"));
    assert_has(&e, &["file.nff:8:1:", "second `v`", "line 1"]);
    let e = err("v\nfrom 1 2 3\nfrom 1 2 3\n");
    assert_has(&e, &["file.nff:3:1:", "`from` appears twice"]);
    let e = err("v\nfrom 1 2 3\nat 1 2 3\nup 0 0 1\nangle 45\nresolution 4 4\n");
    assert_has(&e, &["file.nff:3:1:", "`at` is the same point as `from`"]);
    let e = err("v\nfrom 0 0 3\nat 0 0 0\nup 0 0 1\nangle 45\nresolution 4 4\n");
    assert_has(&e, &["file.nff:4:1:", "`up`", "parallel"]);
    let e = err("v\nfrom 0 0 3\nat 0 0 0\nup 0 1 0\nangle 45\nhither -1\nresolution 4 4\n");
    assert_has(&e, &["file.nff:6:8:", "`hither`", ">= 0"]);
}

#[test]
fn resolution_out_of_range() {
    for (res, col) in [("0 600", 12), ("800 0", 16), ("32769 600", 12), ("800 -5", 16)] {
        let e = err(&format!("v\nfrom 1 2 3\nat 0 0 0\nup 0 0 1\nangle 45\nresolution {res}\n"));
        assert_has(&e, &[&format!("file.nff:6:{col}:"), "`resolution`", "1 to 32768"]);
    }
    let s = parse("v\nfrom 1 2 3\nat 0 0 0\nup 0 0 1\nangle 45\nresolution 32768 1\n");
    assert_eq!((s.camera.width, s.camera.height), (32768, 1));
}

#[test]
fn angle_out_of_range() {
    for a in ["0", "180", "-10", "200"] {
        let e = err(&format!("v\nfrom 1 2 3\nat 0 0 0\nup 0 0 1\nangle {a}\nresolution 4 4\n"));
        assert_has(&e, &["file.nff:5:7:", "`angle`", "between 0 and 180"]);
    }
    let s = parse("v\nfrom 1 2 3\nat 0 0 0\nup 0 0 1\nangle 179.5\nresolution 4 4\n");
    assert_eq!(s.camera.vfov_deg, 179.5);
}

#[test]
fn sphere_radius_must_be_positive() {
    for r in ["0", "-1"] {
        let e = err_body(&format!("s 0 0 0 {r}\n"));
        assert_has(&e, &["file.nff:8:9:", "`s` radius must be > 0"]);
    }
}

#[test]
fn ior_must_be_positive_when_transparent() {
    let e = err_body("f 1 1 1 0.5 0.5 10 0.5 0\n");
    assert_has(&e, &["file.nff:8:24:", "index of refraction must be > 0 when T > 0", "found 0"]);
    let e = err_body("f 1 1 1 0.5 0.5 10 0.5 -1.5\n");
    assert_has(&e, &["file.nff:8:24:", "index of refraction"]);
    let e = err_body("f 1 1 1 0.5 -0.5 10 0 1\n");
    assert_has(&e, &["file.nff:8:13:", "`f` Ks must be >= 0"]);
}

#[test]
fn degenerate_cones_and_patches() {
    let e = err_body("c\n1 1 1 1\n1 1 1 2\n");
    assert_has(&e, &["file.nff:8:1:", "`c` base and apex are the same point"]);
    let e = err_body("c\n0 0 0 0\n0 0 1 0\n");
    assert_has(&e, &["file.nff:8:1:", "both radii 0"]);
    let e = err_body("c 1\n");
    assert_has(&e, &["file.nff:8:3:", "`c` takes no values"]);
    let e = err_body("pp 3\n0 0 0 0 0 1\n1 0 0 0 0 0\n0 1 0 0 0 1\n");
    assert_has(&e, &["file.nff:10:7:", "`pp` vertex normal is zero"]);
}

#[test]
fn load_reports_missing_file() {
    let e = nff::load(Path::new("/nonexistent/file.nff")).unwrap_err().to_string();
    assert_has(&e, &["/nonexistent/file.nff", "file not found"]);
}

// ---- the benchmark scene ---------------------------------------------------------------

#[test]
fn sphereflake_loads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sphereflake.nff");
    let s = nff::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.spheres.len(), 7381);
    assert_eq!(s.triangles.len(), 2);
    assert_eq!(s.lights.len(), 3);
    let k = 1.0 / 3f32.sqrt();
    for l in &s.lights {
        assert!(matches!(l, Light::Point { .. }));
        close(l.color(), Vec3::splat(k));
    }
    let c = &s.camera;
    assert_eq!(c.vfov_deg, 45.0);
    assert_eq!((c.width, c.height), (800, 600));
    assert_eq!(c.eye, Vec3::new(2.1, 1.3, 1.7));
    assert_eq!(c.up, Vec3::Z);
    assert_eq!(s.background, Vec3::new(0.078, 0.361, 0.753));
    // Floor then balls, as in sphereflake.pov.
    let names: Vec<&str> = s.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["nff0", "nff1"]);
    let ball = &s.materials[1];
    close(ball.ambient, Vec3::new(0.1, 0.09, 0.07));
    close(ball.diffuse, Vec3::new(0.5, 0.45, 0.35));
    assert_eq!(ball.reflectivity, Vec3::splat(0.5));
    assert_eq!(ball.shininess, 3.0827);
    assert!(s.spheres.iter().all(|s| s.material == 1));
    assert!(s.triangles.iter().all(|t| t.material == 0));
    assert_eq!(s.spheres[0].radius, 0.5);
    let e = s.effects();
    assert!(e.reflection && e.spheres && e.triangles && !e.refraction && !e.antialiasing);
}
