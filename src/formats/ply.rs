//! PLY meshes (Stanford polygon files): ASCII, binary little-endian and big-endian.
//!
//! The header is read here; the body by `ply_body` (binary bodies as one block, fixed-size
//! vertex records in parallel; ASCII bodies in parallel chunks of lines). What is used: the
//! `vertex` element's `x`, `y`, `z`, optional `nx`, `ny`, `nz` and texture coordinates (`s`/`t`,
//! `u`/`v`, `texture_u`/`texture_v` or `texture_s`/`texture_t`), and the `face` element's
//! `vertex_indices` (or `vertex_index`) list, fan-triangulated as OBJ polygons are. Every other
//! element and property is skipped. PLY has no materials.

use crate::formats::input::strip_bom;
use crate::formats::mesh::{self, Corners};
use crate::formats::{file_bytes, ply_body};
use crate::scene::{InputFile, Material, SceneBuilder};
use crate::{Error, Result};
use glam::{Affine3A, Vec2, Vec3};
use std::path::{Path, PathBuf};

/// A PLY scalar type (both the old names, `uchar`, and the sized ones, `uint8`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

const TYPE_NAMES: &str = "char, uchar, short, ushort, int, uint, float, double, int8, uint8, int16, uint16, int32, \
                          uint32, float32 or float64";

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    pub(crate) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    pub(crate) fn is_int(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The type's name as PLY 1.0 writes it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "char",
            Scalar::U8 => "uchar",
            Scalar::I16 => "short",
            Scalar::U16 => "ushort",
            Scalar::I32 => "int",
            Scalar::U32 => "uint",
            Scalar::F32 => "float",
            Scalar::F64 => "double",
        }
    }

    /// The range of an integer type.
    pub(crate) fn int_range(self) -> std::ops::RangeInclusive<i64> {
        match self {
            Scalar::I8 => i8::MIN as i64..=i8::MAX as i64,
            Scalar::U8 => 0..=u8::MAX as i64,
            Scalar::I16 => i16::MIN as i64..=i16::MAX as i64,
            Scalar::U16 => 0..=u16::MAX as i64,
            Scalar::I32 => i32::MIN as i64..=i32::MAX as i64,
            Scalar::U32 | Scalar::F32 | Scalar::F64 => 0..=u32::MAX as i64,
        }
    }

    /// An ASCII value of this type: an integer within the type's range, or a number (a float
    /// beyond f32's range is an error: octoray keeps 32-bit floats). The message names the
    /// value and the type.
    pub(crate) fn parse_ascii(self, w: &str) -> std::result::Result<f64, String> {
        if self.is_int() {
            let i: i64 = w.parse().map_err(|_| format!("`{w}` is not an integer (the type is {})", self.name()))?;
            if !self.int_range().contains(&i) {
                let (lo, hi) = (self.int_range().start().to_owned(), self.int_range().end().to_owned());
                return Err(format!("{i} is outside the range of {} ({lo} to {hi})", self.name()));
            }
            return Ok(i as f64);
        }
        let x: f64 = w.parse().map_err(|_| format!("`{w}` is not a number"))?;
        if x.is_finite() && (x as f32).is_infinite() {
            return Err(format!("{w} overflows a 32-bit float (at most ±3.4e38)"));
        }
        Ok(x)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
pub(crate) struct Property {
    pub name: String,
    pub kind: Kind,
}

#[derive(Clone, Debug)]
pub(crate) struct Element {
    pub name: String,
    pub count: usize,
    pub props: Vec<Property>,
}

impl Element {
    /// Index of the scalar property called `name`.
    fn scalar(&self, name: &str) -> Option<usize> {
        self.props.iter().position(|p| p.name == name && matches!(p.kind, Kind::Scalar(_)))
    }
    /// The size of a record if every property is a scalar.
    pub(crate) fn fixed_size(&self) -> Option<usize> {
        self.props.iter().map(|p| if let Kind::Scalar(s) = p.kind { Some(s.size()) } else { None }).sum()
    }
    /// The fewest bytes a binary record can take (lists empty).
    fn min_binary_size(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size(),
                Kind::List { count, .. } => count.size(),
            })
            .sum()
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

pub(crate) struct Header {
    pub encoding: Encoding,
    pub elements: Vec<Element>,
    /// Byte offset of the body and the number of header lines (the body's first line is one more).
    pub body_start: usize,
    pub header_lines: usize,
}

/// What the body reader extracts: the vertex element's property indices and the face list's.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Layout {
    pub vertex: usize,
    pub xyz: [usize; 3],
    pub normal: Option<[usize; 3]>,
    pub uv: Option<[usize; 2]>,
    /// (element, property) of the face element's index list.
    pub face: Option<(usize, usize)>,
}

