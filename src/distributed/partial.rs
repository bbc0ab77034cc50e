//! The partial file: one job's exact pixel sums, with what it covers and what it was rendered
//! from (docs/distributed.md has the layout).
//!
//! ```text
//! magic      8 bytes   "OCTOPART"
//! version    u32 LE    FORMAT_VERSION
//! header     u32 LE    length H of the header
//!            H bytes   the header: UTF-8 JSON (image size, aa, region, samples, fingerprint)
//! body       24 bytes a pixel: the region's PixelSum channels, i64 LE, rows top to bottom
//! checksum   u64 LE    Digest::word of every byte before it
//! ```

use super::fingerprint::{Fingerprint, InputEntry};
use crate::film::{PixelSum, Region, SampleRange};
use crate::formats::input::{FileKind, open_regular_file};
use crate::memory::human_bytes;
use crate::scene::Digest;
use crate::scene::input::Digester;
use crate::scene::limits::MAX_IMAGE_SIDE;
use crate::{Error, Result};
use serde_json::{Value, json};
use std::io::{Read, Write};
use std::path::Path;

pub const MAGIC: &[u8; 8] = b"OCTOPART";
pub const FORMAT_VERSION: u32 = 1;
/// Bytes before the header: magic, version, header length.
const PREFIX: u64 = 16;
const CHECKSUM: u64 = 8;
/// Bytes of a pixel in the body: three i64 channels.
pub const PIXEL_BYTES: u64 = 24;
/// The header is JSON of a few kilobytes; more than this is not a header.
const MAX_HEADER: u32 = 64 << 20;

/// What a partial file covers and what it was rendered from.
#[derive(Debug, Clone, PartialEq)]
pub struct PartHeader {
    /// The whole image.
    pub width: u32,
    pub height: u32,
    /// N of the N×N AA grid (its samples are 0..N²).
    pub aa: u32,
    pub region: Region,
    pub samples: SampleRange,
    pub fingerprint: Fingerprint,
    /// The job that rendered it (`3/16 rows`), for people; None for a merge or a render by hand.
    pub job: Option<String>,
}

impl PartHeader {
    fn json(&self) -> Value {
        let r = self.region;
        let f = &self.fingerprint;
        json!({
            "octoray": env!("CARGO_PKG_VERSION"),
            "image": [self.width, self.height],
            "aa": self.aa,
            "region": [r.x0, r.y0, r.x1, r.y1],
            "samples": [self.samples.start, self.samples.end],
            "job": self.job,
            "fingerprint": f.digest().hex(),
            "settings": f.settings.iter().map(|(k, v)| json!([k, v])).collect::<Vec<_>>(),
            "inputs": f.inputs.iter().map(|i| json!({"name": i.name, "bytes": i.bytes, "digest": i.digest.hex()})).collect::<Vec<_>>(),
        })
    }

