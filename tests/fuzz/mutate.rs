//! Mutations of a seed file, drawn by proptest: line and token edits with each format's own
//! words for text, byte edits (with PNG chunk checksums repaired afterwards, and image sizes
//! set to the interesting ones) for images, both for formats of text and binary parts (PLY's
//! header and body), and for JSON (glTF) edits of numbers and strings that keep the syntax, so
//! that most cases get past the JSON parser; GLB's container lengths, and a partial file's
//! header length, body size and checksum, are repaired after the mutations unless a case asks
//! to keep them. Every index is taken modulo what it indexes, so
//! any drawn mutation applies to any input, and proptest can shrink a failing list.

use proptest::prelude::*;

/// Numbers that break arithmetic: zeros, overflow and underflow of f32, the documented limits
/// and one past them, NaN and infinities, integers beyond 32 and 64 bits.
pub const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "0.5",
    "1e30",
    "-1e30",
    "3e38",
    "-3.4e38",
    "1e39",
    "1e-45",
    "1e-40",
    "nan",
    "inf",
    "-inf",
    "1e11",
    "1.5e11",
    "2e19",
    "1e18",
    "32768",
    "32769",
    "64",
    "65",
    "1024",
    "16384",
    "16385",
    "4294967296",
    "-2147483649",
    "99999999999999999999",
    "1.5",
    "-7",
    "0x10",
    "1_000",
    "+5",
    ".5",
    "5.",
    "1e",
    "--1",
];

/// Bytes that text readers trip on.
const ODD_BYTES: &[&[u8]] = &[
    b"\0",
    "\u{feff}".as_bytes(),
    b"\xff",
    b"\xc3",
    b"\r",
    b"\r\n",
    b"\t",
    b"\x0b",
    "é".as_bytes(),
    "\u{2003}".as_bytes(),
    b"\\",
    b"\"",
    b"#",
    b" ",
    b"\n\n\n",
];

/// Sizes worth trying in a partial file's header: the limits and one past them, and those
/// whose products with each other and with 24 bytes a pixel overflow 32 and 64 bits.
const PART_SIZES: &[u64] = &[
    0,
    1,
    2,
    3,
    7,
    8,
    63,
    64,
    65,
    32767,
    32768,
    32769,
    40000,
    65536,
    1 << 30,
    1 << 31,
    4294967295,
    4294967296,
    u64::MAX,
];

/// Image sides worth trying in a PNG header.
const SIDES: &[u32] = &[0, 1, 2, 255, 8192, 8193, 16384, 16385, 32768, 65535, 1 << 24, 0x7fff_ffff, u32::MAX];

#[derive(Debug, Clone)]
pub enum Mutation {
    /// Replace token `tok` of line `line` with dictionary word or number `word`.
    ReplaceToken {
        line: u32,
        tok: u32,
        word: u32,
    },
    /// Replace number `which` of line `line` (a run of digits, signs, points and exponents in
    /// any token: `178,` or `[0,`) with number `word`, keeping the punctuation around it, so
    /// that JSON and TOML arrays stay well-formed.
    ReplaceNumber {
        line: u32,
        which: u32,
        word: u32,
    },
    /// Insert a word before token `tok` of line `line`.
    InsertToken {
        line: u32,
        tok: u32,
        word: u32,
    },
    DeleteLine {
        line: u32,
    },
    /// Repeat line `line` `times` more times.
    DuplicateLine {
        line: u32,
        times: u8,
    },
    SwapLines {
        a: u32,
        b: u32,
    },
    /// Insert a line of 1 to 4 dictionary words.
    InsertLine {
        line: u32,
        words: Vec<u32>,
    },
    /// Insert line `from` of another seed (splicing).
    SpliceLine {
        line: u32,
        seed: u32,
        from: u32,
    },
    Truncate {
        at: u32,
    },
    InsertBytes {
        at: u32,
        which: u32,
    },
    FlipBit {
        at: u32,
        bit: u8,
    },
    SetByte {
        at: u32,
        value: u8,
    },
    /// Overwrite 4 bytes with a big-endian side from `SIDES` (hits IHDR fields, lengths).
    SetU32 {
        at: u32,
        which: u32,
    },
    /// PNG: set the header's width or height.
    PngSide {
        height: bool,
        which: u32,
    },
    /// Copy a range of bytes to another place.
    CopyBytes {
        from: u32,
        to: u32,
        len: u16,
    },
    /// Replace JSON string `which` of line `line` (`"..."`, a key or a value) with one of the
    /// dictionary's quoted words.
    ReplaceString {
        line: u32,
        which: u32,
        word: u32,
    },
    /// Partial file: replace number `which` of the JSON header with size `size` of
    /// `PART_SIZES` (image sides, regions, samples, aa beyond every limit and where products
    /// overflow).
    HeaderNumber {
        which: u32,
        size: u32,
    },
    /// Partial file: set the header's length field (bytes 12..16, little-endian) to a side of
    /// `SIDES`.
    HeaderLength {
        which: u32,
    },
    /// GLB and partial files: leave the container's lengths (and a partial file's body size
    /// and checksum) as the other mutations made them (without it, they are set to what the
    /// chunks or the header hold, so that mutations reach the JSON, accessor and body readers).
    KeepLengths,
}

