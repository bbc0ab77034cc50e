//! PLY and glTF meshes: every encoding and variant loads the same triangles as the OBJ of the
//! same mesh and renders the same image, bit for bit.

use super::mesh_writers as writers;

use glam::{Vec2, Vec3};
use octoray::formats::{load_scene, mesh};
use octoray::scene::{InputFile, Scene};
use octoray::{RenderOptions, render};
use serde_json::json;
use std::path::Path;
use writers::{GltfKind, GltfOptions, TestMesh, sample};

const SCENE: &str = "[camera]\neye = [0.3, 2.2, 2.6]\nlook_at = [0.2, 0, 0]\nwidth = 48\nheight = 32\n\
                     [[lights]]\ntype = \"point\"\nposition = [1, 4, 3]\n";

fn write_png(path: &Path) {
    image::RgbImage::from_fn(4, 4, |x, y| image::Rgb([60 * x as u8, 255 - 50 * y as u8, 90])).save(path).unwrap();
}

fn load(dir: &Path, toml: &str) -> Scene {
    let path = dir.join("scene.toml");
    std::fs::write(&path, toml).unwrap();
    load_scene(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The scene with one mesh file placed under a transform, with the TOML textured material.
fn placed(dir: &Path, file: &str) -> Scene {
    load(
        dir,
        &format!(
            "{SCENE}[textures.t]\nfile = \"tex.png\"\n[materials.m]\ntexture = \"t\"\nspecular = 0.4\nshininess = 20\n\
             [[meshes]]\nfile = \"{file}\"\nmaterial = \"m\"\nscale = [1, 1.5, 1]\nrotate = [10, 20, 5]\ntranslate = [0, -0.2, 0]\n"
        ),
    )
}

fn pixels(s: &Scene) -> Vec<Vec3> {
    render(s, &RenderOptions::default(), &|_| {}).unwrap().image.pixels
}

/// Every triangle's corners, normals and UVs (whatever the vertex pool's layout).
/// A triangle's corners, normals, UVs and material.
type Corners = ([Vec3; 3], Option<[Vec3; 3]>, Option<[Vec2; 3]>, u32);

fn corners(s: &Scene) -> Vec<Corners> {
    let v = &s.vertices;
    s.triangles
        .iter()
        .map(|t| {
            let n = t.has_normals().then(|| t.n.map(|i| v.normals[i as usize]));
            let uv = t.has_uvs().then(|| t.uv.map(|i| v.uvs[i as usize]));
            (v.corners(t), n, uv, t.material)
        })
        .collect()
}

fn write_all_formats(dir: &Path, m: &TestMesh) -> Vec<String> {
    std::fs::write(dir.join("m.obj"), writers::obj(m, "")).unwrap();
    std::fs::write(dir.join("ascii.ply"), writers::ply_ascii(m)).unwrap();
    std::fs::write(dir.join("le.ply"), writers::ply_binary(m, false, "uchar", "int")).unwrap();
    std::fs::write(dir.join("be.ply"), writers::ply_binary(m, true, "uchar", "int")).unwrap();
    let mut files: Vec<String> = ["m.obj", "ascii.ply", "le.ply", "be.ply"].map(String::from).to_vec();
    for (name, kind) in [("ext", GltfKind::External), ("data", GltfKind::DataUri), ("bin", GltfKind::Glb)] {
        files.push(writers::write_gltf(dir, name, m, &GltfOptions { kind, ..Default::default() }));
    }
    files
}

#[test]
fn the_same_mesh_renders_identically_from_obj_ply_and_gltf() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("tex.png"));
    let files = write_all_formats(dir.path(), &sample());
    let obj = placed(dir.path(), &files[0]);
    assert_eq!(obj.triangles.len(), writers::fan(&sample().faces).len());
    let reference = pixels(&obj);
    assert!(reference.iter().any(|p| p.max_element() > 0.05), "the mesh is in view");
    for f in &files[1..] {
        let s = placed(dir.path(), f);
        assert_eq!(corners(&s), corners(&obj), "{f}");
        assert_eq!(s.warnings, obj.warnings, "{f}");
        assert!(pixels(&s) == reference, "{f} renders differently from the OBJ");
    }
}

