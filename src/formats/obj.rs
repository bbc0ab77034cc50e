//! Wavefront OBJ meshes with MTL materials.
//!
//! `obj_reader` parses the geometry (in parallel, reading every statement as tobj did and
//! checking face indices and numbers with the line and column); this module reads the MTL
//! files through tobj, groups the faces into tobj's models (split at `o`/`g` and at material
//! changes), maps MTL materials to octoray materials and flattens the meshes, transformed,
//! into the scene's vertex pool.

use crate::formats::input::{FileKind, read_regular_file, text_of};
use crate::formats::mesh::{self, Corners};
use crate::formats::obj_reader::{Event, ObjGeometry, read_obj};
use crate::formats::{file_bytes, mtl, texture_io::read_texels};
use crate::scene::{InputFile, Material, NO_INDEX, SceneBuilder, TextureMode};
use crate::{Error, Result};
use glam::{Affine3A, Vec3};
use std::collections::HashMap;
use std::io::{BufRead, Read};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// tobj's model: a run of triangles with one name and one material (index into the MTL
/// materials; None: the default).
struct Model {
    name: String,
    material: Option<usize>,
    tris: Range<usize>,
}

/// An OBJ file read, checked and parsed once (with its MTL files when `read_mtl`), to be added
/// to a scene any number of times ([`add_obj`]): a scene placing one mesh six times parses it
/// once.
pub struct ObjFile {
    path: PathBuf,
    geometry: ObjGeometry,
    models: Vec<Model>,
    /// The OBJ file and its MTL files, each with the digest of its bytes.
    source: InputFile,
    mtl_sources: Vec<InputFile>,
    materials: Vec<tobj::Material>,
    mtl_files: Vec<(PathBuf, String)>,
}

/// Reads, checks and parses the OBJ file at `path` (and, with `read_mtl`, the MTL files it
/// names); errors name the file and line.
pub fn parse_obj(path: &Path, read_mtl: bool) -> Result<ObjFile> {
    let bytes = file_bytes::map_file(path)?;
    let source = InputFile::of(path, &bytes);
    let geometry = read_obj(text_of(&bytes, path)?, path)?;
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();

    // Each `mtllib` read in order; its errors name the file (and the OBJ line naming it).
    let mut libs = Vec::new();
    let mut mtl_files = Vec::new();
    let mut mtl_sources = Vec::new();
    if read_mtl {
        for lib in &geometry.mtllibs {
            let name = Path::new(&lib.name);
            let full = dir.join(name);
            let cannot_read = |e: Error| {
                let msg = format!("cannot read material library `{}`: {e}", name.display());
                Error::at(path, lib.line, Some(lib.col), msg)
            };
            let bytes = read_regular_file(&full, FileKind::Text).map_err(cannot_read)?;
            let text = text_of(&bytes, &full)?;
            // tobj reads a colour as three numbers: one-number colours are written out first.
            let normal = mtl::normalise(text).map_err(|(line, msg)| Error::at(&full, line, None, msg))?;
            let mut reader = LineCounter::new(normal.as_bytes());
            let lib = tobj::load_mtl_buf(&mut reader).map_err(|e| {
                let line = reader.line();
                Error::at(&full, line, None, mtl::statement_error("MTL", text, line, &e, mtl::expected_mtl))
            })?;
            libs.push(lib);
            mtl_sources.push(InputFile::of(&full, &bytes));
            mtl_files.push((full, text.to_string()));
        }
    }

    // tobj's models: a new one at `o`/`g` and where `usemtl` changes the material (as the
    // MTL files named before it resolve the name), each after some faces.
    let mut materials: Vec<tobj::Material> = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut merged = 0;
    let mut models = Vec::new();
    let (mut name, mut material, mut start) = ("unnamed_object".to_string(), None, 0);
    for (at, event) in &geometry.events {
        let next_name = match event {
            Event::Name(n) => Some(n),
            Event::Usemtl { name: m, libs: before } => {
                for (mats, map) in libs.iter().take(*before).skip(merged) {
                    let offset = materials.len();
                    materials.extend(mats.iter().cloned());
                    names.extend(map.iter().map(|(k, v)| (k.clone(), v + offset)));
                }
                merged = merged.max((*before).min(libs.len()));
                let m = names.get(m).copied();
                if m != material && *at > start {
                    models.push(Model { name: name.clone(), material, tris: start..*at });
                    start = *at;
                }
                material = m;
                None
            }
        };
        if let Some(n) = next_name {
            if *at > start {
                models.push(Model { name: name.clone(), material, tris: start..*at });
                start = *at;
            }
            name = n.clone();
        }
    }
    models.push(Model { name, material, tris: start..geometry.tris.len() });
    // Libraries after the last `usemtl` still count for the material list.
    for (mats, _) in libs.iter().skip(merged) {
        materials.extend(mats.iter().cloned());
    }
    Ok(ObjFile { path: path.to_path_buf(), source, mtl_sources, geometry, models, materials, mtl_files })
}

