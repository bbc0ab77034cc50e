//! Reading toml_edit's span-preserving document: tables and fields with their key paths, and
//! errors that name the line and column of the key or value at fault.

use super::chunks;
use crate::error::line_col;
use crate::{Error, Result};
use glam::Vec3;
use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;
use toml_edit::{Item, TableLike, Value};

/// What every reader needs: the source (for spans), the file name and its directory.
pub(super) struct Cx<'a> {
    /// The whole file.
    pub(super) src: &'a str,
    pub(super) path: &'a Path,
    pub(super) dir: &'a Path,
    /// Where the text of the document being read lies in the file ([`chunks::Piece::map`]):
    /// spans are offsets into that text.
    pub(super) map: &'a [(usize, usize)],
}

impl Cx<'_> {
    pub(super) fn err(&self, loc: Option<Range<usize>>, msg: impl Into<String>) -> Error {
        match loc {
            Some(r) => {
                let (line, col) = self.line_col(r.start);
                Error::at(self.path, line, Some(col), msg)
            }
            None => Error::file(self.path, msg),
        }
    }
    /// Line and column in the file of an offset into the document's text.
    pub(super) fn line_col(&self, offset: usize) -> (usize, usize) {
        line_col(self.src, chunks::to_file(self.map, offset))
    }
}

/// A table (or inline table) of the document, with its name for messages.
pub(super) struct Tbl<'a> {
    pub(super) t: &'a dyn TableLike,
    /// How messages name it: `[camera]`, `[[spheres]]`, `materials.red.gloss`.
    pub(super) display: String,
    /// Key path of the table, `""` for the root, `spheres[2]`.
    pub(super) path: String,
    /// Where it is written (header or inline table).
    pub(super) loc: Option<Range<usize>>,
}

/// One key's value in a table.
pub(super) struct Field<'a> {
    pub(super) item: &'a Item,
    pub(super) key_loc: Option<Range<usize>>,
    /// Full key path: `spheres[2].radius`.
    pub(super) path: String,
}

impl<'a> Tbl<'a> {
    pub(super) fn child_path(&self, key: &str) -> String {
        if self.path.is_empty() { key.to_string() } else { format!("{}.{key}", self.path) }
    }

    pub(super) fn err(&self, cx: &Cx, msg: impl Into<String>) -> Error {
        cx.err(self.loc.clone(), msg)
    }

    pub(super) fn check_keys(&self, cx: &Cx, allowed: &[&str]) -> Result<()> {
        for (key, _) in self.t.iter() {
            if allowed.contains(&key) {
                continue;
            }
            let loc = self.t.get_key_value(key).and_then(|(k, _)| k.span());
            let hint = match suggest(key, allowed.iter().copied()) {
                Some(s) => format!(", did you mean `{s}`?"),
                None => format!(" (expected one of {})", list(allowed.iter().copied())),
            };
            return Err(cx.err(loc, format!("unknown key `{key}` in {}{hint}", self.display)));
        }
        Ok(())
    }

    pub(super) fn get(&self, key: &str) -> Option<Field<'a>> {
        let (k, item) = self.t.get_key_value(key)?;
        if item.is_none() {
            return None;
        }
        Some(Field { item, key_loc: k.span(), path: self.child_path(key) })
    }

    pub(super) fn req(&self, cx: &Cx, key: &str) -> Result<Field<'a>> {
        self.get(key).ok_or_else(|| self.err(cx, format!("missing key `{key}` in {}", self.display)))
    }

    pub(super) fn entries(&self) -> Vec<(String, Field<'a>)> {
        self.t.iter().filter_map(|(k, _)| self.get(k).map(|f| (k.to_string(), f))).collect()
    }
}

