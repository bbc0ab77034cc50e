//! What the stage queues hold and how much memory a worker's arena can need: the bound that
//! keeps a worker's memory independent of sample counts.

use super::queues::COLUMN_SLACK;
use crate::film::PixelSum;
use crate::scene::Scene;
use octoray_intersect::geometry::Hit8;

/// Rays per queue before it is processed (PERF.md section 5).
pub const QUEUE_CAPACITY: usize = 1024;

/// Shadow queues per worker at most: light i's shadow rays go to queue i mod this, so a
/// packet holds one light's rays (rays toward two lights fail the coherence test and go lane
/// by lane; PERF.md section 5).
pub const SHADOW_QUEUES: usize = 4;

/// The shadow queues a worker has for `scene`: one per light, at most `SHADOW_QUEUES`.
pub fn shadow_queues(scene: &Scene) -> usize {
    scene.lights.len().clamp(1, SHADOW_QUEUES)
}

/// What one worker's queues used, read after each tile it rendered.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct QueueMemory {
    /// Longest any queue got during the tile (at most [`QUEUE_CAPACITY`]).
    pub peak_queue_rays: usize,
    /// Bytes the worker's arena held: its queues and the tile's pixel sums.
    pub arena_bytes: usize,
    /// Ray queues (depths) the worker has built so far: 1 when no secondary ray was spawned.
    pub ray_queues: usize,
}

impl QueueMemory {
    pub fn max(self, o: QueueMemory) -> QueueMemory {
        QueueMemory {
            peak_queue_rays: self.peak_queue_rays.max(o.peak_queue_rays),
            arena_bytes: self.arena_bytes.max(o.arena_bytes),
            ray_queues: self.ray_queues.max(o.ray_queues),
        }
    }
}

/// The most a worker's arena can need for one tile: (max depth + 1) ray queues and
/// `shadow_queues` shadow queues of `capacity` rays each, and the tile's pixel sums;
/// independent of sample counts.
pub fn arena_bound(max_depth: u32, capacity: usize, tile_pixels: usize, shadow_queues: usize) -> usize {
    // origin, dir, throughput, split; slot, key pixel, key sample; path; kind (15 columns,
    // each with its slack); and the closest hits, a packet's at a time
    let ray = 10 * 4 + 3 * 4 + 8 + 1;
    let queue = capacity * ray + capacity.div_ceil(8) * std::mem::size_of::<Hit8>() + 15 * COLUMN_SLACK;
    // origin, dir, tmax, contribution; slot; time, where something moves (12 columns)
    let shadow = capacity * (10 * 4 + 4 + 4) + 12 * COLUMN_SLACK;
    let pixels = tile_pixels * std::mem::size_of::<PixelSum>();
    // 4096: the arena's own chunk headers and alignment.
    (max_depth as usize + 1) * queue + shadow_queues * shadow + pixels + 4096
}
