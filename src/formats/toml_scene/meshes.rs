//! `[[meshes]]`: mesh files placed with a transform, and the files a scene names, read ahead
//! in parallel.

use super::chunks::Streamed;
use super::reader::{Cx, Tbl};
use crate::formats::{mesh, texture_io};
use crate::scene::SceneBuilder;
use crate::{Error, Result};
use glam::{Affine3A, Vec3};
use octoray_intersect::geometry::Aabb;
use rayon::prelude::*;
use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::path::{Path, PathBuf};
use toml_edit::{Document, Item, TableLike};

const MESH_KEYS: &[&str] = &["file", "material", "scale", "rotate", "translate", "placements", "velocity"];
const PLACEMENT_KEYS: &[&str] = &["scale", "rotate", "translate"];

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
    // Every placement, copied or sharing a mesh, as the loop below adds it: its memory
    // checked, and made room for, before the first.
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
    // A file named by several entries with the same material override (or by an entry with
    // `placements`) is kept once, in its own space, and placed by each: (prototype, its box).
    let mut shared: HashMap<(PathBuf, Option<u32>), (u32, Aabb)> = HashMap::new();
    arrays.each(cx, root, "meshes", "[[meshes]]", |cx, t| {
        {
            t.check_keys(cx, MESH_KEYS)?;
            let file_f = t.req(cx, "file")?;
            let file = file_f.string(cx)?;
            let material = match t.get("material") {
                Some(f) => Some(f.lookup(cx, "material", "materials", materials)?),
                None => None,
            };
            let m = entry_transform(cx, t)?;
            let placements = match t.get("placements") {
                None => None,
                Some(f) => Some(
                    f.array_of_tables(cx, "[[meshes.placements]]")?
                        .iter()
                        .map(|p| p.check_keys(cx, PLACEMENT_KEYS).and_then(|_| entry_transform(cx, p)))
                        .collect::<Result<Vec<Affine3A>>>()?,
                ),
            };
            let velocity = super::objects::velocity(cx, t)?;
            if velocity != glam::Vec3::ZERO
                && let Some(f) = t.get("placements")
            {
                return Err(f.key_err(
                    cx,
                    format!("`{}`: a moving mesh (`velocity`) is placed once: give no placements", f.path),
                ));
            }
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
            let named = t.get("material").and_then(|f| f.item.as_str()).map(str::to_string);
            let copies = files.named(&full, &named).saturating_sub(1);
            // A moving mesh is never shared: its triangles go to its moving group.
            if velocity != glam::Vec3::ZERO {
                b.begin_motion(velocity);
                let added = mesh::add(parsed, b, m, material);
                b.end_motion();
                added.map_err(wrap)?;
                return Ok(());
            }
            if placements.is_none() && copies * parsed.triangle_count() < mesh::SHARE_MIN_TRIANGLES {
                mesh::add(parsed, b, m, material).map_err(wrap)?;
                return Ok(());
            }
            let (proto, bounds) = match shared.entry((full.clone(), material)) {
                Entry::Occupied(e) => *e.get(),
                Entry::Vacant(v) => {
                    let proto = b.begin_prototype(file.clone());
                    let added = mesh::add(parsed, b, Affine3A::IDENTITY, material);
                    b.end_prototype();
                    added.map_err(wrap)?;
                    *v.insert((proto, mesh::prototype_box(b, proto)))
                }
            };
            for p in placements.unwrap_or_else(|| vec![Affine3A::IDENTITY]) {
                mesh::add_placement(b, &full, proto, bounds, p * m).map_err(wrap)?;
            }
        }
        Ok(())
    })
}

/// The transform of a `[[meshes]]` entry's (or placement's) `scale`, `rotate` and `translate`.
fn entry_transform(cx: &Cx, t: &Tbl) -> Result<Affine3A> {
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
    Ok(mesh_transform(scale, rotate, translate))
}

/// A `[[meshes]]` entry as the pre-pass sees it: its file, its material override as written,
/// and how many `placements` it has (None without the key).
type MeshEntry = (PathBuf, Option<String>, Option<u64>);

/// The texture images and mesh files a scene names, read and parsed in parallel (textures beside
/// meshes, each file once) before the tables are read in order. The ordered pass takes each
/// file's result, or its error, where it would have read the file, so messages and their order
/// are as without the prefetch; a file named again, or not found by the pre-pass (a malformed
/// entry, which the ordered pass reports), is read there.
pub(super) struct Prefetched {
    textures: HashMap<PathBuf, Result<texture_io::Texels>>,
    meshes: HashMap<(PathBuf, bool), Result<mesh::MeshFile>>,
    /// How many entries name each (file, material override as written).
    named: HashMap<(PathBuf, Option<String>), usize>,
    /// Each entry's file, material override as written, and number of `placements` (None
    /// without the key), in order.
    entries: Vec<MeshEntry>,
}

