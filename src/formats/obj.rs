//! Wavefront OBJ meshes with MTL materials, through tobj.
//!
//! tobj does the parsing and triangulation; this module checks what tobj cannot report with
//! a line number (face indices out of range, non-finite numbers) in a pre-scan of the text,
//! maps MTL materials to octoray materials and flattens the meshes, transformed, into the
//! scene's vertex pool.

use crate::formats::{read_text, texture_io::read_texels};
use crate::scene::{InputFile, Material, NO_INDEX, SceneBuilder, TextureMode, Triangle};
use crate::{Error, Result};
use glam::{Affine3A, Vec2, Vec3, Vec3A};
use std::cell::RefCell;
use std::collections::HashMap;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};

/// An OBJ file read, checked and parsed once (with its MTL files when `read_mtl`), to be added
/// to a scene any number of times ([`add_obj`]): a scene placing one mesh six times parses it
/// once.
pub struct ObjFile {
    path: PathBuf,
    /// The OBJ file and the digest of its bytes (its MTL files' are made when it is added).
    source: InputFile,
    models: Vec<tobj::Model>,
    materials: Vec<tobj::Material>,
    mtl_files: Vec<(PathBuf, String)>,
}

/// Reads, checks and parses the OBJ file at `path` (and, with `read_mtl`, the MTL files it
/// names); errors name the file and line.
pub fn parse_obj(path: &Path, read_mtl: bool) -> Result<ObjFile> {
    let src = read_text(path)?;
    let scan = prescan(&src, path)?;
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();

    // tobj asks for each `mtllib`; it is read here so that its errors name the file.
    let mtl_error: RefCell<Option<Error>> = RefCell::new(None);
    let mtl_files: RefCell<Vec<(PathBuf, String)>> = RefCell::new(Vec::new());
    let loader = |name: &Path| {
        let full = dir.join(name);
        if !read_mtl {
            return Err(tobj::LoadError::OpenFileFailed);
        }
        let fail = |e: Error| {
            let mut slot = mtl_error.borrow_mut();
            if slot.is_none() {
                *slot = Some(e);
            }
            Err(tobj::LoadError::OpenFileFailed)
        };
        let text = match read_text(&full) {
            Ok(t) => t,
            Err(e) => {
                let (line, col) = scan.mtllib_line(name);
                return fail(Error::at(
                    path,
                    line,
                    Some(col),
                    format!("cannot read material library `{}`: {e}", name.display()),
                ));
            }
        };
        let mut reader = LineCounter::new(text.as_bytes());
        match tobj::load_mtl_buf(&mut reader) {
            Ok(r) => {
                mtl_files.borrow_mut().push((full, text.clone()));
                Ok(r)
            }
            Err(e) => fail(Error::at(&full, reader.line(), None, format!("bad MTL statement: {e}"))),
        }
    };

    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let mut reader = LineCounter::new(src.as_bytes());
    let (models, materials) = tobj::load_obj_buf(&mut reader, &opts, loader)
        .map_err(|e| Error::at(path, reader.line(), None, format!("bad OBJ statement: {e}")))?;
    if let Some(e) = mtl_error.into_inner() {
        return Err(e);
    }
    let materials = if read_mtl { materials.unwrap_or_default() } else { Vec::new() };
    let source = InputFile::of(path, src.as_bytes());
    Ok(ObjFile { path: path.to_path_buf(), source, models, materials, mtl_files: mtl_files.into_inner() })
}