/// Which mutations a target's inputs get.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Line and token edits (text formats).
    Text,
    /// Byte edits (images).
    Binary,
    /// Both: a text header and a binary body (PLY).
    Mixed,
    /// Mostly edits that keep JSON well-formed, some line and token edits (.gltf).
    Json,
    /// JSON, line and token, and byte edits, the container's lengths repaired or not (GLB).
    Glb,
    /// Header numbers and lengths, JSON and byte edits, truncation, the lengths and checksum
    /// repaired or not (partial files).
    Partial,
}

/// The mutations of `kind`.
pub fn mutation(kind: Kind) -> BoxedStrategy<Mutation> {
    match kind {
        Kind::Text => text_mutation().boxed(),
        Kind::Binary => binary_mutation().boxed(),
        Kind::Mixed => prop_oneof![3 => text_mutation(), 2 => binary_mutation()].boxed(),
        Kind::Json => prop_oneof![3 => json_mutation(), 1 => text_mutation()].boxed(),
        // A case of four mutations keeps the container's lengths about one time in four.
        Kind::Glb => prop_oneof![
            6 => json_mutation(),
            2 => text_mutation(),
            4 => binary_mutation(),
            1 => Just(Mutation::KeepLengths),
        ]
        .boxed(),
        Kind::Partial => prop_oneof![
            4 => (any::<u32>(), any::<u32>()).prop_map(|(which, size)| Mutation::HeaderNumber { which, size }),
            1 => any::<u32>().prop_map(|which| Mutation::HeaderLength { which }),
            3 => json_mutation(),
            4 => binary_mutation(),
            1 => Just(Mutation::KeepLengths),
        ]
        .boxed(),
    }
}

/// Edits of JSON numbers and strings that keep the text well-formed.
pub(super) fn json_mutation() -> impl Strategy<Value = Mutation> {
    let u = any::<u32>;
    prop_oneof![
        (u(), u(), u()).prop_map(|(line, which, word)| Mutation::ReplaceNumber { line, which, word }),
        (u(), u(), u()).prop_map(|(line, which, word)| Mutation::ReplaceString { line, which, word }),
    ]
}

/// Mutations for text formats.
pub(super) fn text_mutation() -> impl Strategy<Value = Mutation> {
    let u = any::<u32>;
    prop_oneof![
        4 => (u(), u(), u()).prop_map(|(line, tok, word)| Mutation::ReplaceToken { line, tok, word }),
        2 => (u(), u(), u()).prop_map(|(line, tok, word)| Mutation::InsertToken { line, tok, word }),
        2 => (u(), u(), u()).prop_map(|(line, which, word)| Mutation::ReplaceNumber { line, which, word }),
        2 => u().prop_map(|line| Mutation::DeleteLine { line }),
        1 => (u(), 1..32u8).prop_map(|(line, times)| Mutation::DuplicateLine { line, times }),
        1 => (u(), u()).prop_map(|(a, b)| Mutation::SwapLines { a, b }),
        2 => (u(), prop::collection::vec(u(), 1..5)).prop_map(|(line, words)| Mutation::InsertLine { line, words }),
        1 => (u(), u(), u()).prop_map(|(line, seed, from)| Mutation::SpliceLine { line, seed, from }),
        1 => u().prop_map(|at| Mutation::Truncate { at }),
        1 => (u(), u()).prop_map(|(at, which)| Mutation::InsertBytes { at, which }),
        1 => (u(), 0..8u8).prop_map(|(at, bit)| Mutation::FlipBit { at, bit }),
    ]
}