impl Prefetched {
    pub(super) fn read(doc: &Document<&str>, streamed: &Streamed, dir: &Path) -> Prefetched {
        let file = |t: &dyn TableLike| t.get("file").and_then(Item::as_str).map(|f| dir.join(f));
        // Only the textures a material uses are decoded.
        let used = super::materials::used_textures(doc.get("materials"));
        let mut entries: Vec<MeshEntry> = Vec::new();
        let mut count = |t: &dyn TableLike| {
            if let Some(f) = file(t) {
                let m = t.get("material").and_then(Item::as_str).map(str::to_string);
                let placements = t.get("placements").map(|p| match p {
                    Item::ArrayOfTables(a) => a.len() as u64,
                    other => other.as_array().map_or(0, |a| a.len() as u64),
                });
                entries.push((f, m, placements));
            }
        };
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
                .inspect(|t| count(*t))
                .filter_map(|t| file(t).map(|f| (f, !t.contains_key("material"))))
                .map(|(f, read)| {
                    let read = read && mesh::has_materials(&f);
                    (f, read)
                })
                .collect(),
            _ => Vec::new(),
        };
        streamed.each_mesh_table(|t| {
            count(t);
            meshes.extend(file(t).map(|f| {
                let read = !t.contains_key("material") && mesh::has_materials(&f);
                (f, read)
            }))
        });
        let mut named: HashMap<(PathBuf, Option<String>), usize> = HashMap::new();
        for (f, m, _) in &entries {
            *named.entry((f.clone(), m.clone())).or_default() += 1;
        }
        if textures.is_empty() && meshes.is_empty() {
            // No file to read: no thread pool to wake.
            return Prefetched { textures: HashMap::new(), meshes: HashMap::new(), named, entries };
        }
        textures.sort();
        textures.dedup();
        meshes.sort();
        meshes.dedup();
        let (textures, meshes) = rayon::join(
            || textures.into_par_iter().map(|p| (p.clone(), texture_io::read_texels(&p))).collect(),
            || meshes.into_par_iter().map(|(p, read)| ((p.clone(), read), mesh::parse(&p, read))).collect(),
        );
        Prefetched { textures, meshes, named, entries }
    }

    /// How many `[[meshes]]` entries name `path` with material override `material`.
    pub(super) fn named(&self, path: &Path, material: &Option<String>) -> usize {
        self.named.get(&(path.to_path_buf(), material.clone())).copied().unwrap_or(0)
    }

    /// The placements of the files read (those that failed are reported where they are
    /// placed), the mesh instances they make, and what they add to the scene together, as
    /// [`meshes`] will add them: copies of a file where its entries are few or small, one
    /// shared copy (a prototype) and a placement record each where they share it.
    pub(super) fn placed(&self) -> (u64, u64, mesh::PlacedSize) {
        // (entries without `placements`, entries with it, placements those make), per
        // file and material override: the entries [`meshes`] shares or copies together.
        let mut groups: HashMap<(&PathBuf, &Option<String>), (u64, u64, u64)> = HashMap::new();
        for (f, m, p) in &self.entries {
            let g = groups.entry((f, m)).or_default();
            match p {
                None => g.0 += 1,
                Some(n) => (g.1, g.2) = (g.1 + 1, g.2.saturating_add(*n)),
            }
        }
        let mut total = (0u64, 0u64, mesh::PlacedSize::default());
        for ((f, m), (plain, with, placed)) in groups {
            let read = m.is_none() && mesh::has_materials(f);
            let Some(Ok(file)) = self.meshes.get(&(f.clone(), read)) else { continue };
            let copies = (plain + with - 1).saturating_mul(file.triangle_count() as u64);
            let copied = if copies < mesh::SHARE_MIN_TRIANGLES as u64 { plain } else { 0 };
            let mut size = file.placed_size(false).times(copied);
            let sharing = placed.saturating_add(plain - copied);
            if with > 0 || copied < plain {
                let records = mesh::PlacedSize { instances: sharing, ..Default::default() };
                size = size.plus(file.placed_size(true)).plus(records);
            }
            let n = copied.saturating_add(sharing);
            let instances = total.1.saturating_add(file.instances().saturating_mul(n));
            total = (total.0.saturating_add(n), instances, total.2.plus(size));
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