/// A PLY file read and parsed, to be added to a scene any number of times ([`add_ply`]).
pub struct PlyFile {
    pub(crate) path: PathBuf,
    /// The file and the digest of its bytes.
    pub(crate) source: InputFile,
    pub(crate) positions: Vec<Vec3>,
    /// Empty, or one per position.
    pub(crate) normals: Vec<Vec3>,
    /// Empty, or one per position.
    pub(crate) uvs: Vec<Vec2>,
    pub(crate) tris: Vec<[u32; 3]>,
    pub(crate) has_faces: bool,
}

/// Reads and parses the PLY file at `path`. Errors name the file and the header line, body
/// line (ASCII) or byte offset (binary) at fault.
pub fn parse_ply(path: &Path) -> Result<PlyFile> {
    let bytes = file_bytes::map_file(path)?;
    let header = parse_header(&bytes, path)?;
    check_sizes(&header, bytes.len(), path)?;
    let layout = layout(&header, path)?;
    let body = ply_body::read_body(&bytes, &header, &layout, path)?;
    Ok(PlyFile {
        path: path.to_path_buf(),
        source: InputFile::of(path, &bytes),
        positions: body.positions,
        normals: body.normals,
        uvs: body.uvs,
        tris: body.tris,
        has_faces: layout.face.is_some(),
    })
}

/// Adds a parsed PLY file to `builder` (see [`mesh::add`]): every face uses `material`, or a
/// `Material::default()` added once.
impl PlyFile {
    /// What one placement adds to a scene: the file's triangles and vertices (none without
    /// faces).
    pub fn placed_size(&self) -> mesh::PlacedSize {
        if !self.has_faces {
            return mesh::PlacedSize::default();
        }
        let n = |v: usize| v as u64;
        mesh::PlacedSize {
            triangles: n(self.tris.len()),
            positions: n(self.positions.len()),
            normals: n(self.normals.len()),
            uvs: n(self.uvs.len()),
        }
    }
}

pub fn add_ply(ply: &PlyFile, builder: &mut SceneBuilder, transform: Affine3A, material: Option<u32>) -> Result<()> {
    builder.add_input(ply.source.clone());
    if !ply.has_faces {
        builder.warn(format!("{}: no `face` element: the mesh has no triangles", ply.path.display()));
        return Ok(());
    }
    mesh::reserve_placements(builder, &ply.path, "the mesh", ply.placed_size())?;
    let material = material.unwrap_or_else(|| builder.add_material(Material::default()));
    let base = mesh::add_vertices(builder, &ply.path, transform, &ply.positions, &ply.normals, &ply.uvs)?;
    let corners = |empty: bool| if empty { Corners::None } else { Corners::Positions };
    let (normals, uvs) = (corners(ply.normals.is_empty()), corners(ply.uvs.is_empty()));
    mesh::add_triangles(builder, base, &ply.tris, normals, uvs, material);
    Ok(())
}

/// Reads the header up to and including its `end_header` line. A UTF-8 byte-order mark before
/// the `ply` line is skipped (the header is text in every encoding, and an editor saving an
/// ASCII file may add one); byte offsets still count from the start of the file.
pub(crate) fn parse_header(bytes: &[u8], path: &Path) -> Result<Header> {
    let mut pos = bytes.len() - strip_bom(bytes).len();
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(len) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            let what = if line_no == 0 { "not a PLY file: no complete first line" } else { "no `end_header` line" };
            return Err(Error::at(path, line_no.max(1), None, format!("bad PLY header: {what}")));
        };
        line_no += 1;
        let raw = &bytes[pos..pos + len];
        pos += len + 1;
        let err = |msg: String| Error::at(path, line_no, None, format!("bad PLY header: {msg}"));
        let Ok(line) = std::str::from_utf8(raw) else {
            return Err(err("the line is not text".into()));
        };
        let mut words = line.split_ascii_whitespace();
        let head = words.next();
        if line_no == 1 {
            if line.trim_end() != "ply" {
                return Err(err("not a PLY file: the first line must be `ply`".into()));
            }
            continue;
        }
        match head {
            Some("comment" | "obj_info") | None => {}
            Some("format") => {
                let (Some(kind), Some(version), None) = (words.next(), words.next(), words.next()) else {
                    return Err(err("expected `format ascii|binary_little_endian|binary_big_endian 1.0`".into()));
                };
                if version != "1.0" {
                    return Err(err(format!("format version `{version}`: octoray reads PLY 1.0")));
                }
                encoding = Some(match kind {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::BinaryLe,
                    "binary_big_endian" => Encoding::BinaryBe,
                    other => {
                        return Err(err(format!(
                            "unknown format `{other}`: expected ascii, binary_little_endian or binary_big_endian"
                        )));
                    }
                });
            }
            Some("element") => {
                let (Some(name), Some(count), None) = (words.next(), words.next(), words.next()) else {
                    return Err(err("expected `element NAME COUNT`".into()));
                };
                let count: usize = count.parse().map_err(|_| {
                    err(format!("element `{name}` count `{count}` is not a non-negative integer that fits in memory"))
                })?;
                if elements.iter().any(|e| e.name == name) {
                    return Err(err(format!("a second element `{name}`: each element is declared once")));
                }
                elements.push(Element { name: name.to_string(), count, props: Vec::new() });
            }
            Some("property") => {
                let Some(element) = elements.last_mut() else {
                    return Err(err("`property` before any `element`".into()));
                };
                let ty = |name: &str| {
                    Scalar::parse(name)
                        .ok_or_else(|| err(format!("unknown property type `{name}`: expected {TYPE_NAMES}")))
                };
                let words: Vec<&str> = words.collect();
                let (kind, name) = match words.as_slice() {
                    ["list", count, item, name] => {
                        let count = ty(count)?;
                        if !count.is_int() {
                            return Err(err(format!(
                                "list `{name}` has a count of type `{}`: it must be an integer type",
                                words[1]
                            )));
                        }
                        (Kind::List { count, item: ty(item)? }, *name)
                    }
                    [t, name] if *t != "list" => (Kind::Scalar(ty(t)?), *name),
                    _ => {
                        return Err(err(
                            "expected `property TYPE NAME` or `property list COUNT_TYPE ITEM_TYPE NAME`".into()
                        ));
                    }
                };
                if element.props.iter().any(|p| p.name == name) {
                    return Err(err(format!("element `{}` has a second property `{name}`", element.name)));
                }
                element.props.push(Property { name: name.to_string(), kind });
            }
            Some("end_header") => {
                let Some(encoding) = encoding else {
                    return Err(err("`end_header` before any `format` line".into()));
                };
                return Ok(Header { encoding, elements, body_start: pos, header_lines: line_no });
            }
            Some(other) => return Err(err(format!("unknown header keyword `{other}`"))),
        }
    }
}