    fn from_json(v: &Value) -> std::result::Result<PartHeader, String> {
        let u32_at = |v: &Value, what: &str| -> std::result::Result<u32, String> {
            v.as_u64().and_then(|x| u32::try_from(x).ok()).ok_or(format!("`{what}` is not a whole number"))
        };
        let quad = |key: &str, n: usize| -> std::result::Result<Vec<u32>, String> {
            let a = v[key].as_array().filter(|a| a.len() == n).ok_or(format!("`{key}` is not an array of {n}"))?;
            a.iter().map(|x| u32_at(x, key)).collect()
        };
        let image = quad("image", 2)?;
        let r = quad("region", 4)?;
        let s = quad("samples", 2)?;
        let settings = v["settings"]
            .as_array()
            .ok_or("`settings` is not an array")?
            .iter()
            .map(|p| {
                match p.as_array().map(|a| (a.first().and_then(Value::as_str), a.get(1).and_then(Value::as_str))) {
                    Some((Some(k), Some(v))) => Ok((k.to_string(), v.to_string())),
                    _ => Err("`settings` holds something other than pairs of strings".to_string()),
                }
            })
            .collect::<std::result::Result<Vec<_>, String>>()?;
        let inputs = v["inputs"]
            .as_array()
            .ok_or("`inputs` is not an array")?
            .iter()
            .map(|i| {
                let name = i["name"].as_str().ok_or("an input without a `name`")?.to_string();
                let bytes = i["bytes"].as_u64().ok_or("an input without `bytes`")?;
                let digest = i["digest"].as_str().and_then(Digest::from_hex).ok_or("an input without a `digest`")?;
                Ok(InputEntry { name, bytes, digest })
            })
            .collect::<std::result::Result<Vec<_>, String>>()?;
        let fingerprint = Fingerprint { settings, inputs };
        if v["fingerprint"].as_str() != Some(fingerprint.digest().hex().as_str()) {
            return Err("its fingerprint does not match its settings and inputs".into());
        }
        let h = PartHeader {
            width: image[0],
            height: image[1],
            aa: u32_at(&v["aa"], "aa")?,
            region: Region { x0: r[0], y0: r[1], x1: r[2], y1: r[3] },
            samples: SampleRange { start: s[0], end: s[1] },
            fingerprint,
            job: v["job"].as_str().map(str::to_string),
        };
        let (g, s) = (h.region, h.samples);
        let side = 1..=MAX_IMAGE_SIDE;
        if !(1..=64).contains(&h.aa) || !side.contains(&h.width) || !side.contains(&h.height) {
            return Err(format!(
                "image {}x{} with aa {}: out of range (images of 1 to {MAX_IMAGE_SIDE} pixels a side, aa 1 to 64)",
                h.width, h.height, h.aa
            ));
        }
        // The size and grid the fingerprint was made of (its digest covers the settings, not
        // `image` or `aa`): a header relabelled to another size is not that render's part.
        for (key, value) in [("width", h.width), ("height", h.height), ("aa", h.aa)] {
            let setting = h.fingerprint.settings.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str());
            if setting != Some(value.to_string().as_str()) {
                return Err(format!(
                    "its {key} is {value}, but its fingerprinted settings say {}",
                    setting.map_or_else(|| format!("no {key}"), |v| format!("{key} {v}"))
                ));
            }
        }
        if g.x0 >= g.x1 || g.y0 >= g.y1 || g.x1 > h.width || g.y1 > h.height {
            return Err(format!(
                "region {},{},{},{} is empty or outside the {}x{} image",
                g.x0, g.y0, g.x1, g.y1, h.width, h.height
            ));
        }
        if s.is_empty() || s.end > h.aa * h.aa {
            return Err(format!("samples {s} are empty or outside the {0}x{0} grid", h.aa));
        }
        Ok(h)
    }

    /// Pixels in the region.
    pub fn pixels(&self) -> u64 {
        self.region.width() as u64 * self.region.height() as u64
    }

    /// The file's size in bytes once the header is `header_len` bytes (None on overflow).
    fn file_len(&self, header_len: u64) -> Option<u64> {
        self.pixels().checked_mul(PIXEL_BYTES)?.checked_add(PREFIX + header_len + CHECKSUM)
    }
}

/// A writer that also digests what passes through it (the checksum).
struct Digesting<W> {
    inner: W,
    digest: Digester,
}

