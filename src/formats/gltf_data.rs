//! The bytes behind a glTF document: the GLB container, buffers (the GLB's BIN chunk,
//! external files, base64 data URIs) and accessors. Every range a document names (a buffer
//! view in its buffer, an accessor in its view) is checked here before it is read, so a bad
//! file is an error naming the object at fault, never a panic or an out-of-range read.

use crate::formats::file_bytes::{FileBytes, map_file};
use crate::scene::InputFile;
use crate::{Error, Result};
use std::cell::{OnceCell, RefCell};
use std::path::{Path, PathBuf};

const GLB_JSON: u32 = 0x4E4F_534A;
const GLB_BIN: u32 = 0x004E_4942;

/// The JSON chunk and the BIN chunk (if any) of a GLB file; a `.gltf` file is all JSON.
pub(crate) fn split_glb<'a>(bytes: &'a [u8], path: &Path) -> Result<(&'a [u8], Option<&'a [u8]>)> {
    if !bytes.starts_with(b"glTF") {
        return Ok((bytes, None));
    }
    let u32_at = |at: usize| bytes.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    let bad = |msg: String| Error::file(path, format!("bad GLB container: {msg}"));
    let (Some(version), Some(length)) = (u32_at(4), u32_at(8)) else {
        return Err(bad(format!("the 12-byte header is truncated ({} bytes)", bytes.len())));
    };
    if version != 2 {
        return Err(bad(format!("version {version}; octoray reads glTF 2")));
    }
    let length = length as usize;
    if length > bytes.len() || length < 12 {
        return Err(bad(format!("the header gives a length of {length} bytes, the file has {}", bytes.len())));
    }
    let mut chunks = Vec::new();
    let mut at = 12;
    while at < length {
        let (Some(len), Some(kind)) = (u32_at(at), u32_at(at + 4)) else {
            return Err(bad(format!("truncated chunk header at byte {at}")));
        };
        let start = at + 8;
        let end = start.checked_add(len as usize).filter(|&e| e <= length);
        let Some(end) = end else {
            return Err(bad(format!(
                "the chunk at byte {at} ({len} bytes) runs past the end of the file ({length} bytes)"
            )));
        };
        chunks.push((kind, &bytes[start..end]));
        // Chunks are padded to 4 bytes.
        at = end.div_ceil(4) * 4;
    }
    match chunks.as_slice() {
        [(GLB_JSON, json), rest @ ..] => Ok((json, rest.iter().find(|c| c.0 == GLB_BIN).map(|c| c.1))),
        _ => Err(bad("the first chunk must be the JSON chunk".into())),
    }
}

/// The buffers of a document, each loaded on first use and checked against its `byteLength`.
pub(crate) struct Buffers<'a> {
    path: &'a Path,
    dir: PathBuf,
    bin: Option<&'a [u8]>,
    loaded: Vec<OnceCell<FileBytes>>,
    /// The files read (external buffers), each with the digest of its bytes.
    files: RefCell<Vec<InputFile>>,
}

impl<'a> Buffers<'a> {
    pub(crate) fn new(path: &'a Path, doc: &'a gltf::Document, bin: Option<&'a [u8]>) -> Self {
        let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let loaded = (0..doc.buffers().len()).map(|_| OnceCell::new()).collect();
        Buffers { path, dir, bin, loaded, files: RefCell::new(Vec::new()) }
    }

    /// The external buffer files read so far, in the order they were read.
    pub(crate) fn files(&self) -> Vec<InputFile> {
        self.files.borrow().clone()
    }

    /// The bytes of buffer `i` (exactly its `byteLength`).
    pub(crate) fn get(&self, buffer: &gltf::Buffer) -> Result<&[u8]> {
        let i = buffer.index();
        let want = buffer.length();
        let data: &[u8] = match buffer.source() {
            gltf::buffer::Source::Bin => match self.bin {
                Some(b) => b,
                None => {
                    return Err(Error::file(self.path, format!("buffer {i} has no uri and the file has no BIN chunk")));
                }
            },
            gltf::buffer::Source::Uri(uri) => {
                let cell = &self.loaded[i];
                if cell.get().is_none() {
                    let bytes = self.uri_bytes(uri, &format!("buffer {i}"))?;
                    let _ = cell.set(bytes);
                }
                cell.get().map(|b| &**b).unwrap_or_default()
            }
        };
        if data.len() < want {
            return Err(Error::file(
                self.path,
                format!("buffer {i} has {} bytes, fewer than its byteLength of {want}", data.len()),
            ));
        }
        Ok(&data[..want])
    }

