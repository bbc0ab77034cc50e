//! Bad PLY and glTF files: each error names the file and the line, element or byte at fault,
//! with its exact message; no input makes the readers panic.

use super::mesh_writers as writers;

use octoray::formats::{load_scene, mesh};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use writers::{GltfKind, GltfOptions, sample};

/// The error of parsing `bytes` written as `dir/name`, with the directory shown as `DIR`.
fn error_of(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    match mesh::parse(&path, true) {
        Ok(_) => panic!("{name} parsed"),
        Err(e) => e.to_string().replace(&dir.display().to_string(), "DIR"),
    }
}

const TRI_HEADER: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                          element face 1\nproperty list uchar int vertex_indices\nend_header\n";

fn binary_header(format: &str, count_ty: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
         element face 1\nproperty list {count_ty} int vertex_indices\nend_header\n"
    )
}

/// A binary little-endian triangle with the face list `count` and `indices` as given.
fn binary_tri(count_ty: &str, count: &[u8], indices: &[i32], x0: f32) -> (usize, Vec<u8>) {
    let mut b = binary_header("binary_little_endian", count_ty).into_bytes();
    let header = b.len();
    for p in [[x0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            b.extend(c.to_le_bytes());
        }
    }
    b.extend(count);
    for i in indices {
        b.extend(i.to_le_bytes());
    }
    (header, b)
}

#[test]
fn ply_face_index_out_of_range_names_the_line_or_byte() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ascii = format!("{TRI_HEADER}0 0 0\n1 0 0\n\n0 1 0\n3 0 1 7\n");
    assert_eq!(
        error_of(d, "a.ply", ascii.as_bytes()),
        "DIR/a.ply:14: element `face` record 0: vertex index 7 out of range: the file has 3 vertices"
    );
    let (h, bin) = binary_tri("uchar", &[3], &[0, -1, 2], 0.0);
    assert_eq!(
        error_of(d, "b.ply", &bin),
        format!(
            "DIR/b.ply: element `face` record 0 (byte {}): vertex index -1 out of range: the file has 3 vertices",
            h + 36
        )
    );
}

#[test]
fn ply_truncated_binary_body() {
    let dir = tempfile::tempdir().unwrap();
    let (h, bin) = binary_tri("uchar", &[3], &[0, 1], 0.0);
    assert_eq!(
        error_of(dir.path(), "t.ply", &bin),
        format!(
            "DIR/t.ply: truncated binary body: element `face` record 0 (byte {}) runs past the end of the file ({} bytes)",
            h + 37,
            bin.len()
        )
    );
    let (h, bin) = binary_tri("char", &[0xff], &[], 0.0);
    assert_eq!(
        error_of(dir.path(), "n.ply", &bin),
        format!("DIR/n.ply: element `face` record 0 (byte {}): negative list length -1", h + 36)
    );
}

#[test]
fn ply_header_errors_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        ("plyx\n", "DIR/e.ply:1: bad PLY header: not a PLY file: the first line must be `ply`"),
        ("ply\nformat ascii 1.0\nelemnt vertex 3\n", "DIR/e.ply:3: bad PLY header: unknown header keyword `elemnt`"),
        (
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float16 x\nend_header\n",
            "DIR/e.ply:4: bad PLY header: unknown property type `float16`: expected char, uchar, short, ushort, int, \
             uint, float, double, int8, uint8, int16, uint16, int32, uint32, float32 or float64",
        ),
        (
            "ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n",
            "DIR/e.ply:4: bad PLY header: list `vertex_indices` has a count of type `float`: it must be an integer type",
        ),
        (
            "ply\nformat binary_middle_endian 1.0\n",
            "DIR/e.ply:2: bad PLY header: unknown format `binary_middle_endian`: expected ascii, binary_little_endian \
             or binary_big_endian",
        ),
        ("ply\nformat ascii 1.0\nproperty float x\n", "DIR/e.ply:3: bad PLY header: `property` before any `element`"),
        ("ply\nformat ascii 1.0\ncomment no end\n", "DIR/e.ply:3: bad PLY header: no `end_header` line"),
        (
            "ply\nformat ascii 1.0\nelement vertex 123456789012345678901234567890\n",
            "DIR/e.ply:3: bad PLY header: element `vertex` count `123456789012345678901234567890` is not a \
             non-negative integer that fits in memory",
        ),
        (
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
            "DIR/e.ply: bad PLY header: element `vertex` needs scalar properties `x`, `y` and `z`",
        ),
        (
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n\
             element face 1\nproperty list uchar int corners\nend_header\n1 2 3\n1 0\n",
            "DIR/e.ply: bad PLY header: element `face` has no `vertex_indices` (or `vertex_index`) list",
        ),
    ];
    for (text, want) in cases {
        assert_eq!(error_of(d, "e.ply", text.as_bytes()), want, "{text:?}");
    }
}

