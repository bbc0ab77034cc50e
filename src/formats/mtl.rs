//! MTL text made safe for tobj, and what tobj's terse errors mean.
//!
//! tobj reads `Ka`, `Kd`, `Ks`, `Ke` and `Tf` as exactly three numbers and panics on fewer;
//! the MTL specification lets g and b default to r (`Kd 0.5` is a grey). [`normalise`] writes
//! such a line out as three numbers before tobj sees the text (line for line, so line numbers
//! stay), and reports a colour with no number, two or more than three, or a negative one as an
//! error at its line.

use std::borrow::Cow;

/// The colour statements tobj reads as three numbers.
const COLOUR_KEYS: [&str; 5] = ["Ka", "Kd", "Ks", "Ke", "Tf"];

/// `text` with every one-number colour (`Kd r`) written as `Kd r r r`; an error (1-based line,
/// message) for a colour statement with no number or two.
pub fn normalise(text: &str) -> Result<Cow<'_, str>, (usize, String)> {
    let mut out: Option<String> = None;
    let mut done = 0; // bytes of `text` already in `out`
    let mut offset = 0;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        let start = offset;
        offset += line.len();
        let mut words = line.split_whitespace();
        let Some(key) = words.next().filter(|k| COLOUR_KEYS.contains(k)) else { continue };
        let rest: Vec<&str> = words.collect();
        let numbers = rest.iter().take_while(|w| w.parse::<f32>().is_ok()).count();
        if numbers != rest.len() {
            // `Kd spectral file.rfl`, `Kd xyz ...`, or not numbers: tobj's own error says so.
            continue;
        }
        if let Some(neg) = rest.iter().find(|w| w.parse::<f32>().is_ok_and(|v| v < 0.0)) {
            return Err((i + 1, format!("`{key}` colour must be >= 0, found {neg}")));
        }
        match rest.len() {
            0 => return Err((i + 1, format!("`{key}` without a colour: expected `{key} r [g b]`"))),
            2 | 4.. => {
                return Err((
                    i + 1,
                    format!(
                        "`{key}` with {} numbers: expected `{key} r` (a grey) or `{key} r g b`",
                        words_of(rest.len())
                    ),
                ));
            }
            1 => {
                let out = out.get_or_insert_with(|| String::with_capacity(text.len() + 64));
                out.push_str(&text[done..start]);
                let r = rest[0];
                let eol = if line.ends_with("\r\n") {
                    "\r\n"
                } else if line.ends_with('\n') {
                    "\n"
                } else {
                    ""
                };
                out.push_str(&format!("{key} {r} {r} {r}{eol}"));
                done = offset;
            }
            _ => {}
        }
    }
    Ok(match out {
        None => Cow::Borrowed(text),
        Some(mut s) => {
            s.push_str(&text[done..]);
            Cow::Owned(s)
        }
    })
}

/// "two", "four", ... for a count of numbers in messages.
fn words_of(n: usize) -> String {
    match n {
        2 => "two".into(),
        4 => "four".into(),
        n => n.to_string(),
    }
}

/// The error `e` about line `line` of `src` (a `format` file, `OBJ` or `MTL`), with the line's
/// text (its first 60 characters) and what a statement of its kind should look like
/// ([`expected_obj`], [`expected_mtl`]).
pub fn statement_error(
    format: &str,
    src: &str,
    line: usize,
    e: &dyn std::fmt::Display,
    expected: fn(&str) -> &str,
) -> String {
    let text = src.lines().nth(line.saturating_sub(1)).unwrap_or("").trim();
    let shown: String = text.chars().take(60).collect();
    let ellipsis = if shown.len() < text.len() { "..." } else { "" };
    let key = text.split_whitespace().next().unwrap_or("");
    format!("bad {format} statement `{shown}{ellipsis}`: {e}; expected {}", expected(key))
}

/// What a statement starting with `key` should look like, for tobj's errors.
pub fn expected_mtl(key: &str) -> &'static str {
    match key {
        "Ka" | "Kd" | "Ks" | "Ke" | "Tf" => "a colour of one or three numbers (`Kd r [g b]`)",
        "Ns" | "Ni" | "d" | "Tr" => "one number",
        "illum" => "a whole number (the illumination model)",
        "newmtl" => "a material name (`newmtl NAME`)",
        k if k.starts_with("map_") || k == "bump" => "a file name",
        _ => "a statement of the MTL format",
    }
}

/// What an OBJ statement starting with `key` should look like, for tobj's errors.
pub fn expected_obj(key: &str) -> &'static str {
    match key {
        "v" => "`v x y z` with numbers, optionally a weight w or a colour r g b",
        "vt" => "`vt u v` with numbers (optionally w)",
        "vn" => "`vn x y z` with 3 numbers",
        "f" | "l" => "`f v1 v2 v3 ...` with v, v/vt, v//vn or v/vt/vn indices",
        "usemtl" => "a material name (`usemtl NAME`)",
        "mtllib" => "a file name (`mtllib FILE.mtl`)",
        "o" | "g" => "a name",
        _ => "a statement of the OBJ format",
    }
}

#[cfg(test)]
mod tests {
    use super::{expected_obj, normalise, statement_error};

    #[test]
    fn statement_errors_show_the_line_shortened() {
        let src = format!("v 1 2 3\nvn {}\n", "1 ".repeat(40));
        let e = statement_error("OBJ", &src, 2, &"normal parse error", expected_obj);
        assert!(e.starts_with("bad OBJ statement `vn 1 1 "), "{e}");
        assert!(e.ends_with("...`: normal parse error; expected `vn x y z` with 3 numbers"), "{e}");
    }

    #[test]
    fn one_number_colours_become_three() {
        let t = "newmtl a\nKd 0.5\r\nKs 1 2 3\n  Ka 0.25";
        assert_eq!(normalise(t).unwrap(), "newmtl a\nKd 0.5 0.5 0.5\r\nKs 1 2 3\nKa 0.25 0.25 0.25");
        assert!(matches!(normalise("Kd 1 1 1\n").unwrap(), std::borrow::Cow::Borrowed(_)));
        assert_eq!(normalise("newmtl a\nKd\n").unwrap_err().0, 2);
        assert_eq!(normalise("Ks 1 2\n").unwrap_err().0, 1);
        // Not numbers: left for tobj to report.
        assert_eq!(normalise("Kd spectral x.rfl\n").unwrap(), "Kd spectral x.rfl\n");
    }
}