/// Mutations for binary formats (images).
fn binary_mutation() -> impl Strategy<Value = Mutation> {
    let u = any::<u32>;
    prop_oneof![
        3 => (u(), 0..8u8).prop_map(|(at, bit)| Mutation::FlipBit { at, bit }),
        3 => (u(), any::<u8>()).prop_map(|(at, value)| Mutation::SetByte { at, value }),
        2 => (u(), u()).prop_map(|(at, which)| Mutation::SetU32 { at, which }),
        3 => (any::<bool>(), u()).prop_map(|(height, which)| Mutation::PngSide { height, which }),
        1 => u().prop_map(|at| Mutation::Truncate { at }),
        1 => (u(), u(), any::<u16>()).prop_map(|(from, to, len)| Mutation::CopyBytes { from, to, len }),
    ]
}

/// What mutations draw from: the format's words and the other seeds (for splicing).
pub struct Context<'a> {
    pub words: &'a [&'a str],
    pub seeds: &'a [Vec<u8>],
}

impl Context<'_> {
    /// Dictionary word `i` (modulo) among the quoted ones, without a trailing `:`.
    pub(super) fn quoted_word(&self, i: u32) -> Option<&[u8]> {
        let quoted = || {
            self.words
                .iter()
                .map(|w| w.strip_suffix(':').unwrap_or(w))
                .filter(|w| w.len() >= 2 && w.starts_with('"') && w.ends_with('"') && !w[1..w.len() - 1].contains('"'))
        };
        let n = quoted().count();
        quoted().nth(pick(i, n)).map(str::as_bytes)
    }

    pub(super) fn word(&self, i: u32) -> &[u8] {
        let n = self.words.len() + NUMBERS.len();
        let i = i as usize % n;
        if i < self.words.len() { self.words[i].as_bytes() } else { NUMBERS[i - self.words.len()].as_bytes() }
    }
}

/// Byte ranges of `bytes`' lines split at `\n` (the newlines excluded): one more than the
/// newlines, so an empty input is one empty line. Edits splice the input in place through
/// these ranges instead of copying it line by line.
fn line_spans(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, _) in bytes.iter().enumerate().filter(|&(_, &b)| b == b'\n') {
        out.push((start, i));
        start = i + 1;
    }
    out.push((start, bytes.len()));
    out
}

/// Inserts `line` as line `at` of `data` (`at` = the line count appends it).
fn insert_line(data: &mut Vec<u8>, spans: &[(usize, usize)], at: usize, line: &[u8]) {
    match spans.get(at) {
        Some(&(s, _)) => {
            data.splice(s..s, line.iter().copied().chain([b'\n']));
        }
        None => data.extend([b'\n'].into_iter().chain(line.iter().copied())),
    }
}

/// Byte ranges of the whitespace-separated tokens of `line`.
pub(super) fn tokens(line: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < line.len() {
        if line[i].is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let s = i;
        while i < line.len() && !line[i].is_ascii_whitespace() {
            i += 1;
        }
        out.push((s, i));
    }
    out
}

/// Byte ranges of the numbers in `line`: runs of digits, `-`, `+`, `.`, `e` and `E` that hold
/// a digit.
pub(super) fn numbers(line: &[u8]) -> Vec<(usize, usize)> {
    let in_number = |b: u8| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.' | b'e' | b'E');
    let mut out = Vec::new();
    let mut i = 0;
    while i < line.len() {
        if !in_number(line[i]) {
            i += 1;
            continue;
        }
        let s = i;
        while i < line.len() && in_number(line[i]) {
            i += 1;
        }
        if line[s..i].iter().any(u8::is_ascii_digit) {
            out.push((s, i));
        }
    }
    out
}

/// Byte ranges of the JSON strings of `line`, quotes included (escapes are not followed: a
/// string with `\"` in it splits, which is one more way to mutate).
pub(super) fn strings(line: &[u8]) -> Vec<(usize, usize)> {
    let quotes: Vec<usize> = line.iter().enumerate().filter(|(_, b)| **b == b'"').map(|(i, _)| i).collect();
    quotes.chunks_exact(2).map(|q| (q[0], q[1] + 1)).collect()
}

