//! Partitioning a range of references in place about a split, with the bounds of both sides
//! gathered on the way: one pass for small ranges, parallel chunks for large ones. Both are
//! deterministic: the order they leave depends only on the range's contents (the parallel one
//! on fixed chunk offsets, never on the thread count).

use super::binning::{Bounds, CHUNK, PrimRef};
use rayon::prelude::*;

/// Moves the references for which `left` holds to the front: returns their number and the
/// bounds of the left and right sides. Sequential: from both ends, a right reference at the
/// front swaps with the last unseen one.
pub(super) fn partition(refs: &mut [PrimRef], left: impl Fn(&PrimRef) -> bool) -> (usize, Bounds, Bounds) {
    let (mut lb, mut rb) = (Bounds::EMPTY, Bounds::EMPTY);
    let mut i = 0;
    let mut j = refs.len();
    while i < j {
        if left(&refs[i]) {
            lb.add(&refs[i]);
            i += 1;
        } else {
            j -= 1;
            refs.swap(i, j);
            rb.add(&refs[j]);
        }
    }
    (i, lb, rb)
}

/// One chunk's count of left references and the bounds of its two kinds.
#[derive(Clone, Copy)]
struct ChunkSides {
    left: usize,
    lb: Bounds,
    rb: Bounds,
}

