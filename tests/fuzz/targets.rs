//! The parsers under fuzzing (and the merge of partial files): one [`Target`] a line in
//! [`TARGETS`]. A new format is one more
//! line: its name, the extension of its files, its loader, and the words its mutations may
//! insert; its seeds are the files of that extension under scenes/ and in
//! tests/fuzz/corpus/NAME/.

use super::mutate::Kind;
use glam::{Affine3A, Vec3};
use octoray::formats::{mesh, nff, texture_io, toml_scene};
use octoray::scene::{Camera, Lens, SceneBuilder, TextureMode};
use std::path::Path;

pub struct Target {
    /// Names the corpus and regression folders (tests/fuzz/corpus/NAME, .../regressions/NAME).
    pub name: &'static str,
    /// Extension of the fuzzed file (`case.EXT` in the case folder).
    pub ext: &'static str,
    /// Extensions of the seed files under scenes/.
    pub seed_exts: &'static [&'static str],
    /// Line and token mutations (text), byte mutations (images), both (PLY), or mostly ones
    /// that keep JSON well-formed (glTF).
    pub mutations: Kind,
    /// Words of the format that mutations insert (numbers come from `mutate::NUMBERS`).
    pub words: &'static [&'static str],
    /// Loads the file at the path as octoray would.
    pub load: fn(&Path) -> octoray::Result<()>,
    /// Files written beside every case (name, contents).
    pub companions: &'static [(&'static str, &'static [u8])],
    /// Most bytes a case may allocate, given its size.
    pub memory_limit: fn(usize) -> usize,
    /// Cases of a CI run (`cargo test`: about a minute for all targets on 2 cores).
    pub ci_cases: u32,
}

/// Text formats: the documented multiple of the input (at most 4 times) with room for the
/// meshes and textures a scene names (scenes/ has a 2104-triangle mesh and 512×512 textures).
fn text_memory(len: usize) -> usize {
    (256 << 20) + 16 * len
}

/// Textures: the largest texture's decode buffer and texels (8192×8192 at 8 + 12 bytes a
/// pixel) and the decoder's own buffers.
fn texture_memory(_: usize) -> usize {
    (8192 * 8192 * 20) + (128 << 20)
}

const CAMERA: Camera =
    Camera { eye: Vec3::Z, look_at: Vec3::ZERO, up: Vec3::Y, vfov_deg: 45.0, width: 8, height: 8, lens: Lens::PINHOLE };

fn load_toml(p: &Path) -> octoray::Result<()> {
    toml_scene::load(p).map(drop)
}

fn load_nff(p: &Path) -> octoray::Result<()> {
    nff::load(p).map(drop)
}

/// A mesh file (any format `mesh` reads) parsed with its materials and added to a scene.
fn load_mesh(p: &Path) -> octoray::Result<()> {
    let file = mesh::parse(p, mesh::has_materials(p))?;
    mesh::add(&file, &mut SceneBuilder::new(p, CAMERA), Affine3A::IDENTITY, None)
}

/// The MTL file is read through the OBJ that names it (the `mtl_host.obj` companion).
fn load_mtl(p: &Path) -> octoray::Result<()> {
    load_mesh(&p.with_file_name("mtl_host.obj"))
}

fn load_texture(p: &Path) -> octoray::Result<()> {
    texture_io::load_texture(p, "t", TextureMode::Modulate).map(drop)
}

/// A partial file read whole: header, body and checksum.
fn load_partial(p: &Path) -> octoray::Result<()> {
    octoray::distributed::partial::read_partial(p).map(drop)
}

/// The case merged with the top half of its frame (the `top.partial` companion), into the
/// whole frame and into a bigger part. A gap is an error about the parts together, which
/// names none of them (`merge: the parts leave a gap ...`): it is the case's.
fn load_merge(p: &Path) -> octoray::Result<()> {
    let parts = [p.with_file_name("top.partial"), p.to_path_buf()];
    for whole in [true, false] {
        octoray::distributed::merge::merge(&parts, whole)
            .map_err(|e| if e.file.is_none() && e.msg.starts_with("merge: ") { e.in_file(p) } else { e })?;
    }
    Ok(())
}