pub(super) fn pick(i: u32, n: usize) -> usize {
    if n == 0 { 0 } else { i as usize % n }
}

/// Applies one line- or token-level mutation; false if `m` is none.
fn apply_lines(m: &Mutation, data: &mut Vec<u8>, cx: &Context) -> bool {
    use Mutation::*;
    if !matches!(
        m,
        ReplaceToken { .. }
            | InsertToken { .. }
            | ReplaceNumber { .. }
            | ReplaceString { .. }
            | DeleteLine { .. }
            | DuplicateLine { .. }
            | SwapLines { .. }
            | InsertLine { .. }
            | SpliceLine { .. }
    ) {
        return false;
    }
    let spans = line_spans(data);
    let n = spans.len();
    match m {
        ReplaceToken { line, tok, word } | InsertToken { line, tok, word } => {
            let (l0, l1) = spans[pick(*line, n)];
            let toks = tokens(&data[l0..l1]);
            let w = cx.word(*word);
            match toks.get(pick(*tok, toks.len().max(1))) {
                Some(&(s, e)) if matches!(m, ReplaceToken { .. }) => {
                    data.splice(l0 + s..l0 + e, w.iter().copied());
                }
                Some(&(s, _)) => {
                    data.splice(l0 + s..l0 + s, w.iter().copied().chain([b' ']));
                }
                None => {
                    data.splice(l1..l1, w.iter().copied());
                }
            }
        }
        ReplaceNumber { line, which, word } => {
            let (l0, l1) = spans[pick(*line, n)];
            let nums = numbers(&data[l0..l1]);
            if let Some(&(s, e)) = nums.get(pick(*which, nums.len())) {
                data.splice(l0 + s..l0 + e, NUMBERS[pick(*word, NUMBERS.len())].bytes());
            }
        }
        ReplaceString { line, which, word } => {
            let (l0, l1) = spans[pick(*line, n)];
            let found = strings(&data[l0..l1]);
            if let (Some(&(s, e)), Some(w)) = (found.get(pick(*which, found.len())), cx.quoted_word(*word)) {
                data.splice(l0 + s..l0 + e, w.iter().copied());
            }
        }
        DeleteLine { line } if n > 1 => {
            // The line and the newline after it; the last line, with the newline before it.
            let i = pick(*line, n);
            let range = if i + 1 < n { spans[i].0..spans[i + 1].0 } else { spans[i - 1].1..spans[i].1 };
            data.drain(range);
        }
        DuplicateLine { line, times } => {
            let (s, e) = spans[pick(*line, n)];
            let copies: Vec<u8> = (0..*times).flat_map(|_| data[s..e].iter().copied().chain([b'\n'])).collect();
            data.splice(s..s, copies);
        }
        SwapLines { a, b } => {
            let (x, y) = (pick(*a, n), pick(*b, n));
            let (i, j) = (x.min(y), x.max(y));
            if i != j {
                let ((si, ei), (sj, ej)) = (spans[i], spans[j]);
                let swapped: Vec<u8> = [&data[sj..ej], &data[ei..sj], &data[si..ei]].concat();
                data.splice(si..ej, swapped);
            }
        }
        InsertLine { line, words } => {
            let l: Vec<u8> = words.iter().map(|&w| cx.word(w)).collect::<Vec<_>>().join(&b' ');
            insert_line(data, &spans, pick(*line, n + 1), &l);
        }
        SpliceLine { line, seed, from } => {
            let other = &cx.seeds[pick(*seed, cx.seeds.len())];
            let other_spans = line_spans(other);
            let (s, e) = other_spans[pick(*from, other_spans.len())];
            insert_line(data, &spans, pick(*line, n + 1), &other[s..e]);
        }
        _ => {}
    }
    true
}