/// [`partition`] for large ranges, in parallel chunks of [`CHUNK`] references, in place.
///
/// A first parallel pass counts and bounds each chunk's left and right references; their sum n_l
/// is where the sides meet. The references on the wrong side (right ones before n_l, left ones
/// from n_l on) are as many on each side; the k-th wrong one before n_l (counting up) swaps with
/// the k-th wrong one from the end (counting down). Each task takes the wrong references of one
/// chunk before n_l, and the slice after n_l that holds their partners: the slices are
/// disjoint, so the tasks share nothing.
pub(super) fn partition_par(refs: &mut [PrimRef], left: impl Fn(&PrimRef) -> bool + Sync) -> (usize, Bounds, Bounds) {
    let sides: Vec<ChunkSides> = refs
        .par_chunks(CHUNK)
        .map(|c| {
            let mut s = ChunkSides { left: 0, lb: Bounds::EMPTY, rb: Bounds::EMPTY };
            for r in c {
                if left(r) {
                    s.left += 1;
                    s.lb.add(r);
                } else {
                    s.rb.add(r);
                }
            }
            s
        })
        .collect();
    let nl: usize = sides.iter().map(|s| s.left).sum();
    let lb = sides.iter().fold(Bounds::EMPTY, |b, s| b.merge(s.lb));
    let rb = sides.iter().fold(Bounds::EMPTY, |b, s| b.merge(s.rb));
    let (front, back) = refs.split_at_mut(nl);
    // Wrong references per chunk of each side: right ones in the front's chunks (counting up),
    // left ones in the back's chunks counted from the end. The back is cut at the whole
    // range's chunk offsets, so its first chunk is short where n_l is not on one; only that
    // chunk, which the first pass counted with the front's last, is counted again.
    let (g, part) = (nl / CHUNK, nl % CHUNK);
    let wrong_front: Vec<usize> = (0..front.len().div_ceil(CHUNK))
        .map(|c| if c < g { CHUNK - sides[c].left } else { front[c * CHUNK..].iter().filter(|r| !left(r)).count() })
        .collect();
    let back_chunks: Vec<(usize, usize)> = (0..(part + back.len()).div_ceil(CHUNK))
        .map(|b| ((b * CHUNK).saturating_sub(part), ((b + 1) * CHUNK - part).min(back.len())))
        .collect();
    let wrong_back: Vec<usize> = back_chunks
        .iter()
        .enumerate()
        .map(|(b, &(s, e))| if b == 0 && part != 0 { back[s..e].iter().filter(|r| left(r)).count() } else { sides[g + b].left })
        .collect();
    debug_assert_eq!(wrong_front.iter().sum::<usize>(), wrong_back.iter().sum::<usize>());
    // Position in `back` of the k-th wrong reference counted from the end.
    let from_end = |k: usize| -> usize {
        let mut seen = 0;
        for (c, &(s, e)) in back_chunks.iter().enumerate().rev() {
            if seen + wrong_back[c] > k {
                let mut skip = k - seen;
                for i in (s..e).rev() {
                    if left(&back[i]) {
                        if skip == 0 {
                            return i;
                        }
                        skip -= 1;
                    }
                }
            }
            seen += wrong_back[c];
        }
        unreachable!("as many wrong references after the meeting point as before it")
    };
    // Each front chunk's first rank, and the span of `back` its partners lie in.
    let first: Vec<usize> = wrong_front
        .iter()
        .scan(0, |k, &w| {
            *k += w;
            Some(*k - w)
        })
        .collect();
    let spans: Vec<(usize, usize)> = first
        .par_iter()
        .zip(&wrong_front)
        .map(|(&k, &w)| if w == 0 { (0, 0) } else { (from_end(k + w - 1), from_end(k) + 1) })
        .collect();
    // Cut `back` into the spans: front chunk c's span lies above chunk c + 1's.
    let mut rest = back;
    let mut rest_start = 0;
    let mut cut_spans: Vec<Option<&mut [PrimRef]>> = Vec::with_capacity(spans.len());
    for &(s, e) in spans.iter().rev() {
        if s == e {
            cut_spans.push(None);
            continue;
        }
        let (_, tail) = rest.split_at_mut(s - rest_start);
        let (span, tail) = tail.split_at_mut(e - s);
        cut_spans.push(Some(span));
        rest = tail;
        rest_start = e;
    }
    cut_spans.reverse();
    front.par_chunks_mut(CHUNK).zip(cut_spans).for_each(|(chunk, span)| {
        let Some(span) = span else { return };
        let mut j = span.len();
        for r in chunk.iter_mut().filter(|r| !left(r)) {
            // The next partner down the span (every left reference in it is one).
            j -= 1;
            while !left(&span[j]) {
                j -= 1;
            }
            std::mem::swap(r, &mut span[j]);
        }
    });
    (nl, lb, rb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Aabb;
    use glam::Vec3;

    fn refs(n: u32, seed: u64) -> Vec<PrimRef> {
        (0..n)
            .map(|i| {
                let h = crate::sampling::mix64(i as u64 ^ seed << 32);
                let p = Vec3::new((h & 0xffff) as f32, ((h >> 16) & 0xffff) as f32, (h >> 40) as f32);
                PrimRef::new(Aabb::new(p, p + Vec3::ONE), i)
            })
            .collect()
    }

    /// The parallel partition puts the same references on each side as the sequential one,
    /// with the same bounds, whatever the split (none left, all left, the meeting point on a
    /// chunk boundary or not) and the thread count, and leaves the same order on every run.
    #[test]
    fn parallel_partition_splits_as_the_sequential_one() {
        for (n, seed) in [(0u32, 1u64), (1, 2), (4095, 3), (4096, 4), (20_000, 5), (70_001, 6)] {
            for threshold in [0.0f32, 0.1, 0.5, 0.9, 1.1, 4096.0 / 65536.0] {
                let limit = threshold * 65536.0;
                let left = |r: &PrimRef| r.lo().x < limit;
                let mut a = refs(n, seed);
                let (na, la, ra) = partition(&mut a, left);
                let mut orders = Vec::new();
                for threads in [1, 2, 5] {
                    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                    let mut b = refs(n, seed);
                    let (nb, lb, rb) = pool.install(|| partition_par(&mut b, left));
                    assert_eq!((na, la, ra), (nb, lb, rb), "n {n}, threshold {threshold}");
                    assert!(b[..nb].iter().all(left) && !b[nb..].iter().any(left));
                    let mut ids: Vec<u32> = b.iter().map(|r| r.id()).collect();
                    orders.push(ids.clone());
                    ids.sort_unstable();
                    assert!(ids.iter().copied().eq(0..n), "a permutation");
                }
                assert!(orders.windows(2).all(|w| w[0] == w[1]), "same order on 1, 2 and 5 threads");
            }
        }
    }
}