impl<'a> Field<'a> {
    pub(super) fn loc(&self) -> Option<Range<usize>> {
        self.item.span().or_else(|| self.key_loc.clone())
    }
    pub(super) fn line_col(&self, cx: &Cx) -> (usize, usize) {
        cx.line_col(self.loc().map_or(0, |r| r.start))
    }
    pub(super) fn err(&self, cx: &Cx, msg: impl Into<String>) -> Error {
        cx.err(self.loc(), msg)
    }
    pub(super) fn key_err(&self, cx: &Cx, msg: impl Into<String>) -> Error {
        cx.err(self.key_loc.clone().or_else(|| self.loc()), msg)
    }
    pub(super) fn type_err(&self, cx: &Cx, expected: &str) -> Error {
        self.err(cx, format!("expected {expected} for `{}`, found {}", self.path, item_kind(self.item)))
    }
    pub(super) fn value(&self, cx: &Cx, expected: &str) -> Result<&'a Value> {
        self.item.as_value().ok_or_else(|| self.type_err(cx, expected))
    }

    pub(super) fn table(&self, cx: &Cx, display: &str) -> Result<Tbl<'a>> {
        let t = self.item.as_table_like().ok_or_else(|| self.type_err(cx, "a table"))?;
        Ok(Tbl { t, display: display.to_string(), path: self.path.clone(), loc: self.loc() })
    }

    /// `[[name]]` tables, or an inline array of inline tables.
    pub(super) fn array_of_tables(&self, cx: &Cx, display: &str) -> Result<Vec<Tbl<'a>>> {
        let mut out = Vec::new();
        match self.item {
            Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    let loc = t.span().or_else(|| self.loc());
                    out.push(Tbl { t, display: display.to_string(), path: format!("{}[{i}]", self.path), loc });
                }
            }
            Item::Value(Value::Array(a)) => {
                for (i, v) in a.iter().enumerate() {
                    let path = format!("{}[{i}]", self.path);
                    let Value::InlineTable(t) = v else {
                        return Err(cx.err(v.span(), format!("expected a table for `{path}`, found {}", value_kind(v))));
                    };
                    out.push(Tbl { t, display: display.to_string(), path, loc: v.span() });
                }
            }
            _ => return Err(self.type_err(cx, &format!("an array of tables ({display})"))),
        }
        Ok(out)
    }

    pub(super) fn number(&self, cx: &Cx) -> Result<f32> {
        number(cx, self.value(cx, "a number")?, &self.path, self.loc())
    }

    pub(super) fn int_in(&self, cx: &Cx, lo: i64, hi: i64) -> Result<i64> {
        let v = self.value(cx, "an integer")?;
        let Value::Integer(i) = v else {
            return Err(self.type_err(cx, "an integer"));
        };
        let i = *i.value();
        if i < lo || i > hi {
            let range = if hi == i64::MAX { format!(">= {lo}") } else { format!("in {lo}..={hi}") };
            return Err(self.err(cx, format!("`{}` must be {range}, found {i}", self.path)));
        }
        Ok(i)
    }

    pub(super) fn string(&self, cx: &Cx) -> Result<String> {
        match self.value(cx, "a string")? {
            Value::String(s) => Ok(s.value().clone()),
            _ => Err(self.type_err(cx, "a string")),
        }
    }

    pub(super) fn vec3(&self, cx: &Cx) -> Result<Vec3> {
        let v = self.value(cx, "an array of 3 numbers")?;
        vecn::<3>(cx, v, &self.path, self.loc()).map(Vec3::from_array)
    }

    /// A point or direction: [`Self::vec3`] with every component within
    /// [`MAX_COORDINATE`](crate::scene::limits::MAX_COORDINATE).
    pub(super) fn point(&self, cx: &Cx) -> Result<Vec3> {
        point(cx, self.value(cx, "an array of 3 numbers")?, &self.path, self.loc())
    }

    /// A length (a radius): [`Self::number`] within
    /// [`MAX_COORDINATE`](crate::scene::limits::MAX_COORDINATE).
    pub(super) fn length(&self, cx: &Cx) -> Result<f32> {
        let x = self.number(cx)?;
        match crate::scene::limits::coordinate_error(format_args!("`{}`", self.path), x) {
            Some(m) => Err(self.err(cx, m)),
            None => Ok(x),
        }
    }

    pub(super) fn vec3_or_scalar(&self, cx: &Cx, expected: &str) -> Result<Vec3> {
        match self.value(cx, expected)? {
            v @ (Value::Integer(_) | Value::Float(_)) => Ok(Vec3::splat(number(cx, v, &self.path, self.loc())?)),
            v @ Value::Array(_) => vecn::<3>(cx, v, &self.path, self.loc()).map(Vec3::from_array),
            _ => Err(self.type_err(cx, expected)),
        }
    }

    /// A colour: a number s (= [s, s, s]) or [r, g, b], every component >= 0.
    pub(super) fn colour(&self, cx: &Cx) -> Result<Vec3> {
        let c = self.vec3_or_scalar(cx, "a colour (a number or an array of 3 numbers)")?;
        if c.min_element() < 0.0 {
            return Err(self.err(cx, format!("`{}` must be >= 0 in every component, found {c}", self.path)));
        }
        Ok(c)
    }

    /// An array of exactly 3 elements, each read by `elem`.
    pub(super) fn triple<T>(
        &self,
        cx: &Cx,
        elem: impl Fn(&Cx, &Value, &str, Option<Range<usize>>) -> Result<T>,
    ) -> Result<[T; 3]> {
        let expected = "an array of 3 arrays";
        let Value::Array(a) = self.value(cx, expected)? else {
            return Err(self.type_err(cx, expected));
        };
        if a.len() != 3 {
            return Err(self.err(cx, format!("expected {expected} for `{}`, found {} elements", self.path, a.len())));
        }
        let mut out = Vec::with_capacity(3);
        for (i, v) in a.iter().enumerate() {
            out.push(elem(cx, v, &format!("{}[{i}]", self.path), v.span().or_else(|| self.loc()))?);
        }
        Ok(out.try_into().unwrap_or_else(|_| unreachable!("three elements")))
    }

    /// The index of the material or texture this string names.
    pub(super) fn lookup(&self, cx: &Cx, what: &str, table: &str, names: &HashMap<String, u32>) -> Result<u32> {
        let name = self.string(cx)?;
        if let Some(&i) = names.get(&name) {
            return Ok(i);
        }
        let mut known: Vec<&str> = names.keys().map(String::as_str).collect();
        known.sort_unstable();
        let hint = match suggest(&name, known.iter().copied()) {
            Some(s) => format!(", did you mean `{s}`?"),
            None if known.is_empty() => format!(" (the scene defines no [{table}.NAME])"),
            None => format!(" (defined: {})", list(known.iter().copied())),
        };
        Err(self.err(cx, format!("unknown {what} `{name}` for `{}`{hint}", self.path)))
    }
}

