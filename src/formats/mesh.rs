//! Mesh files of every format (OBJ with MTL, PLY, glTF 2.0), chosen by extension in one place
//! ([`parse`]), parsed once and placed with a transform any number of times ([`add`]); and the
//! vertex and triangle code the formats share: positions by the placement's matrix, normals by
//! its inverse transpose, renormalised.

use crate::formats::{gltf_mesh, obj, ply};
use crate::memory::human_bytes;
use crate::scene::{NO_INDEX, SceneBuilder, Triangle, limits};
use crate::{Error, Result};
use glam::{Affine3A, Mat3A, Vec2, Vec3, Vec3A};
use rayon::prelude::*;
use std::path::Path;

/// A mesh file read and parsed once, to be added to a scene any number of times.
pub enum MeshFile {
    Obj(Box<obj::ObjFile>),
    Ply(Box<ply::PlyFile>),
    Gltf(Box<gltf_mesh::GltfFile>),
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Format {
    Obj,
    Ply,
    Gltf,
}

/// The format named by the extension (`.obj`, `.ply`, `.gltf`, `.glb`, in any case); None for
/// any other.
fn format(path: &Path) -> Option<Format> {
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("obj") => Some(Format::Obj),
        Some("ply") => Some(Format::Ply),
        Some("gltf" | "glb") => Some(Format::Gltf),
        _ => None,
    }
}

/// Whether `path` names a mesh file by its extension.
pub fn is_mesh_file(path: &Path) -> bool {
    format(path).is_some()
}

/// Whether the file's format has materials of its own (PLY has none, so whether a placement
/// overrides them does not change how it is parsed).
pub fn has_materials(path: &Path) -> bool {
    format(path) != Some(Format::Ply)
}

/// Reads and parses the mesh file at `path`; with `read_materials`, also the materials and
/// textures it has or names (MTL files, glTF base colours and textures). Errors name the file
/// and the line, element or byte offset at fault.
pub fn parse(path: &Path, read_materials: bool) -> Result<MeshFile> {
    Ok(match format(path) {
        Some(Format::Obj) => MeshFile::Obj(Box::new(obj::parse_obj(path, read_materials)?)),
        Some(Format::Ply) => MeshFile::Ply(Box::new(ply::parse_ply(path)?)),
        Some(Format::Gltf) => MeshFile::Gltf(Box::new(gltf_mesh::parse_gltf(path, read_materials)?)),
        None => {
            let ext = path.extension().map(|e| format!("`.{}`", e.to_string_lossy()));
            let what = ext.map_or_else(|| "a file without an extension".to_string(), |e| format!("a {e} file"));
            return Err(Error::file(
                path,
                format!("{what} is not a mesh file octoray reads: expected .obj, .ply, .gltf or .glb"),
            ));
        }
    })
}

impl MeshFile {
    /// The mesh instances one placement of the file makes: 1, or a glTF file's node instances
    /// of its primitives.
    pub fn instances(&self) -> u64 {
        match self {
            MeshFile::Gltf(f) => f.instance_count(),
            _ => 1,
        }
    }

    /// What one placement of the file adds to a scene ([`PlacedSize`]).
    pub fn placed_size(&self) -> PlacedSize {
        match self {
            MeshFile::Obj(f) => f.placed_size(),
            MeshFile::Ply(f) => f.placed_size(),
            MeshFile::Gltf(f) => f.placed_size(),
        }
    }
}

/// What placements of mesh files add to a scene: triangles, and the vertex pool's positions,
/// normals and texture coordinates (a glTF file's every node instance of its primitives
/// counted). Sums and multiples saturate: a size that large is refused all the same.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlacedSize {
    pub triangles: u64,
    pub positions: u64,
    pub normals: u64,
    pub uvs: u64,
}

impl PlacedSize {
    /// `n` placements of `self`.
    pub fn times(self, n: u64) -> PlacedSize {
        PlacedSize {
            triangles: self.triangles.saturating_mul(n),
            positions: self.positions.saturating_mul(n),
            normals: self.normals.saturating_mul(n),
            uvs: self.uvs.saturating_mul(n),
        }
    }