const TOML_WORDS: &[&str] = &[
    "[camera]",
    "[render]",
    "[world]",
    "[[lights]]",
    "[[spheres]]",
    "[[triangles]]",
    "[[meshes]]",
    "[textures.t]",
    "[materials.m]",
    "[materials.m.gloss]",
    "[lights.x]",
    "camera",
    "eye",
    "look_at",
    "up",
    "fov",
    "width",
    "height",
    "shutter",
    "velocity",
    "aa",
    "max_depth",
    "cutoff",
    "seed",
    "background",
    "ambient",
    "file",
    "mode",
    "blend_color",
    "color",
    "diffuse",
    "specular",
    "shininess",
    "reflectivity",
    "transmission",
    "ior",
    "gloss",
    "radius",
    "samples",
    "texture",
    "type",
    "position",
    "center",
    "material",
    "vertices",
    "normals",
    "uvs",
    "scale",
    "rotate",
    "translate",
    "=",
    "[",
    "]",
    "{",
    "}",
    ",",
    ".",
    "\"",
    "'",
    "\"\"\"",
    "#",
    "\"point\"",
    "\"sphere\"",
    "\"blend\"",
    "\"modulate\"",
    "\"m\"",
    "\"t\"",
    "true",
    "1979-05-27T07:32:00Z",
    "[]",
    "[0, 0, 0]",
    "[[0, 0, 0], [1, 0, 0], [0, 1, 0]]",
    "{ radius = 1, samples = 2 }",
    "\"meshes/column.obj\"",
    "\"textures/checker.png\"",
    "\"checker.png\"",
    "\"fuzz.obj\"",
    "\"missing.png\"",
    "\"/dev/zero\"",
    "\"/dev/urandom\"",
    "\".\"",
    "\"\"",
    "\"\\u0000\"",
    "lights = [{ type = \"point\", position = [0, 1, 0] }]",
];

const NFF_WORDS: &[&str] = &[
    "v",
    "b",
    "l",
    "f",
    "c",
    "s",
    "p",
    "pp",
    "from",
    "at",
    "up",
    "angle",
    "hither",
    "resolution",
    "#",
    "3",
    "4",
    "100",
];

const OBJ_WORDS: &[&str] = &[
    "v",
    "vt",
    "vn",
    "f",
    "l",
    "p",
    "o",
    "g",
    "s",
    "mtllib",
    "usemtl",
    "a",
    "fuzz.mtl",
    "missing.mtl",
    "/dev/zero",
    "1/1/1",
    "1//1",
    "1/1",
    "-1",
    "-1/-1/-1",
    "2/",
    "/1",
    "1/2/3/4",
    "0/0/0",
    "-99999",
    "4294967297",
];

const MTL_WORDS: &[&str] = &[
    "newmtl",
    "Ka",
    "Kd",
    "Ks",
    "Ke",
    "Tf",
    "Ns",
    "Ni",
    "d",
    "Tr",
    "illum",
    "map_Kd",
    "map_Ka",
    "map_Ks",
    "bump",
    "a",
    "b",
    "spectral",
    "xyz",
    "-s",
    "-o",
    "checker.png",
    "missing.png",
    "/dev/zero",
    "textures",
    "case.mtl",
];

const PLY_WORDS: &[&str] = &[
    "ply",
    "format",
    "ascii",
    "binary_little_endian",
    "binary_big_endian",
    "1.0",
    "comment",
    "obj_info",
    "element",
    "property",
    "list",
    "end_header",
    "vertex",
    "face",
    "edge",
    "char",
    "uchar",
    "short",
    "ushort",
    "int",
    "uint",
    "float",
    "double",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "float32",
    "float64",
    "x",
    "y",
    "z",
    "nx",
    "ny",
    "nz",
    "s",
    "t",
    "u",
    "v",
    "texture_u",
    "texture_v",
    "vertex_indices",
    "vertex_index",
    "3",
    "4",
    "255",
    "256",
    "65535",
    "2147483647",
];