/// Applies `m` to `data`.
pub fn apply(m: &Mutation, data: &mut Vec<u8>, cx: &Context) {
    if apply_lines(m, data, cx) {
        return;
    }
    let n = data.len();
    match m {
        Mutation::Truncate { at } => data.truncate(pick(*at, n + 1)),
        Mutation::InsertBytes { at, which } => {
            let b = ODD_BYTES[pick(*which, ODD_BYTES.len())];
            let at = pick(*at, n + 1);
            data.splice(at..at, b.iter().copied());
        }
        Mutation::FlipBit { at, bit } if n > 0 => data[pick(*at, n)] ^= 1 << bit,
        Mutation::SetByte { at, value } if n > 0 => data[pick(*at, n)] = *value,
        Mutation::SetU32 { at, which } if n >= 4 => {
            let at = pick(*at, n - 3);
            data[at..at + 4].copy_from_slice(&SIDES[pick(*which, SIDES.len())].to_be_bytes());
        }
        Mutation::PngSide { height, which } if data.starts_with(b"\x89PNG") && n >= 24 => {
            // IHDR's data starts at byte 16: width, then height.
            let at = if *height { 20 } else { 16 };
            data[at..at + 4].copy_from_slice(&SIDES[pick(*which, SIDES.len())].to_be_bytes());
        }
        Mutation::HeaderLength { which } if data.starts_with(b"OCTOPART") && n >= 16 => {
            data[12..16].copy_from_slice(&SIDES[pick(*which, SIDES.len())].to_le_bytes());
        }
        Mutation::HeaderNumber { which, size } if data.starts_with(b"OCTOPART") && n >= 16 => {
            let len = (u32::from_le_bytes(data[12..16].try_into().unwrap()) as usize).min(n - 16);
            let nums = numbers(&data[16..16 + len]);
            if let Some(&(s, e)) = nums.get(pick(*which, nums.len())) {
                let v = PART_SIZES[pick(*size, PART_SIZES.len())].to_string();
                data.splice(16 + s..16 + e, v.into_bytes());
            }
        }
        Mutation::CopyBytes { from, to, len } if n > 0 => {
            let from = pick(*from, n);
            let end = (from + *len as usize).min(n);
            let chunk = data[from..end].to_vec();
            let to = pick(*to, n + 1);
            data.splice(to..to, chunk);
        }
        _ => {}
    }
}