    pub fn plus(self, o: PlacedSize) -> PlacedSize {
        PlacedSize {
            triangles: self.triangles.saturating_add(o.triangles),
            positions: self.positions.saturating_add(o.positions),
            normals: self.normals.saturating_add(o.normals),
            uvs: self.uvs.saturating_add(o.uvs),
        }
    }

    /// Bytes the scene holds them in: 40 a triangle, 12 a position or normal, 8 a UV.
    pub fn bytes(self) -> u64 {
        let each = [(self.triangles, 40), (self.positions, 12), (self.normals, 12), (self.uvs, 8)];
        each.iter().fold(0u64, |a, &(n, b)| a.saturating_add(n.saturating_mul(b)))
    }
}

/// Makes room in `builder`'s scene for `size` more, about to be flattened into it (`what`
/// places them: "500 `[[meshes]]` placements"; `path` is the file that asks), after checking,
/// before anything is allocated, that the scene can index them and that the memory they take
/// can be had (`memory::check_available`): an error names the triangles and the memory. Room
/// already made is not asked for again, so the placements of a scene checked as a whole are
/// not checked one by one. This is where repeated placements multiply memory: instances that
/// share a mesh's triangles would replace it.
pub fn reserve_placements(builder: &mut SceneBuilder, path: &Path, what: &str, size: PlacedSize) -> Result<()> {
    let s = builder.scene_mut();
    let pool = &s.vertices;
    let short = |spare: usize, want: u64| want.saturating_sub(spare as u64);
    let need = PlacedSize {
        triangles: short(s.triangles.capacity() - s.triangles.len(), size.triangles),
        positions: short(pool.positions.capacity() - pool.positions.len(), size.positions),
        normals: short(pool.normals.capacity() - pool.normals.len(), size.normals),
        uvs: short(pool.uvs.capacity() - pool.uvs.len(), size.uvs),
    };
    if need == PlacedSize::default() {
        return Ok(());
    }
    // Indices are u32 and NO_INDEX (u32::MAX) marks a missing one.
    let fits = |have: usize, more: u64| (have as u64).checked_add(more).is_some_and(|n| n < NO_INDEX as u64);
    let vertices =
        [(pool.positions.len(), size.positions), (pool.normals.len(), size.normals), (pool.uvs.len(), size.uvs)];
    if let Some(&(have, more)) = vertices.iter().find(|&&(have, more)| !fits(have, more)) {
        return Err(Error::file(
            path,
            format!(
                "{what} make {} triangles and {} vertices, normals or texture coordinates: more than the 4294967294 \
                 a scene can index",
                size.triangles,
                have as u64 + more
            ),
        ));
    }
    let flattening = format!("flattening {what} into {} triangles", size.triangles);
    crate::memory::check_available(&flattening, need.bytes()).map_err(|e| e.in_file(path))?;
    let failed = |_| {
        Error::file(path, format!("{flattening} needs {} of memory: the allocation failed", human_bytes(need.bytes())))
    };
    s.triangles.try_reserve_exact(need.triangles as usize).map_err(failed)?;
    let pool = &mut s.vertices;
    pool.positions.try_reserve_exact(need.positions as usize).map_err(failed)?;
    pool.normals.try_reserve_exact(need.normals as usize).map_err(failed)?;
    pool.uvs.try_reserve_exact(need.uvs as usize).map_err(failed)?;
    Ok(())
}

/// Adds a parsed mesh to `builder`, every position transformed by `transform` and every normal
/// by its inverse transpose (renormalised). With `material`, every face uses it; without, faces
/// use the file's own materials, and faces without one a `Material::default()` added once.
pub fn add(file: &MeshFile, builder: &mut SceneBuilder, transform: Affine3A, material: Option<u32>) -> Result<()> {
    match file {
        MeshFile::Obj(f) => obj::add_obj(f, builder, transform, material),
        MeshFile::Ply(f) => ply::add_ply(f, builder, transform, material),
        MeshFile::Gltf(f) => gltf_mesh::add_gltf(f, builder, transform, material),
    }
}

/// Where a placement's vertices start in the scene's vertex pool.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PoolBase {
    pub p: u32,
    pub n: u32,
    pub uv: u32,
}

/// Below this many items a loop runs on the calling thread alone.
const PAR_MIN: usize = 1 << 14;

