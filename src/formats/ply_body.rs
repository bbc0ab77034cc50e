//! The body of a PLY file: binary (little- or big-endian) read in place from the file's bytes,
//! with no allocation per record; ASCII read in parallel chunks of lines.

use crate::formats::ply::{Element, Encoding, Header, Kind, Layout, Scalar};
use crate::scene::limits;
use crate::{Error, Result};
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use std::ops::Range;
use std::path::Path;

/// What octoray keeps of a PLY body.
#[derive(Default)]
pub(crate) struct Body {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub tris: Vec<[u32; 3]>,
}

pub(crate) fn read_body(bytes: &[u8], h: &Header, layout: &Layout, path: &Path) -> Result<Body> {
    match h.encoding {
        Encoding::Ascii => ascii_body(bytes, h, layout, path),
        Encoding::BinaryLe => binary_body::<false>(bytes, h, layout, path),
        Encoding::BinaryBe => binary_body::<true>(bytes, h, layout, path),
    }
}

/// Below this many records a loop runs on the calling thread alone.
const PAR_MIN: usize = 1 << 14;

/// The property slots of a vertex record: x, y, z, nx, ny, nz, u, v.
fn vertex_slots(e: &Element, layout: &Layout) -> Vec<Option<usize>> {
    let mut slots = vec![None; e.props.len()];
    for (k, &i) in layout.xyz.iter().enumerate() {
        slots[i] = Some(k);
    }
    for (k, &i) in layout.normal.iter().flatten().enumerate() {
        slots[i] = Some(3 + k);
    }
    for (k, &i) in layout.uv.iter().flatten().enumerate() {
        slots[i] = Some(6 + k);
    }
    slots
}

// ---------------------------------------------------------------------------------------------
// Binary

#[inline(always)]
fn bytes_n<const N: usize, const BE: bool>(b: &[u8]) -> [u8; N] {
    let mut a = [0u8; N];
    a.copy_from_slice(&b[..N]);
    if BE {
        a.reverse();
    }
    a
}

/// The scalar of type `ty` at the start of `b` (at least `ty.size()` bytes), as f32.
#[inline(always)]
fn read_f32<const BE: bool>(b: &[u8], ty: Scalar) -> f32 {
    match ty {
        Scalar::F32 => f32::from_le_bytes(bytes_n::<4, BE>(b)),
        Scalar::F64 => f64::from_le_bytes(bytes_n::<8, BE>(b)) as f32,
        _ => read_int::<BE>(b, ty) as f32,
    }
}

/// The integer of type `ty` at the start of `b` (at least `ty.size()` bytes); float types
/// (never a list count or an index: the header reader rules them out) read as their value.
#[inline(always)]
fn read_int<const BE: bool>(b: &[u8], ty: Scalar) -> i64 {
    match ty {
        Scalar::I8 => b[0] as i8 as i64,
        Scalar::U8 => b[0] as i64,
        Scalar::I16 => i16::from_le_bytes(bytes_n::<2, BE>(b)) as i64,
        Scalar::U16 => u16::from_le_bytes(bytes_n::<2, BE>(b)) as i64,
        Scalar::I32 => i32::from_le_bytes(bytes_n::<4, BE>(b)) as i64,
        Scalar::U32 => u32::from_le_bytes(bytes_n::<4, BE>(b)) as i64,
        Scalar::F32 | Scalar::F64 => read_f32::<BE>(b, ty) as i64,
    }
}

