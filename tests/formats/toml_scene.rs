//! Valid TOML scenes load into exactly the expected scene model.

use glam::{Vec2, Vec3};
use octoray::formats::{load_scene, texture_io::load_texture, toml_scene};
use octoray::scene::{Camera, Gloss, Lens, Light, Material, NO_INDEX, RenderSettings, Scene, TextureMode};
use std::path::{Path, PathBuf};

const CAMERA: &str = "[camera]\neye = [0, 2, 7]\nlook_at = [0, 0, 0]\n";

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

fn load_in(dir: &Path, src: &str) -> Scene {
    let path = write(dir, "scene.toml", src);
    match load_scene(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn load_str(src: &str) -> Scene {
    let dir = tempfile::tempdir().unwrap();
    load_in(dir.path(), src)
}

/// A w×h PNG whose texel (x, y) is `f(x, y)`.
fn write_png(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    image::RgbImage::from_fn(w, h, |x, y| image::Rgb(f(x, y))).save(path).unwrap();
}

#[track_caller]
fn close(a: Vec3, b: Vec3) {
    assert!((a - b).abs().max_element() < 1e-5, "{a} != {b}");
}

/// A scene that uses every key.
const FULL_SCENE: &str = r#"
[camera]
eye = [0, 2.5, 7]
look_at = [0, 0.8, 0]
up = [0, 0, 1]
fov = 60
width = 320
height = 200

[render]
aa = 3
max_depth = 7
cutoff = 0.01
seed = 42

[world]
background = [0.1, 0.2, 0.3]
ambient = 0.5

[textures.checker]
file = "textures/checker.png"
mode = "blend"
blend_color = [1, 1, 0]

[materials.red]
color = [1, 0, 0]
ambient = 0.2
diffuse = 0.7
specular = 0.5
shininess = 20
reflectivity = 0.3
gloss = { radius = 0.1, samples = 4 }
texture = "checker"

[materials.glass]
transmission = [0.9, 0.9, 1]
ior = 1.5
specular = [1, 0.5, 0.25]

[[lights]]
type = "point"
position = [5, 5, 5]
color = [1, 0.5, 0.25]

[[lights]]
type = "sphere"
position = [-5, 5, 5]
radius = 0.5
samples = 4

[[spheres]]
center = [0, 1, 0]
radius = 1
material = "red"

[[spheres]]
center = [2, 1, 0]
radius = 0.5
material = "glass"

[[triangles]]
vertices = [[0, 0, 0], [1, 0, 0], [0, 0, 1]]
normals = [[0, 2, 0], [0, 1, 0], [0, 1, 0]]
uvs = [[0, 0], [1, 0], [0, 1]]
material = "glass"
"#;

#[test]
fn full_scene_parses_into_the_model() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("textures/checker.png"), 2, 1, |x, _| if x == 0 { [255, 0, 0] } else { [0, 0, 255] });
    let s = load_in(dir.path(), FULL_SCENE);
    full_scene_view_and_settings(&s);
    full_scene_materials(&s);
    full_scene_objects(&s);
}