/// Adds `positions` transformed by `transform`, `normals` by its inverse transpose
/// (renormalised by [`limits::unit_or_zero`]: a zero or unusable normal stays zero, a huge or
/// tiny one keeps its direction) and `uvs` as they are to the scene's vertex pool. A position
/// that is not finite, or beyond [`limits::MAX_COORDINATE`], after the transform is an error
/// naming the file: the one check of every mesh format's vertices as the scene will hold them
/// (each reader checks the file's own numbers where they are written).
pub(crate) fn add_vertices(
    builder: &mut SceneBuilder,
    path: &Path,
    transform: Affine3A,
    positions: &[Vec3],
    normals: &[Vec3],
    uvs: &[Vec2],
) -> Result<PoolBase> {
    let pool = &mut builder.scene_mut().vertices;
    let base = PoolBase { p: pool.positions.len() as u32, n: pool.normals.len() as u32, uv: pool.uvs.len() as u32 };
    // Indices are u32 and NO_INDEX (u32::MAX) marks a missing one.
    let fits = |have: usize, more: usize| have.checked_add(more).is_some_and(|n| n < NO_INDEX as usize);
    if !fits(pool.positions.len(), positions.len())
        || !fits(pool.normals.len(), normals.len())
        || !fits(pool.uvs.len(), uvs.len())
    {
        return Err(Error::file(
            path,
            "the scene would have more than 4294967294 vertices, normals or texture coordinates",
        ));
    }
    let start = pool.positions.len();
    pool.positions.par_extend(positions.par_iter().with_min_len(PAR_MIN).map(|&p| transform.transform_point3(p)));
    let bad = |q: &Vec3| !q.is_finite() || q.abs().max_element() > limits::MAX_COORDINATE;
    if let Some(i) = pool.positions[start..].par_iter().with_min_len(PAR_MIN).position_first(bad) {
        let (p, q) = (positions[i], pool.positions[start + i]);
        pool.positions.truncate(start);
        return Err(Error::file(path, vertex_error(p, q)));
    }
    let normal_matrix = transform.matrix3.inverse().transpose();
    pool.normals.par_extend(normals.par_iter().with_min_len(PAR_MIN).map(|&n| transform_normal(normal_matrix, n)));
    pool.uvs.extend_from_slice(uvs);
    Ok(base)
}

/// Why vertex `p`, `q` after the mesh transform, cannot be in the scene.
fn vertex_error(p: Vec3, q: Vec3) -> String {
    let what = format!("vertex ({}, {}, {}) after the mesh transform: ({}, {}, {})", p.x, p.y, p.z, q.x, q.y, q.z);
    match limits::point_error(what, q) {
        Some((_, msg)) if q.is_finite() => msg,
        _ => format!("vertex ({}, {}, {}) is not finite after the mesh transform", p.x, p.y, p.z),
    }
}

/// A normal transformed by the inverse transpose `m`, renormalised.
pub(crate) fn transform_normal(m: Mat3A, n: Vec3) -> Vec3 {
    limits::unit_or_zero(Vec3::from(m * Vec3A::from(n)))
}

/// Where a triangle's normal or UV indices come from.
#[derive(Clone, Copy)]
pub(crate) enum Corners<'a> {
    /// It has none.
    None,
    /// Its position indices (PLY and glTF vertices carry all their attributes).
    Positions,
    /// Indices of their own, one triple per triangle (OBJ's `v/vt/vn`).
    Own(&'a [[u32; 3]]),
}

/// Adds triangles whose indices (checked by the parser against the arrays given to
/// [`add_vertices`]) count from `base`; zero-area ones are skipped and counted by the builder.
pub(crate) fn add_triangles(
    builder: &mut SceneBuilder,
    base: PoolBase,
    tris: &[[u32; 3]],
    normals: Corners,
    uvs: Corners,
    material: u32,
) {
    let corner = |c: Corners, i: usize, from: u32| match c {
        Corners::None => [NO_INDEX; 3],
        Corners::Positions => tris[i].map(|k| k + from),
        Corners::Own(own) => own[i].map(|k| k + from),
    };
    let triangle = |i: usize| Triangle {
        p: tris[i].map(|k| k + base.p),
        n: corner(normals, i, base.n),
        uv: corner(uvs, i, base.uv),
        material,
    };
    builder.add_triangles((0..tris.len()).into_par_iter().with_min_len(PAR_MIN).map(triangle));
}
