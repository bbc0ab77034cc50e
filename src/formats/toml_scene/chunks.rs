//! A TOML scene split at its top-level table headers, so that the arrays of tables that can be
//! long (`[[lights]]`, `[[spheres]]`, `[[triangles]]`, `[[meshes]]`) are parsed one element at
//! a time, each dropped once read.
//!
//! toml_edit's document keeps a span, a representation and decor for every value: a whole
//! scene of a million lights took 50 times its size (3.8 GB for 75 MB). Here the rest of the
//! file (the camera, settings, textures, materials, and any inline arrays) is one document
//! (the head, at most [`MAX_HEAD_BYTES`] of text), and each `[[lights]]` element is a document
//! of its own text, parsed when the lights are read. Every span is mapped back to the file, so
//! messages name the same lines and columns as a parse of the whole file would.
//!
//! The split needs only the tokens: a header is a `[` at the start of a line outside any array
//! or inline table (strings and comments are whole tokens, so brackets inside them do not
//! count). A header below a streamed element (`[lights.x]`) belongs to that element, as TOML
//! says; an element and the same key in the head (`lights = [...]` with `[[lights]]`) is
//! TOML's duplicate key.

use super::reader::{Cx, Tbl};
use crate::error::line_col;
use crate::{Error, Result};
use std::borrow::Cow;
use std::ops::Range;
use std::path::Path;
use toml_edit::{Document, Item, TableLike};
use toml_parser::lexer::TokenKind;

/// The arrays of tables read one element at a time.
pub(super) const STREAMED: [&str; 4] = ["lights", "spheres", "triangles", "meshes"];

/// Most text the head document may have (about 50 bytes of memory per byte of it).
pub(super) const MAX_HEAD_BYTES: usize = 16 << 20;

/// Some ranges of the file, parsed together as one document.
#[derive(Debug, Default)]
pub(super) struct Piece {
    ranges: Vec<Range<usize>>,
}

impl Piece {
    fn push(&mut self, r: Range<usize>) {
        match self.ranges.last_mut() {
            Some(last) if last.end == r.start => last.end = r.end,
            _ if r.is_empty() => {}
            _ => self.ranges.push(r),
        }
    }

    pub(super) fn len(&self) -> usize {
        self.ranges.iter().map(|r| r.len()).sum()
    }

    /// The piece's text: borrowed where it is one range of `src`.
    pub(super) fn text<'s>(&self, src: &'s str) -> Cow<'s, str> {
        match self.ranges.as_slice() {
            [] => Cow::Borrowed(""),
            [r] => Cow::Borrowed(&src[r.clone()]),
            rs => Cow::Owned(rs.iter().map(|r| &src[r.clone()]).collect()),
        }
    }

    /// (offset in the piece, offset in the file) where each range starts.
    pub(super) fn map(&self) -> Vec<(usize, usize)> {
        let mut at = 0;
        let mut out = Vec::with_capacity(self.ranges.len().max(1));
        for r in &self.ranges {
            out.push((at, r.start));
            at += r.len();
        }
        if out.is_empty() {
            out.push((0, 0));
        }
        out
    }
}

/// A file offset from an offset into a piece's text, given the piece's [`Piece::map`].
pub(super) fn to_file(map: &[(usize, usize)], offset: usize) -> usize {
    let i = map.partition_point(|&(p, _)| p <= offset).saturating_sub(1);
    let (p, f) = map[i];
    f + (offset - p)
}

/// The file, split: the head, and each streamed array's elements in order.
#[derive(Debug, Default)]
pub(super) struct Split {
    pub(super) head: Piece,
    /// Each element's own range (16 bytes an element: a million lights take 16 MB).
    elements: [Vec<Range<usize>>; 4],
    /// Tables below an element (`[lights.x]`), per array: (element, range), in file order
    /// (so by element). Rare.
    below: [Vec<(usize, Range<usize>)>; 4],
}

impl Split {
    /// How many elements streamed array `k` has.
    pub(super) fn count(&self, k: usize) -> usize {
        self.elements[k].len()
    }