/// Finds the properties octoray reads.
fn layout(h: &Header, path: &Path) -> Result<Layout> {
    let Some(vertex) = h.elements.iter().position(|e| e.name == "vertex") else {
        return Err(Error::file(path, "bad PLY header: no `vertex` element"));
    };
    let v = &h.elements[vertex];
    let find3 = |names: [&str; 3]| -> Option<[usize; 3]> {
        Some([v.scalar(names[0])?, v.scalar(names[1])?, v.scalar(names[2])?])
    };
    let Some(xyz) = find3(["x", "y", "z"]) else {
        return Err(Error::file(path, "bad PLY header: element `vertex` needs scalar properties `x`, `y` and `z`"));
    };
    let normal = find3(["nx", "ny", "nz"]);
    let uv = [["s", "t"], ["u", "v"], ["texture_u", "texture_v"], ["texture_s", "texture_t"]]
        .iter()
        .find_map(|[a, b]| Some([v.scalar(a)?, v.scalar(b)?]));
    let face = match h.elements.iter().position(|e| e.name == "face") {
        None => None,
        Some(f) => {
            let e = &h.elements[f];
            let list = e.props.iter().position(|p| p.name == "vertex_indices" || p.name == "vertex_index");
            match list.map(|i| (i, e.props[i].kind)) {
                Some((i, Kind::List { item, .. })) if item.is_int() => Some((f, i)),
                Some((i, _)) => {
                    return Err(Error::file(
                        path,
                        format!("bad PLY header: `{}` of element `face` must be a list of integers", e.props[i].name),
                    ));
                }
                None => {
                    return Err(Error::file(
                        path,
                        "bad PLY header: element `face` has no `vertex_indices` (or `vertex_index`) list",
                    ));
                }
            }
        }
    };
    if h.elements[vertex].count >= u32::MAX as usize {
        return Err(Error::file(path, "bad PLY header: more vertices than octoray can index (4294967294)"));
    }
    Ok(Layout { vertex, xyz, normal, uv, face })
}

/// Checks the sizes the header announces against the body's length before anything is
/// allocated for them: each binary record takes at least its scalars and list counts, each
/// ASCII value at least one character and one separator.
fn check_sizes(h: &Header, file_len: usize, path: &Path) -> Result<()> {
    let body = file_len - h.body_start;
    let mut need: usize = 0;
    for e in &h.elements {
        let per = match h.encoding {
            Encoding::Ascii => 2 * e.props.len(),
            _ => e.min_binary_size(),
        };
        let bytes = e.count.checked_mul(per).and_then(|b| b.checked_add(need));
        match bytes {
            Some(b) if b <= body => need = b,
            _ => {
                return Err(Error::file(
                    path,
                    format!(
                        "element `{}` announces {} records of at least {per} bytes each, more than the {body} bytes \
                         of the body can hold (after {need} bytes of the elements before it)",
                        e.name, e.count
                    ),
                ));
            }
        }
    }
    Ok(())
}
