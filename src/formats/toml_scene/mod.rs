//! octoray's native scene format (TOML); every key is documented in docs/scene-format.md.
//!
//! The file is parsed with toml_edit's span-preserving [`Document`], and read by hand rather
//! than through serde so that every error (unknown key, missing key, wrong type, bad value)
//! names the line and column of the key or value at fault and the key's full path
//! (`spheres[2].radius`). One file per part of the document: the reader of spans and values
//! (`reader`), the view and settings (`camera`), textures and materials (`materials`), lights
//! and primitives (`objects`), mesh files (`meshes`).

mod camera;
mod materials;
pub mod meshes;
mod objects;
mod reader;


use crate::error::line_col;
use crate::formats::read_text;
use crate::scene::{InputFile, Scene, SceneBuilder};
use crate::{Error, Result};
use meshes::Prefetched;
use reader::{Cx, Tbl};
use std::path::Path;
use toml_edit::Document;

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
    let doc = Document::parse(src).map_err(|e| {
        let (line, col) = line_col(src, e.span().map_or(0, |s| s.start));
        Error::at(path, line, Some(col), format!("TOML syntax error: {}", e.message().trim_end()))
    })?;
    let cx = Cx { src, path, dir: path.parent().unwrap_or(Path::new("")) };
    let mut files = Prefetched::read(&doc, cx.dir);
    let root = Tbl { t: doc.as_table(), display: "the top level".into(), path: String::new(), loc: None };
    root.check_keys(&cx, ROOT_KEYS)?;
    let mut b = SceneBuilder::new(path, camera::camera(&cx, &root)?);
    b.add_input(InputFile::of(path, src.as_bytes()));
    camera::render_settings(&cx, &root, &mut b)?;
    camera::world(&cx, &root, &mut b)?;
    let textures = materials::textures(&cx, &root, &mut files, &mut b)?;
    let materials = materials::materials(&cx, &root, &textures, &mut b)?;
    objects::lights(&cx, &root, &mut b)?;
    objects::spheres(&cx, &root, &materials, &mut b)?;
    objects::triangles(&cx, &root, &materials, &mut b)?;
    meshes::meshes(&cx, &root, &materials, &mut files, &mut b)?;
    Ok(b.finish())
}
