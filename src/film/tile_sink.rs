//! The image a render fills, tile by tile.
//!
//! The worker that finishes a tile copies its pixels straight into the image (one short lock
//! per tile; tiles are disjoint, so the order they arrive in does not matter) and adds its
//! counters (integers: the sum does not depend on the order either). No tile waits in a list
//! for a serial assembly at the end, and the image's pages, allocated zeroed and untouched, are
//! first written by the workers while they render rather than by one thread afterwards (a
//! page's first touch is expensive on virtual machines, so the zeroing and the copy belong on
//! the workers: docs/perf-log.md, tenth pass).

use super::{Framebuffer, Region, TraceStats};
use glam::Vec3;
use std::sync::Mutex;

pub(crate) struct TileSink {
    region: Region,
    image: Mutex<(Framebuffer, TraceStats)>,
}

impl TileSink {
    pub fn new(region: Region) -> Self {
        let fb = Framebuffer::new(region.width(), region.height());
        TileSink { region, image: Mutex::new((fb, TraceStats::default())) }
    }

    /// Puts `tile`'s pixels (row by row) into the image and adds its counters.
    pub fn put(&self, tile: Region, pixels: &[Vec3], stats: TraceStats) {
        let (w, r) = (tile.width() as usize, self.region);
        assert_eq!(pixels.len(), w * tile.height() as usize, "a tile's pixels");
        let mut guard = self.image.lock().unwrap_or_else(|p| p.into_inner());
        let (fb, total) = &mut *guard;
        let stride = fb.width as usize;
        for (row, y) in pixels.chunks_exact(w).zip(tile.y0..tile.y1) {
            let start = (y - r.y0) as usize * stride + (tile.x0 - r.x0) as usize;
            fb.pixels[start..start + w].copy_from_slice(row);
        }
        *total += stats;
    }

    pub fn finish(self) -> (Framebuffer, TraceStats) {
        self.image.into_inner().unwrap_or_else(|p| p.into_inner())
    }
}
