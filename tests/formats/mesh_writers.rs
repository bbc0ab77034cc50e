//! One mesh written as OBJ, PLY (ASCII, binary little- and big-endian, any index types) and
//! glTF (.gltf with a .bin, a data URI, or .glb), for the mesh-format tests.

#![allow(dead_code)]

use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

/// Polygons over vertices that carry a position, a normal and a UV each.
#[derive(Clone)]
pub struct TestMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    pub faces: Vec<Vec<u32>>,
}

/// A bumpy 5×5 grid of quads and a pentagon beside it; UVs are multiples of 1/4, so glTF's
/// flipped v (1 − v) is exact.
pub fn sample() -> TestMesh {
    let mut m = TestMesh { positions: Vec::new(), normals: Vec::new(), uvs: Vec::new(), faces: Vec::new() };
    for j in 0..5 {
        for i in 0..5 {
            let (x, z) = (i as f32 * 0.5 - 1.0, j as f32 * 0.5 - 1.0);
            let y = 0.15 * ((i * 7 + j * 3) % 5) as f32;
            m.positions.push([x, y, z]);
            let n = [x * 0.3, 1.0, z * -0.2];
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            m.normals.push(n.map(|c| c / len));
            m.uvs.push([i as f32 / 4.0, j as f32 / 4.0]);
        }
    }
    for j in 0..4u32 {
        for i in 0..4u32 {
            let k = j * 5 + i;
            m.faces.push(vec![k, k + 5, k + 6, k + 1]);
        }
    }
    let base = m.positions.len() as u32;
    for k in 0..5 {
        let a = k as f32 * std::f32::consts::TAU / 5.0;
        m.positions.push([1.6 + 0.5 * a.cos(), 0.3, 0.5 * a.sin()]);
        m.normals.push([0.0, 1.0, 0.0]);
        m.uvs.push([0.25 * k as f32, 0.75]);
    }
    m.faces.push((base..base + 5).rev().collect());
    m
}

/// Fan triangulation, as OBJ polygons are triangulated.
pub fn fan(faces: &[Vec<u32>]) -> Vec<[u32; 3]> {
    let mut out = Vec::new();
    for f in faces {
        for k in 2..f.len() {
            out.push([f[0], f[k - 1], f[k]]);
        }
    }
    out
}

pub fn obj(m: &TestMesh, header: &str) -> String {
    let mut s = header.to_string();
    for p in &m.positions {
        writeln!(s, "v {} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for n in &m.normals {
        writeln!(s, "vn {} {} {}", n[0], n[1], n[2]).unwrap();
    }
    for t in &m.uvs {
        writeln!(s, "vt {} {}", t[0], t[1]).unwrap();
    }
    for f in &m.faces {
        let c: Vec<String> = f.iter().map(|i| format!("{0}/{0}/{0}", i + 1)).collect();
        writeln!(s, "f {}", c.join(" ")).unwrap();
    }
    s
}

/// The vertex and face elements' header lines (with properties octoray skips).
fn ply_header(m: &TestMesh, format: &str, count_ty: &str, index_ty: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment made by the octoray tests\nobj_info a test mesh\n\
         element vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n\
         property float nx\nproperty float ny\nproperty float nz\nproperty double s\nproperty double t\n\
         element edge 2\nproperty int vertex1\nproperty list uchar float weights\nproperty int vertex2\n\
         element face {}\nproperty uchar flags\nproperty list {count_ty} {index_ty} vertex_indices\n\
         property list ushort short extra\nend_header\n",
        m.positions.len(),
        m.faces.len()
    )
}

pub fn ply_ascii(m: &TestMesh) -> Vec<u8> {
    let mut s = ply_header(m, "ascii", "uchar", "int");
    for ((p, n), t) in m.positions.iter().zip(&m.normals).zip(&m.uvs) {
        writeln!(s, "{} {} {} 7 {} {} {} {} {}", p[0], p[1], p[2], n[0], n[1], n[2], t[0], t[1]).unwrap();
    }
    s.push_str("0 2 0.5 1.5 1\n\n3 0 2\n");
    for f in &m.faces {
        let idx: Vec<String> = f.iter().map(u32::to_string).collect();
        writeln!(s, "1 {} {} 2 -1 5", f.len(), idx.join(" ")).unwrap();
    }
    s.into_bytes()
}