/// A reader's position in a binary body, which knows where it is for messages.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl<'a> Cursor<'a> {
    /// The next `n` bytes of record `r` of element `e`, or the error of a truncated body.
    #[inline]
    fn take(&mut self, n: usize, e: &Element, r: usize) -> Result<&'a [u8]> {
        match self.pos.checked_add(n) {
            Some(end) if end <= self.bytes.len() => {
                let s = &self.bytes[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            _ => Err(self.truncated(e, r)),
        }
    }
    fn truncated(&self, e: &Element, r: usize) -> Error {
        Error::file(
            self.path,
            format!(
                "truncated binary body: element `{}` record {r} (byte {}) runs past the end of the file ({} bytes)",
                e.name,
                self.pos,
                self.bytes.len()
            ),
        )
    }
    /// A list's length from its count bytes.
    fn list_len<const BE: bool>(&self, b: &[u8], ty: Scalar, e: &Element, r: usize, at: usize) -> Result<usize> {
        let n = read_int::<BE>(b, ty);
        usize::try_from(n).map_err(|_| {
            Error::file(self.path, format!("element `{}` record {r} (byte {at}): negative list length {n}", e.name))
        })
    }
}

fn binary_body<const BE: bool>(bytes: &[u8], h: &Header, layout: &Layout, path: &Path) -> Result<Body> {
    let mut c = Cursor { bytes, pos: h.body_start, path };
    let mut body = Body::default();
    let nverts = h.elements[layout.vertex].count;
    for (ei, e) in h.elements.iter().enumerate() {
        if ei == layout.vertex {
            binary_vertices::<BE>(&mut c, e, layout, &mut body)?;
        } else if let Some((_, list)) = layout.face.filter(|&(f, _)| f == ei) {
            body.tris = match binary_triangles::<BE>(&c, e, nverts) {
                Some((tris, len)) => {
                    c.pos += len;
                    tris
                }
                None => binary_faces::<BE>(&mut c, e, list, nverts)?,
            };
        } else if let Some(size) = e.fixed_size() {
            let n = e.count.checked_mul(size).filter(|&n| n <= bytes.len() - c.pos);
            match n {
                Some(n) => c.pos += n,
                None => {
                    c.pos += (bytes.len() - c.pos) / size.max(1) * size;
                    return Err(c.truncated(e, (c.pos - h.body_start) / size.max(1)));
                }
            }
        } else {
            for r in 0..e.count {
                skip_record::<BE>(&mut c, e, r)?;
            }
        }
    }
    let rest = &bytes[c.pos..];
    if !rest.iter().all(u8::is_ascii_whitespace) {
        return Err(Error::file(
            path,
            format!(
                "trailing data: {} bytes after the last record of the last element (from byte {}): the header \
                 announces fewer records, or smaller ones, than the body holds",
                rest.len(),
                c.pos
            ),
        ));
    }
    Ok(body)
}

/// Steps over one record of `e`, reading only its list counts.
fn skip_record<const BE: bool>(c: &mut Cursor, e: &Element, r: usize) -> Result<()> {
    for p in &e.props {
        match p.kind {
            Kind::Scalar(s) => {
                c.take(s.size(), e, r)?;
            }
            Kind::List { count, item } => {
                let at = c.pos;
                let b = c.take(count.size(), e, r)?;
                let n = c.list_len::<BE>(b, count, e, r, at)?;
                c.take(n.saturating_mul(item.size()), e, r)?;
            }
        }
    }
    Ok(())
}

