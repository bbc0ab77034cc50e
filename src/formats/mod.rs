//! Scene file formats (TOML, NFF), mesh files (OBJ/MTL, PLY, glTF), texture images and output
//! images.
//!
//! Every loader reports bad input as an [`Error`] naming the file, the line and
//! what was expected; none panics.

mod file_bytes;
mod gltf_data;
pub mod gltf_mesh;
pub mod image_out;
pub mod input;
pub mod mesh;
pub mod mtl;
pub mod nff;
pub mod obj;
mod obj_reader;
pub mod output;
pub mod ply;
mod ply_body;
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
        _ if mesh::is_mesh_file(path) => {
            let name =
                path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
            Err(Error::file(
                path,
                format!(
                    "a mesh file, not a scene: a scene places it with a [[meshes]] table (`file = \"{name}\"`) beside \
                     its camera and lights; expected a .toml or .nff scene file"
                ),
            ))
        }
        _ => Err(Error::file(path, "unknown scene format: expected a .toml or .nff file")),
    }
}

/// Reads a whole text file (a regular file of at most [`input::MAX_TEXT_BYTES`], UTF-8, a
/// leading byte-order mark dropped), mapping every failure to an error naming the file.
pub fn read_text(path: &Path) -> Result<String> {
    input::read_text_file(path)
}

/// Writes a file atomically: `write` fills a temporary file in the target's directory, which is
/// then synced and renamed over the target. A failure at any point leaves the target as it was
/// (absent, or the old file) and removes the temporary file. Where `path` is a symlink, its
/// target is written (the link stays). The temporary file is registered for the signal
/// handler ([`output::remove_partials`]), and ones a killed run left for the same output are
/// removed first ([`output::remove_stale_partials`]).
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<&mut std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    use std::io::Write;
    let target = output::resolve_output(path)?;
    let dir = output::folder_of(&target);
    output::remove_stale_partials(&target);
    let mut builder = tempfile::Builder::new();
    let prefix = output::partial_prefix(&target, std::process::id());
    builder.prefix(&prefix).suffix(".partial");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // Readable by others like any ordinary output (tempfile's default is 0600).
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let mut tmp = builder
        .tempfile_in(dir)
        .map_err(|e| Error::file(path, format!("cannot create a file in {}: {e}", dir.display())))?;
    let tmp_path = tmp.path().to_path_buf();
    output::register_partial(&tmp_path);
    let result = (|| {
        {
            let mut w = std::io::BufWriter::new(tmp.as_file_mut());
            write(&mut w).map_err(|e| Error::file(path, format!("cannot write: {e}")))?;
            w.flush().map_err(|e| Error::io(path, &e))?;
        }
        tmp.as_file().sync_all().map_err(|e| Error::io(path, &e))?;
        tmp.persist(&target)
            .map_err(|e| Error::file(path, format!("cannot move the finished file into place: {}", e.error)))?;
        Ok(())
    })();
    output::unregister_partial(&tmp_path);
    result
}
