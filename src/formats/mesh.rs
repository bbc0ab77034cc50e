//! Mesh files of every format (OBJ with MTL, PLY, glTF 2.0), chosen by extension in one place
//! ([`parse`]), parsed once and placed with a transform any number of times ([`add`]); and the
//! vertex and triangle code the formats share: positions by the placement's matrix, normals by
//! its inverse transpose, renormalised.

use crate::formats::{gltf_mesh, obj, ply};
use crate::scene::{NO_INDEX, SceneBuilder, Transform, Triangle, limits};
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

impl MeshFile {
    /// Triangles one placement of the file adds (zero-area ones included).
    pub fn triangle_count(&self) -> usize {
        match self {
            MeshFile::Obj(f) => f.triangle_count(),
            MeshFile::Ply(f) => f.tris.len(),
            MeshFile::Gltf(f) => f.triangle_count(),
        }
    }
}

/// Placements of one file below this many copied triangles in all are copied (flattened)
/// rather than shared: a single-level tree traces faster, and small scenes keep their images.
pub const SHARE_MIN_TRIANGLES: usize = 1 << 16;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Format {
    Obj,
    Ply,
    Gltf,
}

/// The format named by the extension; anything not `.ply`, `.gltf` or `.glb` is read as OBJ,
/// as every mesh file was before the other formats.
fn format(path: &Path) -> Format {
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("ply") => Format::Ply,
        Some("gltf" | "glb") => Format::Gltf,
        _ => Format::Obj,
    }
}

/// Whether the file's format has materials of its own (PLY has none, so whether a placement
/// overrides them does not change how it is parsed).
pub fn has_materials(path: &Path) -> bool {
    format(path) != Format::Ply
}

/// Reads and parses the mesh file at `path`; with `read_materials`, also the materials and
/// textures it has or names (MTL files, glTF base colours and textures). Errors name the file
/// and the line, element or byte offset at fault.
pub fn parse(path: &Path, read_materials: bool) -> Result<MeshFile> {
    Ok(match format(path) {
        Format::Obj => MeshFile::Obj(Box::new(obj::parse_obj(path, read_materials)?)),
        Format::Ply => MeshFile::Ply(Box::new(ply::parse_ply(path)?)),
        Format::Gltf => MeshFile::Gltf(Box::new(gltf_mesh::parse_gltf(path, read_materials)?)),
    })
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

/// The placement of a shared copy under `m` (object to world), or an error naming `path` when
/// `m` cannot be inverted in f32.
pub(crate) fn placement(path: &Path, m: Affine3A) -> Result<Transform> {
    let (c, t) = (m.matrix3, m.translation);
    let rows = [
        [c.x_axis.x, c.y_axis.x, c.z_axis.x, t.x],
        [c.x_axis.y, c.y_axis.y, c.z_axis.y, t.y],
        [c.x_axis.z, c.y_axis.z, c.z_axis.z, t.z],
    ];
    Transform::from_rows(rows)
        .ok_or_else(|| Error::file(path, format!("a placement's transform {rows:?} cannot be inverted")))
}

/// Places prototype `proto`, of object box `bounds`, under `m`: an error naming `path` when the
/// placed box reaches past [`limits::MAX_COORDINATE`] (the check [`add_vertices`] makes of
/// copied vertices).
pub(crate) fn add_placement(
    builder: &mut SceneBuilder,
    path: &Path,
    proto: u32,
    bounds: octoray_intersect::geometry::Aabb,
    m: Affine3A,
) -> Result<()> {
    let t = placement(path, m)?;
    let n = builder.placed_primitives() + builder.scene().prototypes[proto as usize].primitive_count() as u64;
    if n > crate::scene::MAX_INSTANCED_PRIMITIVES {
        return Err(Error::file(
            path,
            format!(
                "placement {} would bring the placed primitives to {n}: at most {} fit (fewer placements or smaller meshes)",
                builder.scene().instances.len(),
                crate::scene::MAX_INSTANCED_PRIMITIVES
            ),
        ));
    }
    if !bounds.is_empty() {
        let w = t.world_bounds(bounds);
        let far = w.min.abs().max(w.max.abs()).max_element();
        if !far.is_finite() || far > limits::MAX_COORDINATE {
            return Err(Error::file(
                path,
                format!(
                    "a placement reaches ({}, {}, {}) .. ({}, {}, {}): coordinates must stay within {:e}",
                    w.min.x,
                    w.min.y,
                    w.min.z,
                    w.max.x,
                    w.max.y,
                    w.max.z,
                    limits::MAX_COORDINATE
                ),
            ));
        }
    }
    builder.add_instance(proto, t);
    Ok(())
}

/// The object box of prototype `proto` of the scene being built.
pub(crate) fn prototype_box(builder: &SceneBuilder, proto: u32) -> octoray_intersect::geometry::Aabb {
    use octoray_intersect::geometry::Aabb;
    let s = builder.scene();
    let p = &s.prototypes[proto as usize];
    let spheres = p.spheres.iter().map(|c| Aabb::new(c.center - c.radius, c.center + c.radius));
    let tris = p.triangles.iter().map(|t| Aabb::from_points(&s.vertices.corners(t)));
    spheres.chain(tris).fold(Aabb::EMPTY, Aabb::union)
}
