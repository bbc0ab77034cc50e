//! Scene file formats (TOML, NFF, OBJ/MTL), texture images and output images.
//!
//! Every loader reports bad input as an [`Error`](crate::Error) naming the file, the line and
//! what was expected; none panics.

pub mod image_out;
pub mod nff;
pub mod obj;
pub mod texture_io;
pub mod toml_scene;

use crate::{Error, Result, scene::Scene};
use std::path::Path;

/// Loads a scene, choosing the format from the extension (`.toml`, `.nff`).
pub fn load_scene(path: &Path) -> Result<Scene> {
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("toml") => toml_scene::load(path),
        Some("nff") => nff::load(path),
        _ => Err(Error::file(path, "unknown scene format: expected a .toml or .nff file")),
    }
}

/// Reads a whole text file, mapping I/O failures to an error naming the file.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, &e))?;
    String::from_utf8(bytes)
        .map_err(|e| Error::file(path, format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to())))
}