/// The bytes of an integer of PLY type `ty`.
fn int_bytes(v: i64, ty: &str, be: bool) -> Vec<u8> {
    let mut b = match ty {
        "char" | "int8" => (v as i8).to_le_bytes().to_vec(),
        "uchar" | "uint8" => (v as u8).to_le_bytes().to_vec(),
        "short" | "int16" => (v as i16).to_le_bytes().to_vec(),
        "ushort" | "uint16" => (v as u16).to_le_bytes().to_vec(),
        "int" | "int32" => (v as i32).to_le_bytes().to_vec(),
        "uint" | "uint32" => (v as u32).to_le_bytes().to_vec(),
        _ => panic!("not an integer type: {ty}"),
    };
    if be {
        b.reverse();
    }
    b
}

pub fn ply_binary(m: &TestMesh, be: bool, count_ty: &str, index_ty: &str) -> Vec<u8> {
    let format = if be { "binary_big_endian" } else { "binary_little_endian" };
    let mut out = ply_header(m, format, count_ty, index_ty).into_bytes();
    let f32b = |x: f32| if be { x.to_be_bytes() } else { x.to_le_bytes() };
    let f64b = |x: f64| if be { x.to_be_bytes() } else { x.to_le_bytes() };
    for ((p, n), t) in m.positions.iter().zip(&m.normals).zip(&m.uvs) {
        for c in p {
            out.extend(f32b(*c));
        }
        out.push(7);
        for c in n {
            out.extend(f32b(*c));
        }
        out.extend(f64b(t[0] as f64));
        out.extend(f64b(t[1] as f64));
    }
    for (v1, w, v2) in [(0, vec![0.5f32, 1.5], 1), (3, vec![], 2)] {
        out.extend(int_bytes(v1, "int", be));
        out.push(w.len() as u8);
        for x in w {
            out.extend(f32b(x));
        }
        out.extend(int_bytes(v2, "int", be));
    }
    for f in &m.faces {
        out.push(1);
        out.extend(int_bytes(f.len() as i64, count_ty, be));
        for &i in f {
            out.extend(int_bytes(i as i64, index_ty, be));
        }
        out.extend(int_bytes(2, "ushort", be));
        out.extend(int_bytes(-1, "short", be));
        out.extend(int_bytes(5, "short", be));
    }
    out
}

/// How a glTF file holds its buffer.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum GltfKind {
    /// `NAME.gltf` and `NAME.bin`.
    External,
    /// `NAME.gltf` with a base64 data URI.
    DataUri,
    /// `NAME.glb`.
    Glb,
}

/// Index width of a glTF file: 1, 2 or 4 bytes, or 0 for no indices (unindexed triangles).
pub struct GltfOptions {
    pub kind: GltfKind,
    pub index_bytes: usize,
    /// Extra JSON merged into the root (materials, textures, images, ...).
    pub extra: Value,
    /// The mesh's primitive gets `"material": 0`.
    pub material: bool,
    /// Bytes appended to the buffer (an embedded image), and their buffer view index is
    /// `bufferViews.len()` of the mesh part (4 with indices, 3 without).
    pub appended: Vec<u8>,
}

impl Default for GltfOptions {
    fn default() -> Self {
        GltfOptions {
            kind: GltfKind::External,
            index_bytes: 4,
            extra: json!({}),
            material: false,
            appended: Vec::new(),
        }
    }
}

fn pad4(v: &mut Vec<u8>, with: u8) {
    while !v.len().is_multiple_of(4) {
        v.push(with);
    }
}