    /// Element `i` of streamed array `k`, with the tables below it.
    pub(super) fn element(&self, k: usize, i: usize) -> Piece {
        let mut p = Piece::default();
        p.push(self.elements[k][i].clone());
        let below = &self.below[k];
        let from = below.partition_point(|(e, _)| *e < i);
        for (_, r) in below[from..].iter().take_while(|(e, _)| *e == i) {
            p.push(r.clone());
        }
        p
    }
}

/// What a top-level header starts.
enum Header {
    /// `[[lights]]`: element of streamed array k.
    Element(usize),
    /// `[lights.x]` or `[[lights.x]]`: a table below streamed array k.
    Below(usize),
    /// Anything else.
    Head,
}

fn header_kind(text: &str) -> Header {
    fn bare_key(s: &str) -> (&str, &str) {
        let n = s.bytes().take_while(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-')).count();
        (&s[..n], &s[n..])
    }
    let (double, inner) = match text.strip_prefix("[[") {
        Some(rest) => (true, rest),
        None => (false, &text[1..]),
    };
    let (key, after) = bare_key(inner.trim_start_matches([' ', '\t']));
    let after = after.trim_start_matches([' ', '\t']);
    match STREAMED.iter().position(|s| *s == key) {
        Some(k) if double && after.starts_with("]]") => Header::Element(k),
        Some(k) if after.starts_with('.') => Header::Below(k),
        _ => Header::Head,
    }
}

/// Byte offsets of the top-level table headers of `src`, in order, to `f`.
fn each_header_start(src: &str, mut f: impl FnMut(usize)) {
    let mut depth = 0usize;
    let mut line_start = true;
    for tok in toml_parser::Source::new(src).lex() {
        match tok.kind() {
            TokenKind::Newline => line_start = true,
            TokenKind::Whitespace | TokenKind::Comment => {}
            TokenKind::LeftSquareBracket | TokenKind::LeftCurlyBracket => {
                if depth == 0 && line_start && tok.kind() == TokenKind::LeftSquareBracket {
                    f(tok.span().start());
                }
                depth += 1;
                line_start = false;
            }
            TokenKind::RightSquareBracket | TokenKind::RightCurlyBracket => {
                depth = depth.saturating_sub(1);
                line_start = false;
            }
            _ => line_start = false,
        }
    }
}

/// Splits `src` into the head and the streamed elements.
pub(super) fn split(src: &str) -> Split {
    let mut out = Split::default();
    // Each section runs from its header to the next one (the first, from the file's start).
    let section = |out: &mut Split, r: Range<usize>| match header_kind(&src[r.clone()]) {
        Header::Element(k) => out.elements[k].push(r),
        Header::Below(k) if !out.elements[k].is_empty() => {
            let i = out.elements[k].len() - 1;
            out.below[k].push((i, r));
        }
        Header::Below(_) | Header::Head => out.head.push(r),
    };
    let mut prev: Option<usize> = None;
    each_header_start(src, |start| {
        match prev {
            None => out.head.push(0..start),
            Some(p) => section(&mut out, p..start),
        }
        prev = Some(start);
    });
    match prev {
        None => out.head.push(0..src.len()),
        Some(p) => section(&mut out, p..src.len()),
    }
    out
}

/// Parses a document's text; a syntax error names its line and column in the file.
pub(super) fn parse_doc<'t>(cx: &Cx, text: &'t str) -> Result<Document<&'t str>> {
    Document::parse(text).map_err(|e| {
        let (line, col) = cx.line_col(e.span().map_or(0, |s| s.start));
        Error::at(cx.path, line, Some(col), format!("TOML syntax error: {}", e.message().trim_end()))
    })
}

/// TOML's duplicate key where a streamed array also has its key in the head (`lights = [...]`
/// or `[lights]` with `[[lights]]`): reported, as a parse of the whole file would, at the
/// later of the two.
pub(super) fn check_duplicates(cx: &Cx, head: &Document<&str>, split: &Split) -> Result<()> {
    for (k, key) in STREAMED.iter().enumerate() {
        let Some(first) = split.elements[k].first() else { continue };
        let Some((head_key, _)) = head.as_table().get_key_value(key) else { continue };
        let header = first.start;
        let element_at = header + cx.src[header..].find(key).unwrap_or(0);
        let head_at = head_key.span().map_or(0, |s| to_file(cx.map, s.start));
        let (line, col) = line_col(cx.src, element_at.max(head_at));
        return Err(Error::at(cx.path, line, Some(col), "TOML syntax error: duplicate key"));
    }
    Ok(())
}