fn binary_vertices<const BE: bool>(c: &mut Cursor, e: &Element, layout: &Layout, body: &mut Body) -> Result<()> {
    let slots = vertex_slots(e, layout);
    let start = c.pos;
    if let Some(stride) = e.fixed_size() {
        // Fixed-size records: read in place, in parallel.
        let mut offsets = Vec::with_capacity(e.props.len());
        let mut types = Vec::with_capacity(e.props.len());
        let mut off = 0;
        for p in &e.props {
            let Kind::Scalar(s) = p.kind else { unreachable!("fixed-size records have scalars only") };
            offsets.push(off);
            types.push(s);
            off += s.size();
        }
        let n = e.count.checked_mul(stride).filter(|&n| n <= c.bytes.len() - start);
        let Some(n) = n else {
            c.pos += (c.bytes.len() - start) / stride.max(1) * stride;
            return Err(c.truncated(e, (c.pos - start) / stride.max(1)));
        };
        let data = &c.bytes[start..start + n];
        c.pos += n;
        let get = |rec: &[u8], i: usize| read_f32::<BE>(&rec[offsets[i]..], types[i]);
        let records = || data.par_chunks_exact(stride.max(1)).with_min_len(PAR_MIN);
        let [x, y, z] = layout.xyz;
        records().map(|r| Vec3::new(get(r, x), get(r, y), get(r, z))).collect_into_vec(&mut body.positions);
        if let Some([x, y, z]) = layout.normal {
            records().map(|r| Vec3::new(get(r, x), get(r, y), get(r, z))).collect_into_vec(&mut body.normals);
        }
        if let Some([u, v]) = layout.uv {
            records().map(|r| Vec2::new(get(r, u), get(r, v))).collect_into_vec(&mut body.uvs);
        }
        let at = |r: usize| format!("byte {}", start + r * stride);
        let raw = |r: usize, pi: usize| raw_f64::<BE>(c.bytes, e, start + r * stride, pi);
        return check_finite(body, (e, layout), (&at, &raw), c.path);
    }
    // Records with lists: walked one by one, each value read where it lies.
    let mut record_starts = Vec::new();
    body.positions.reserve(e.count);
    for r in 0..e.count {
        record_starts.push(c.pos);
        let mut v = [0f32; 8];
        for (p, slot) in e.props.iter().zip(&slots) {
            match p.kind {
                Kind::Scalar(s) => {
                    let b = c.take(s.size(), e, r)?;
                    if let Some(k) = *slot {
                        v[k] = read_f32::<BE>(b, s);
                    }
                }
                Kind::List { count, item } => {
                    let at = c.pos;
                    let b = c.take(count.size(), e, r)?;
                    let n = c.list_len::<BE>(b, count, e, r, at)?;
                    c.take(n.saturating_mul(item.size()), e, r)?;
                }
            }
        }
        push_vertex(body, layout, &v);
    }
    let at = |r: usize| format!("byte {}", record_starts[r]);
    let raw = |r: usize, pi: usize| raw_f64::<BE>(c.bytes, e, record_starts[r], pi);
    check_finite(body, (e, layout), (&at, &raw), c.path)
}

/// Property `pi` of the record of `e` at byte `start`, where it is a double: the value as the
/// file writes it (to tell a double that overflows f32 from one that is not finite).
fn raw_f64<const BE: bool>(bytes: &[u8], e: &Element, start: usize, pi: usize) -> Option<f64> {
    let mut at = start;
    for (i, p) in e.props.iter().enumerate() {
        match p.kind {
            Kind::Scalar(Scalar::F64) if i == pi => {
                return Some(f64::from_le_bytes(bytes_n::<8, BE>(bytes.get(at..)?)));
            }
            Kind::Scalar(_) if i == pi => return None,
            Kind::Scalar(s) => at += s.size(),
            Kind::List { count, item } => {
                let n = usize::try_from(read_int::<BE>(bytes.get(at..at + count.size())?, count)).ok()?;
                at += count.size() + n.checked_mul(item.size())?;
            }
        }
    }
    None
}

fn push_vertex(body: &mut Body, layout: &Layout, v: &[f32; 8]) {
    body.positions.push(Vec3::new(v[0], v[1], v[2]));
    if layout.normal.is_some() {
        body.normals.push(Vec3::new(v[3], v[4], v[5]));
    }
    if layout.uv.is_some() {
        body.uvs.push(Vec2::new(v[6], v[7]));
    }
}

/// A vertex record's place in messages (`byte 1234`), and property `pi` of record `r` as the
/// file writes it where it is a double.
type Places<'a> = (&'a dyn Fn(usize) -> String, &'a dyn Fn(usize, usize) -> Option<f64>);

