//! Mesh files of every format (OBJ with MTL, PLY, glTF 2.0), chosen by extension in one place
//! ([`parse`]), parsed once and placed with a transform any number of times ([`add`]); and the
//! vertex and triangle code the formats share: positions by the placement's matrix, normals by
//! its inverse transpose, renormalised.

use crate::formats::{gltf_mesh, obj, ply};
use crate::memory::human_bytes;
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

    /// What one placement of the file adds to a scene ([`PlacedSize`]): to the scene's own
    /// geometry, or with `into_prototype` to a shared copy (its triangles kept once, a glTF
    /// file's nodes flattened inside it: placements are one level deep).
    pub fn placed_size(&self, into_prototype: bool) -> PlacedSize {
        match self {
            MeshFile::Obj(f) => f.placed_size(),
            MeshFile::Ply(f) => f.placed_size(),
            MeshFile::Gltf(f) => f.placed_size(!into_prototype),
        }
        .shared_if(into_prototype)
    }
}

/// What placements of mesh files add to a scene: triangles copied into the scene's own list,
/// triangles kept once in a shared copy (a prototype, placed by instances), the vertex pool's
/// positions, normals and texture coordinates (both kinds') and the instance records (a glTF
/// file's every node instance of its primitives counted, as copies or as placements, the way
/// it will be added). Sums and multiples saturate: a size that large is refused all the same.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlacedSize {
    pub triangles: u64,
    pub kept_once: u64,
    pub positions: u64,
    pub normals: u64,
    pub uvs: u64,
    pub instances: u64,
}

/// Bytes of one placement of a shared copy in the scene (its [`crate::scene::Instance`]).
pub const INSTANCE_BYTES: u64 = std::mem::size_of::<crate::scene::Instance>() as u64;

impl PlacedSize {
    /// `n` placements of `self`.
    pub fn times(self, n: u64) -> PlacedSize {
        PlacedSize {
            triangles: self.triangles.saturating_mul(n),
            kept_once: self.kept_once.saturating_mul(n),
            positions: self.positions.saturating_mul(n),
            normals: self.normals.saturating_mul(n),
            uvs: self.uvs.saturating_mul(n),
            instances: self.instances.saturating_mul(n),
        }
    }

    pub fn plus(self, o: PlacedSize) -> PlacedSize {
        PlacedSize {
            triangles: self.triangles.saturating_add(o.triangles),
            kept_once: self.kept_once.saturating_add(o.kept_once),
            positions: self.positions.saturating_add(o.positions),
            normals: self.normals.saturating_add(o.normals),
            uvs: self.uvs.saturating_add(o.uvs),
            instances: self.instances.saturating_add(o.instances),
        }
    }

    /// `self` added into a shared copy: its triangles kept once, in the prototype.
    pub fn shared(self) -> PlacedSize {
        PlacedSize { triangles: 0, kept_once: self.triangles.saturating_add(self.kept_once), ..self }
    }

    fn shared_if(self, into_prototype: bool) -> PlacedSize {
        if into_prototype { self.shared() } else { self }
    }

    /// Triangles the scene holds, copied or kept once.
    pub fn all_triangles(self) -> u64 {
        self.triangles.saturating_add(self.kept_once)
    }

    /// Bytes the scene holds them in: 40 a triangle, 12 a position or normal, 8 a UV,
    /// [`INSTANCE_BYTES`] a placement.
    pub fn bytes(self) -> u64 {
        let each = [
            (self.all_triangles(), 40),
            (self.positions, 12),
            (self.normals, 12),
            (self.uvs, 8),
            (self.instances, INSTANCE_BYTES),
        ];
        each.iter().fold(0u64, |a, &(n, b)| a.saturating_add(n.saturating_mul(b)))
    }
}

/// Makes room in `builder`'s scene for `size` more, about to be added to it (`what` places
/// them: "500 `[[meshes]]` placements"; `path` is the file that asks), after checking, before
/// anything is allocated, that the scene can index them and that the memory they take can be
/// had (`memory::check_available`): an error names the triangles and the memory. Room is made
/// in the vertex pool, in the triangle list being added to (the open prototype's, or the
/// scene's own: `size.triangles`) and for the placements; triangles kept once in prototypes not
/// yet begun (`size.kept_once`) are counted in the memory and get their room when their own
/// mesh is added. Room already made is not asked for again, so the placements of a scene
/// checked as a whole are not checked one by one. Placements that copy a mesh multiply its
/// memory; those that share it (instances) cost a placement record each.
pub fn reserve_placements(builder: &mut SceneBuilder, path: &Path, what: &str, size: PlacedSize) -> Result<()> {
    let (pool, tris, instances) = builder.room();
    let short = |spare: usize, want: u64| want.saturating_sub(spare as u64);
    let need = PlacedSize {
        triangles: short(tris.capacity() - tris.len(), size.triangles),
        kept_once: size.kept_once,
        positions: short(pool.positions.capacity() - pool.positions.len(), size.positions),
        normals: short(pool.normals.capacity() - pool.normals.len(), size.normals),
        uvs: short(pool.uvs.capacity() - pool.uvs.len(), size.uvs),
        instances: short(instances.capacity() - instances.len(), size.instances),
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
                size.all_triangles(),
                have as u64 + more
            ),
        ));
    }
    let flattening = format!("flattening {what} into {} triangles", size.all_triangles());
    crate::memory::check_available(&flattening, need.bytes()).map_err(|e| e.in_file(path))?;
    let failed = |_| {
        Error::file(path, format!("{flattening} needs {} of memory: the allocation failed", human_bytes(need.bytes())))
    };
    tris.try_reserve_exact(need.triangles as usize).map_err(failed)?;
    instances.try_reserve_exact(need.instances as usize).map_err(failed)?;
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