/// The streamed arrays' elements, read one at a time.
pub(super) struct Streamed<'a> {
    pub(super) split: &'a Split,
    pub(super) src: &'a str,
    pub(super) path: &'a Path,
    pub(super) dir: &'a Path,
}

impl Streamed<'_> {
    /// Calls `f` with each element of the array of tables `key` (named `display` in
    /// messages): the head's, where the head has the key (inline arrays, quoted headers), or
    /// else each streamed element, parsed alone and dropped after `f`.
    pub(super) fn each(
        &self,
        cx: &Cx,
        root: &Tbl,
        key: &str,
        display: &str,
        mut f: impl FnMut(&Cx, &Tbl) -> Result<()>,
    ) -> Result<()> {
        if let Some(all) = root.get(key) {
            for t in all.array_of_tables(cx, display)? {
                f(cx, &t)?;
            }
            return Ok(());
        }
        let Some(k) = STREAMED.iter().position(|s| *s == key) else { return Ok(()) };
        for i in 0..self.split.count(k) {
            let piece = self.split.element(k, i);
            let text = piece.text(self.src);
            let map = piece.map();
            let ecx = Cx { src: self.src, path: self.path, dir: self.dir, map: &map };
            let doc = parse_doc(&ecx, &text)?;
            let Some(t) = doc.get(key).and_then(Item::as_array_of_tables).and_then(|a| a.get(0)) else {
                return Err(ecx.err(Some(0..0), format!("expected a {display} table")));
            };
            let tbl = Tbl { t, display: display.to_string(), path: format!("{key}[{i}]"), loc: t.span() };
            f(&ecx, &tbl)?;
        }
        Ok(())
    }

    /// The streamed `[[meshes]]` tables, parsed: what the prefetch reads. A table that does
    /// not parse is left for the ordered pass to report.
    pub(super) fn each_mesh_table(&self, mut f: impl FnMut(&dyn TableLike)) {
        for i in 0..self.split.count(3) {
            let piece = self.split.element(3, i);
            let text = piece.text(self.src);
            if let Ok(doc) = Document::parse(text.as_ref())
                && let Some(t) = doc.get("meshes").and_then(Item::as_array_of_tables).and_then(|a| a.get(0))
            {
                f(t);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(src: &str) -> (String, Vec<Vec<String>>) {
        let s = split(src);
        let el = (0..4).map(|k| (0..s.count(k)).map(|i| s.element(k, i).text(src).into_owned()).collect()).collect();
        (s.head.text(src).into_owned(), el)
    }

    #[test]
    fn elements_are_split_out_and_the_rest_is_the_head() {
        let src = "a = 1\n[[lights]]\nx = [\n[1]]\n[camera]\ns = \"[[spheres]]\"\n[[spheres]] # c\nr = 1\n\
                   [lights.sub]\n[[ lights ]]\n[[meshes.x]]\n[materials.m]\n";
        let (head, el) = texts(src);
        assert_eq!(head, "a = 1\n[camera]\ns = \"[[spheres]]\"\n[[meshes.x]]\n[materials.m]\n");
        assert_eq!(el[0], ["[[lights]]\nx = [\n[1]]\n[lights.sub]\n", "[[ lights ]]\n"]);
        assert_eq!(el[1], ["[[spheres]] # c\nr = 1\n"]);
        let s = split(src);
        // The element's text maps back to the file.
        let m = s.element(1, 0).map();
        assert_eq!(to_file(&m, 0), src.find("[[spheres]] #").unwrap());
        let h = s.head.map();
        assert_eq!(to_file(&h, "a = 1\n[camera]".len()), src.find("[camera]").unwrap() + "[camera]".len());
    }

    #[test]
    fn a_table_below_an_element_joins_that_element() {
        let src = "[[lights]]\na = 1\n[camera]\n[lights.x]\nb = 2\n";
        let (head, el) = texts(src);
        assert_eq!(head, "[camera]\n");
        assert_eq!(el[0], ["[[lights]]\na = 1\n[lights.x]\nb = 2\n"]);
    }
}