#[test]
fn gltf_base_colour_and_texture_match_the_same_mtl() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("tex.png"));
    let m = sample();
    let mtl = "newmtl paint\nKa 0.05 0.05 0.05\nKd 0.4 0.4 0.4\nmap_Kd tex.png\n";
    std::fs::write(dir.path().join("m.mtl"), mtl).unwrap();
    std::fs::write(dir.path().join("m.obj"), writers::obj(&m, "mtllib m.mtl\nusemtl paint\n")).unwrap();
    let material = |image: serde_json::Value| {
        json!({
            "materials": [{"name": "paint", "pbrMetallicRoughness":
                {"baseColorFactor": [0.5, 0.5, 0.5, 1.0], "baseColorTexture": {"index": 0}, "metallicFactor": 0.3}}],
            "textures": [{"source": 0}],
            "images": [image],
        })
    };
    let png = std::fs::read(dir.path().join("tex.png")).unwrap();
    let variants = [
        (GltfKind::External, material(json!({"uri": "tex.png"})), Vec::new()),
        (
            GltfKind::DataUri,
            material(json!({"uri": format!("data:image/png;base64,{}", writers::base64(&png))})),
            Vec::new(),
        ),
        (GltfKind::Glb, material(json!({"bufferView": 4, "mimeType": "image/png"})), png.clone()),
        // Without the mimeType glTF requires beside a bufferView (the gltf crate panicked on
        // it): the bytes say PNG.
        (GltfKind::Glb, material(json!({"bufferView": 4})), png.clone()),
    ];
    let scene = |file: &str| load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"{file}\"\nrotate = [0, 30, 0]\n"));
    let obj = scene("m.obj");
    let reference = pixels(&obj);
    for (i, (kind, extra, appended)) in variants.into_iter().enumerate() {
        let o = GltfOptions { kind, extra, material: true, appended, ..Default::default() };
        let file = writers::write_gltf(dir.path(), &format!("g{i}"), &m, &o);
        let s = scene(&file);
        assert_eq!(s.materials.len(), 1, "{file}");
        assert_eq!(s.materials[0].ambient, obj.materials[0].ambient, "{file}");
        assert_eq!(s.materials[0].diffuse, obj.materials[0].diffuse, "{file}");
        assert_eq!(s.textures[0].texels, obj.textures[0].texels, "{file}");
        assert_eq!(corners(&s), corners(&obj), "{file}");
        assert!(pixels(&s) == reference, "{file} renders differently from the OBJ");
    }
}

#[test]
fn ply_reads_every_integer_type_for_counts_and_indices() {
    let dir = tempfile::tempdir().unwrap();
    let m = sample();
    std::fs::write(dir.path().join("m.obj"), writers::obj(&m, "")).unwrap();
    let reference = corners(&load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"m.obj\"\n")));
    let counts =
        ["uchar", "uint8", "char", "int8", "ushort", "short", "uint16", "int16", "int", "uint", "int32", "uint32"];
    let indices =
        ["uchar", "char", "ushort", "short", "int", "uint", "uint8", "int8", "uint16", "int16", "int32", "uint32"];
    for (k, (count, index)) in counts.iter().zip(indices).enumerate() {
        for be in [false, true] {
            std::fs::write(dir.path().join("m.ply"), writers::ply_binary(&m, be, count, index)).unwrap();
            let s = load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"m.ply\"\n"));
            assert_eq!(corners(&s), reference, "list {count} {index}, big-endian {be} ({k})");
        }
    }
}