/// An error naming the first vertex with a value that is not finite (or a double beyond f32's
/// range, named as such), or a position beyond [`limits::MAX_COORDINATE`].
fn check_finite(body: &Body, (e, layout): (&Element, &Layout), (at, raw): Places, path: &Path) -> Result<()> {
    let bad3 = |a: &[Vec3]| a.par_iter().with_min_len(PAR_MIN).position_first(|p| !p.is_finite());
    let bad2 = |a: &[Vec2]| a.par_iter().with_min_len(PAR_MIN).position_first(|p| !p.is_finite());
    const FAR: &str = "position beyond the bound";
    let beyond = |p: &Vec3| p.abs().max_element() > limits::MAX_COORDINATE;
    let far = body.positions.par_iter().with_min_len(PAR_MIN).position_first(|p| p.is_finite() && beyond(p));
    let found = [
        bad3(&body.positions).map(|r| (r, "position", body.positions[r].to_array().to_vec())),
        bad3(&body.normals).map(|r| (r, "normal", body.normals[r].to_array().to_vec())),
        bad2(&body.uvs).map(|r| (r, "texture coordinate", body.uvs[r].to_array().to_vec())),
        far.map(|r| (r, FAR, Vec::new())),
    ];
    match found.into_iter().flatten().min_by_key(|f| f.0) {
        None => Ok(()),
        Some((r, FAR, _)) => {
            let p = body.positions[r];
            let what = format!("element `{}` record {r} ({}): position ({}, {}, {})", e.name, at(r), p.x, p.y, p.z);
            let (_, msg) = limits::point_error(what, p).unwrap_or_default();
            Err(Error::file(path, msg))
        }
        Some((r, what, v)) => {
            // The property of the first value that is not finite: a double that overflows f32?
            let j = v.iter().position(|x| !x.is_finite()).unwrap_or(0);
            let pi = match what {
                "position" => Some(layout.xyz[j]),
                "normal" => layout.normal.map(|n| n[j]),
                _ => layout.uv.map(|u| u[j]),
            };
            if let Some(pi) = pi
                && let Some(x) = raw(r, pi).filter(|x| x.is_finite())
            {
                return Err(Error::file(
                    path,
                    format!(
                        "element `{}` record {r} ({}): `{}` value {x:e} overflows a 32-bit float (at most ±3.4e38)",
                        e.name,
                        at(r),
                        e.props[pi].name
                    ),
                ));
            }
            let v: Vec<String> = v.iter().map(f32::to_string).collect();
            Err(Error::file(
                path,
                format!("element `{}` record {r} ({}): {what} ({}) is not finite", e.name, at(r), v.join(", ")),
            ))
        }
    }
}

/// Appends the fan triangulation of a face, exactly as OBJ polygons are triangulated (tobj's
/// reading): (a, b, c), (a, c, d), ...; one corner gives (a, a, a) and two (a, b, b), which
/// the scene skips and counts as zero-area triangles.
#[inline]
fn fan(tris: &mut Vec<[u32; 3]>, index: impl Fn(usize) -> Result<u32>, n: usize) -> Result<()> {
    match n {
        0 => {}
        1 => {
            let a = index(0)?;
            tris.push([a, a, a]);
        }
        2 => {
            let (a, b) = (index(0)?, index(1)?);
            tris.push([a, b, b]);
        }
        _ => {
            let a = index(0)?;
            let mut b = index(1)?;
            for k in 2..n {
                let c = index(k)?;
                tris.push([a, b, c]);
                b = c;
            }
        }
    }
    Ok(())
}

/// `place` is empty (ASCII: the error names the line) or ` (byte N)`.
fn index_error(e: &Element, r: usize, place: &str, i: i64, nverts: usize) -> String {
    let s = if nverts == 1 { "vertex" } else { "vertices" };
    format!("element `{}` record {r}{place}: vertex index {i} out of range: the file has {nverts} {s}", e.name)
}

