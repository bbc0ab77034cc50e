//! NFF lines split into words with their columns (bytes for ASCII lines, `char`s otherwise).

#[derive(Clone, Copy)]
pub(super) struct Tok<'a> {
    pub(super) text: &'a str,
    /// 1-based column in characters.
    pub(super) col: usize,
}

pub(super) struct Line<'a> {
    /// 1-based line number.
    pub(super) no: usize,
    pub(super) toks: Vec<Tok<'a>>,
}

/// Line number (1-based) and byte range of a line, tokenised when the parser reaches it
/// (`Parser::line`): 12 bytes a line rather than its tokens (about 20 times that). Files are
/// at most 1 GiB (`input::MAX_TEXT_BYTES`), so 32 bits hold the offsets.
pub(super) struct RawLine {
    pub(super) no: u32,
    pub(super) start: u32,
    pub(super) len: u32,
}

impl<'a> Line<'a> {
    pub(super) fn key(&self) -> Tok<'a> {
        self.toks[0]
    }
    pub(super) fn args(&self) -> &[Tok<'a>] {
        &self.toks[1..]
    }
}

pub(super) fn tokenize(line: &str) -> Vec<Tok<'_>> {
    if line.is_ascii() { tokenize_ascii(line) } else { tokenize_chars(line) }
}

/// Words split at `char::is_whitespace`, columns counted in characters.
fn tokenize_chars(line: &str) -> Vec<Tok<'_>> {
    let mut toks = Vec::new();
    let mut start: Option<(usize, usize)> = None; // (byte offset, column)
    let mut col = 0;
    for (i, ch) in line.char_indices() {
        col += 1;
        if ch.is_whitespace() {
            if let Some((s, c)) = start.take() {
                toks.push(Tok { text: &line[s..i], col: c });
            }
        } else if start.is_none() {
            start = Some((i, col));
        }
    }
    if let Some((s, c)) = start {
        toks.push(Tok { text: &line[s..], col: c });
    }
    toks
}

/// [`tokenize`] for an ASCII line, byte by byte: a column is its byte offset + 1, and the
/// separators are the ASCII characters that `char::is_whitespace` accepts (vertical tab
/// included, which `u8::is_ascii_whitespace` leaves out).
fn tokenize_ascii(line: &str) -> Vec<Tok<'_>> {
    let bytes = line.as_bytes();
    let space = |b: u8| matches!(b, b' ' | b'\t' | b'\n' | b'\x0B' | b'\x0C' | b'\r');
    let mut toks = Vec::with_capacity(8);
    let mut i = 0;
    while i < bytes.len() {
        if space(bytes[i]) {
            i += 1;
            continue;
        }
        let s = i;
        while i < bytes.len() && !space(bytes[i]) {
            i += 1;
        }
        toks.push(Tok { text: &line[s..i], col: s + 1 });
    }
    toks
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(t: &[Tok<'_>]) -> Vec<(String, usize)> {
        t.iter().map(|t| (t.text.to_string(), t.col)).collect()
    }

    #[test]
    fn ascii_tokenizer_splits_as_the_char_tokenizer() {
        // Every ASCII separator char::is_whitespace knows (\x0B and \x0C too), runs of them,
        // leading and trailing ones, and bytes next to them that are not separators.
        let alphabet = [b' ', b'\t', b'\n', b'\x0B', b'\x0C', b'\r', b'\x1F', b'\x00', b'a', b'1', b'.', b'-', b'#'];
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..20_000 {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let len = (state >> 58) as usize;
            let mut bits = state;
            let line: String = (0..len)
                .map(|_| {
                    bits = bits.rotate_left(7).wrapping_mul(0x2545_F491_4F6C_DD1D);
                    alphabet[(bits >> 60) as usize % alphabet.len()] as char
                })
                .collect();
            assert_eq!(words(&tokenize_ascii(&line)), words(&tokenize_chars(&line)), "line {line:?}");
        }
        // A non-ASCII line takes the char path: columns in characters, U+00A0 and U+2003 separate.
        let t = tokenize("s\u{a0}1 \u{e9}2\u{2003}3");
        assert_eq!(words(&t), [("s", 1), ("1", 3), ("\u{e9}2", 5), ("3", 8)].map(|(w, c)| (w.to_string(), c)));
    }
}
