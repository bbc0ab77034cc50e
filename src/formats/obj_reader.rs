//! The OBJ geometry reader: the text cut into chunks of whole lines and each chunk parsed on
//! its own thread, after a first parallel pass that counts every chunk's lines and `v`, `vt`
//! and `vn` statements (so relative indices and line numbers resolve in place).
//!
//! It reads every statement as tobj (which parsed OBJ files before) reads it, and reports the
//! same errors with the same messages and precedence: first the checks of numbers and face
//! indices, which name the line and column (the first in the file wins), then the statements
//! tobj rejects, at their line, with the statement's text, tobj's message and what was expected
//! (`bad OBJ statement `vn 1 2`: normal parse error; expected `vn x y z` with 3 numbers`).

use crate::formats::mtl::{expected_obj, statement_error};
use crate::formats::ply_body::{CHUNK, line_chunks};
use crate::scene::{NO_INDEX, limits};
use crate::{Error, Result};
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use std::path::Path;

/// The geometry of an OBJ file, and the statements that split it into tobj's models.
#[derive(Default)]
pub(crate) struct ObjGeometry {
    pub positions: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub normals: Vec<Vec3>,
    /// Position indices of each triangle (polygons fan-triangulated).
    pub tris: Vec<[u32; 3]>,
    /// UV (normal) indices of each triangle, `NO_INDEX` for a corner without one; empty when
    /// no corner has one.
    pub tri_uvs: Vec<[u32; 3]>,
    pub tri_normals: Vec<[u32; 3]>,
    /// `o`/`g` and `usemtl` statements, each with the number of triangles before it.
    pub events: Vec<(usize, Event)>,
    pub mtllibs: Vec<Mtllib>,
}

pub(crate) enum Event {
    /// `o` or `g`: the name of the models that follow.
    Name(String),
    /// `usemtl NAME`, after `libs` `mtllib` statements.
    Usemtl { name: String, libs: usize },
}

/// An `mtllib` statement: its line and column, and the file it names (tobj's reading).
pub(crate) struct Mtllib {
    pub line: usize,
    pub col: usize,
    pub name: String,
}

/// tobj's messages (its `LoadError`'s display) for the statements it rejects.
const POSITION: &str = "position parse error";
const SCALING: &str = "scaling (w) by zero";
const COLOR: &str = "color parse error (too many or too few components)";
const NORMAL: &str = "normal parse error";
const TEXCOORD: &str = "texcoord parse error";
const FACE: &str = "face parse error";
const MATERIAL: &str = "material parse error";
const POLYGON: &str = "invalid polygon";

/// Counts of one chunk, or the totals before it.
#[derive(Clone, Copy, Default)]
struct Counts {
    lines: usize,
    /// `v`, `vt`, `vn` statements.
    v: [usize; 3],
    mtllibs: usize,
}

fn head_kind(line: &str) -> Option<usize> {
    match line.split_whitespace().next() {
        Some("v") => Some(0),
        Some("vt") => Some(1),
        Some("vn") => Some(2),
        _ => None,
    }
}

fn count(chunk: &str) -> Counts {
    let mut c = Counts::default();
    for line in chunk.lines() {
        c.lines += 1;
        let first = line.trim_start().as_bytes();
        if first.first() == Some(&b'v') {
            if let Some(k) = head_kind(line) {
                c.v[k] += 1;
            }
        } else if first.starts_with(b"mtllib") && line.split_whitespace().next() == Some("mtllib") {
            c.mtllibs += 1;
        }
    }
    c
}