/// The common face element, one list per record and every face a triangle with indices in
/// range, checked and read in parallel as fixed-size records: the triangles and the bytes they
/// took. None for any other element or record (the sequential walk reads it, and names the
/// record at fault).
fn binary_triangles<const BE: bool>(c: &Cursor, e: &Element, nverts: usize) -> Option<(Vec<[u32; 3]>, usize)> {
    let [p] = e.props.as_slice() else { return None };
    let Kind::List { count, item } = p.kind else { return None };
    let (cs, is) = (count.size(), item.size());
    let stride = cs + 3 * is;
    let len = e.count.checked_mul(stride)?;
    let data = c.bytes.get(c.pos..c.pos.checked_add(len)?)?;
    let index = |r: &[u8], k: usize| read_int::<BE>(&r[cs + k * is..], item);
    let records = || data.par_chunks_exact(stride).with_min_len(PAR_MIN);
    let bad = |r: &[u8]| read_int::<BE>(r, count) != 3 || (0..3).any(|k| !(0..nverts as i64).contains(&index(r, k)));
    if records().any(bad) {
        return None;
    }
    let mut tris = Vec::new();
    records().map(|r| [0, 1, 2].map(|k| index(r, k) as u32)).collect_into_vec(&mut tris);
    Some((tris, len))
}

fn binary_faces<const BE: bool>(c: &mut Cursor, e: &Element, list: usize, nverts: usize) -> Result<Vec<[u32; 3]>> {
    let mut tris = Vec::with_capacity(e.count);
    let path = c.path;
    for r in 0..e.count {
        let record = c.pos;
        for (pi, p) in e.props.iter().enumerate() {
            match p.kind {
                Kind::Scalar(s) => {
                    c.take(s.size(), e, r)?;
                }
                Kind::List { count, item } => {
                    let at = c.pos;
                    let b = c.take(count.size(), e, r)?;
                    let n = c.list_len::<BE>(b, count, e, r, at)?;
                    let items = c.take(n.saturating_mul(item.size()), e, r)?;
                    if pi == list {
                        let size = item.size();
                        let index = |k: usize| {
                            let i = read_int::<BE>(&items[k * size..], item);
                            if (0..nverts as i64).contains(&i) {
                                Ok(i as u32)
                            } else {
                                Err(Error::file(path, index_error(e, r, &format!(" (byte {record})"), i, nverts)))
                            }
                        };
                        fan(&mut tris, index, n)?;
                    }
                }
            }
        }
    }
    Ok(tris)
}

// ---------------------------------------------------------------------------------------------
// ASCII

/// `text` cut into pieces of about `target` bytes that end at a newline (or the end).
pub(crate) fn line_chunks(text: &[u8], target: usize) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    while start < text.len() {
        let mut end = (start + target.max(1)).min(text.len());
        if end < text.len() {
            end = text[end..].iter().position(|&b| b == b'\n').map_or(text.len(), |i| end + i + 1);
        }
        out.push(start..end);
        start = end;
    }
    out
}

/// Bytes per chunk of an ASCII body: large enough that the per-chunk work is negligible,
/// small enough that both cores share a mid-sized file.
pub(crate) const CHUNK: usize = 1 << 20;

fn is_blank(line: &[u8]) -> bool {
    line.iter().all(u8::is_ascii_whitespace)
}

/// Lines and non-blank lines (records) of a chunk.
fn count_lines(chunk: &[u8]) -> (usize, usize) {
    let mut lines = 0;
    let mut records = 0;
    for line in chunk.split(|&b| b == b'\n') {
        lines += 1;
        records += !is_blank(line) as usize;
    }
    // A chunk ending with a newline has no line after it.
    if chunk.last() == Some(&b'\n') {
        lines -= 1;
    }
    (lines, records)
}

/// What one chunk of an ASCII body gives, or its first error (line, message).
#[derive(Default)]
struct ChunkOut {
    body: Body,
    error: Option<(usize, String)>,
}