/// JSON keys and values of glTF (with the quotes and colons the seeds write them with), and
/// JSON's own tokens.
const GLTF_WORDS: &[&str] = &[
    "\"asset\":",
    "\"version\":",
    "\"2.0\"",
    "\"1.0\"",
    "\"scene\":",
    "\"scenes\":",
    "\"nodes\":",
    "\"mesh\":",
    "\"children\":",
    "\"matrix\":",
    "\"translation\":",
    "\"rotation\":",
    "\"scale\":",
    "\"meshes\":",
    "\"primitives\":",
    "\"attributes\":",
    "\"POSITION\":",
    "\"NORMAL\":",
    "\"TEXCOORD_0\":",
    "\"TEXCOORD_1\":",
    "\"indices\":",
    "\"material\":",
    "\"mode\":",
    "\"buffers\":",
    "\"buffer\":",
    "\"byteLength\":",
    "\"byteOffset\":",
    "\"byteStride\":",
    "\"uri\":",
    "\"bufferViews\":",
    "\"bufferView\":",
    "\"accessors\":",
    "\"componentType\":",
    "\"normalized\":",
    "\"count\":",
    "\"type\":",
    "\"min\":",
    "\"max\":",
    "\"sparse\":",
    "\"materials\":",
    "\"pbrMetallicRoughness\":",
    "\"baseColorFactor\":",
    "\"baseColorTexture\":",
    "\"index\":",
    "\"texCoord\":",
    "\"textures\":",
    "\"source\":",
    "\"images\":",
    "\"mimeType\":",
    "\"extensionsUsed\":",
    "\"extensionsRequired\":",
    "\"SCALAR\"",
    "\"VEC2\"",
    "\"VEC3\"",
    "\"VEC4\"",
    "\"MAT4\"",
    "\"image/png\"",
    "\"image/jpeg\"",
    "\"fuzz.bin\"",
    "\"checker.png\"",
    "\"missing.bin\"",
    "\"/dev/zero\"",
    "\"case.gltf\"",
    "\"a%20b.bin\"",
    "\"http://example.com/a.bin\"",
    "\"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA\"",
    "\"data:image/png;base64,iVBORw0KGgo=\"",
    "\"data:,x\"",
    "5120",
    "5121",
    "5122",
    "5123",
    "5125",
    "5126",
    "34962",
    "34963",
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "null",
    "true",
    "false",
    "\"\"",
    "[]",
    "{}",
    "[0, 0, 0]",
    "[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0]",
];

/// Companions: an MTL file for OBJ seeds that name `fuzz.mtl`, an OBJ for TOML seeds that name
/// `fuzz.obj`, and the OBJ that reads the fuzzed MTL file.
const MESH_COMPANIONS: &[(&str, &[u8])] = &[
    ("fuzz.mtl", b"newmtl a\nKa 0.1 0.1 0.1\nKd 0.5\nKs 1 1 1\nNs 20\nmap_Kd checker.png\nnewmtl b\nKd 1 0 0\n"),
    ("fuzz.obj", b"mtllib fuzz.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"),
    (
        "mtl_host.obj",
        b"mtllib case.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n\
         usemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 2 4 3\nusemtl grey\nf 1 2 4\nusemtl marble\nf 1 3 4\n",
    ),
];

/// The external buffer of the .gltf seeds (`"uri": "fuzz.bin"`).
const GLTF_COMPANIONS: &[(&str, &[u8])] = &[("fuzz.bin", include_bytes!("companions/fuzz.bin"))];

/// JSON keys and values of a partial file's header.
const PARTIAL_WORDS: &[&str] = &[
    "\"aa\":",
    "\"fingerprint\":",
    "\"image\":",
    "\"inputs\":",
    "\"job\":",
    "\"octoray\":",
    "\"region\":",
    "\"samples\":",
    "\"settings\":",
    "\"bytes\":",
    "\"digest\":",
    "\"name\":",
    "\"width\"",
    "\"height\"",
    "\"sampling_version\"",
    "\"1/3 rows\"",
    "\"\"",
    "null",
    "[]",
    "{}",
    "[0, 0, 8, 6]",
    "[0, 4]",
    "[8, 6]",
];