#[test]
fn ply_faces_fan_like_obj_polygons_points_and_lines_included() {
    let dir = tempfile::tempdir().unwrap();
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\nf 1 2 3 4 5\nf 1 2\nf 3\nf 2 3 4\n";
    std::fs::write(dir.path().join("m.obj"), obj).unwrap();
    let ply = "ply\r\nformat ascii 1.0\r\nelement vertex 5\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n\
               element face 5\r\nproperty list uchar uint vertex_index\r\nend_header\r\n\
               0 0 0\r\n1 0 0\r\n1 1 0\r\n0 1 0\r\n-1 0.5 0\r\n5 0 1 2 3 4\r\n2 0 1\r\n1 2\r\n0\r\n3 1 2 3\r\n";
    std::fs::write(dir.path().join("m.ply"), ply).unwrap();
    let a = load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"m.obj\"\n"));
    let b = load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"m.ply\"\n"));
    assert_eq!(corners(&b), corners(&a));
    assert_eq!(b.triangles.len(), 4);
    assert_eq!(b.warnings, a.warnings);
    assert_eq!(b.warnings, vec!["skipped 2 zero-area triangles".to_string()]);
}

#[test]
fn ply_texture_coordinate_names_and_vertex_lists() {
    let dir = tempfile::tempdir().unwrap();
    for (u, v) in [("s", "t"), ("u", "v"), ("texture_u", "texture_v"), ("texture_s", "texture_t")] {
        // A list property in the vertex element makes its records variable in size.
        let head = format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty list uchar int tags\nproperty double x\n\
             property double y\nproperty double z\nproperty float {u}\nproperty float {v}\n\
             element face 1\nproperty list uchar int vertex_indices\nend_header\n"
        );
        let mut bytes = head.into_bytes();
        for (k, p) in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]].iter().enumerate() {
            bytes.push(k as u8);
            for t in 0..k as i32 {
                bytes.extend(t.to_le_bytes());
            }
            for c in p {
                bytes.extend(c.to_le_bytes());
            }
            bytes.extend((0.25f32 * k as f32).to_le_bytes());
            bytes.extend((0.5f32).to_le_bytes());
        }
        bytes.push(3);
        for i in 0..3i32 {
            bytes.extend(i.to_le_bytes());
        }
        std::fs::write(dir.path().join("m.ply"), bytes).unwrap();
        let s = load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"m.ply\"\n"));
        let c = corners(&s);
        assert_eq!(c[0].0, [Vec3::ZERO, Vec3::X, Vec3::Y], "{u}/{v}");
        assert_eq!(c[0].1, None);
        assert_eq!(c[0].2, Some([Vec2::new(0.0, 0.5), Vec2::new(0.25, 0.5), Vec2::new(0.5, 0.5)]), "{u}/{v}");
    }
}

#[test]
fn ply_without_faces_adds_nothing_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let ply = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
    std::fs::write(dir.path().join("p.ply"), ply).unwrap();
    let s = load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"p.ply\"\n"));
    assert!(s.triangles.is_empty() && s.materials.is_empty());
    assert_eq!(s.warnings.len(), 1);
    assert!(s.warnings[0].ends_with("p.ply: no `face` element: the mesh has no triangles"), "{:?}", s.warnings);
}

#[test]
fn gltf_index_widths_and_unindexed_triangles_load_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let m = sample();
    let mut reference = None;
    for bytes in [0, 1, 2, 4] {
        let file = writers::write_gltf(dir.path(), "m", &m, &GltfOptions { index_bytes: bytes, ..Default::default() });
        let s = load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"{file}\"\n"));
        let c = corners(&s);
        assert_eq!(c.len(), writers::fan(&m.faces).len());
        assert_eq!(*reference.get_or_insert_with(|| c.clone()), c, "{bytes}-byte indices");
        // No material in the file: one default material.
        assert_eq!(s.materials, vec![octoray::scene::Material::default()]);
    }
}

/// A one-triangle glTF document around `nodes` (and `scenes`), node 0's mesh the triangle.
fn triangle_gltf(dir: &Path, name: &str, extra: serde_json::Value) -> String {
    let tri = TestMesh {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        normals: vec![[0.0, 0.0, 1.0]; 3],
        uvs: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
        faces: vec![vec![0, 1, 2]],
    };
    writers::write_gltf(dir, name, &tri, &GltfOptions { extra, ..Default::default() })
}