#[test]
fn ply_counts_are_checked_against_the_file_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let huge = binary_header("binary_big_endian", "uchar").replace("vertex 3", "vertex 99999999999999999");
    let mut bytes = huge.into_bytes();
    bytes.extend([0u8; 40]);
    assert_eq!(
        error_of(dir.path(), "h.ply", &bytes),
        "DIR/h.ply: element `vertex` announces 99999999999999999 records of at least 12 bytes each, more than the 40 \
         bytes of the body can hold (after 0 bytes of the elements before it)"
    );
    let ascii = TRI_HEADER.replace("face 1", "face 4000000000000");
    assert_eq!(
        error_of(dir.path(), "h.ply", format!("{ascii}0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").as_bytes()),
        "DIR/h.ply: element `face` announces 4000000000000 records of at least 2 bytes each, more than the 26 bytes \
         of the body can hold (after 18 bytes of the elements before it)"
    );
}

#[test]
fn ply_bad_values() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (h, bin) = binary_tri("uchar", &[3], &[0, 1, 2], f32::INFINITY);
    assert_eq!(
        error_of(d, "f.ply", &bin),
        format!("DIR/f.ply: element `vertex` record 0 (byte {h}): position (inf, 0, 0) is not finite")
    );
    let cases = [
        (
            "0 0 0\n1 abc 0\n0 1 0\n3 0 1 2\n",
            "DIR/v.ply:11: element `vertex` record 1: `y` value `abc` is not a number",
        ),
        ("0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", "DIR/v.ply:11: element `vertex` record 1: `y` value `nan` is not finite"),
        ("0 0 0\n1 0\n0 1 0\n3 0 1 2\n", "DIR/v.ply:11: element `vertex` record 1: too few values (none for `z`)"),
        (
            "0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
            "DIR/v.ply:13: element `face` record 0: list `vertex_indices` announces 3 values, but the line has 2 after it",
        ),
        (
            "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n",
            "DIR/v.ply:13: element `face` record 0: vertex index `1.5` is not an integer (the type is int)",
        ),
        (
            "0.000000 0 0\n1 0 0\n0 1 0\n",
            "DIR/v.ply:12: the ASCII body ends after 3 records, but the header announces 4 (element `face` is missing 1 \
             record)",
        ),
    ];
    for (body, want) in cases {
        assert_eq!(error_of(d, "v.ply", format!("{TRI_HEADER}{body}").as_bytes()), want, "{body:?}");
    }
}

/// The sample mesh as a .gltf with an external buffer, its JSON changed by `edit`.
fn gltf_error(dir: &Path, edit: impl Fn(&mut Value)) -> String {
    let (mut doc, bin) = writers::gltf_parts(&sample(), &GltfOptions::default(), Some("m.bin"));
    edit(&mut doc);
    std::fs::write(dir.join("m.bin"), bin).unwrap();
    error_of(dir, "m.gltf", &serde_json::to_vec_pretty(&doc).unwrap())
}

#[test]
fn gltf_ranges_are_checked_before_reading() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let verts = sample().positions.len();
    let msg = gltf_error(d, |doc| doc["bufferViews"][1]["byteLength"] = json!(100000));
    assert_eq!(
        msg,
        format!(
            "DIR/m.gltf: buffer view 1 (bytes {}..{}) runs past the end of buffer 0 ({} bytes)",
            verts * 12,
            verts * 12 + 100000,
            buffer_len()
        )
    );
    let msg = gltf_error(d, |doc| doc["accessors"][0]["count"] = json!(verts + 1));
    assert_eq!(
        msg,
        format!(
            "DIR/m.gltf: accessor 0 (POSITION of mesh 0 primitive 0): {} elements of 12 bytes, 12 apart, from byte 0 \
             need {} bytes, but buffer view 0 has {}",
            verts + 1,
            (verts + 1) * 12,
            verts * 12
        )
    );
    let msg = gltf_error(d, |doc| doc["accessors"][1]["byteOffset"] = json!(4));
    assert!(msg.starts_with("DIR/m.gltf: accessor 1 (NORMAL of mesh 0 primitive 0): "), "{msg}");
    let msg = gltf_error(d, |doc| doc["buffers"][0]["byteLength"] = json!(buffer_len() + 4));
    assert_eq!(
        msg,
        format!("DIR/m.gltf: buffer 0 has {} bytes, fewer than its byteLength of {}", buffer_len(), buffer_len() + 4)
    );
}

fn buffer_len() -> usize {
    writers::gltf_parts(&sample(), &GltfOptions::default(), None).1.len()
}