    /// The bytes a URI names: a base64 data URI, or a file relative to the glTF file.
    pub(crate) fn uri_bytes(&self, uri: &str, what: &str) -> Result<FileBytes> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((_, data)) = rest.split_once(";base64,") else {
                return Err(Error::file(self.path, format!("{what}: only base64 data URIs are read")));
            };
            return base64_decode(data)
                .map(FileBytes::Read)
                .ok_or_else(|| Error::file(self.path, format!("{what}: the data URI is not valid base64")));
        }
        let file = self.uri_path(uri, what)?;
        let bytes = map_file(&file).map_err(|e| Error::file(self.path, format!("{what}: cannot read `{uri}`: {e}")))?;
        self.files.borrow_mut().push(InputFile::of(&file, &bytes));
        Ok(bytes)
    }

    /// The file a relative URI names (percent-decoded, relative to the glTF file).
    pub(crate) fn uri_path(&self, uri: &str, what: &str) -> Result<PathBuf> {
        let scheme = uri.split_once(':').is_some_and(|(s, _)| !s.contains('/') && s.len() > 1);
        if scheme {
            return Err(Error::file(self.path, format!("{what}: `{uri}` is not a relative file reference")));
        }
        let decoded = percent_decode(uri)
            .ok_or_else(|| Error::file(self.path, format!("{what}: `{uri}` has a bad percent escape")))?;
        Ok(self.dir.join(decoded))
    }

    /// The bytes of a buffer view, checked against its buffer.
    pub(crate) fn view(&self, view: &gltf::buffer::View) -> Result<&[u8]> {
        let buffer = view.buffer();
        let data = self.get(&buffer)?;
        let (off, len) = (view.offset(), view.length());
        match off.checked_add(len) {
            Some(end) if end <= data.len() => Ok(&data[off..end]),
            _ => Err(Error::file(
                self.path,
                format!(
                    "buffer view {} (bytes {off}..{}) runs past the end of buffer {} ({} bytes)",
                    view.index(),
                    off as u128 + len as u128,
                    buffer.index(),
                    data.len()
                ),
            )),
        }
    }

    /// The elements of an accessor, checked against its buffer view. `what` says what it is
    /// for (`POSITION of mesh 0 primitive 1`).
    pub(crate) fn accessor(&self, a: &gltf::Accessor, what: &str) -> Result<Elements<'_>> {
        let fail = |msg: String| Err(Error::file(self.path, format!("accessor {} ({what}): {msg}", a.index())));
        if a.sparse().is_some() {
            return fail("sparse accessors are not read".into());
        }
        let Some(view) = a.view() else {
            return fail("no buffer view (an all-zero accessor), which octoray does not read".into());
        };
        let data = self.view(&view)?;
        let size = a.size();
        let stride = view.stride().unwrap_or(size);
        let (count, offset) = (a.count(), a.offset());
        if count > 0 {
            let need = (count as u128 - 1) * stride as u128 + size as u128;
            if offset as u128 + need > data.len() as u128 {
                return fail(format!(
                    "{count} elements of {size} bytes, {stride} apart, from byte {offset} need {} bytes, but buffer view {} \
                     has {}",
                    offset as u128 + need,
                    view.index(),
                    data.len()
                ));
            }
        }
        Ok(Elements {
            data,
            offset,
            stride,
            count,
            component: a.data_type(),
            dims: a.dimensions().multiplicity(),
            normalized: a.normalized(),
        })
    }
}

/// An accessor's elements, in range of their bytes ([`Buffers::accessor`] checked it).
pub(crate) struct Elements<'a> {
    data: &'a [u8],
    offset: usize,
    stride: usize,
    pub count: usize,
    pub component: gltf::accessor::DataType,
    pub dims: usize,
    pub normalized: bool,
}

impl Elements<'_> {
    /// Component `c` of element `k` as a float (integers normalised when the accessor says so).
    #[inline]
    pub(crate) fn float(&self, k: usize, c: usize) -> f32 {
        use gltf::accessor::DataType as D;
        let at = self.offset + k * self.stride + c * self.component.size();
        let b = &self.data[at..];
        let n = self.normalized;
        match self.component {
            D::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            D::U8 if n => b[0] as f32 / 255.0,
            D::U16 if n => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
            D::I8 if n => (b[0] as i8 as f32 / 127.0).max(-1.0),
            D::I16 if n => (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0),
            _ => self.uint(k, c) as f32,
        }
    }

    /// Component `c` of element `k` as an integer (indices).
    #[inline]
    pub(crate) fn uint(&self, k: usize, c: usize) -> u64 {
        use gltf::accessor::DataType as D;
        let at = self.offset + k * self.stride + c * self.component.size();
        let b = &self.data[at..];
        match self.component {
            D::U8 => b[0] as u64,
            D::I8 => b[0] as i8 as u64,
            D::U16 => u16::from_le_bytes([b[0], b[1]]) as u64,
            D::I16 => i16::from_le_bytes([b[0], b[1]]) as u64,
            D::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64,
            D::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64,
        }
    }
}

/// Standard base64 (padding optional); None for any other character.
pub(crate) fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let s = s.trim_end_matches('=').as_bytes();
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for &c in s {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    // A single leftover character cannot end valid base64.
    (bits < 6).then_some(out)
}

/// `%XX` escapes decoded; None for a bad escape or a result that is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::{base64_decode, percent_decode};

    #[test]
    fn base64_round_trips() {
        assert_eq!(base64_decode("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(base64_decode("aGVsbG8").unwrap(), b"hello");
        assert_eq!(base64_decode("AAECAwQF").unwrap(), [0, 1, 2, 3, 4, 5]);
        assert_eq!(base64_decode("").unwrap(), b"");
        assert!(base64_decode("a").is_none());
        assert!(base64_decode("a*bc").is_none());
    }

    #[test]
    fn percent_escapes() {
        assert_eq!(percent_decode("a%20b.bin").unwrap(), "a b.bin");
        assert!(percent_decode("a%2").is_none());
        assert!(percent_decode("a%zz").is_none());
    }
}