/// Parses the OBJ text `src` of the file `path`.
pub(crate) fn read_obj(src: &str, path: &Path) -> Result<ObjGeometry> {
    let chunks: Vec<&str> = line_chunks(src.as_bytes(), CHUNK).into_iter().map(|r| &src[r]).collect();
    let counts: Vec<Counts> = chunks.par_iter().map(|c| count(c)).collect();
    let mut before = Vec::with_capacity(counts.len());
    let mut total = Counts::default();
    for c in &counts {
        before.push(total);
        total.lines += c.lines;
        for k in 0..3 {
            total.v[k] += c.v[k];
        }
        total.mtllibs += c.mtllibs;
    }
    if total.v.iter().any(|&n| n >= NO_INDEX as usize) {
        return Err(Error::file(path, "more than 4294967294 `v`, `vt` or `vn` lines"));
    }
    let outs: Vec<Chunk> = chunks
        .par_iter()
        .zip(&before)
        .map(|(text, &b)| {
            let mut c = Chunk { before: b, total: total.v, seen: b.v, ..Default::default() };
            c.parse(text);
            c
        })
        .collect();
    if let Some((line, col, msg)) = outs.iter().find_map(|c| c.scan_error.clone()) {
        return Err(Error::at(path, line, Some(col), msg));
    }
    if let Some((line, msg)) = outs.iter().find_map(|c| c.statement_error) {
        return Err(Error::at(path, line, None, statement_error("OBJ", src, line, &msg, expected_obj)));
    }
    Ok(merge(outs))
}

/// The chunks' geometry in file order.
fn merge(outs: Vec<Chunk>) -> ObjGeometry {
    let mut g = ObjGeometry::default();
    let sum = |f: &dyn Fn(&Chunk) -> usize| outs.iter().map(f).sum::<usize>();
    g.positions.reserve_exact(sum(&|c| c.g.positions.len()));
    g.uvs.reserve_exact(sum(&|c| c.g.uvs.len()));
    g.normals.reserve_exact(sum(&|c| c.g.normals.len()));
    let ntris = sum(&|c| c.g.tris.len());
    g.tris.reserve_exact(ntris);
    let any_uvs = outs.iter().any(|c| !c.g.tri_uvs.is_empty());
    let any_normals = outs.iter().any(|c| !c.g.tri_normals.is_empty());
    for mut c in outs {
        let base = g.tris.len();
        g.positions.append(&mut c.g.positions);
        g.uvs.append(&mut c.g.uvs);
        g.normals.append(&mut c.g.normals);
        let n = c.g.tris.len();
        g.tris.append(&mut c.g.tris);
        for (any, from, to) in
            [(any_uvs, &mut c.g.tri_uvs, &mut g.tri_uvs), (any_normals, &mut c.g.tri_normals, &mut g.tri_normals)]
        {
            if any {
                to.reserve(ntris.saturating_sub(to.len()));
                from.resize(n, [NO_INDEX; 3]);
                to.append(from);
            }
        }
        g.events.extend(c.g.events.into_iter().map(|(at, e)| (at + base, e)));
        g.mtllibs.append(&mut c.g.mtllibs);
    }
    g
}

/// One chunk's parse.
#[derive(Default)]
struct Chunk {
    /// Lines, statements and `mtllib`s before the chunk, and `v`/`vt`/`vn` in the whole file.
    before: Counts,
    total: [usize; 3],
    /// `v`, `vt`, `vn` statements up to the current line (the pre-scan's count).
    seen: [usize; 3],
    g: ObjGeometry,
    /// The first error of the number and index checks: (line, column, message).
    scan_error: Option<(usize, usize, String)>,
    /// The first statement tobj rejects: (line, tobj's message).
    statement_error: Option<(usize, &'static str)>,
    /// A face's corners (v, vt, vn), kept between faces: no allocation per face.
    corners: Vec<[u32; 3]>,
}

/// 1-based character column of `word`, a slice of `line`.
fn col_of(line: &str, word: &str) -> usize {
    line[..word.as_ptr() as usize - line.as_ptr() as usize].chars().count() + 1
}

const WHAT: [&str; 3] = ["vertex", "texture coordinate", "normal"];
const KEY: [&str; 3] = ["v", "vt", "vn"];

impl Chunk {
    fn parse(&mut self, text: &str) {
        let mut ln = self.before.lines;
        for line in text.lines() {
            ln += 1;
            // ASCII whitespace is `split_whitespace`'s (tobj's) but for the vertical tab.
            if line.is_ascii() && !line.as_bytes().contains(&0x0b) {
                self.statement(ln, line, line.split_ascii_whitespace());
            } else {
                self.statement(ln, line, line.split_whitespace());
            }
        }
    }