/// Rebuilds a GLB container around what its chunks hold now: the JSON chunk runs from its
/// `JSON` chunk type (looked for in the first 64 bytes: edits of the header's bytes may have
/// moved it) to the first `BIN\0` chunk type after it (or the end), each chunk is padded to 4
/// bytes, and the header's and chunks' lengths are set; the version stays as it is. Anything
/// that does not start with the GLB magic and hold a `JSON` chunk type is left alone.
fn repair_glb(data: &mut Vec<u8>) {
    if data.len() < 12 || !data.starts_with(b"glTF") {
        return;
    }
    let head = &data[12..data.len().min(64)];
    let Some(json_at) = head.windows(4).position(|w| w == b"JSON").map(|i| i + 16) else { return };
    let bin_at =
        data[json_at..].windows(4).position(|w| w == b"BIN\0").map(|i| i + json_at).filter(|&i| i >= json_at + 4);
    let (json_end, bin) = match bin_at {
        Some(i) => (i - 4, Some(data[i + 4..].to_vec())),
        None => (data.len(), None),
    };
    let mut json = data[json_at..json_end].to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut out = data[..8].to_vec();
    out.extend_from_slice(&[0; 4]);
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if let Some(mut bin) = bin {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    let total = out.len() as u32;
    out[8..12].copy_from_slice(&total.to_le_bytes());
    *data = out;
}

/// Rebuilds a partial file around its header: the length field set to the JSON value that
/// starts at byte 16 (mutations may have changed its text or the field), the body cut or
/// padded with zeros to what the header's region needs (where that is at most 16 MiB), and the
/// checksum set. Anything that does not start with `OCTOPART` and a JSON value is left alone.
fn repair_partial(data: &mut Vec<u8>) {
    if data.len() < 16 || !data.starts_with(b"OCTOPART") {
        return;
    }
    let mut values = serde_json::Deserializer::from_slice(&data[16..]).into_iter::<serde_json::Value>();
    let Some(Ok(header)) = values.next() else { return };
    let h = values.byte_offset();
    let region: Option<Vec<u64>> = header["region"].as_array().map(|a| a.iter().filter_map(|v| v.as_u64()).collect());
    let body_len = match region.as_deref() {
        Some(&[x0, y0, x1, y1]) => x1
            .checked_sub(x0)
            .zip(y1.checked_sub(y0))
            .and_then(|(w, h)| w.checked_mul(h)?.checked_mul(24))
            .filter(|&b| b <= 16 << 20),
        _ => None,
    };
    let mut body = data[16 + h..data.len().saturating_sub(8).max(16 + h)].to_vec();
    if let Some(b) = body_len {
        body.resize(b as usize, 0);
    }
    let mut out = data[..12].to_vec();
    out.extend_from_slice(&(h as u32).to_le_bytes());
    out.extend_from_slice(&data[16..16 + h]);
    out.extend_from_slice(&body);
    let sum = octoray::scene::Digest::of(&out).word();
    out.extend_from_slice(&sum.to_le_bytes());
    *data = out;
}

/// CRC-32 (ISO 3309, PNG's).
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

/// Rewrites the checksum of every whole chunk of a PNG, so that mutated chunks reach the
/// decoder instead of failing its CRC check.
pub fn fix_png_crcs(data: &mut [u8]) {
    if !data.starts_with(b"\x89PNG\r\n\x1a\n") {
        return;
    }
    let mut at = 8;
    while at + 12 <= data.len() {
        let len = u32::from_be_bytes(data[at..at + 4].try_into().unwrap()) as usize;
        let Some(end) = (at + 8).checked_add(len).filter(|&e| e + 4 <= data.len()) else { break };
        let crc = crc32(&data[at + 4..end]);
        data[end..end + 4].copy_from_slice(&crc.to_be_bytes());
        at = end + 4;
    }
}

/// The seed `seed` (modulo their number) with `mutations` applied.
pub fn mutated(seed: usize, mutations: &[Mutation], cx: &Context) -> Vec<u8> {
    let mut data = cx.seeds[seed % cx.seeds.len()].clone();
    for m in mutations {
        apply(m, &mut data, cx);
    }
    fix_png_crcs(&mut data);
    if !mutations.iter().any(|m| matches!(m, Mutation::KeepLengths)) {
        repair_glb(&mut data);
        repair_partial(&mut data);
    }
    data
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_of_iend_is_pngs() {
        assert_eq!(crc32(b"IEND"), 0xAE42_6082);
    }

    #[test]
    fn json_strings_are_found_with_their_quotes() {
        let line = br#"  "uri": "a b.bin", "x""#;
        let found: Vec<&[u8]> = strings(line).iter().map(|&(s, e)| &line[s..e]).collect();
        assert_eq!(found, [&br#""uri""#[..], br#""a b.bin""#, br#""x""#]);
    }

    #[test]
    fn numbers_are_found_inside_punctuation() {
        let line = b"  \"count\": 178, [0.5,-1e3] TEXCOORD_0 e-";
        let found: Vec<&[u8]> = numbers(line).iter().map(|&(s, e)| &line[s..e]).collect();
        assert_eq!(found, [&b"178"[..], b"0.5", b"-1e3", b"0"]);
    }

    #[test]
    fn a_repaired_partial_file_has_its_header_length_body_and_checksum() {
        let seed = include_bytes!("corpus/partial/region.partial").to_vec();
        let mut same = seed.clone();
        repair_partial(&mut same);
        assert_eq!(same, seed, "a whole part is left as it is");
        // A region of one row more (4 pixels): the body grows by 4 × 24 bytes, the checksum
        // follows.
        let mut taller = seed.clone();
        let text = String::from_utf8_lossy(&seed[16..]).into_owned();
        let at = 16 + text.find("\"region\":[3,1,7,5]").unwrap() + "\"region\":[3,1,7,".len();
        taller[at] = b'6';
        repair_partial(&mut taller);
        assert_eq!(taller.len(), seed.len() + 4 * 24);
        let (data, sum) = taller.split_at(taller.len() - 8);
        assert_eq!(octoray::scene::Digest::of(data).word().to_le_bytes(), sum);
    }

    #[test]
    fn a_repaired_glb_has_the_lengths_of_its_chunks() {
        let mut glb = b"glTF\x02\0\0\0\x99\0\0\0\x04\0\0\0JSON{\"a\":1}\x07\0\0\0BIN\0abc".to_vec();
        repair_glb(&mut glb);
        let want = b"glTF\x02\0\0\0\x28\0\0\0\x08\0\0\0JSON{\"a\":1} \x04\0\0\0BIN\0abc\0";
        assert_eq!(glb, want.to_vec());
        let mut text = b"{\"asset\": 1}".to_vec();
        repair_glb(&mut text);
        assert_eq!(text, b"{\"asset\": 1}");
    }
}