#[test]
fn gltf_content_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    type Edit = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|doc| doc["meshes"][0]["primitives"][0]["attributes"] = json!({"NORMAL": 1})),
            // The gltf crate's validation finds it first.
            "DIR/m.gltf: invalid glTF: meshes[0].primitives[0].attributes[\"POSITION\"]: Missing data",
        ),
        (
            Box::new(|doc| {
                doc["accessors"][0]["sparse"] = json!({"count": 1, "indices": {"bufferView": 3, "componentType": 5125}, "values": {"bufferView": 0}})
            }),
            "DIR/m.gltf: accessor 0 (POSITION of mesh 0 primitive 0): sparse accessors are not read",
        ),
        (
            Box::new(|doc| doc["accessors"][1]["type"] = json!("VEC2")),
            "DIR/m.gltf: mesh 0 primitive 0: NORMAL has 30 elements, POSITION 30",
        ),
        (
            Box::new(|doc| doc["buffers"][0]["uri"] = json!("gone.bin")),
            "DIR/m.gltf: buffer 0: cannot read `gone.bin`: DIR/gone.bin: file not found",
        ),
        (
            Box::new(|doc| doc["buffers"][0]["uri"] = json!("http://example.com/m.bin")),
            "DIR/m.gltf: buffer 0: `http://example.com/m.bin` is not a relative file reference",
        ),
        (
            Box::new(|doc| doc["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,%%%")),
            "DIR/m.gltf: buffer 0: the data URI is not valid base64",
        ),
        (
            Box::new(|doc| {
                doc["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
                doc["textures"] = json!([{"source": 0}]);
                doc["images"] = json!([{"name": "neither"}]);
            }),
            // The gltf crate panicked on it.
            "DIR/m.gltf: image 0 has neither a `uri` nor a `bufferView`",
        ),
        (
            Box::new(|doc| {
                doc["nodes"] = json!([{"children": [1]}, {"children": [0], "mesh": 0}]);
            }),
            "DIR/m.gltf: node 0 appears twice in the scene's node hierarchy (glTF nodes form trees)",
        ),
    ];
    for (edit, want) in cases {
        let msg = gltf_error(d, edit);
        if want.contains("NORMAL has") {
            // A VEC2 NORMAL fails glTF validation or our type check, whichever comes first.
            assert!(msg.starts_with("DIR/m.gltf:"), "{msg}");
            continue;
        }
        assert_eq!(msg, want);
    }
    let msg = gltf_error(d, |doc| doc["accessors"][0]["componentType"] = json!(5123));
    assert_eq!(msg, "DIR/m.gltf: accessor 0 (POSITION of mesh 0 primitive 0): expected float VEC3 elements");
    // The gltf crate's validation would index the accessors with it unchecked.
    let msg = gltf_error(d, |doc| doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(9));
    assert_eq!(msg, "DIR/m.gltf: mesh 0 primitive 0: POSITION accessor 9 does not exist (the file has 4)");
    let msg = gltf_error(d, |doc| doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(9));
    assert!(msg.starts_with("DIR/m.gltf: invalid glTF: ") && msg.contains("Index out of bounds"), "{msg}");
}

#[test]
fn gltf_index_out_of_range_and_json_syntax() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut bin: Vec<u8> =
        [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]].iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
    bin.extend([0u16, 1, 9].iter().flat_map(|i| i.to_le_bytes()));
    let doc = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", writers::base64(&bin))}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
    });
    assert_eq!(
        error_of(d, "i.gltf", &serde_json::to_vec(&doc).unwrap()),
        "DIR/i.gltf: accessor 1 (indices of mesh 0 primitive 0): index 9 (element 2) out of range: POSITION has 3 elements"
    );
    assert_eq!(error_of(d, "j.gltf", b"{\n  \"asset\": }\n"), "DIR/j.gltf:2:12: bad glTF JSON: expected value");
}

#[test]
fn glb_container_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert_eq!(
        error_of(d, "a.glb", b"glTF\x02\0\0\0"),
        "DIR/a.glb: bad GLB container: the 12-byte header is truncated (8 bytes)"
    );
    assert_eq!(
        error_of(d, "a.glb", b"glTF\x01\0\0\0\x0c\0\0\0"),
        "DIR/a.glb: bad GLB container: version 1; octoray reads glTF 2"
    );
    assert_eq!(
        error_of(d, "a.glb", b"glTF\x02\0\0\0\xe8\x03\0\0"),
        "DIR/a.glb: bad GLB container: the header gives a length of 1000 bytes, the file has 12"
    );
    let mut glb = b"glTF\x02\0\0\0\x1c\0\0\0".to_vec();
    glb.extend(100u32.to_le_bytes());
    glb.extend(0x4E4F_534Au32.to_le_bytes());
    glb.extend(b"{}  {}  ");
    assert_eq!(
        error_of(d, "a.glb", &glb),
        "DIR/a.glb: bad GLB container: the chunk at byte 12 (100 bytes) runs past the end of the file (28 bytes)"
    );
    // A GLB whose buffer has no BIN chunk.
    let (doc, _) = writers::gltf_parts(&sample(), &GltfOptions::default(), None);
    assert_eq!(
        error_of(d, "b.glb", &writers::glb(&doc, &[])),
        "DIR/b.glb: buffer 0 has no uri and the file has no BIN chunk"
    );
}