fn ascii_body(bytes: &[u8], h: &Header, layout: &Layout, path: &Path) -> Result<Body> {
    let text = &bytes[h.body_start..];
    let chunks = line_chunks(text, CHUNK);
    let counts: Vec<(usize, usize)> = chunks.par_iter().map(|r| count_lines(&text[r.clone()])).collect();
    // Records of each element, in order; elements without properties take no lines.
    let mut ends = Vec::with_capacity(h.elements.len());
    let mut total = 0usize;
    for e in &h.elements {
        total += if e.props.is_empty() { 0 } else { e.count };
        ends.push(total);
    }
    let have: usize = counts.iter().map(|c| c.1).sum();
    if have < total {
        let lines: usize = h.header_lines + counts.iter().map(|c| c.0).sum::<usize>();
        let e = ends.iter().position(|&end| end > have).unwrap_or(0);
        let missing = ends[e] - have;
        return Err(Error::at(
            path,
            lines.max(1),
            None,
            format!(
                "the ASCII body ends after {have} records, but the header announces {total} (element `{}` is missing \
                 {missing} record{})",
                h.elements[e].name,
                if missing == 1 { "" } else { "s" }
            ),
        ));
    }
    let mut first = Vec::with_capacity(chunks.len());
    let (mut line, mut record) = (h.header_lines + 1, 0);
    for &(l, r) in &counts {
        first.push((line, record));
        line += l;
        record += r;
    }
    if have > total {
        // The line of record `total`, the first the header does not announce.
        let c = first.partition_point(|&(_, rec)| rec <= total) - 1;
        let (mut line, mut rec) = first[c];
        for raw in text[chunks[c].clone()].split(|&b| b == b'\n') {
            if !is_blank(raw) {
                if rec == total {
                    break;
                }
                rec += 1;
            }
            line += 1;
        }
        return Err(Error::at(
            path,
            line,
            None,
            format!("trailing data: the ASCII body has {have} records, but the header announces {total}"),
        ));
    }
    let slots = vertex_slots(&h.elements[layout.vertex], layout);
    let cx = AsciiCx { h, layout, ends: &ends, slots: &slots };
    let outs: Vec<ChunkOut> =
        chunks.par_iter().zip(&first).map(|(r, &(line, record))| cx.chunk(&text[r.clone()], line, record)).collect();
    let mut body = Body::default();
    for o in &outs {
        if let Some((line, msg)) = &o.error {
            return Err(Error::at(path, *line, None, msg.clone()));
        }
    }
    let sum = |f: fn(&ChunkOut) -> usize| outs.iter().map(f).sum::<usize>();
    body.positions.reserve_exact(sum(|o| o.body.positions.len()));
    body.normals.reserve_exact(sum(|o| o.body.normals.len()));
    body.uvs.reserve_exact(sum(|o| o.body.uvs.len()));
    body.tris.reserve_exact(sum(|o| o.body.tris.len()));
    for o in outs {
        body.positions.extend_from_slice(&o.body.positions);
        body.normals.extend_from_slice(&o.body.normals);
        body.uvs.extend_from_slice(&o.body.uvs);
        body.tris.extend_from_slice(&o.body.tris);
    }
    Ok(body)
}

struct AsciiCx<'a> {
    h: &'a Header,
    layout: &'a Layout,
    /// One past the last record of each element.
    ends: &'a [usize],
    slots: &'a [Option<usize>],
}