fn full_scene_view_and_settings(s: &Scene) {
    assert_eq!(
        s.camera,
        Camera {
            eye: Vec3::new(0.0, 2.5, 7.0),
            look_at: Vec3::new(0.0, 0.8, 0.0),
            up: Vec3::Z,
            vfov_deg: 60.0,
            width: 320,
            height: 200,
            lens: Lens::PINHOLE,
        }
    );
    assert_eq!(s.settings, RenderSettings { aa: 3, max_depth: 7, cutoff: 0.01, seed: 42, ..Default::default() });
    assert_eq!(s.background, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(s.ambient, Vec3::splat(0.5));
    assert_eq!(s.textures.len(), 1);
    let t = &s.textures[0];
    assert_eq!((t.name.as_str(), t.width, t.height), ("checker", 2, 1));
    assert_eq!(t.texels, vec![Vec3::X, Vec3::Z]);
    assert_eq!(t.mode, TextureMode::Blend(Vec3::new(1.0, 1.0, 0.0)));
}

fn full_scene_materials(s: &Scene) {
    assert_eq!(s.materials.len(), 2);
    let red = &s.materials[0];
    assert_eq!(red.name, "red");
    close(red.ambient, Vec3::new(0.2, 0.0, 0.0));
    close(red.diffuse, Vec3::new(0.7, 0.0, 0.0));
    assert_eq!(red.specular, Vec3::splat(0.5));
    assert_eq!(red.shininess, 20.0);
    assert_eq!(red.reflectivity, Vec3::splat(0.3));
    assert_eq!(red.transmission, Vec3::ZERO);
    assert_eq!(red.ior, 1.0);
    assert_eq!(red.gloss, Gloss { radius: 0.1, samples: 4 });
    assert_eq!(red.texture, Some(0));
    let glass = &s.materials[1];
    assert_eq!(
        *glass,
        Material {
            name: "glass".into(),
            transmission: Vec3::new(0.9, 0.9, 1.0),
            ior: 1.5,
            specular: Vec3::new(1.0, 0.5, 0.25),
            ..Material::default()
        }
    );
}

fn full_scene_objects(s: &Scene) {
    assert_eq!(
        s.lights,
        vec![
            Light::Point { position: Vec3::splat(5.0), color: Vec3::new(1.0, 0.5, 0.25) },
            Light::Sphere { center: Vec3::new(-5.0, 5.0, 5.0), radius: 0.5, color: Vec3::ONE, samples: 4 },
        ]
    );
    assert_eq!(s.spheres.len(), 2);
    assert_eq!((s.spheres[0].center, s.spheres[0].radius, s.spheres[0].material), (Vec3::Y, 1.0, 0));
    assert_eq!((s.spheres[1].center, s.spheres[1].radius, s.spheres[1].material), (Vec3::new(2.0, 1.0, 0.0), 0.5, 1));
    assert_eq!(s.triangles.len(), 1);
    let tri = s.triangles[0];
    assert_eq!(tri.material, 1);
    assert_eq!(s.vertices.corners(&tri), [Vec3::ZERO, Vec3::X, Vec3::Z]);
    // Normals are normalised.
    assert_eq!(tri.n.map(|i| s.vertices.normals[i as usize]), [Vec3::Y; 3]);
    assert_eq!(tri.uv.map(|i| s.vertices.uvs[i as usize]), [Vec2::ZERO, Vec2::X, Vec2::Y]);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let fx = s.effects();
    assert!(fx.antialiasing && fx.area_lights && fx.gloss && fx.reflection && fx.refraction && fx.textures);
    assert!(fx.vertex_normals && fx.spheres && fx.triangles);
}

#[test]
fn defaults() {
    let s = load_str(CAMERA);
    assert_eq!(
        s.camera,
        Camera {
            eye: Vec3::new(0.0, 2.0, 7.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            vfov_deg: 45.0,
            width: 800,
            height: 600,
            lens: Lens::PINHOLE,
        }
    );
    assert_eq!(s.settings, RenderSettings::default());
    assert_eq!(s.settings.cutoff, 1.0 / 255.0);
    assert_eq!(s.background, Vec3::ZERO);
    assert_eq!(s.ambient, Vec3::ONE);
    assert!(s.lights.is_empty() && s.materials.is_empty() && s.spheres.is_empty() && s.triangles.is_empty());

    let s =
        load_str(&format!("{CAMERA}[materials.m]\n[[lights]]\ntype = \"sphere\"\nposition = [0, 1, 0]\nradius = 0\n"));
    assert_eq!(s.materials, vec![Material { name: "m".into(), ..Material::default() }]);
    assert_eq!(s.lights, vec![Light::Sphere { center: Vec3::Y, radius: 0.0, color: Vec3::ONE, samples: 1 }]);
}

#[test]
fn colour_or_scalar() {
    let s = load_str(&format!(
        "{CAMERA}[world]\nbackground = 0.25\nambient = [0.1, 0.2, 0.3]\n[materials.a]\ncolor = 0.5\nreflectivity = [0.1, 0.2, 0.3]\n\
         [materials.b]\ncolor = [1, 0.5, 0]\nambient = [1, 1, 0.5]\ndiffuse = 1\n"
    ));
    assert_eq!(s.background, Vec3::splat(0.25));
    assert_eq!(s.ambient, Vec3::new(0.1, 0.2, 0.3));
    close(s.materials[0].ambient, Vec3::splat(0.05));
    close(s.materials[0].diffuse, Vec3::splat(0.4));
    assert_eq!(s.materials[0].reflectivity, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(s.materials[1].ambient, Vec3::new(1.0, 0.5, 0.0));
    assert_eq!(s.materials[1].diffuse, Vec3::new(1.0, 0.5, 0.0));
}

#[test]
fn inline_arrays_of_tables() {
    let s = load_str(&format!(
        "lights = [{{ type = \"point\", position = [1, 2, 3] }}]\n\
         spheres = [{{ center = [0, 0, 0], radius = 2, material = \"m\" }}]\n{CAMERA}[materials.m]\n"
    ));
    assert_eq!(s.lights, vec![Light::Point { position: Vec3::new(1.0, 2.0, 3.0), color: Vec3::ONE }]);
    assert_eq!(s.spheres[0].radius, 2.0);
}

#[test]
fn zero_area_triangle_is_skipped_with_a_warning() {
    let s = load_str(&format!(
        "{CAMERA}[materials.m]\n[[triangles]]\nvertices = [[0, 0, 0], [1, 0, 0], [2, 0, 0]]\nmaterial = \"m\"\n\
         [[triangles]]\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nmaterial = \"m\"\n"
    ));
    assert_eq!(s.triangles.len(), 1);
    assert_eq!(s.warnings, vec!["skipped 1 zero-area triangle".to_string()]);
}

#[test]
fn mesh_transform_applies_to_positions_and_normals() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "meshes/tri.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 0 0\nvn 0 1 0\nvn 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1/1 2/2/2 3/3/3\n",
    );
    let s = load_in(
        dir.path(),
        &format!(
            "{CAMERA}[materials.m]\n[[meshes]]\nfile = \"meshes/tri.obj\"\nmaterial = \"m\"\n\
             scale = [2, 1, 1]\nrotate = [0, 0, 90]\ntranslate = [1, 2, 3]\n"
        ),
    );
    assert_eq!(s.triangles.len(), 1);
    let t = s.triangles[0];
    assert_eq!(t.material, 0);
    // S: x*2; Rz(90): (x, y) -> (-y, x); T: + (1, 2, 3).
    let p = s.vertices.corners(&t);
    close(p[0], Vec3::new(1.0, 2.0, 3.0));
    close(p[1], Vec3::new(1.0, 4.0, 3.0));
    close(p[2], Vec3::new(0.0, 2.0, 3.0));
    // Normals: inverse transpose of R·S is R·S⁻¹: (1,0,0) -> (0.5,0,0) -> (0,0.5,0) -> unit (0,1,0);
    // (0,1,0) -> (-1,0,0); (1,1,0) -> (0.5,1,0) -> (-1,0.5,0) / |.|.
    let n = t.n.map(|i| s.vertices.normals[i as usize]);
    close(n[0], Vec3::Y);
    close(n[1], -Vec3::X);
    close(n[2], Vec3::new(-1.0, 0.5, 0.0).normalize());
    let uv = t.uv.map(|i| s.vertices.uvs[i as usize]);
    assert_eq!(uv, [Vec2::ZERO, Vec2::X, Vec2::Y]);
}

#[test]
fn mesh_rotation_order_is_x_then_y_then_z() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.obj", "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n");
    let s = load_in(dir.path(), &format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\nrotate = [90, 90, 0]\n"));
    // (1,0,0): Rx(90) -> (1,0,0); Ry(90) -> (0,0,-1).  (0,0,1): Rx(90) -> (0,-1,0); Ry -> (0,-1,0).
    let p = s.vertices.corners(&s.triangles[0]);
    close(p[1], Vec3::new(0.0, 0.0, -1.0));
    close(p[2], Vec3::new(0.0, -1.0, 0.0));
    // No MTL and no override: one default material.
    assert_eq!(s.materials, vec![Material::default()]);
    assert!(!s.triangles[0].has_normals() && !s.triangles[0].has_uvs());
}

#[test]
fn obj_without_mtl_adds_one_default_material_and_triangulates() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "m.obj",
        "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\no b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf -3 -2 -1\n",
    );
    let s = load_in(
        dir.path(),
        &format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\n[[meshes]]\nfile = \"m.obj\"\nscale = 2\n"),
    );
    assert_eq!(s.triangles.len(), 6);
    // One default per mesh file loaded.
    assert_eq!(s.materials.len(), 2);
    assert!(s.materials.iter().all(|m| *m == Material::default()));
    let (lo, hi) = s.bounds();
    assert_eq!((lo, hi), (Vec3::ZERO, Vec3::new(2.0, 2.0, 2.0)));
}