/// Adds a parsed OBJ file to `builder`, every position transformed by `transform` and every
/// normal by its inverse transpose (renormalised). With `material`, every face uses that
/// material; without it, faces use their MTL materials (Ka, Kd, Ks, Ns, map_Kd), added again
/// for each placement as loading the file again would, and faces without one use a
/// `Material::default()` added once.
pub fn add_obj(obj: &ObjFile, builder: &mut SceneBuilder, transform: Affine3A, material: Option<u32>) -> Result<()> {
    let (path, models, mtl_files) = (obj.path.as_path(), &obj.models, &obj.mtl_files);
    builder.add_input(obj.source.clone());
    for (p, text) in mtl_files {
        builder.add_input(InputFile::of(p, text.as_bytes()));
    }
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();

    // MTL material i -> scene material, added on first use.
    let mtl_materials: &[tobj::Material] = if material.is_none() { &obj.materials } else { &[] };
    let mut mapped: Vec<Option<u32>> = vec![None; mtl_materials.len()];
    let mut textures: HashMap<PathBuf, u32> = HashMap::new();
    let mut default_material: Option<u32> = None;

    let normal_matrix = transform.matrix3.inverse().transpose();

    for model in models {
        let mesh = &model.mesh;
        let mat = match (material, mesh.material_id) {
            (Some(m), _) => m,
            (None, Some(id)) if id < mtl_materials.len() => match mapped[id] {
                Some(m) => m,
                None => {
                    let m = map_material(&mtl_materials[id], mtl_files, &dir, builder, &mut textures)?;
                    mapped[id] = Some(m);
                    m
                }
            },
            (None, _) => *default_material.get_or_insert_with(|| builder.add_material(Material::default())),
        };

        let nverts = mesh.positions.len() / 3;
        let has_normals = !mesh.normals.is_empty() && mesh.normals.len() == mesh.positions.len();
        let has_uvs = !mesh.texcoords.is_empty() && mesh.texcoords.len() / 2 == nverts;
        if !mesh.normals.is_empty() && !has_normals {
            builder.warn(format!(
                "{}: object `{}` gives normals for some faces only; its vertex normals are ignored",
                path.display(),
                model.name
            ));
        }
        if !mesh.texcoords.is_empty() && !has_uvs {
            builder.warn(format!(
                "{}: object `{}` gives texture coordinates for some faces only; they are ignored",
                path.display(),
                model.name
            ));
        }

        let mut p_index = Vec::with_capacity(nverts);
        for p in mesh.positions.chunks_exact(3) {
            let q = transform.transform_point3(Vec3::new(p[0], p[1], p[2]));
            if !q.is_finite() {
                return Err(Error::file(
                    path,
                    format!("vertex ({}, {}, {}) is not finite after the mesh transform", p[0], p[1], p[2]),
                ));
            }
            p_index.push(builder.add_position(q));
        }
        let n_index: Vec<u32> = if has_normals {
            mesh.normals
                .chunks_exact(3)
                .map(|n| {
                    let m = Vec3::from(normal_matrix * Vec3A::new(n[0], n[1], n[2]));
                    builder.add_normal(normalize_or_keep_zero(m))
                })
                .collect()
        } else {
            Vec::new()
        };
        let uv_index: Vec<u32> = if has_uvs {
            mesh.texcoords.chunks_exact(2).map(|t| builder.add_uv(Vec2::new(t[0], t[1]))).collect()
        } else {
            Vec::new()
        };

        for tri in mesh.indices.chunks_exact(3) {
            let i = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
            if i.iter().any(|&k| k >= nverts) {
                // The pre-scan rules this out; tobj reporting it anyway is still not a panic.
                return Err(Error::file(path, "face index out of range"));
            }
            let t = Triangle {
                p: i.map(|k| p_index[k]),
                n: if has_normals { i.map(|k| n_index[k]) } else { [NO_INDEX; 3] },
                uv: if has_uvs { i.map(|k| uv_index[k]) } else { [NO_INDEX; 3] },
                material: mat,
            };
            builder.add_triangle(t);
        }
    }
    Ok(())
}

/// `v / |v|`, or zero where `v` has no usable length (the renderer then falls back to the
/// geometric normal); never NaN.
fn normalize_or_keep_zero(v: Vec3) -> Vec3 {
    let len = v.length();
    if len > 0.0 && len.is_finite() {
        let n = v / len;
        if n.is_finite() {
            return n;
        }
    }
    Vec3::ZERO
}

