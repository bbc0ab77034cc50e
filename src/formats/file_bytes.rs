//! A mesh file's bytes, memory-mapped: the readers parse the page cache in place, with no copy
//! into a buffer of our own (which costs its page faults and zeroing on top of the copy). The
//! file is opened through [`input`](crate::formats::input) first, so only a regular file within
//! the mesh size cap is ever mapped.

use crate::Result;
use crate::formats::input::{FileKind, open_regular_file, read_regular_file};
use std::ops::Deref;
use std::path::Path;

/// The bytes of a file: mapped, or read where mapping is not possible (an empty file).
pub(crate) enum FileBytes {
    Mapped(memmap2::Mmap),
    Read(Vec<u8>),
}

impl Deref for FileBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            FileBytes::Mapped(m) => m,
            FileBytes::Read(v) => v,
        }
    }
}

/// Maps the regular file at `path` (a mesh file or glTF buffer, at most
/// [`FileKind::Mesh`]'s cap) read-only; errors name the file.
pub(crate) fn map_file(path: &Path) -> Result<FileBytes> {
    let (file, len) = open_regular_file(path, FileKind::Mesh)?;
    if len == 0 {
        return Ok(FileBytes::Read(Vec::new()));
    }
    // SAFETY: the map is read-only and private to this process, of a regular file (checked
    // above). Another process truncating the file while it is read would fault the reader
    // (SIGBUS), as it would any program that maps its input; octoray never writes the files it
    // reads.
    match unsafe { memmap2::MmapOptions::new().len(len as usize).map(&file) } {
        Ok(m) => Ok(FileBytes::Mapped(m)),
        Err(_) => read_regular_file(path, FileKind::Mesh).map(FileBytes::Read),
    }
}
