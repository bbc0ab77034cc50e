//! Damaged or ill-formed input that loaded without a word (cut JPEGs, negative MTL and NFF
//! colours, PLY values outside their type, trailing data, extra values, other format versions,
//! duplicate properties, OBJ face vertices ending in a slash, a scene file given as a mesh,
//! glTF node cycles, missing texture coordinate sets and non-affine node matrices), and
//! messages that named the wrong thing: each now gets its exact error.

use super::mesh_writers as writers;

use octoray::formats::texture_io::read_texels;
use octoray::formats::{load_scene, mesh};
use serde_json::{Value, json};
use std::path::Path;
use writers::{GltfOptions, sample};

/// The error of `load` on `bytes` written as `dir/name`, the directory shown as `DIR`.
fn error_with(dir: &Path, name: &str, bytes: &[u8], load: impl Fn(&Path) -> octoray::Result<()>) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    match load(&path) {
        Ok(()) => panic!("{name} loaded"),
        Err(e) => e.to_string().replace(&dir.display().to_string(), "DIR"),
    }
}

fn mesh_error(dir: &Path, name: &str, bytes: &[u8]) -> String {
    error_with(dir, name, bytes, |p| mesh::parse(p, true).map(drop))
}

fn scene_error(dir: &Path, name: &str, text: &str) -> String {
    error_with(dir, name, text.as_bytes(), |p| load_scene(p).map(drop))
}

const CAMERA: &str = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nwidth = 8\nheight = 6\n";

/// A JPEG of `w`×`h` noise (so that its image data is not tiny).
fn noise_jpeg(w: u32, h: u32) -> Vec<u8> {
    let mut state = 12345u32;
    let img = image::RgbImage::from_fn(w, h, |_, _| {
        state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
        image::Rgb([(state >> 24) as u8, (state >> 16) as u8, (state >> 8) as u8])
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Jpeg).unwrap();
    out.into_inner()
}

#[test]
fn cut_or_inflated_jpegs_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let jpeg = noise_jpeg(64, 48);
    let texture = |p: &Path| read_texels(p).map(drop);
    std::fs::write(d.join("whole.jpg"), &jpeg).unwrap();
    assert!(texture(&d.join("whole.jpg")).is_ok(), "a whole JPEG loads");
    // Cut to a third: the decoder filled the rest in.
    let cut = error_with(d, "cut.jpg", &jpeg[..jpeg.len() / 3], texture);
    assert_eq!(cut, "DIR/cut.jpg: truncated or corrupt JPEG: its image data is cut off (no end-of-image marker)");
    // A few hundred bytes claiming 8000×8000 (the start-of-frame's height and width set): it
    // decoded to black, 927 MB.
    let small = noise_jpeg(8, 8);
    let sof = small.windows(2).position(|w| w == [0xFF, 0xC0]).expect("a baseline JPEG");
    let mut big = small.clone();
    big[sof + 5..sof + 9].copy_from_slice(&[0x1F, 0x40, 0x1F, 0x40]);
    let sos = small.windows(2).position(|w| w == [0xFF, 0xDA]).unwrap();
    let data = small.len() - (sos + 2 + u16::from_be_bytes([small[sos + 2], small[sos + 3]]) as usize);
    assert_eq!(
        error_with(d, "big.jpg", &big, texture),
        format!(
            "DIR/big.jpg: truncated or corrupt JPEG: {data} bytes of image data cannot hold 8000x8000 pixels (its \
             1000000 8x8 blocks need 125000 bytes at the least)"
        )
    );
    // The same check for images compared by diff.
    let image = |p: &Path| octoray::formats::image_out::read_image(p).map(drop);
    assert_eq!(
        error_with(d, "cut2.jpg", &jpeg[..jpeg.len() / 3], image),
        "DIR/cut2.jpg: truncated or corrupt JPEG: its image data is cut off (no end-of-image marker)"
    );
}

#[test]
fn negative_or_overlong_colours_are_errors_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("m.obj"), "mtllib m.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    for (mtl, want) in [
        ("newmtl a\nKd -1 0 0\n", "DIR/m.mtl:2: `Kd` colour must be >= 0, found -1"),
        ("newmtl a\nKs 1 0 0 0\n", "DIR/m.mtl:2: `Ks` with four numbers: expected `Ks r` (a grey) or `Ks r g b`"),
        ("newmtl a\nKa -0.5\n", "DIR/m.mtl:2: `Ka` colour must be >= 0, found -0.5"),
    ] {
        std::fs::write(d.join("m.mtl"), mtl).unwrap();
        let e = error_with(d, "m.obj", &std::fs::read(d.join("m.obj")).unwrap(), |p| mesh::parse(p, true).map(drop));
        assert!(e.starts_with(want), "{mtl:?}: {e}");
    }
    let nff = "v\nfrom 0 -5 1\nat 0 0 0\nup 0 0 1\nangle 40\nresolution 8 6\n";
    for (line, want) in [
        ("f -1 0.5 0.5 1 0 10 0 1", "DIR/c.nff:7:3: `f` red must be >= 0, found -1"),
        ("f 1 1 -0.2 1 0 10 0 1", "DIR/c.nff:7:7: `f` blue must be >= 0, found -0.2"),
        ("b 0 -1 0", "DIR/c.nff:7:5: `b` colour must be >= 0, found -1"),
    ] {
        assert_eq!(scene_error(d, "c.nff", &format!("{nff}{line}\ns 0 0 0 1\n")), want, "{line}");
    }
}