/// A mesh placed several times is parsed once; each placement adds what loading the file
/// again would: the scene equals one whose placements name separate copies of the file.
#[test]
fn mesh_placed_again_adds_what_a_copy_of_its_file_would() {
    let dir = tempfile::tempdir().unwrap();
    let mtl = "newmtl red\nKd 1 0 0\n";
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nusemtl red\nf 1//1 2//1 3//1\n";
    for name in ["a", "b", "c"] {
        write(dir.path(), &format!("{name}.mtl"), mtl);
        write(dir.path(), &format!("{name}.obj"), &obj.replace("m.mtl", &format!("{name}.mtl")));
    }
    let placements = |files: [&str; 3]| {
        format!(
            "{CAMERA}[materials.gold]\ncolor = [1, 0.8, 0]\n\
             [[meshes]]\nfile = \"{}\"\n\
             [[meshes]]\nfile = \"{}\"\nscale = 2\nrotate = [0, 90, 0]\n\
             [[meshes]]\nfile = \"{}\"\nmaterial = \"gold\"\ntranslate = [0, 0, 5]\n",
            files[0], files[1], files[2]
        )
    };
    let shared = load_in(dir.path(), &placements(["a.obj", "a.obj", "a.obj"]));
    let copies = load_in(dir.path(), &placements(["a.obj", "b.obj", "c.obj"]));
    assert_eq!(shared.triangles.len(), 3);
    assert_eq!(shared.triangles, copies.triangles);
    assert_eq!(shared.vertices, copies.vertices);
    assert_eq!(shared.materials, copies.materials);
    // Two MTL placements add the red material twice, as two loads would; the third is gold.
    let names: Vec<_> = shared.triangles.iter().map(|t| shared.materials[t.material as usize].name.as_str()).collect();
    assert_eq!(names, ["red", "red", "gold"]);
}

