//! The tiles of a region and the queue both engines' workers take them from.
//!
//! One worker per thread takes the next tile from a shared counter until none is left, so the
//! threads stay busy to the last tile however uneven the tiles' costs (a parallel iterator's
//! adaptive splitting would give each thread a few long runs of tiles, and where the costly
//! tiles sit together, as glossy_balls' balls in the middle of its image, one thread would idle
//! while another finishes its run). What a tile renders depends only on the tile, never on the
//! worker that took it or when.

use super::{Region, TileOrder};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The tiles of `region`, `size` pixels square (smaller at the right and bottom edges), in
/// `order`.
pub(crate) fn tiles(region: Region, size: u32, order: TileOrder) -> Vec<Region> {
    let mut out = Vec::new();
    let mut y = region.y0;
    while y < region.y1 {
        let mut x = region.x0;
        while x < region.x1 {
            out.push(Region { x0: x, y0: y, x1: (x + size).min(region.x1), y1: (y + size).min(region.y1) });
            x += size;
        }
        y += size;
    }
    match order {
        TileOrder::RowMajor => {}
        TileOrder::Reversed => out.reverse(),
        TileOrder::Shuffled(seed) => {
            // Fisher–Yates with keyed hashes: deterministic for a seed.
            for i in (1..out.len()).rev() {
                let j = (crate::sampling::key::mix64(seed ^ i as u64) % (i as u64 + 1)) as usize;
                out.swap(i, j);
            }
        }
    }
    out
}

/// A region's tiles, handed out one at a time in their order.
pub(crate) struct TileQueue {
    tiles: Vec<Region>,
    next: AtomicUsize,
}

impl TileQueue {
    pub fn new(region: Region, size: u32, order: TileOrder) -> Self {
        TileQueue { tiles: tiles(region, size.max(1), order), next: AtomicUsize::new(0) }
    }

    /// How many workers to start: one per thread of the current rayon pool, at most one per
    /// tile.
    pub fn workers(&self) -> usize {
        rayon::current_num_threads().clamp(1, self.tiles.len().max(1))
    }

    /// The next tile no worker has taken, if any is left.
    pub fn next(&self) -> Option<Region> {
        self.tiles.get(self.next.fetch_add(1, Ordering::Relaxed)).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_tile_is_handed_out_once_across_workers() {
        let region = Region { x0: 3, y0: 5, x1: 103, y1: 70 };
        let q = TileQueue::new(region, 16, TileOrder::Shuffled(7));
        let taken: Vec<Region> = {
            use rayon::prelude::*;
            let per_worker: Vec<Vec<Region>> =
                (0..4).into_par_iter().map(|_| std::iter::from_fn(|| q.next()).collect()).collect();
            per_worker.concat()
        };
        let mut want = tiles(region, 16, TileOrder::RowMajor);
        let mut got = taken.clone();
        let key = |r: &Region| (r.y0, r.x0);
        want.sort_by_key(key);
        got.sort_by_key(key);
        assert_eq!(got, want);
        let area: u32 = taken.iter().map(|t| t.width() * t.height()).sum();
        assert_eq!(area, region.width() * region.height());
        assert_eq!(q.next(), None);
    }
}