/// The top half of the merge target's frame (rows 0..3 of 8×6, aa 2).
const MERGE_COMPANIONS: &[(&str, &[u8])] = &[("top.partial", include_bytes!("companions/top.partial"))];

/// Every parser. One line each.
#[rustfmt::skip]
pub const TARGETS: &[Target] = &[
    Target { name: "toml", ext: "toml", seed_exts: &["toml"], mutations: Kind::Text, words: TOML_WORDS, load: load_toml, companions: MESH_COMPANIONS, memory_limit: text_memory, ci_cases: 2500 },
    Target { name: "nff", ext: "nff", seed_exts: &["nff"], mutations: Kind::Text, words: NFF_WORDS, load: load_nff, companions: &[], memory_limit: text_memory, ci_cases: 2000 },
    Target { name: "obj", ext: "obj", seed_exts: &["obj"], mutations: Kind::Text, words: OBJ_WORDS, load: load_mesh, companions: MESH_COMPANIONS, memory_limit: text_memory, ci_cases: 2000 },
    Target { name: "mtl", ext: "mtl", seed_exts: &["mtl"], mutations: Kind::Text, words: MTL_WORDS, load: load_mtl, companions: MESH_COMPANIONS, memory_limit: text_memory, ci_cases: 2000 },
    Target { name: "texture", ext: "png", seed_exts: &["png", "jpg", "jpeg"], mutations: Kind::Binary, words: &[], load: load_texture, companions: &[], memory_limit: texture_memory, ci_cases: 2000 },
    Target { name: "ply", ext: "ply", seed_exts: &["ply"], mutations: Kind::Mixed, words: PLY_WORDS, load: load_mesh, companions: &[], memory_limit: text_memory, ci_cases: 3000 },
    Target { name: "gltf", ext: "gltf", seed_exts: &["gltf"], mutations: Kind::Json, words: GLTF_WORDS, load: load_mesh, companions: GLTF_COMPANIONS, memory_limit: text_memory, ci_cases: 3000 },
    Target { name: "glb", ext: "glb", seed_exts: &["glb"], mutations: Kind::Glb, words: GLTF_WORDS, load: load_mesh, companions: &[], memory_limit: text_memory, ci_cases: 3000 },
    Target { name: "partial", ext: "partial", seed_exts: &["partial"], mutations: Kind::Partial, words: PARTIAL_WORDS, load: load_partial, companions: &[], memory_limit: text_memory, ci_cases: 2000 },
    Target { name: "merge", ext: "partial", seed_exts: &[], mutations: Kind::Partial, words: PARTIAL_WORDS, load: load_merge, companions: MERGE_COMPANIONS, memory_limit: text_memory, ci_cases: 2000 },
];

impl Target {
    /// The seed inputs: files of the target's extensions under scenes/ (recursively) and in
    /// tests/fuzz/corpus/NAME/, in name order, each content once (scenes/bench/ holds copies).
    pub fn seeds(&self) -> Vec<Vec<u8>> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut files = Vec::new();
        collect(&root.join("scenes"), self.seed_exts, &mut files);
        let corpus = root.join("tests/fuzz/corpus").join(self.name);
        if let Ok(entries) = std::fs::read_dir(&corpus) {
            files.extend(entries.flatten().map(|e| e.path()).filter(|p| p.is_file()));
        }
        files.sort();
        let mut seeds: Vec<Vec<u8>> = Vec::new();
        for f in &files {
            let bytes = std::fs::read(f).expect("a seed file");
            if !seeds.contains(&bytes) {
                seeds.push(bytes);
            }
        }
        seeds
    }
}

fn collect(dir: &Path, exts: &[&str], out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, exts, out);
        } else if p.extension().and_then(|x| x.to_str()).is_some_and(|x| exts.contains(&x)) {
            out.push(p);
        }
    }
}