#[test]
fn mtl_materials_and_map_kd() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("meshes/wood.png"), 1, 2, |_, y| if y == 0 { [255, 255, 255] } else { [0, 51, 0] });
    write(
        dir.path(),
        "meshes/m.mtl",
        "newmtl wood\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nNs 32\nmap_Kd wood.png\n\nnewmtl plain\nKd 1 0 0\n",
    );
    write(
        dir.path(),
        "meshes/m.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl wood\nf 1/1 2/2 3/3\nusemtl plain\nf 1 3 2\no other\nf 2 3 1\n",
    );
    let s = load_in(dir.path(), &format!("{CAMERA}[[meshes]]\nfile = \"meshes/m.obj\"\n"));
    assert_eq!(s.triangles.len(), 3);
    let wood = &s.materials[s.triangles[0].material as usize];
    assert_eq!(wood.name, "wood");
    assert_eq!(wood.ambient, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(wood.diffuse, Vec3::new(0.4, 0.5, 0.6));
    assert_eq!(wood.specular, Vec3::new(0.7, 0.8, 0.9));
    assert_eq!(wood.shininess, 32.0);
    assert_eq!(wood.texture, Some(0));
    assert_eq!(s.textures[0].texels, vec![Vec3::ONE, Vec3::new(0.0, 0.2, 0.0)]);
    assert_eq!(s.textures[0].mode, TextureMode::Modulate);
    assert!(s.triangles[0].has_uvs());
    let plain = &s.materials[s.triangles[1].material as usize];
    assert_eq!(plain.name, "plain");
    assert_eq!(plain.diffuse, Vec3::X);
    assert_eq!(plain.ambient, Material::default().ambient);
    assert_eq!(plain.texture, None);
    // A later object keeps the last `usemtl` (tobj's reading): not the default material.
    assert_eq!(s.triangles[2].material, s.triangles[1].material);
}

#[test]
fn material_override_ignores_mtl() {
    let dir = tempfile::tempdir().unwrap();
    // The MTL file does not even exist: with an override it is not read.
    write(dir.path(), "m.obj", "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n");
    let s = load_in(
        dir.path(),
        &format!("{CAMERA}[materials.gold]\ncolor = [1, 0.8, 0]\n[[meshes]]\nfile = \"m.obj\"\nmaterial = \"gold\"\n"),
    );
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.triangles[0].material, 0);
}