#[test]
fn gltf_node_hierarchy_matrices_and_trs_apply() {
    let dir = tempfile::tempdir().unwrap();
    // Node 1 (translate x by 10, scale 2) holds node 2 (a matrix: translate y by 5), which holds
    // the mesh; node 3 places the mesh again with a quarter turn about z. Scene 1 is the default.
    let nodes = json!({
        "scene": 1,
        "scenes": [{"nodes": [0]}, {"nodes": [1, 3]}],
        "nodes": [
            {"mesh": 0},
            {"translation": [10, 0, 0], "scale": [2, 2, 2], "children": [2]},
            {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,5,0,1], "mesh": 0},
            {"rotation": [0, 0, 0.70710677, 0.70710677], "mesh": 0},
        ],
    });
    let file = triangle_gltf(dir.path(), "n", nodes);
    let s = load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"{file}\"\ntranslate = [0, 0, 1]\n"));
    let c = corners(&s);
    assert_eq!(c.len(), 2);
    assert_eq!(c[0].0, [Vec3::new(10.0, 10.0, 1.0), Vec3::new(12.0, 10.0, 1.0), Vec3::new(10.0, 12.0, 1.0)]);
    let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 1e-6;
    let want = [Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0), Vec3::new(-1.0, 0.0, 1.0)];
    assert!(c[1].0.iter().zip(want).all(|(&a, b)| close(a, b)), "{:?}", c[1].0);
    assert!(c[1].1.unwrap().iter().all(|&n| close(n, Vec3::Z)));
    // v = 1 − v_gltf: the writer stored 1 − v, so octoray reads the mesh's own UVs.
    assert_eq!(c[0].2, Some([Vec2::ZERO, Vec2::X, Vec2::Y]));
}

#[test]
fn gltf_other_primitive_modes_are_ignored_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let extra = json!({"meshes": [{"primitives": [
        {"attributes": {"POSITION": 0}, "indices": 3},
        {"attributes": {"POSITION": 0}, "mode": 1},
        {"attributes": {"POSITION": 0}, "mode": 0},
    ]}]});
    let file = triangle_gltf(dir.path(), "modes", extra);
    let s = load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"{file}\"\n"));
    assert_eq!(s.triangles.len(), 1);
    assert!(!s.triangles[0].has_normals());
    assert!(
        s.warnings[0].ends_with("modes.gltf: 2 primitives of a mode other than TRIANGLES ignored"),
        "{:?}",
        s.warnings
    );
}

#[test]
fn a_material_override_skips_gltf_materials_and_their_textures() {
    let dir = tempfile::tempdir().unwrap();
    let extra = json!({
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": "missing.png"}],
    });
    let tri = TestMesh {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        normals: vec![[0.0, 0.0, 1.0]; 3],
        uvs: vec![[0.0, 0.0]; 3],
        faces: vec![vec![0, 1, 2]],
    };
    let file = writers::write_gltf(dir.path(), "o", &tri, &GltfOptions { extra, material: true, ..Default::default() });
    let s = load(dir.path(), &format!("{SCENE}[materials.m]\n[[meshes]]\nfile = \"{file}\"\nmaterial = \"m\"\n"));
    assert_eq!(s.materials.len(), 1);
    assert!(s.textures.is_empty());
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, format!("{SCENE}[[meshes]]\nfile = \"{file}\"\n")).unwrap();
    let msg = load_scene(&path).unwrap_err().to_string();
    assert!(msg.contains("image 0: cannot load texture `missing.png`") && msg.contains("file not found"), "{msg}");
}

