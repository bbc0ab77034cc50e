//! `[[meshes]]`: mesh files placed with a transform, and the files a scene names, read ahead
//! in parallel.

use super::chunks::Streamed;
use super::reader::{Cx, Tbl};
use crate::formats::{mesh, texture_io};
use crate::scene::SceneBuilder;
use crate::{Error, Result};
use glam::{Affine3A, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::path::{Path, PathBuf};
use toml_edit::{Document, Item, TableLike};

const MESH_KEYS: &[&str] = &["file", "material", "scale", "rotate", "translate"];

/// `[[meshes]]`: each file parsed once, placed as often as it is named.
pub(super) fn meshes(
    cx: &Cx,
    root: &Tbl,
    arrays: &Streamed,
    materials: &HashMap<String, u32>,
    files: &mut Prefetched,
    b: &mut SceneBuilder,
) -> Result<()> {
    let path = cx.path;
    // Every placement flattened: its memory checked, and made room for, before the first.
    let (placements, instances, size) = files.placed();
    if placements > 0 {
        let s = if placements == 1 { "" } else { "s" };
        let mut what = format!("{placements} [[meshes]] placement{s}");
        if instances != placements {
            what += &format!(" ({instances} mesh instances with the glTF files' nodes)");
        }
        mesh::reserve_placements(b, path, &what, size)?;
    }
    // Each file parsed once (per whether its materials are read), however often placed.
    let mut parsed: HashMap<(PathBuf, bool), mesh::MeshFile> = HashMap::new();
    arrays.each(cx, root, "meshes", "[[meshes]]", |cx, t| {
        {
            t.check_keys(cx, MESH_KEYS)?;
            let file_f = t.req(cx, "file")?;
            let file = file_f.string(cx)?;
            let material = match t.get("material") {
                Some(f) => Some(f.lookup(cx, "material", "materials", materials)?),
                None => None,
            };
            let scale = match t.get("scale") {
                None => Vec3::ONE,
                Some(f) => {
                    let s = f.vec3_or_scalar(cx, "a number or an array of 3 numbers")?;
                    if s.cmpeq(Vec3::ZERO).any() {
                        return Err(f.err(cx, format!("`{}` must be nonzero in every component, found {s}", f.path)));
                    }
                    s
                }
            };
            let rotate = t.get("rotate").map_or(Ok(Vec3::ZERO), |f| f.vec3(cx))?;
            let translate = t.get("translate").map_or(Ok(Vec3::ZERO), |f| f.point(cx))?;
            let m = mesh_transform(scale, rotate, translate);
            let full = cx.dir.join(&file);
            let wrap = |e: Error| {
                if e.line.is_some() {
                    // An error inside the mesh file (or its MTL): it names its own file and line.
                    let (line, _) = file_f.line_col(cx);
                    Error { msg: format!("{} (mesh of {}:{line})", e.msg, path.display()), ..e }
                } else {
                    file_f.err(cx, format!("cannot load mesh file `{file}`: {e}"))
                }
            };
            let read_materials = material.is_none() && mesh::has_materials(&full);
            let parsed = match parsed.entry((full.clone(), read_materials)) {
                Entry::Occupied(e) => e.into_mut(),
                Entry::Vacant(v) => v.insert(files.mesh(&full, read_materials).map_err(wrap)?),
            };
            mesh::add(parsed, b, m, material).map_err(wrap)?;
        }
        Ok(())
    })
}

/// The texture images and mesh files a scene names, read and parsed in parallel (textures beside
/// meshes, each file once) before the tables are read in order. The ordered pass takes each
/// file's result, or its error, where it would have read the file, so messages and their order
/// are as without the prefetch; a file named again, or not found by the pre-pass (a malformed
/// entry, which the ordered pass reports), is read there.
pub(super) struct Prefetched {
    textures: HashMap<PathBuf, Result<texture_io::Texels>>,
    meshes: HashMap<(PathBuf, bool), Result<mesh::MeshFile>>,
    /// How many `[[meshes]]` tables name each file.
    placements: HashMap<(PathBuf, bool), u64>,
}

impl Prefetched {
    pub(super) fn read(doc: &Document<&str>, streamed: &Streamed, dir: &Path) -> Prefetched {
        let file = |t: &dyn TableLike| t.get("file").and_then(Item::as_str).map(|f| dir.join(f));
        // Only the textures a material uses are decoded.
        let used = super::materials::used_textures(doc.get("materials"));
        let mut textures: Vec<PathBuf> = doc
            .get("textures")
            .and_then(Item::as_table_like)
            .map(|all| {
                all.iter()
                    .filter(|(name, _)| used.iter().any(|u| u == name))
                    .filter_map(|(_, t)| t.as_table_like().and_then(file))
                    .collect()
            })
            .unwrap_or_default();
        // (file, whether its materials are read: no `material` key, and a format that has them)
        let mut meshes: Vec<(PathBuf, bool)> = match doc.get("meshes") {
            Some(Item::ArrayOfTables(all)) => all
                .iter()
                .filter_map(|t| file(t).map(|f| (f, !t.contains_key("material"))))
                .map(|(f, read)| {
                    let read = read && mesh::has_materials(&f);
                    (f, read)
                })
                .collect(),
            _ => Vec::new(),
        };
        streamed.each_mesh_table(|t| {
            meshes.extend(file(t).map(|f| {
                let read = !t.contains_key("material") && mesh::has_materials(&f);
                (f, read)
            }))
        });
        let mut placements: HashMap<(PathBuf, bool), u64> = HashMap::new();
        for m in &meshes {
            *placements.entry(m.clone()).or_default() += 1;
        }
        if textures.is_empty() && meshes.is_empty() {
            // No file to read: no thread pool to wake.
            return Prefetched { textures: HashMap::new(), meshes: HashMap::new(), placements };
        }
        textures.sort();
        textures.dedup();
        meshes.sort();
        meshes.dedup();
        let (textures, meshes) = rayon::join(
            || textures.into_par_iter().map(|p| (p.clone(), texture_io::read_texels(&p))).collect(),
            || meshes.into_par_iter().map(|(p, read)| ((p.clone(), read), mesh::parse(&p, read))).collect(),
        );
        Prefetched { textures, meshes, placements }
    }

    /// The placements of the files read (those that failed are reported where they are
    /// placed), the mesh instances they make, and what they add to the scene together.
    pub(super) fn placed(&self) -> (u64, u64, mesh::PlacedSize) {
        let mut total = (0u64, 0u64, mesh::PlacedSize::default());
        for (key, &n) in &self.placements {
            if let Some(Ok(file)) = self.meshes.get(key) {
                let instances = total.1.saturating_add(file.instances().saturating_mul(n));
                total = (total.0 + n, instances, total.2.plus(file.placed_size().times(n)));
            }
        }
        total
    }

    pub(super) fn texels(&mut self, path: &Path) -> Result<texture_io::Texels> {
        self.textures.remove(path).unwrap_or_else(|| texture_io::read_texels(path))
    }

    pub(super) fn mesh(&mut self, path: &Path, read_materials: bool) -> Result<mesh::MeshFile> {
        self.meshes.remove(&(path.to_path_buf(), read_materials)).unwrap_or_else(|| mesh::parse(path, read_materials))
    }
}

/// M = T·Rz·Ry·Rx·S: scale, then rotate about x, y and z (degrees), then translate.
pub fn mesh_transform(scale: Vec3, rotate_deg: Vec3, translate: Vec3) -> Affine3A {
    let r = rotate_deg * (std::f32::consts::PI / 180.0);
    Affine3A::from_translation(translate)
        * Affine3A::from_rotation_z(r.z)
        * Affine3A::from_rotation_y(r.y)
        * Affine3A::from_rotation_x(r.x)
        * Affine3A::from_scale(scale)
}