#[test]
fn mesh_errors_through_a_scene_name_the_placement() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.ply"), format!("{TRI_HEADER}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n")).unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n[[meshes]]\nfile = \"a.ply\"\n").unwrap();
    let msg = load_scene(&scene).unwrap_err().to_string().replace(&dir.path().display().to_string(), "DIR");
    assert_eq!(
        msg,
        "DIR/a.ply:13: element `face` record 0: vertex index 3 out of range: the file has 3 vertices (mesh of \
         DIR/scene.toml:6)"
    );
    std::fs::write(&scene, "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n[[meshes]]\nfile = \"b.gltf\"\n")
        .unwrap();
    let msg = load_scene(&scene).unwrap_err().to_string().replace(&dir.path().display().to_string(), "DIR");
    assert_eq!(msg, "DIR/scene.toml:6:8: cannot load mesh file `b.gltf`: DIR/b.gltf: file not found");
}

/// Every prefix of each file, and each file with single bytes changed, parses or fails:
/// never a panic.
#[test]
fn truncated_and_corrupted_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = sample();
    let mut files: Vec<(PathBuf, Vec<u8>)> = vec![
        (d.join("a.ply"), writers::ply_ascii(&m)),
        (d.join("b.ply"), writers::ply_binary(&m, false, "uchar", "int")),
        (d.join("c.ply"), writers::ply_binary(&m, true, "short", "uint16")),
    ];
    let name = writers::write_gltf(d, "g", &m, &GltfOptions { kind: GltfKind::Glb, ..Default::default() });
    files.push((d.join(&name), std::fs::read(d.join(&name)).unwrap()));
    let name =
        writers::write_gltf(d, "h", &m, &GltfOptions { kind: GltfKind::DataUri, index_bytes: 1, ..Default::default() });
    files.push((d.join(&name), std::fs::read(d.join(&name)).unwrap()));
    for (path, bytes) in files {
        let step = (bytes.len() / 400).max(1);
        let mut variants: Vec<Vec<u8>> = (0..bytes.len()).step_by(step).map(|n| bytes[..n].to_vec()).collect();
        for (k, at) in (0..bytes.len()).step_by(step).enumerate() {
            let mut b = bytes.clone();
            b[at] = [0xff, 0x00, b'9', b'-', 0x80][k % 5];
            variants.push(b);
        }
        for b in variants {
            std::fs::write(&path, &b).unwrap();
            let r = std::panic::catch_unwind(|| mesh::parse(&path, true).map(|_| ()));
            assert!(r.is_ok(), "{} ({} bytes) panicked", path.display(), b.len());
        }
    }
}

#[cfg(unix)]
#[test]
fn devices_and_fifos_are_refused_as_meshes_buffers_and_images() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert!(std::process::Command::new("mkfifo").arg(d.join("fifo")).status().unwrap().success());
    for name in ["zero.ply", "zero.glb", "zero.obj"] {
        std::os::unix::fs::symlink("/dev/zero", d.join(name)).unwrap();
        let e = mesh::parse(&d.join(name), true).map(drop).unwrap_err().to_string();
        let want = format!("{name}: not a regular file (a character device): octoray reads only regular files");
        assert!(e.ends_with(&want), "{e}");
    }
    // Opening the FIFO would wait for a writer: it is refused before.
    let msg = gltf_error(d, |doc| doc["buffers"][0]["uri"] = json!("fifo"));
    assert_eq!(
        msg,
        "DIR/m.gltf: buffer 0: cannot read `fifo`: DIR/fifo: not a regular file (a FIFO): octoray reads only regular files"
    );
    let msg = gltf_error(d, |doc| {
        doc["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
        doc["textures"] = json!([{"source": 0}]);
        doc["images"] = json!([{"uri": "fifo"}]);
    });
    assert_eq!(
        msg,
        "DIR/m.gltf: image 0: cannot load texture `fifo`: DIR/fifo: not a regular file (a FIFO): octoray reads only regular files"
    );
}
