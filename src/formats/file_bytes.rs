//! A mesh file's bytes, memory-mapped: the readers parse the page cache in place, with no copy
//! into a buffer of our own (which costs its page faults and zeroing on top of the copy).

use crate::{Error, Result};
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

/// Maps the file at `path` read-only; I/O errors name the file.
pub(crate) fn map_file(path: &Path) -> Result<FileBytes> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, &e))?;
    let len = file.metadata().map_err(|e| Error::io(path, &e))?.len();
    if len == 0 {
        return Ok(FileBytes::Read(Vec::new()));
    }
    // SAFETY: the map is read-only and private to this process. Another process truncating the
    // file while it is read would fault the reader (SIGBUS), as it would any program that maps
    // its input; octoray never writes the files it reads.
    match unsafe { memmap2::Mmap::map(&file) } {
        Ok(m) => Ok(FileBytes::Mapped(m)),
        Err(_) => std::fs::read(path).map(FileBytes::Read).map_err(|e| Error::io(path, &e)),
    }
}

/// The bytes as UTF-8 text, or the error [`read_text`](crate::formats::read_text) gives.
pub(crate) fn as_text<'a>(bytes: &'a [u8], path: &Path) -> Result<&'a str> {
    std::str::from_utf8(bytes).map_err(|e| Error::file(path, format!("not UTF-8 text (byte {})", e.valid_up_to())))
}