const PLY_HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                        element face 1\nproperty list uchar int vertex_indices\nend_header\n";

#[test]
fn ply_values_beyond_their_type_trailing_data_and_header_duplicates_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tri = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let uchar = PLY_HEAD.replace("property float x", "property uchar x");
    let cases = [
        (
            uchar.clone() + "300 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
            "DIR/p.ply:10: element `vertex` record 0: `x` value 300 is outside the range of uchar (0 to 255)",
        ),
        (
            uchar.clone() + "1.5 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
            "DIR/p.ply:10: element `vertex` record 0: `x` value `1.5` is not an integer (the type is uchar)",
        ),
        (
            format!("{PLY_HEAD}{tri}3 0 1 2\n"),
            "DIR/p.ply:14: trailing data: the ASCII body has 5 records, but the header announces 4",
        ),
        (
            format!("{PLY_HEAD}0 0 0 7\n1 0 0\n0 1 0\n3 0 1 2\n"),
            "DIR/p.ply:10: element `vertex` record 0: 1 value more than its 3 properties",
        ),
        (
            format!("{PLY_HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 2 9 9\n"),
            "DIR/p.ply:13: element `face` record 0: 2 values more than its 1 property",
        ),
        (
            PLY_HEAD.replace("ascii 1.0", "ascii 2.0") + tri,
            "DIR/p.ply:2: bad PLY header: format version `2.0`: octoray reads PLY 1.0",
        ),
        (
            PLY_HEAD.replace("property float z\n", "property float z\nproperty float x\n") + tri,
            "DIR/p.ply:7: bad PLY header: element `vertex` has a second property `x`",
        ),
        (
            PLY_HEAD.replace("element face 1\n", "element vertex 1\nproperty float x\nelement face 1\n") + tri,
            "DIR/p.ply:7: bad PLY header: a second element `vertex`: each element is declared once",
        ),
        (
            PLY_HEAD.replace("property float x", "property double x") + "1e300 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
            "DIR/p.ply:10: element `vertex` record 0: `x` value 1e300 overflows a 32-bit float (at most ±3.4e38)",
        ),
        (
            format!("{PLY_HEAD}0 0 0\n1 0 0\n0 1 0\n5 0 1 2\n"),
            "DIR/p.ply:13: element `face` record 0: list `vertex_indices` announces 5 values, but the line has 3 after it",
        ),
        (
            format!("{PLY_HEAD}0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n"),
            "DIR/p.ply:13: element `face` record 0: length of list `vertex_indices`: 300 is outside the range of uchar (0 to 255)",
        ),
    ];
    for (text, want) in &cases {
        assert_eq!(&mesh_error(d, "p.ply", text.as_bytes()), want, "{text:?}");
    }
    // Binary: a double beyond f32 named as such, and bytes after the last record.
    let head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty float y\n\
                property float z\nnproperty float nx\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        .replace("nproperty float nx\n", "");
    let mut bin = head.clone().into_bytes();
    for (x, y) in [(1e300f64, 0f32), (1.0, 0.0), (0.0, 1.0)] {
        bin.extend(x.to_le_bytes());
        bin.extend(y.to_le_bytes());
        bin.extend(0f32.to_le_bytes());
    }
    bin.push(3);
    [0i32, 1, 2].iter().for_each(|i| bin.extend(i.to_le_bytes()));
    let at = head.len();
    assert_eq!(
        mesh_error(d, "b.ply", &bin),
        format!(
            "DIR/b.ply: element `vertex` record 0 (byte {at}): `x` value 1e300 overflows a 32-bit float (at most ±3.4e38)"
        )
    );
    bin[at..at + 8].copy_from_slice(&0f64.to_le_bytes());
    let n = bin.len();
    bin.extend(b"garbage");
    assert_eq!(
        mesh_error(d, "b.ply", &bin),
        format!(
            "DIR/b.ply: trailing data: 7 bytes after the last record of the last element (from byte {n}): the header \
             announces fewer records, or smaller ones, than the body holds"
        )
    );
    // A final newline is no trailing data.
    bin.truncate(n);
    bin.push(b'\n');
    std::fs::write(d.join("b.ply"), &bin).unwrap();
    assert!(mesh::parse(&d.join("b.ply"), true).is_ok());
}

