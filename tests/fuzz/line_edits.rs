//! The line and token edits splice the input in place; held here to the plain reading of
//! each edit (split the input into lines, edit the list, join it again) on every text seed.

use super::mutate::{self, Context, Mutation, json_mutation, numbers, pick, strings, text_mutation, tokens};
use super::targets::TARGETS;
use proptest::prelude::*;
use std::sync::LazyLock;

/// The text targets (TOML, NFF, OBJ, MTL, glTF) and their seeds, read once.
static TEXT_SEEDS: LazyLock<Vec<(usize, Vec<Vec<u8>>)>> =
    LazyLock::new(|| [0, 1, 2, 3, 6].into_iter().map(|t| (t, TARGETS[t].seeds())).collect());

/// `m` applied to the input's lines as a list of lines; `None` for a mutation that is not one
/// of lines or tokens.
fn reference(m: &Mutation, data: &[u8], cx: &Context) -> Option<Vec<u8>> {
    use Mutation::*;
    let lines = |b: &[u8]| -> Vec<Vec<u8>> { b.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect() };
    let mut ls = lines(data);
    let n = ls.len();
    match m {
        ReplaceToken { line, tok, word } | InsertToken { line, tok, word } => {
            let l = &mut ls[pick(*line, n)];
            let toks = tokens(l);
            let w = cx.word(*word).to_vec();
            match toks.get(pick(*tok, toks.len().max(1))) {
                Some(&(s, e)) if matches!(m, ReplaceToken { .. }) => drop(l.splice(s..e, w)),
                Some(&(s, _)) => drop(l.splice(s..s, w.into_iter().chain([b' ']))),
                None => l.extend(w),
            }
        }
        ReplaceNumber { line, which, word } => {
            let l = &mut ls[pick(*line, n)];
            let nums = numbers(l);
            if let Some(&(s, e)) = nums.get(pick(*which, nums.len())) {
                l.splice(s..e, mutate::NUMBERS[pick(*word, mutate::NUMBERS.len())].bytes());
            }
        }
        ReplaceString { line, which, word } => {
            let l = &mut ls[pick(*line, n)];
            let found = strings(l);
            if let (Some(&(s, e)), Some(w)) = (found.get(pick(*which, found.len())), cx.quoted_word(*word)) {
                l.splice(s..e, w.iter().copied());
            }
        }
        DeleteLine { line } => {
            if n > 1 {
                ls.remove(pick(*line, n));
            }
        }
        DuplicateLine { line, times } => {
            let i = pick(*line, n);
            let copy = ls[i].clone();
            for _ in 0..*times {
                ls.insert(i, copy.clone());
            }
        }
        SwapLines { a, b } => ls.swap(pick(*a, n), pick(*b, n)),
        InsertLine { line, words } => {
            let l: Vec<u8> = words.iter().map(|&w| cx.word(w)).collect::<Vec<_>>().join(&b' ');
            ls.insert(pick(*line, n + 1), l);
        }
        SpliceLine { line, seed, from } => {
            let other = lines(&cx.seeds[pick(*seed, cx.seeds.len())]);
            ls.insert(pick(*line, n + 1), other[pick(*from, other.len())].clone());
        }
        _ => return None,
    }
    Some(ls.join(&b'\n'))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn line_edits_in_place_equal_the_edits_of_the_split_lines(
        target in any::<u32>(),
        seed in any::<u32>(),
        m in prop_oneof![text_mutation(), json_mutation()],
        trailing_newline in any::<bool>(),
    ) {
        // A text target's seed, with and without its last newline.
        let (t, seeds) = &TEXT_SEEDS[pick(target, TEXT_SEEDS.len())];
        let cx = Context { words: TARGETS[*t].words, seeds };
        let mut data = seeds[pick(seed, seeds.len())].clone();
        if !trailing_newline && data.last() == Some(&b'\n') {
            data.pop();
        }
        // Byte edits (truncation, odd bytes, bit flips) are the same code either way.
        if let Some(want) = reference(&m, &data, &cx) {
            mutate::apply(&m, &mut data, &cx);
            prop_assert_eq!(data, want);
        }
    }
}