    fn scan_fail(&mut self, ln: usize, line: &str, word: &str, msg: String) {
        if self.scan_error.is_none() {
            self.scan_error = Some((ln, col_of(line, word), msg));
        }
    }

    fn reject(&mut self, ln: usize, msg: &'static str) {
        if self.statement_error.is_none() {
            self.statement_error = Some((ln, msg));
        }
    }

    fn statement<'a>(&mut self, ln: usize, line: &'a str, mut words: impl Iterator<Item = &'a str>) {
        let Some(head) = words.next() else { return };
        match head {
            "v" | "vt" | "vn" => {
                let k = KEY.iter().position(|&h| h == head).unwrap_or(0);
                self.seen[k] += 1;
                // Up to 7 numbers matter to tobj; every one is checked for finiteness, and a
                // position's x, y and z against the coordinate bound (texture coordinates wrap,
                // normals are normalised; the mesh transform's result is checked in `mesh`).
                let mut vals = [Err(()); 8];
                let mut n = 0;
                for w in words {
                    let r = w.parse::<f32>();
                    if let Ok(x) = r {
                        if !x.is_finite() {
                            self.scan_fail(ln, line, w, format!("{} component `{w}` is not a finite number", WHAT[k]));
                        } else if k == 0
                            && n < 3
                            && let Some(msg) = limits::coordinate_error("a vertex component", x)
                        {
                            self.scan_fail(ln, line, w, msg);
                        }
                    }
                    if n < vals.len() {
                        vals[n] = r.map_err(|_| ());
                    }
                    n += 1;
                }
                self.vertex_statement(ln, k, &vals, n);
            }
            "f" | "l" | "p" => self.face(ln, line, words, head != "p"),
            "o" | "g" => {
                let size = line.chars().next().map_or(1, char::len_utf8);
                let name = line[size..].trim();
                let name = if name.is_empty() { "unnamed_object" } else { name };
                self.g.events.push((self.g.tris.len(), Event::Name(name.to_string())));
            }
            "mtllib" => {
                let name = line.split_once(' ').unwrap_or_default().1.trim().to_string();
                self.g.mtllibs.push(Mtllib { line: ln, col: col_of(line, head), name });
            }
            "usemtl" => {
                let name = line.split_once(' ').unwrap_or_default().1.trim();
                if name.is_empty() {
                    self.reject(ln, MATERIAL);
                } else {
                    let libs = self.before.mtllibs + self.g.mtllibs.len();
                    self.g.events.push((self.g.tris.len(), Event::Usemtl { name: name.to_string(), libs }));
                }
            }
            _ => {}
        }
    }

    /// A `v`, `vt` or `vn` statement as tobj reads it, from the first numbers of its line
    /// (`n` words in all).
    fn vertex_statement(&mut self, ln: usize, k: usize, vals: &[Result<f32, ()>; 8], n: usize) {
        let need = [3, 2, 3][k];
        let ok = |i: usize| vals[i].unwrap_or(0.0);
        if n < need || vals[..need].iter().any(Result::is_err) {
            self.reject(ln, [POSITION, TEXCOORD, NORMAL][k]);
        }
        match k {
            0 => {
                let mut p = Vec3::new(ok(0), ok(1), ok(2));
                match n {
                    4 => match vals[3] {
                        // tobj divides by w, and rejects a w of zero.
                        Ok(w) => {
                            if w == 0.0 {
                                self.reject(ln, SCALING);
                            } else {
                                p /= Vec3::splat(w);
                            }
                        }
                        Err(()) => self.reject(ln, POSITION),
                    },
                    5 | 7.. => self.reject(ln, COLOR),
                    _ => {}
                }
                self.g.positions.push(p);
            }
            1 => self.g.uvs.push(Vec2::new(ok(0), ok(1))),
            _ => self.g.normals.push(Vec3::new(ok(0), ok(1), ok(2))),
        }
    }

