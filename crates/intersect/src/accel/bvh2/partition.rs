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

/// [`partition`] for large ranges, in parallel chunks of [`CHUNK`] references, in place.
///
/// First each chunk is partitioned on its own ([`partition`], in parallel), which also bounds
/// its two sides: chunk c becomes its left references then its right ones. Their total n_l is
/// where the sides meet. The references on the wrong side (the right ones of the chunks before
/// n_l, the left ones of the chunks after) then form one run per chunk, as many on each side;
/// the k-th wrong reference before n_l swaps with the k-th after it, counting up on both
/// sides. The pairs form runs of consecutive references on both sides, swapped in parallel as
/// disjoint slices. One pass over the range, then moves of only the wrong references.
pub(super) fn partition_par(refs: &mut [PrimRef], left: impl Fn(&PrimRef) -> bool + Sync) -> (usize, Bounds, Bounds) {
    let sides: Vec<(usize, Bounds, Bounds)> = refs.par_chunks_mut(CHUNK).map(|c| partition(c, &left)).collect();
    let nl: usize = sides.iter().map(|s| s.0).sum();
    let lb = sides.iter().fold(Bounds::EMPTY, |b, s| b.merge(s.1));
    let rb = sides.iter().fold(Bounds::EMPTY, |b, s| b.merge(s.2));
    // The wrong runs, as (start, end) positions: right references before n_l, left ones after.
    let mut front_runs = Vec::new();
    let mut back_runs = Vec::new();
    for (c, &(l, _, _)) in sides.iter().enumerate() {
        let (start, end) = (c * CHUNK, (c * CHUNK + CHUNK).min(refs.len()));
        let split = start + l;
        if split < nl {
            front_runs.push((split, end.min(nl)));
        }
        if split > nl {
            back_runs.push((start.max(nl), split));
        }
    }
    // Pair them up: runs of equal length, in position order on both sides.
    let mut pairs = Vec::new();
    let (mut i, mut j) = (0, 0);
    let (mut f, mut b) = (front_runs.first().copied(), back_runs.first().copied());
    while let (Some((fs, fe)), Some((bs, be))) = (f, b) {
        let len = (fe - fs).min(be - bs);
        pairs.push((fs, bs, len));
        f = if fs + len < fe {
            Some((fs + len, fe))
        } else {
            i += 1;
            front_runs.get(i).copied()
        };
        b = if bs + len < be {
            Some((bs + len, be))
        } else {
            j += 1;
            back_runs.get(j).copied()
        };
    }
    debug_assert!(f.is_none() && b.is_none(), "as many wrong references on each side");
    // Disjoint slices of both sides, cut in position order.
    let (mut front, mut back) = refs.split_at_mut(nl);
    let (mut fat, mut bat) = (0, nl);
    let mut slices = Vec::with_capacity(pairs.len());
    for &(fs, bs, len) in &pairs {
        let (_, rest) = std::mem::take(&mut front).split_at_mut(fs - fat);
        let (x, rest) = rest.split_at_mut(len);
        front = rest;
        fat = fs + len;
        let (_, rest) = std::mem::take(&mut back).split_at_mut(bs - bat);
        let (y, rest) = rest.split_at_mut(len);
        back = rest;
        bat = bs + len;
        slices.push((x, y));
    }
    slices.into_par_iter().for_each(|(x, y)| x.swap_with_slice(y));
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
                let h = crate::test_rng::mix64(i as u64 ^ seed << 32);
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