#[test]
fn missing_mtl_without_override_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nmtllib missing.mtl\nf 1 2 3\n");
    let path = write(dir.path(), "scene.toml", &format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\n"));
    let msg = toml_scene::load(&path).unwrap_err().to_string();
    assert!(msg.contains("m.obj:4:1:"), "{msg}");
    assert!(msg.contains("missing.mtl"), "{msg}");
    assert!(msg.contains("file not found"), "{msg}");
}

#[test]
fn missing_map_kd_names_mtl_line() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.mtl", "newmtl a\nKd 1 1 1\nmap_Kd nope.png\n");
    write(dir.path(), "m.obj", "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n");
    let path = write(dir.path(), "scene.toml", &format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\n"));
    let msg = toml_scene::load(&path).unwrap_err().to_string();
    assert!(msg.contains("m.mtl:3:"), "{msg}");
    assert!(msg.contains("nope.png"), "{msg}");
    assert!(msg.contains("file not found"), "{msg}");
}

#[test]
fn obj_index_out_of_range_names_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1//1 2//2 3//1\n");
    let path = write(dir.path(), "scene.toml", &format!("{CAMERA}\n[[meshes]]\nfile = \"m.obj\"\n"));
    let msg = toml_scene::load(&path).unwrap_err().to_string();
    assert!(msg.contains("m.obj:6:8:"), "{msg}");
    assert!(msg.contains("face normal index 2 out of range"), "{msg}");
    assert!(msg.contains("scene.toml:6)"), "{msg}");

    write(dir.path(), "m.obj", "v 0 0 0\nv 1 0 0\nf 1 2 -3\nv 0 1 0\n");
    let msg = toml_scene::load(&path).unwrap_err().to_string();
    assert!(msg.contains("m.obj:3:7:"), "{msg}");
    assert!(msg.contains("face vertex index -3 out of range"), "{msg}");

    write(dir.path(), "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 0 2\n");
    let msg = toml_scene::load(&path).unwrap_err().to_string();
    assert!(msg.contains("m.obj:4:5:"), "{msg}");
}

#[test]
fn obj_bad_statement_names_line() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.obj", "v 0 0 0\nv 1 0 0\nv 0 one 0\nf 1 2 3\n");
    let path = write(dir.path(), "scene.toml", &format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\n"));
    let msg = toml_scene::load(&path).unwrap_err().to_string();
    assert!(msg.contains("m.obj:3:"), "{msg}");

    write(dir.path(), "m.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n");
    let msg = toml_scene::load(&path).unwrap_err().to_string();
    assert!(msg.contains("m.obj:3:5:"), "{msg}");
    assert!(msg.contains("not a finite number"), "{msg}");
}

#[test]
fn zero_length_obj_normal_is_kept_as_zero() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nvn 0 0 3\nf 1//1 2//2 3//2\n");
    let s = load_in(dir.path(), &format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\nscale = [1, 2, 3]\n"));
    let t = s.triangles[0];
    let n = t.n.map(|i| s.vertices.normals[i as usize]);
    assert_eq!(n[0], Vec3::ZERO);
    close(n[1], Vec3::Z);
    assert!(s.vertices.normals.iter().all(|n| n.is_finite()));
}

#[test]
fn mixed_normals_in_one_object_are_dropped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 2 4 3\n");
    let s = load_in(dir.path(), &format!("{CAMERA}[[meshes]]\nfile = \"m.obj\"\n"));
    assert_eq!(s.triangles.len(), 2);
    assert!(s.triangles.iter().all(|t| t.n == [NO_INDEX; 3]));
    assert!(s.warnings.iter().any(|w| w.contains("normals for some faces only")), "{:?}", s.warnings);
}

#[test]
fn texture_missing() {
    let msg = load_texture(Path::new("/nonexistent/t.png"), "t", TextureMode::Modulate).unwrap_err().to_string();
    assert_eq!(msg, "/nonexistent/t.png: file not found");
}

