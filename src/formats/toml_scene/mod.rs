//! octoray's native scene format (TOML); every key is documented in docs/scene-format.md.
//!
//! The file is parsed with toml_edit's span-preserving `Document` (the long arrays of tables
//! one element at a time: `chunks`), and read by hand rather
//! than through serde so that every error (unknown key, missing key, wrong type, bad value)
//! names the line and column of the key or value at fault and the key's full path
//! (`spheres[2].radius`). One file per part of the document: the reader of spans and values
//! (`reader`), the view and settings (`camera`), textures and materials (`materials`), lights
//! and primitives (`objects`), mesh files (`meshes`).

mod camera;
mod chunks;
mod materials;
pub mod meshes;
mod objects;
mod reader;

use crate::formats::read_text;
use crate::memory::human_bytes;
use crate::scene::{InputFile, Scene, SceneBuilder};
use crate::{Error, Result};
use meshes::Prefetched;
use reader::{Cx, Tbl};
use std::path::Path;

/// Reads and parses the TOML scene file at `path`.
pub fn load(path: &Path) -> Result<Scene> {
    let src = read_text(path)?;
    parse(&src, path)
}

const ROOT_KEYS: &[&str] =
    &["camera", "render", "world", "textures", "materials", "lights", "spheres", "triangles", "meshes"];

/// Largest image side and the largest N of an N×N sample grid.
const MAX_SIDE: i64 = 32768;
const MAX_SAMPLES: i64 = 64;

/// Parses a TOML scene; `path` names the file in messages, and every file path in the scene
/// is relative to its directory.
pub fn parse(src: &str, path: &Path) -> Result<Scene> {
    let dir = path.parent().unwrap_or(Path::new(""));
    // The long arrays of tables are read one element at a time (chunks.rs): memory stays a
    // small multiple of the file's size.
    let split = chunks::split(src);
    let head_bytes = split.head.len();
    if head_bytes > chunks::MAX_HEAD_BYTES {
        return Err(Error::file(
            path,
            format!(
                "the scene's tables other than [[lights]], [[spheres]], [[triangles]] and [[meshes]] take {} of \
                 text, more than the {} octoray reads as one document (write long lists of primitives as \
                 [[spheres]] tables, not inline arrays)",
                human_bytes(head_bytes as u64),
                human_bytes(chunks::MAX_HEAD_BYTES as u64)
            ),
        ));
    }
    let head_text = split.head.text(src);
    let head_map = split.head.map();
    let cx = Cx { src, path, dir, map: &head_map };
    let doc = chunks::parse_doc(&cx, &head_text)?;
    chunks::check_duplicates(&cx, &doc, &split)?;
    let streamed = chunks::Streamed { split: &split, src, path, dir };
    let mut files = Prefetched::read(&doc, &streamed, cx.dir);
    let root = Tbl { t: doc.as_table(), display: "the top level".into(), path: String::new(), loc: None };
    root.check_keys(&cx, ROOT_KEYS)?;
    let (cam, shutter) = camera::camera(&cx, &root)?;
    let mut b = SceneBuilder::new(path, cam);
    b.scene_mut().motion.shutter = shutter;
    // The streamed arrays' sizes are known: no growth by doubling (and its transient copy).
    let scene = b.scene_mut();
    scene.lights.reserve(split.count(0));
    scene.spheres.reserve(split.count(1));
    scene.triangles.reserve(split.count(2));
    scene.vertices.positions.reserve(3 * split.count(2));
    b.add_input(InputFile::of(path, src.as_bytes()));
    camera::render_settings(&cx, &root, &mut b)?;
    camera::world(&cx, &root, &mut b)?;
    let mut textures = materials::textures(&cx, &root)?;
    let materials = materials::materials(&cx, &root, &mut textures, &mut files, &mut b)?;
    objects::lights(&cx, &root, &streamed, &mut b)?;
    objects::spheres(&cx, &root, &streamed, &materials, &mut b)?;
    objects::triangles(&cx, &root, &streamed, &materials, &mut b)?;
    meshes::meshes(&cx, &root, &streamed, &materials, &mut files, &mut b)?;
    check_motion(path, b.scene())?;
    Ok(b.finish())
}

/// Every moving group's displacement over the shutter within the coordinate limit, and no
/// motion in a scene that places prototypes (the instanced engines do not trace it).
fn check_motion(path: &Path, scene: &Scene) -> Result<()> {
    let shutter = scene.motion.shutter;
    for g in scene.motion.groups.iter().filter(|g| !g.is_empty()) {
        for t in [shutter.open, shutter.close] {
            let d = g.velocity * t;
            let what = format_args!(
                "the displacement velocity·t of the primitives of `velocity` [{}, {}, {}] at time {t} of `camera.shutter`",
                g.velocity.x, g.velocity.y, g.velocity.z
            );
            if let Some((_, msg)) = crate::scene::limits::point_error(what, d) {
                return Err(Error::file(path, msg));
            }
        }
    }
    if scene.motion.has_moving() && scene.is_instanced() {
        return Err(Error::file(
            path,
            "a scene with moving primitives (`velocity`) cannot also share meshes between placements \
             (`placements`, or a mesh file named by several entries): motion blur is not traced through instances",
        ));
    }
    Ok(())
}