/// The glTF document (JSON) and its binary buffer for `m`; without indices the vertices are
/// unrolled, three per triangle.
pub fn gltf_parts(m: &TestMesh, o: &GltfOptions, bin_uri: Option<&str>) -> (Value, Vec<u8>) {
    let tris = fan(&m.faces);
    let corners: Vec<u32> = if o.index_bytes == 0 {
        tris.iter().flatten().copied().collect()
    } else {
        (0..m.positions.len() as u32).collect()
    };
    let mut bin = Vec::new();
    let mut views = Vec::new();
    let mut push_view = |bin: &mut Vec<u8>, data: Vec<u8>, target: Option<u32>| {
        pad4(bin, 0);
        let mut v = json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": data.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        bin.extend(data);
        views.push(v);
    };
    let pos: Vec<u8> = corners.iter().flat_map(|&i| m.positions[i as usize]).flat_map(f32::to_le_bytes).collect();
    let nrm: Vec<u8> = corners.iter().flat_map(|&i| m.normals[i as usize]).flat_map(f32::to_le_bytes).collect();
    let uv: Vec<u8> = corners
        .iter()
        .flat_map(|&i| {
            let [u, v] = m.uvs[i as usize];
            [u, 1.0 - v]
        })
        .flat_map(f32::to_le_bytes)
        .collect();
    push_view(&mut bin, pos, Some(34962));
    push_view(&mut bin, nrm, Some(34962));
    push_view(&mut bin, uv, Some(34962));
    let n = corners.len();
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for &i in &corners {
        for c in 0..3 {
            lo[c] = lo[c].min(m.positions[i as usize][c]);
            hi[c] = hi[c].max(m.positions[i as usize][c]);
        }
    }
    let mut accessors = vec![
        json!({"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi}),
        json!({"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"}),
        json!({"bufferView": 2, "componentType": 5126, "count": n, "type": "VEC2"}),
    ];
    let mut prim = json!({"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}});
    if o.index_bytes > 0 {
        let flat: Vec<u32> = tris.iter().flatten().copied().collect();
        let (bytes, ct): (Vec<u8>, u32) = match o.index_bytes {
            1 => (flat.iter().map(|&i| i as u8).collect(), 5121),
            2 => (flat.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(), 5123),
            _ => (flat.iter().flat_map(|&i| i.to_le_bytes()).collect(), 5125),
        };
        push_view(&mut bin, bytes, Some(34963));
        accessors.push(json!({"bufferView": 3, "componentType": ct, "count": flat.len(), "type": "SCALAR"}));
        prim["indices"] = json!(3);
    }
    if !o.appended.is_empty() {
        push_view(&mut bin, o.appended.clone(), None);
    }
    if o.material {
        prim["material"] = json!(0);
    }
    let mut buffer = json!({"byteLength": bin.len()});
    if let Some(uri) = bin_uri {
        buffer["uri"] = json!(uri);
    }
    let mut doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [prim]}],
        "buffers": [buffer],
        "bufferViews": views,
        "accessors": accessors,
    });
    if let (Value::Object(d), Value::Object(x)) = (&mut doc, &o.extra) {
        for (k, v) in x {
            d.insert(k.clone(), v.clone());
        }
    }
    (doc, bin)
}

pub fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A GLB container of a JSON document and a binary chunk.
pub fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
    glb_of_json(serde_json::to_vec(doc).unwrap(), bin)
}

/// A GLB container of JSON text (as it is) and a binary chunk.
pub fn glb_of_json(mut json: Vec<u8>, bin: &[u8]) -> Vec<u8> {
    pad4(&mut json, b' ');
    let mut bin = bin.to_vec();
    pad4(&mut bin, 0);
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(0x4E4F_534Au32.to_le_bytes());
    out.extend(json);
    if !bin.is_empty() {
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(0x004E_4942u32.to_le_bytes());
        out.extend(bin);
    }
    out
}

/// Writes `m` as `dir/NAME.gltf` (+ `NAME.bin`) or `dir/NAME.glb`; returns the file name.
pub fn write_gltf(dir: &Path, name: &str, m: &TestMesh, o: &GltfOptions) -> String {
    match o.kind {
        GltfKind::External => {
            let bin_name = format!("{name}.bin");
            let (doc, bin) = gltf_parts(m, o, Some(&bin_name));
            std::fs::write(dir.join(&bin_name), bin).unwrap();
            std::fs::write(dir.join(format!("{name}.gltf")), serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
            format!("{name}.gltf")
        }
        GltfKind::DataUri => {
            let (_, bin) = gltf_parts(m, o, None);
            let uri = format!("data:application/octet-stream;base64,{}", base64(&bin));
            let (doc, _) = gltf_parts(m, o, Some(&uri));
            std::fs::write(dir.join(format!("{name}.gltf")), serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
            format!("{name}.gltf")
        }
        GltfKind::Glb => {
            let (doc, bin) = gltf_parts(m, o, None);
            std::fs::write(dir.join(format!("{name}.glb")), glb(&doc, &bin)).unwrap();
            format!("{name}.glb")
        }
    }
}