#[test]
fn corrupt_png_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let png = write(dir.path(), "bad.png", "this is not a PNG at all");
    let msg = load_texture(&png, "bad", TextureMode::Modulate).unwrap_err().to_string();
    assert!(msg.contains("bad.png:"), "{msg}");
    assert!(msg.contains("cannot decode image"), "{msg}");

    // A truncated real PNG.
    let good = dir.path().join("good.png");
    write_png(&good, 8, 8, |x, y| [x as u8, y as u8, 0]);
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(&png, &bytes[..bytes.len() / 2]).unwrap();
    let msg = load_texture(&png, "bad", TextureMode::Modulate).unwrap_err().to_string();
    assert!(msg.contains("bad.png:"), "{msg}");

    // Through a scene that uses it: the scene line and the texture path.
    let scene = write(
        dir.path(),
        "scene.toml",
        &format!("{CAMERA}[textures.t]\nfile = \"bad.png\"\n[materials.m]\ntexture = \"t\"\n"),
    );
    let msg = load_scene(&scene).unwrap_err().to_string();
    assert!(msg.contains("scene.toml:5:8:"), "{msg}");
    assert!(msg.contains("bad.png"), "{msg}");
}

#[test]
fn jpeg_texture_loads() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.jpg");
    image::RgbImage::from_pixel(4, 3, image::Rgb([200, 100, 50])).save(&p).unwrap();
    let t = load_texture(&p, "t", TextureMode::Modulate).unwrap();
    assert_eq!((t.width, t.height, t.texels.len()), (4, 3, 12));
    close(t.texels[5], Vec3::new(200.0, 100.0, 50.0) / 255.0);
    assert!(t.texels.iter().all(|c| (c.x - 200.0 / 255.0).abs() < 0.03));
}

#[test]
fn paths_are_relative_to_the_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "scenes/meshes/m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let scene = write(dir.path(), "scenes/s.toml", &format!("{CAMERA}[[meshes]]\nfile = \"meshes/m.obj\"\n"));
    let s = load_scene(&scene).unwrap();
    assert_eq!(s.triangles.len(), 1);
    assert_eq!(s.source, scene);
}

#[test]
fn parse_takes_source_text() {
    let s = toml_scene::parse(CAMERA, Path::new("virtual/scene.toml")).unwrap();
    assert_eq!(s.source, PathBuf::from("virtual/scene.toml"));
    let e = toml_scene::parse("[camera]\n", Path::new("virtual/scene.toml")).unwrap_err();
    assert_eq!((e.line, e.col), (Some(1), Some(1)));
    assert_eq!(e.to_string(), "virtual/scene.toml:1:1: missing key `eye` in [camera]");
}

/// Texture and mesh files are read ahead, in parallel; what the scene gets, and which error
/// comes first, is as if each were read in order where the scene names it.
#[test]
fn files_read_ahead_load_as_in_order() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("t.png"), 2, 1, |x, _| if x == 0 { [255, 0, 0] } else { [0, 0, 255] });
    write(dir.path(), "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    // One file as two textures (decoded once, copied for the second mode), one mesh placed
    // twice.
    let s = load_in(
        dir.path(),
        &format!(
            "{CAMERA}[textures.a]\nfile = \"t.png\"\n[textures.b]\nfile = \"t.png\"\nmode = \"blend\"\n\
             blend_color = 0.5\n[materials.m]\ntexture = \"a\"\n[materials.n]\ntexture = \"b\"\n\
             [[meshes]]\nfile = \"m.obj\"\nmaterial = \"m\"\n[[meshes]]\nfile = \"m.obj\"\nmaterial = \"n\"\n"
        ),
    );
    let direct = load_texture(&dir.path().join("t.png"), "a", TextureMode::Modulate).unwrap();
    assert_eq!(s.textures.len(), 2);
    assert_eq!((s.textures[0].name.as_str(), s.textures[1].name.as_str()), ("a", "b"));
    assert!(s.textures.iter().all(|t| t.texels == direct.texels && (t.width, t.height) == (2, 1)));
    assert_eq!(s.triangles.len(), 2);
    // A missing texture and a missing mesh: the texture, named first, is the error.
    let both = format!(
        "{CAMERA}[textures.a]\nfile = \"gone.png\"\n[materials.m]\ncolor = 1\n[[meshes]]\nfile = \"gone.obj\"\nmaterial = \"m\"\n"
    );
    let msg = toml_scene::load(&write(dir.path(), "both.toml", &both)).unwrap_err().to_string();
    assert!(msg.contains("gone.png") && !msg.contains("gone.obj"), "{msg}");
    // An error before any file is read still comes first, though the files were read ahead.
    let early = format!("{CAMERA}fov = 500\n{}", &both[CAMERA.len()..]);
    let msg = toml_scene::load(&write(dir.path(), "early.toml", &early)).unwrap_err().to_string();
    assert!(msg.contains("fov") && !msg.contains("gone"), "{msg}");
}