#[test]
fn binary_ply_of_triangles_alone_reads_as_the_obj() {
    // One list per face record, every face a triangle: the parallel path of the reader.
    let dir = tempfile::tempdir().unwrap();
    let mut m = sample();
    m.faces = writers::fan(&m.faces).iter().map(|t| t.to_vec()).collect();
    std::fs::write(dir.path().join("m.obj"), writers::obj(&m, "")).unwrap();
    let reference = corners(&load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"m.obj\"\n")));
    for be in [false, true] {
        let mut bytes = format!(
            "ply\nformat {} 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\nproperty float u\nproperty float v\n\
             element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            if be { "binary_big_endian" } else { "binary_little_endian" },
            m.positions.len(),
            m.faces.len()
        )
        .into_bytes();
        let f32b = |x: f32| if be { x.to_be_bytes() } else { x.to_le_bytes() };
        for ((p, n), t) in m.positions.iter().zip(&m.normals).zip(&m.uvs) {
            for c in p.iter().chain(n).chain(t) {
                bytes.extend(f32b(*c));
            }
        }
        for f in &m.faces {
            bytes.push(3);
            for &i in f {
                bytes.extend(if be { i.to_be_bytes() } else { i.to_le_bytes() });
            }
        }
        std::fs::write(dir.path().join("t.ply"), bytes).unwrap();
        let s = load(dir.path(), &format!("{SCENE}[[meshes]]\nfile = \"t.ply\"\n"));
        assert_eq!(corners(&s), reference, "big-endian {be}");
    }
}

#[test]
fn a_byte_order_mark_is_skipped_in_every_mesh_format() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_png(&d.join("tex.png"));
    const BOM: &[u8] = "\u{feff}".as_bytes();
    for f in write_all_formats(d, &sample()) {
        let plain = placed(d, &f);
        let bytes = if f.ends_with(".glb") {
            // The mark starts the JSON chunk.
            let (doc, bin) = writers::gltf_parts(&sample(), &GltfOptions::default(), None);
            writers::glb_of_json([BOM, &serde_json::to_vec(&doc).unwrap()].concat(), &bin)
        } else {
            [BOM, &std::fs::read(d.join(&f)).unwrap()].concat()
        };
        std::fs::write(d.join(format!("bom_{f}")), bytes).unwrap();
        let s = placed(d, &format!("bom_{f}"));
        assert_eq!(corners(&s), corners(&plain), "{f}");
    }
    // Positions in the text count from the character after the mark.
    for (name, text) in [("p.ply", "ply\nformat ascii 1.0\nelement vertex x\n"), ("j.gltf", "{\n  \"asset\": 1}")] {
        let path = d.join(name);
        std::fs::write(&path, text).unwrap();
        let without = mesh::parse(&path, true).map(drop).unwrap_err().to_string();
        std::fs::write(&path, [BOM, text.as_bytes()].concat()).unwrap();
        assert_eq!(mesh::parse(&path, true).map(drop).unwrap_err().to_string(), without);
    }
}

#[test]
fn every_file_a_mesh_reads_is_a_scene_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = sample();
    write_png(&d.join("tex.png"));
    std::fs::copy(d.join("tex.png"), d.join("img.png")).unwrap();
    std::fs::write(d.join("m.mtl"), "newmtl paint\nmap_Kd tex.png\n").unwrap();
    std::fs::write(d.join("m.obj"), writers::obj(&m, "mtllib m.mtl\nusemtl paint\n")).unwrap();
    std::fs::write(d.join("a.ply"), writers::ply_ascii(&m)).unwrap();
    let extra = json!({
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": "img.png"}],
    });
    let o = GltfOptions { kind: GltfKind::External, extra, material: true, ..Default::default() };
    let gltf = writers::write_gltf(d, "g", &m, &o);
    let meshes: String = ["m.obj", "a.ply", &gltf].iter().map(|f| format!("[[meshes]]\nfile = \"{f}\"\n")).collect();
    let s = load(d, &format!("{SCENE}{meshes}"));
    let names: Vec<String> = s.inputs.iter().map(|f| f.path.file_name().unwrap().to_string_lossy().into()).collect();
    assert_eq!(names, ["scene.toml", "m.obj", "m.mtl", "tex.png", "a.ply", "g.gltf", "img.png", "g.bin"]);
    // Each with the digest of its bytes, for the render's fingerprint.
    for f in &s.inputs {
        assert_eq!(*f, InputFile::of(&f.path, &std::fs::read(&f.path).unwrap()), "{}", f.path.display());
    }
}