fn map_material(
    m: &tobj::Material,
    mtl_files: &[(PathBuf, String)],
    obj_dir: &Path,
    builder: &mut SceneBuilder,
    textures: &mut HashMap<PathBuf, u32>,
) -> Result<u32> {
    let d = Material::default();
    let v = |c: Option<[f32; 3]>, dflt: Vec3| c.map(Vec3::from_array).unwrap_or(dflt);
    let mut mat = Material {
        name: m.name.clone(),
        ambient: v(m.ambient, d.ambient),
        diffuse: v(m.diffuse, d.diffuse),
        specular: v(m.specular, d.specular),
        shininess: m.shininess.unwrap_or(d.shininess),
        ..d
    };
    for (what, x) in [("Ka", mat.ambient), ("Kd", mat.diffuse), ("Ks", mat.specular)] {
        if !x.is_finite() {
            return Err(mtl_error(mtl_files, &m.name, what, format!("{what} of material `{}` is not finite", m.name)));
        }
    }
    if !mat.shininess.is_finite() || mat.shininess < 0.0 {
        return Err(mtl_error(
            mtl_files,
            &m.name,
            "Ns",
            format!("Ns of material `{}` must be a finite number >= 0, found {}", m.name, mat.shininess),
        ));
    }
    if let Some(tex) = &m.diffuse_texture {
        // Options (`-s 1 1 1 file.png`) come before the file name.
        let file = if tex.starts_with('-') { tex.split_whitespace().last().unwrap_or(tex) } else { tex.as_str() };
        let (mtl_path, _) = find_material_file(mtl_files, &m.name);
        let base = mtl_path.and_then(|p| p.parent()).unwrap_or(obj_dir);
        let full = base.join(file);
        let index = match textures.get(&full) {
            Some(&i) => i,
            None => {
                let t = read_texels(&full).map_err(|e| {
                    mtl_error(mtl_files, &m.name, "map_Kd", format!("cannot load texture `{file}`: {e}"))
                })?;
                builder.add_input(t.source.clone());
                let i = builder.add_texture(t.into_texture(file, TextureMode::Modulate));
                textures.insert(full, i);
                i
            }
        };
        mat.texture = Some(index);
    }
    Ok(builder.add_material(mat))
}

/// The MTL file (and its text) that defines material `name`.
fn find_material_file<'a>(mtl_files: &'a [(PathBuf, String)], name: &str) -> (Option<&'a Path>, Option<&'a str>) {
    for (p, text) in mtl_files {
        if text.lines().any(|l| is_newmtl(l, name)) {
            return (Some(p.as_path()), Some(text.as_str()));
        }
    }
    (None, None)
}

fn is_newmtl(line: &str, name: &str) -> bool {
    let mut w = line.split_whitespace();
    w.next() == Some("newmtl") && line.trim_start()["newmtl".len()..].trim() == name
}

/// An error about statement `key` of MTL material `name`, at its line where it can be found.
fn mtl_error(mtl_files: &[(PathBuf, String)], name: &str, key: &str, msg: String) -> Error {
    let (Some(path), Some(text)) = find_material_file(mtl_files, name) else {
        return Error::msg(msg);
    };
    let mut in_material = false;
    let mut newmtl_line = 1;
    for (i, line) in text.lines().enumerate() {
        if line.split_whitespace().next() == Some("newmtl") {
            in_material = is_newmtl(line, name);
            if in_material {
                newmtl_line = i + 1;
            }
        } else if in_material && line.split_whitespace().next() == Some(key) {
            return Error::at(path, i + 1, None, msg);
        }
    }
    Error::at(path, newmtl_line, None, msg)
}

/// What the pre-scan learnt besides the errors it reports.
struct Scan {
    /// (line, column, name) of every `mtllib` statement.
    mtllibs: Vec<(usize, usize, String)>,
}

impl Scan {
    fn mtllib_line(&self, name: &Path) -> (usize, usize) {
        let name = name.to_string_lossy();
        self.mtllibs
            .iter()
            .find(|(_, _, n)| n.split_whitespace().any(|w| w == name) || *n == name)
            .or(self.mtllibs.first())
            .map_or((1, 1), |(l, c, _)| (*l, *c))
    }
}