#[test]
fn obj_face_vertices_ending_in_a_slash_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let v = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
    for (f, col, w) in [("f 1/ 2 3", 3, "1/"), ("f 1 2// 3", 5, "2//"), ("f 1 2 3///", 7, "3///")] {
        let e = mesh_error(d, "f.obj", format!("{v}{f}\n").as_bytes());
        assert_eq!(e, format!("DIR/f.obj:6:{col}: bad face vertex `{w}`: expected v, v/vt, v//vn or v/vt/vn indices"));
    }
    // The forms that are fine.
    std::fs::write(d.join("ok.obj"), format!("{v}f 1/1 2//1 3/1/1\n")).unwrap();
    assert!(mesh::parse(&d.join("ok.obj"), true).is_ok());
}

#[test]
fn files_of_the_wrong_kind_say_where_they_belong() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("other.toml"), CAMERA).unwrap();
    let e = scene_error(d, "s.toml", &format!("{CAMERA}[[meshes]]\nfile = \"other.toml\"\n"));
    assert_eq!(
        e,
        "DIR/s.toml:7:8: cannot load mesh file `other.toml`: DIR/other.toml: a `.toml` file is not a mesh file octoray \
         reads: expected .obj, .ply, .gltf or .glb"
    );
    std::fs::write(d.join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = load_scene(&d.join("m.obj")).unwrap_err().to_string().replace(&d.display().to_string(), "DIR");
    assert_eq!(
        e,
        "DIR/m.obj: a mesh file, not a scene: a scene places it with a [[meshes]] table (`file = \"m.obj\"`) beside its \
         camera and lights; expected a .toml or .nff scene file"
    );
}

/// The sample mesh as a .gltf with an external buffer, its JSON changed by `edit`.
fn gltf_error(dir: &Path, edit: impl Fn(&mut Value)) -> String {
    let (mut doc, bin) =
        writers::gltf_parts(&sample(), &GltfOptions { material: true, ..Default::default() }, Some("m.bin"));
    doc["materials"] = json!([{}]);
    edit(&mut doc);
    std::fs::write(dir.join("m.bin"), bin).unwrap();
    mesh_error(dir, "m.gltf", &serde_json::to_vec_pretty(&doc).unwrap())
}

#[test]
fn gltf_cycles_missing_texture_coordinates_and_bad_node_transforms_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let no_scene = |doc: &mut Value| {
        let o = doc.as_object_mut().unwrap();
        o.remove("scene");
        o.remove("scenes");
    };
    // Two nodes each the other's child, and no scene: there is no root, and nothing loaded.
    let e = gltf_error(d, |doc| {
        no_scene(doc);
        doc["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
    });
    assert_eq!(e, "DIR/m.gltf: node 0 is its own ancestor (its children lead back to it): glTF nodes form trees");
    // A texture that reads a coordinate set the primitive lacks.
    image::RgbImage::new(2, 2).save(d.join("t.png")).unwrap();
    let e = gltf_error(d, |doc| {
        doc["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 9}}}]);
        doc["textures"] = json!([{"source": 0}]);
        doc["images"] = json!([{"uri": "t.png"}]);
    });
    assert_eq!(
        e,
        "DIR/m.gltf: mesh 0 primitive 0: its material's base colour texture reads TEXCOORD_9, which the primitive \
         does not have"
    );
    // A node matrix with a projective last row, and one holding 1e39 (infinite as f32).
    let mut m: Vec<Value> = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1].iter().map(|&v| json!(v)).collect();
    m[3] = json!(0.5);
    let e = gltf_error(d, |doc| doc["nodes"] = json!([{"mesh": 0, "matrix": m.clone()}]));
    assert_eq!(
        e,
        "DIR/m.gltf: node 0: its matrix is not affine (its last row is 0.5, 0, 0, 1; glTF requires 0, 0, 0, 1)"
    );
    m[3] = json!(0);
    m[12] = json!(1e39);
    let e = gltf_error(d, |doc| doc["nodes"] = json!([{"children": [1]}, {"mesh": 0, "matrix": m.clone()}]));
    assert_eq!(
        e,
        "DIR/m.gltf: node 1: its transform holds a number that is not finite (or beyond 32-bit floats, ±3.4e38)"
    );
    // A transform that is finite, but takes the vertices beyond the bound: the node is named.
    let path = d.join("m.gltf");
    let (mut doc, _) = writers::gltf_parts(&sample(), &GltfOptions::default(), Some("m.bin"));
    doc["nodes"] = json!([{"children": [1]}, {"mesh": 0, "scale": [1e30, 1, 1]}]);
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let file = mesh::parse(&path, true).unwrap();
    let cam = octoray::scene::Camera {
        eye: glam::Vec3::Z,
        look_at: glam::Vec3::ZERO,
        up: glam::Vec3::Y,
        vfov_deg: 45.0,
        width: 8,
        height: 8,
        lens: octoray::scene::Lens::PINHOLE,
    };
    let mut b = octoray::scene::SceneBuilder::new(&path, cam);
    let e = mesh::add(&file, &mut b, glam::Affine3A::IDENTITY, None).unwrap_err().to_string();
    assert!(e.contains("m.gltf: node 1: vertex (") && e.contains("after the mesh transform"), "{e}");
}