/// A texture is decoded once per file (entries naming the same file and mode share one scene
/// texture) and only when a material uses it; an unused one has its header checked and is
/// warned about.
#[test]
fn textures_are_decoded_once_per_file_and_only_when_used() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("t.png"), 2, 1, |x, _| if x == 0 { [255, 0, 0] } else { [0, 0, 255] });
    let entries: String = (0..6).map(|i| format!("[textures.t{i}]\nfile = \"t.png\"\n")).collect();
    let unused = load_in(dir.path(), &format!("{CAMERA}{entries}"));
    assert!(unused.textures.is_empty() && unused.inputs.len() == 1, "{:?}", unused.textures);
    assert_eq!(unused.warnings.len(), 6);
    assert_eq!(unused.warnings[0], "texture `t0` (t.png) is used by no material: not loaded");
    let used = load_in(
        dir.path(),
        &format!("{CAMERA}{entries}[materials.a]\ntexture = \"t2\"\n[materials.b]\ntexture = \"t5\"\n"),
    );
    assert_eq!(used.textures.len(), 1, "one file, one mode: one texture");
    assert_eq!(used.materials[0].texture, used.materials[1].texture);
    assert_eq!(used.warnings.len(), 4);
    // An unused entry is still checked as far as its header.
    std::fs::write(dir.path().join("x.png"), b"not an image").unwrap();
    let bad = format!("{CAMERA}[textures.x]\nfile = \"x.png\"\n");
    let msg = toml_scene::load(&write(dir.path(), "bad.toml", &bad)).unwrap_err().to_string();
    assert!(
        msg.contains("bad.toml:5:8: cannot load texture file `x.png`: ") && msg.contains("Invalid PNG signature"),
        "{msg}"
    );
}

#[test]
fn scenes_without_lights_or_primitives_say_what_is_missing() {
    let dir = tempfile::tempdir().unwrap();
    let camera = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nwidth = 8\nheight = 6\n";
    let light = "[[lights]]\ntype = \"point\"\nposition = [3, 3, 3]\n";
    let ball = "[materials.m]\ncolor = 0.5\n[[spheres]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n";
    let missing = |text: &str| {
        let path = dir.path().join("s.toml");
        std::fs::write(&path, text).unwrap();
        load_scene(&path).unwrap().what_is_missing()
    };
    assert!(missing(&format!("{camera}{light}{ball}")).is_empty());
    assert_eq!(missing(&format!("{camera}{ball}")), ["no lights: the surfaces get only the ambient term"]);
    assert_eq!(missing(&format!("{camera}{light}")), ["no spheres or triangles: the image shows the background alone"]);
}

#[test]
fn lens_keys() {
    let lens = |keys: &str| load_str(&format!("{CAMERA}{keys}")).camera.lens;
    assert_eq!(lens(""), Lens::PINHOLE);
    assert_eq!(lens("aperture = 0\nfocus_distance = 3\n"), Lens::PINHOLE, "radius 0 is the pinhole");
    assert_eq!(lens("aperture = 0.25\nfocus_distance = 3\n"), Lens { radius: 0.25, focus_distance: 3.0 });
    // Default focus: the plane through look_at, |look_at − eye| = √53 away.
    assert_eq!(lens("aperture = 0.25\n"), Lens { radius: 0.25, focus_distance: 53f32.sqrt() });
    // focus_point: its distance along the view direction (x is across it).
    let d = |keys: &str| lens(keys).focus_distance;
    assert!((d("aperture = 0.25\nfocus_point = [3, 0, 0]\n") - 53f32.sqrt()).abs() < 1e-5);
    assert!((d("aperture = 0.25\nfocus_point = [0, 1, 3.5]\n") - 0.5 * 53f32.sqrt()).abs() < 1e-5);
}

#[test]
fn translucency_key() {
    let s = load_str(&format!(
        "{CAMERA}[materials.frosted]\ntransmission = 0.9\nior = 1.5\ntranslucency = {{ radius = 0.2, samples = 3 }}\n\
         [[spheres]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"frosted\"\n"
    ));
    let m = s.materials.iter().find(|m| m.name == "frosted").unwrap();
    assert_eq!(m.translucency, Gloss { radius: 0.2, samples: 3 });
    assert!(m.is_translucent());
}