    /// An `f` or `l` statement (`p` only has its indices checked, as tobj ignores it).
    fn face<'a>(&mut self, ln: usize, line: &'a str, words: impl Iterator<Item = &'a str>, tobj_reads: bool) {
        let mut corners = std::mem::take(&mut self.corners);
        corners.clear();
        let mut rejected = false;
        for w in words {
            let mut c = [NO_INDEX; 3];
            // v, v/vt, v//vn or v/vt/vn: a slash is followed by an index, but for the empty vt
            // of v//vn (tobj takes `1/`, `1//` and `1///` for `1`; they are none of them).
            if w.ends_with('/') {
                self.scan_fail(ln, line, w, bad_face_vertex(w));
                rejected = true;
            }
            for (k, part) in w.split('/').enumerate() {
                if part.is_empty() {
                    if k == 0 {
                        self.scan_fail(ln, line, w, bad_face_vertex(w));
                        rejected = true;
                    }
                    continue;
                }
                let Ok(i) = part.parse::<i64>() else {
                    if k < 3 {
                        self.scan_fail(ln, line, w, bad_face_vertex(w));
                    }
                    rejected = true;
                    continue;
                };
                if k >= 3 {
                    rejected = true;
                    continue;
                }
                if i == 0 {
                    let msg = format!(
                        "face {} index 0 in `{w}`: OBJ indices start at 1 (negative ones count back from the last \
                         `{}` line)",
                        WHAT[k], KEY[k]
                    );
                    self.scan_fail(ln, line, w, msg);
                    continue;
                }
                let ok =
                    if i > 0 { (i as u64) <= self.total[k] as u64 } else { i.unsigned_abs() <= self.seen[k] as u64 };
                if !ok {
                    let msg = self.out_of_range(k, i, w);
                    self.scan_fail(ln, line, w, msg);
                    continue;
                }
                c[k] = if i > 0 { (i - 1) as u32 } else { (self.seen[k] as i64 + i) as u32 };
            }
            corners.push(c);
        }
        if tobj_reads {
            if rejected {
                self.reject(ln, FACE);
            } else if corners.is_empty() {
                self.reject(ln, POLYGON);
            } else {
                self.triangulate(&corners);
            }
        }
        self.corners = corners;
    }

    fn out_of_range(&self, k: usize, i: i64, w: &str) -> String {
        let n = if i > 0 { self.total[k] } else { self.seen[k] };
        let s = if n == 1 { "" } else { "s" };
        let key = KEY[k];
        let why = if i > 0 {
            format!("the file has {n} `{key}` line{s}")
        } else {
            format!("{n} `{key}` line{s} precede this face")
        };
        format!("face {} index {i} out of range in `{w}`: {why}", WHAT[k])
    }

    /// tobj's triangulation: a fan (a, b, c), (a, c, d), ...; one corner is (a, a, a) and two
    /// are (a, b, b), which the scene skips as zero-area triangles.
    fn triangulate(&mut self, c: &[[u32; 3]]) {
        let (a, b) = (c[0], c[1.min(c.len() - 1)]);
        match c.len() {
            1 => self.push_tri([a, a, a]),
            2 => self.push_tri([a, b, b]),
            _ => {
                for k in 2..c.len() {
                    self.push_tri([a, c[k - 1], c[k]]);
                }
            }
        }
    }

    fn push_tri(&mut self, t: [[u32; 3]; 3]) {
        let g = &mut self.g;
        g.tris.push(t.map(|c| c[0]));
        for (k, list) in [(1, &mut g.tri_uvs), (2, &mut g.tri_normals)] {
            let idx = t.map(|c| c[k]);
            if idx != [NO_INDEX; 3] || !list.is_empty() {
                list.resize(g.tris.len() - 1, [NO_INDEX; 3]);
                list.push(idx);
            }
        }
    }
}

fn bad_face_vertex(w: &str) -> String {
    format!("bad face vertex `{w}`: expected v, v/vt, v//vn or v/vt/vn indices")
}