/// Checks every face index against the vertex data (positive indices against the whole
/// file, as tobj resolves them; negative ones against what precedes the face) and every
/// v/vt/vn number for finiteness, reporting the line and column of the first bad one.
fn prescan(src: &str, path: &Path) -> Result<Scan> {
    let mut total = [0usize; 3]; // v, vt, vn
    for line in src.lines() {
        match line.split_whitespace().next() {
            Some("v") => total[0] += 1,
            Some("vt") => total[1] += 1,
            Some("vn") => total[2] += 1,
            _ => {}
        }
    }
    let mut seen = [0usize; 3];
    let mut mtllibs = Vec::new();
    const WHAT: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    const KEY: [&str; 3] = ["v", "vt", "vn"];
    for (ln, line) in src.lines().enumerate() {
        let ln = ln + 1;
        let col_of = |word: &str| line[..word.as_ptr() as usize - line.as_ptr() as usize].chars().count() + 1;
        let mut words = line.split_whitespace();
        let Some(head) = words.next() else { continue };
        match head {
            "v" | "vt" | "vn" => {
                let k = KEY.iter().position(|&h| h == head).unwrap_or(0);
                seen[k] += 1;
                for w in words {
                    if may_be_non_finite(w) && w.parse::<f32>().is_ok_and(|x| !x.is_finite()) {
                        return Err(Error::at(
                            path,
                            ln,
                            Some(col_of(w)),
                            format!("{} component `{w}` is not a finite number", WHAT[k]),
                        ));
                    }
                }
            }
            "mtllib" => {
                let rest = line.trim_start()["mtllib".len()..].trim();
                mtllibs.push((ln, col_of(head), rest.to_string()));
            }
            "f" | "l" | "p" => {
                for w in words {
                    for (k, part) in w.split('/').enumerate().take(3) {
                        if part.is_empty() && k > 0 {
                            continue;
                        }
                        let bad = |msg: String| Err(Error::at(path, ln, Some(col_of(w)), msg));
                        let Ok(i) = part.parse::<i64>() else {
                            return bad(format!("bad face vertex `{w}`: expected v, v/vt, v//vn or v/vt/vn indices"));
                        };
                        let ok = if i > 0 {
                            (i as u64) <= total[k] as u64
                        } else {
                            i != 0 && i.unsigned_abs() <= seen[k] as u64
                        };
                        if !ok {
                            let n = if i > 0 { total[k] } else { seen[k] };
                            let s = if n == 1 { "" } else { "s" };
                            let key = KEY[k];
                            let why = if i > 0 {
                                format!("the file has {n} `{key}` line{s}")
                            } else {
                                format!("{n} `{key}` line{s} precede this face")
                            };
                            return bad(format!("face {} index {i} out of range in `{w}`: {why}", WHAT[k]));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(Scan { mtllibs })
}

/// Whether `word` could parse as an infinite or NaN f32: only with a letter (`inf`, `NaN`, an
/// exponent) or with 39 characters or more (a decimal that overflows). Plain decimals, nearly
/// every OBJ number, skip the parse: it was half the cost of reading cols238's mesh.
fn may_be_non_finite(word: &str) -> bool {
    word.len() >= 39 || !word.bytes().all(|b| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.'))
}

/// A reader over a text that knows which line its consumer has read up to: tobj stops at the
/// statement it fails on, so this gives that statement's line.
struct LineCounter<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> LineCounter<'a> {
    fn new(data: &'a [u8]) -> Self {
        LineCounter { data, pos: 0 }
    }
    /// 1-based line of the last byte consumed.
    fn line(&self) -> usize {
        let done = &self.data[..self.pos];
        let newlines = done.iter().filter(|&&b| b == b'\n').count();
        if done.last() == Some(&b'\n') { newlines.max(1) } else { newlines + 1 }
    }
}

impl Read for LineCounter<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let rest = &self.data[self.pos..];
        let n = rest.len().min(buf.len());
        buf[..n].copy_from_slice(&rest[..n]);
        self.pos += n;
        Ok(n)
    }
}

impl BufRead for LineCounter<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(&self.data[self.pos..])
    }
    fn consume(&mut self, amt: usize) {
        self.pos = (self.pos + amt).min(self.data.len());
    }
}

#[cfg(test)]
mod tests {
    use super::may_be_non_finite;

    /// The pre-scan skips parsing the words this rejects: none of them may parse non-finite.
    #[test]
    fn only_words_that_may_be_non_finite_are_parsed() {
        let mut words: Vec<String> = [
            "inf",
            "-inf",
            "+infinity",
            "NaN",
            "nan",
            "1e39",
            "-3.5e38",
            "1E-50",
            "0",
            "-0",
            "+1.5",
            ".5",
            "5.",
            "-",
            "1.2.3",
            "--1",
        ]
        .map(String::from)
        .to_vec();
        // Around f32::MAX (3.4028235e38): 39 digits can overflow, 38 cannot.
        words.push("340282356779733661637539395458142568448".into());
        words.push("340282346638528859811704183484516925440".into());
        words.push("9".repeat(38));
        words.push(format!("-{}.9", "9".repeat(37)));
        words.push("9".repeat(39));
        words.extend((0..5000u64).map(crate::sampling::mix64).map(|h| format!("{}", f32::from_bits(h as u32))));
        for w in &words {
            if w.parse::<f32>().is_ok_and(|x| !x.is_finite()) {
                assert!(may_be_non_finite(w), "`{w}` parses non-finite but would be skipped");
            }
        }
        assert!(!may_be_non_finite("-0.125") && !may_be_non_finite(&"9".repeat(38)));
    }
}