impl AsciiCx<'_> {
    /// Parses the records of one chunk, whose first line is `line` and first record `record`.
    fn chunk(&self, chunk: &[u8], mut line: usize, mut record: usize) -> ChunkOut {
        let mut out = ChunkOut::default();
        let total = self.ends.last().copied().unwrap_or(0);
        let mut e = self.ends.partition_point(|&end| end <= record);
        let mut scratch = Vec::new();
        for raw in chunk.split(|&b| b == b'\n') {
            if record >= total {
                break;
            }
            if !is_blank(raw) {
                while self.ends[e] <= record {
                    e += 1;
                }
                let start = if e == 0 { 0 } else { self.ends[e - 1] };
                if let Err(msg) = self.record(raw, e, record - start, &mut out.body, &mut scratch) {
                    out.error = Some((line, msg));
                    return out;
                }
                record += 1;
            }
            line += 1;
        }
        out
    }

    /// Parses record `r` of element `e`; an error is the message for its line. `scratch` holds a
    /// face's indices (kept between records: no allocation per face).
    fn record(&self, raw: &[u8], e: usize, r: usize, body: &mut Body, scratch: &mut Vec<u32>) -> Result<(), String> {
        let el = &self.h.elements[e];
        let is_vertex = e == self.layout.vertex;
        let face_list = self.layout.face.filter(|&(f, _)| f == e).map(|(_, l)| l);
        if !is_vertex && face_list.is_none() {
            return Ok(());
        }
        let at = || format!("element `{}` record {r}", el.name);
        let text = std::str::from_utf8(raw).map_err(|_| format!("{}: the line is not text", at()))?;
        let mut words = text.split_ascii_whitespace();
        let mut v = [0f32; 8];
        for (pi, p) in el.props.iter().enumerate() {
            let short = || format!("{}: too few values (none for `{}`)", at(), p.name);
            let w = words.next().ok_or_else(short)?;
            match p.kind {
                Kind::Scalar(ty) => {
                    ty.parse_ascii(w).map_err(|why| format!("{}: `{}` value {why}", at(), p.name))?;
                    if let Some(k) = self.slots.get(pi).copied().flatten().filter(|_| is_vertex) {
                        // Read straight as f32 (not through f64: that rounds twice).
                        let x: f32 =
                            w.parse().map_err(|_| format!("{}: `{}` value `{w}` is not a number", at(), p.name))?;
                        if !x.is_finite() {
                            return Err(format!("{}: `{}` value `{w}` is not finite", at(), p.name));
                        }
                        // Slots 0 to 2 are the position's x, y and z.
                        if k < 3
                            && let Some(msg) = limits::coordinate_error(format_args!("{}: `{}`", at(), p.name), x)
                        {
                            return Err(msg);
                        }
                        v[k] = x;
                    }
                }
                Kind::List { count, item } => {
                    let n =
                        count.parse_ascii(w).map_err(|why| format!("{}: length of list `{}`: {why}", at(), p.name))?
                            as usize;
                    let few = |got: usize| {
                        format!("{}: list `{}` announces {n} values, but the line has {got} after it", at(), p.name)
                    };
                    if Some(pi) == face_list {
                        let nverts = self.h.elements[self.layout.vertex].count;
                        scratch.clear();
                        for got in 0..n {
                            let w = words.next().ok_or_else(|| few(got))?;
                            let i = item.parse_ascii(w).map_err(|why| format!("{}: vertex index {why}", at()))? as i64;
                            if !(0..nverts as i64).contains(&i) {
                                return Err(index_error(el, r, "", i, nverts));
                            }
                            scratch.push(i as u32);
                        }
                        fan(&mut body.tris, |k| Ok(scratch[k]), n).map_err(|e| e.msg)?;
                    } else {
                        for got in 0..n {
                            words.next().ok_or_else(|| few(got))?;
                        }
                    }
                }
            }
        }
        let extra = words.count();
        if extra > 0 {
            return Err(format!(
                "{}: {extra} value{} more than its {} propert{}",
                at(),
                if extra == 1 { "" } else { "s" },
                el.props.len(),
                if el.props.len() == 1 { "y" } else { "ies" }
            ));
        }
        if is_vertex {
            push_vertex(body, self.layout, &v);
        }
        Ok(())
    }
}