impl<W: Write> Write for Digesting<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.digest.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Writes `sums` (the region's, row-major) as a partial file at `path`, atomically.
pub fn write_partial(path: &Path, header: &PartHeader, sums: &[PixelSum]) -> Result<()> {
    assert_eq!(sums.len() as u64, header.pixels(), "a partial file's sums cover its region");
    let json = serde_json::to_vec(&header.json()).expect("JSON of plain values");
    crate::formats::write_atomically(path, |w| {
        let mut d = Digesting { inner: w, digest: Digester::new() };
        d.write_all(MAGIC)?;
        d.write_all(&FORMAT_VERSION.to_le_bytes())?;
        d.write_all(&(json.len() as u32).to_le_bytes())?;
        d.write_all(&json)?;
        let mut buf = Vec::with_capacity(PIXEL_BYTES as usize * 1024);
        for chunk in sums.chunks(1024) {
            buf.clear();
            for s in chunk {
                for c in s.fixed() {
                    buf.extend_from_slice(&c.to_le_bytes());
                }
            }
            d.write_all(&buf)?;
        }
        let sum = d.digest.finish().word();
        d.inner.write_all(&sum.to_le_bytes())
    })
}

/// Reads a partial file's header, checking its magic, version and size (not its checksum:
/// the body's reader does, reading every byte). Only a regular file is read (a FIFO or a
/// folder is refused before a byte is read).
pub fn read_header(path: &Path) -> Result<PartHeader> {
    let (mut f, len) = open_regular_file(path, FileKind::Partial)?;
    read_header_from(&mut f, len, path).map(|(h, _)| h)
}

/// [`read_header`] from `f` (at its start, `len` bytes in all): the header and its length.
fn read_header_from(f: &mut impl Read, len: u64, path: &Path) -> Result<(PartHeader, u32)> {
    let mut prefix = [0u8; PREFIX as usize];
    let got = read_up_to(f, &mut prefix).map_err(|e| Error::io(path, &e))?;
    if got < MAGIC.len() || &prefix[..8] != MAGIC {
        return Err(Error::file(
            path,
            "not an octoray partial file (it does not start with `OCTOPART`): merge takes the .partial files that `octoray render --job` writes",
        ));
    }
    if got < PREFIX as usize {
        return Err(Error::file(path, format!("truncated: {len} bytes, shorter than a partial file's header")));
    }
    let version = u32::from_le_bytes(prefix[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(Error::file(
            path,
            format!("partial file format version {version}: this octoray reads version {FORMAT_VERSION}"),
        ));
    }
    let header_len = u32::from_le_bytes(prefix[12..16].try_into().expect("4 bytes"));
    if header_len > MAX_HEADER {
        return Err(Error::file(
            path,
            format!(
                "corrupt: its header says the header is {header_len} bytes, more than the {} a header can be",
                human_bytes(MAX_HEADER as u64)
            ),
        ));
    }
    if PREFIX + header_len as u64 > len {
        return Err(Error::file(
            path,
            format!("truncated: {len} bytes, but its header says the header alone is {header_len} bytes"),
        ));
    }
    let mut json = vec![0u8; header_len as usize];
    f.read_exact(&mut json).map_err(|e| Error::io(path, &e))?;
    let value: Value = serde_json::from_slice(&json).map_err(|e| Error::file(path, format!("corrupt header: {e}")))?;
    let header = PartHeader::from_json(&value).map_err(|m| Error::file(path, format!("corrupt header: {m}")))?;
    // At most 32768² pixels of 24 bytes and a 64 MiB header: no overflow, checked all the same.
    let want =
        header.file_len(header_len as u64).ok_or_else(|| Error::file(path, "corrupt header: its size overflows"))?;
    if len < want {
        return Err(Error::file(path, format!("truncated: {len} bytes, expected {want} for its region")));
    }
    if len > want {
        return Err(Error::file(path, format!("corrupt: {len} bytes, expected {want} for its region")));
    }
    Ok((header, header_len))
}

fn read_up_to(f: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match f.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// A reader that also digests what passes through it (the checksum).
struct DigestingReader<R> {
    inner: R,
    digest: Digester,
}

impl<R: Read> Read for DigestingReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.digest.update(&buf[..n]);
        Ok(n)
    }
}

/// Reads a partial file row by row: its header, then each row of its region's sums, given to
/// `row` with its image row `y` as it is read (one row in memory at a time). Checks the
/// checksum once every byte is read, so a file changed since [`read_header`] or corrupted on
/// its way is an error (after `row` has seen its rows: a caller keeps nothing of a failed read).
pub fn read_rows(path: &Path, mut row: impl FnMut(u32, &[PixelSum])) -> Result<PartHeader> {
    let (file, len) = open_regular_file(path, FileKind::Partial)?;
    let mut r = DigestingReader { inner: std::io::BufReader::with_capacity(1 << 20, file), digest: Digester::new() };
    let (header, _) = read_header_from(&mut r, len, path)?;
    let g = header.region;
    let w = g.width() as usize;
    let mut bytes = vec![0u8; w * PIXEL_BYTES as usize];
    let mut sums = vec![PixelSum::default(); w];
    let truncated = |e: std::io::Error| match e.kind() {
        std::io::ErrorKind::UnexpectedEof => Error::file(path, "truncated: it changed while it was being read"),
        _ => Error::io(path, &e),
    };
    for y in g.y0..g.y1 {
        r.read_exact(&mut bytes).map_err(truncated)?;
        for (s, p) in sums.iter_mut().zip(bytes.chunks_exact(PIXEL_BYTES as usize)) {
            *s = PixelSum::from_fixed(std::array::from_fn(|c| {
                i64::from_le_bytes(p[c * 8..c * 8 + 8].try_into().expect("8 bytes"))
            }));
        }
        row(y, &sums);
    }
    let digest = r.digest.finish().word();
    let mut sum = [0u8; CHECKSUM as usize];
    r.inner.read_exact(&mut sum).map_err(truncated)?;
    if digest != u64::from_le_bytes(sum) {
        return Err(Error::file(path, "corrupt: its checksum does not match its contents"));
    }
    Ok(header)
}

/// Reads a partial file whole: its header and its region's sums, row-major ([`read_rows`]).
pub fn read_partial(path: &Path) -> Result<(PartHeader, Vec<PixelSum>)> {
    let header = read_header(path)?;
    let what = format!("reading the {}x{} region of {}", header.region.width(), header.region.height(), path.display());
    let mut sums: Vec<PixelSum> = Vec::new();
    let n = header.pixels();
    let bytes = n.saturating_mul(std::mem::size_of::<PixelSum>() as u64);
    crate::memory::check_available(&what, bytes)?;
    sums.reserve_exact(n as usize);
    let read = read_rows(path, |_, row| sums.extend_from_slice(row))?;
    if read != header {
        return Err(Error::file(path, "changed while it was being read"));
    }
    Ok((read, sums))
}