/// Whether all, and whether any, of the corners of `tris` have an index in `list` (a
/// per-triangle list, empty when no corner has one).
fn coverage(list: &[[u32; 3]], tris: &Range<usize>) -> (bool, bool) {
    if list.is_empty() || tris.is_empty() {
        return (false, false);
    }
    let corners = list[tris.clone()].iter().flatten();
    (corners.clone().all(|&i| i != NO_INDEX), corners.clone().any(|&i| i != NO_INDEX))
}

/// Adds a parsed OBJ file to `builder`, every position transformed by `transform` and every
/// normal by its inverse transpose (renormalised). With `material`, every face uses that
/// material; without it, faces use their MTL materials (Ka, Kd, Ks, Ns, map_Kd), added again
/// for each placement as loading the file again would, and faces without one use a
/// `Material::default()` added once.
impl ObjFile {
    /// What one placement adds to a scene: the file's triangles and vertices.
    pub fn placed_size(&self) -> mesh::PlacedSize {
        let g = &self.geometry;
        let n = |v: usize| v as u64;
        mesh::PlacedSize {
            triangles: n(g.tris.len()),
            positions: n(g.positions.len()),
            normals: n(g.normals.len()),
            uvs: n(g.uvs.len()),
        }
    }
}

pub fn add_obj(obj: &ObjFile, builder: &mut SceneBuilder, transform: Affine3A, material: Option<u32>) -> Result<()> {
    let (path, mtl_files, g) = (obj.path.as_path(), &obj.mtl_files, &obj.geometry);
    mesh::reserve_placements(builder, path, "the mesh", obj.placed_size())?;
    builder.add_input(obj.source.clone());
    for f in &obj.mtl_sources {
        builder.add_input(f.clone());
    }
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();

    // MTL material i -> scene material, added on first use.
    let mtl_materials: &[tobj::Material] = if material.is_none() { &obj.materials } else { &[] };
    let mut mapped: Vec<Option<u32>> = vec![None; mtl_materials.len()];
    let mut default_material: Option<u32> = None;
    // The file's vertices, added before the first model with triangles.
    let mut base = None;

    for model in &obj.models {
        let mat = match (material, model.material) {
            (Some(m), _) => m,
            (None, Some(id)) if id < mtl_materials.len() => match mapped[id] {
                Some(m) => m,
                None => {
                    let m = map_material(&mtl_materials[id], mtl_files, &dir, builder)?;
                    mapped[id] = Some(m);
                    m
                }
            },
            (None, _) => *default_material.get_or_insert_with(|| builder.add_material(Material::default())),
        };

        let (has_normals, some_normals) = coverage(&g.tri_normals, &model.tris);
        let (has_uvs, some_uvs) = coverage(&g.tri_uvs, &model.tris);
        if some_normals && !has_normals {
            builder.warn(format!(
                "{}: object `{}` gives normals for some faces only; its vertex normals are ignored",
                path.display(),
                model.name
            ));
        }
        if some_uvs && !has_uvs {
            builder.warn(format!(
                "{}: object `{}` gives texture coordinates for some faces only; they are ignored",
                path.display(),
                model.name
            ));
        }
        if model.tris.is_empty() {
            continue;
        }
        let base = match base {
            Some(b) => b,
            None => *base.insert(mesh::add_vertices(builder, path, transform, &g.positions, &g.normals, &g.uvs)?),
        };
        let r = model.tris.clone();
        let normals = if has_normals { Corners::Own(&g.tri_normals[r.clone()]) } else { Corners::None };
        let uvs = if has_uvs { Corners::Own(&g.tri_uvs[r.clone()]) } else { Corners::None };
        mesh::add_triangles(builder, base, &g.tris[r], normals, uvs, mat);
    }
    Ok(())
}

fn map_material(
    m: &tobj::Material,
    mtl_files: &[(PathBuf, String)],
    obj_dir: &Path,
    builder: &mut SceneBuilder,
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
        // Decoded once for the scene, however often the mesh is placed.
        let index = builder.texture_from(&full, TextureMode::Modulate, || {
            let t = read_texels(&full)
                .map_err(|e| mtl_error(mtl_files, &m.name, "map_Kd", format!("cannot load texture `{file}`: {e}")))?;
            let source = t.source.clone();
            Ok((t.into_texture(file, TextureMode::Modulate), Some(source)))
        })?;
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