pub(super) fn number(cx: &Cx, v: &Value, what: &str, loc: Option<Range<usize>>) -> Result<f32> {
    let loc = v.span().or(loc);
    let x = match v {
        Value::Integer(i) => *i.value() as f64,
        Value::Float(f) => *f.value(),
        _ => {
            return Err(cx.err(loc, format!("expected a number for `{what}`, found {}", value_kind(v))));
        }
    };
    let y = x as f32;
    if !y.is_finite() {
        let shown = if x.is_finite() { format!("{x:e}") } else { x.to_string() };
        return Err(cx.err(loc, format!("`{what}` must be a finite number, found {shown}")));
    }
    Ok(y)
}

pub(super) fn vecn<const N: usize>(cx: &Cx, v: &Value, what: &str, loc: Option<Range<usize>>) -> Result<[f32; N]> {
    let loc = v.span().or(loc);
    let Value::Array(a) = v else {
        return Err(cx.err(loc, format!("expected an array of {N} numbers for `{what}`, found {}", value_kind(v))));
    };
    if a.len() != N {
        return Err(cx.err(loc, format!("expected an array of {N} numbers for `{what}`, found {} elements", a.len())));
    }
    let mut out = [0.0; N];
    for (i, (o, e)) in out.iter_mut().zip(a.iter()).enumerate() {
        *o = number(cx, e, &format!("{what}[{i}]"), loc.clone())?;
    }
    Ok(out)
}

/// [`vecn`] of a point: every component within
/// [`MAX_COORDINATE`](crate::scene::limits::MAX_COORDINATE), or an error at the one beyond it.
pub(super) fn point(cx: &Cx, v: &Value, what: &str, loc: Option<Range<usize>>) -> Result<Vec3> {
    let p = Vec3::from_array(vecn::<3>(cx, v, what, loc.clone())?);
    for i in 0..3 {
        if let Some(msg) = crate::scene::limits::coordinate_error(format_args!("`{what}[{i}]`"), p[i]) {
            let at = v.as_array().and_then(|a| a.get(i)).and_then(Value::span).or(v.span()).or(loc);
            return Err(cx.err(at, msg));
        }
    }
    Ok(p)
}

pub(super) fn item_kind(item: &Item) -> &'static str {
    match item {
        Item::None => "nothing",
        Item::Value(v) => value_kind(v),
        Item::Table(_) => "a table",
        Item::ArrayOfTables(_) => "an array of tables",
    }
}

pub(super) fn value_kind(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::InlineTable(_) => "a table",
    }
}

/// The candidate closest to `word`, if it is close enough to be a likely typo.
pub(super) fn suggest<'s>(word: &str, candidates: impl Iterator<Item = &'s str>) -> Option<&'s str> {
    candidates
        .map(|c| (strsim::jaro_winkler(word, c), c))
        .filter(|(score, _)| *score >= 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}

pub(super) fn list<'s>(names: impl Iterator<Item = &'s str>) -> String {
    names.map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
}
