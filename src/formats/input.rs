//! Reading input files: the one place every loader opens a file (scenes, meshes, MTL files,
//! glTF buffers, textures, images to compare; the mesh files that are memory-mapped are opened
//! here too, by [`open_regular_file`]). Only regular files are read (a symlink to one is fine): a
//! device such as `/dev/zero` or `/dev/urandom`, a FIFO, a socket or a directory is refused by
//! name before a byte is read, so no input can be read forever or until memory runs out. Every
//! kind of file has a size cap ([`FileKind::max_bytes`], documented in docs/scene-format.md),
//! checked against the file's size before reading and enforced while reading (a file that
//! grows meanwhile stops at the cap).

use crate::memory::{human_bytes, human_bytes_apart};
use crate::{Error, Result};
use std::io::Read;
use std::path::Path;

/// What a file is read as; each kind has its own size cap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// TOML or NFF scene, MTL material library.
    Text,
    /// OBJ, PLY, glTF or GLB mesh file, or a glTF buffer (`.bin`): memory-mapped.
    Mesh,
    /// PNG or JPEG texture.
    Texture,
    /// An image read back (`octoray diff`): PNG, JPEG, PFM or EXR, up to 32768×32768 pixels.
    Image,
    /// A partial file (`octoray merge`): a region of at most 32768×32768 pixels.
    Partial,
}

/// Largest scene or MTL file: 1 GiB.
pub const MAX_TEXT_BYTES: u64 = 1 << 30;
/// Largest mesh file or glTF buffer: 1 GiB (a binary PLY of about 50 million triangles).
pub const MAX_MESH_BYTES: u64 = 1 << 30;
/// Largest texture file: 1 GiB (a texture of the largest size, 8192×8192 16-bit RGBA, is
/// 512 MiB uncompressed).
pub const MAX_TEXTURE_BYTES: u64 = 1 << 30;
/// Largest image read back: a 32768×32768 PFM (12 bytes a pixel) and its header.
pub const MAX_IMAGE_BYTES: u64 = 32768 * 32768 * 12 + 4096;
/// Largest partial file: a 32768×32768 region (24 bytes a pixel), the longest header (64 MiB)
/// and the 24 bytes around them.
pub const MAX_PARTIAL_BYTES: u64 = 32768 * 32768 * 24 + (64 << 20) + 24;

impl FileKind {
    pub fn max_bytes(self) -> u64 {
        match self {
            FileKind::Text => MAX_TEXT_BYTES,
            FileKind::Mesh => MAX_MESH_BYTES,
            FileKind::Texture => MAX_TEXTURE_BYTES,
            FileKind::Image => MAX_IMAGE_BYTES,
            FileKind::Partial => MAX_PARTIAL_BYTES,
        }
    }
    fn what(self) -> &'static str {
        match self {
            FileKind::Text => "a scene, mesh or material file",
            FileKind::Mesh => "a mesh file or glTF buffer",
            FileKind::Texture => "a texture",
            FileKind::Image => "an image",
            FileKind::Partial => "a partial file",
        }
    }
}

/// What a path that is not a regular file is, for the message.
fn file_type_name(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() { "a directory" } else { "not a file" }
}

fn not_regular(path: &Path, t: std::fs::FileType) -> Error {
    Error::file(path, format!("not a regular file ({}): octoray reads only regular files", file_type_name(t)))
}

fn too_big(path: &Path, kind: FileKind, size: u64) -> Error {
    let cap = kind.max_bytes();
    let (have, max) = human_bytes_apart(size, cap);
    Error::file(
        path,
        format!(
            "file too large: {have} ({size} bytes); the largest {} octoray reads is {max} ({cap} bytes)",
            kind.what()
        ),
    )
}

/// Opens the regular file at `path` (following symlinks) for reading, refusing anything else
/// and anything larger than `kind`'s cap; returns the file and its size. Errors name the file.
pub fn open_regular_file(path: &Path, kind: FileKind) -> Result<(std::fs::File, u64)> {
    // The type is checked before opening: opening a FIFO for reading would wait for a writer.
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, &e))?;
    if !meta.is_file() {
        return Err(not_regular(path, meta.file_type()));
    }
    if meta.len() > kind.max_bytes() {
        return Err(too_big(path, kind, meta.len()));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        // Non-blocking, in case the path was swapped for a FIFO since the check; it changes
        // nothing for a regular file.
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(|e| Error::io(path, &e))?;
    // The file opened is checked again: the path may name another file by now.
    let meta = file.metadata().map_err(|e| Error::io(path, &e))?;
    if !meta.is_file() {
        return Err(not_regular(path, meta.file_type()));
    }
    if meta.len() > kind.max_bytes() {
        return Err(too_big(path, kind, meta.len()));
    }
    Ok((file, meta.len()))
}

/// Reads the whole of the regular file at `path` (following symlinks), refusing anything else
/// and anything larger than `kind`'s cap; errors name the file.
pub fn read_regular_file(path: &Path, kind: FileKind) -> Result<Vec<u8>> {
    let (file, len) = open_regular_file(path, kind)?;
    let max = kind.max_bytes();
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(len as usize)
        .map_err(|_| Error::file(path, format!("not enough memory to read the file ({})", human_bytes(len))))?;
    // One byte past the cap tells a file that grew past it from one that ends there.
    file.take(max + 1).read_to_end(&mut bytes).map_err(|e| Error::io(path, &e))?;
    if bytes.len() as u64 > max {
        return Err(too_big(path, kind, bytes.len() as u64));
    }
    Ok(bytes)
}

/// The UTF-8 byte-order mark, accepted (and skipped) at the start of every text format.
pub const BOM: &[u8] = b"\xEF\xBB\xBF";

/// `bytes` without a leading byte-order mark.
pub fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(BOM).unwrap_or(bytes)
}

/// The error for `bytes` (the file `path`'s text) that are valid UTF-8 up to `at`: at the line
/// and column of the first bad byte.
fn not_utf8(path: &Path, bytes: &[u8], at: usize) -> Error {
    // The valid prefix is text: its lines and characters give the position.
    let before = std::str::from_utf8(&bytes[..at]).unwrap_or_default();
    let (line, col) = crate::error::line_col(before, at);
    Error::at(path, line, Some(col), format!("not UTF-8 text: byte 0x{:02X} is not valid UTF-8 here", bytes[at]))
}

/// The text of a file's bytes, in place: a byte-order mark at the start is skipped, and bytes
/// that are not UTF-8 are an error at the line and column of the first bad one (counted from
/// the character after the mark, as every position in the file is).
pub fn text_of<'a>(bytes: &'a [u8], path: &Path) -> Result<&'a str> {
    let bytes = strip_bom(bytes);
    std::str::from_utf8(bytes).map_err(|e| not_utf8(path, bytes, e.valid_up_to()))
}

/// [`read_regular_file`] as UTF-8 text: a byte-order mark at the start is dropped, and text
/// that is not UTF-8 is an error at the line and column of the first bad byte.
pub fn read_text_file(path: &Path) -> Result<String> {
    let mut bytes = read_regular_file(path, FileKind::Text)?;
    if bytes.starts_with(BOM) {
        bytes.drain(..BOM.len());
    }
    String::from_utf8(bytes).map_err(|e| not_utf8(path, e.as_bytes(), e.utf8_error().valid_up_to()))
}
