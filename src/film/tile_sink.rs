//! The image a render fills, tile by tile.
//!
//! The worker that finishes a tile copies its pixels straight into the image (one short lock
//! per tile; tiles are disjoint, so the order they arrive in does not matter) and adds its
//! counters (integers: the sum does not depend on the order either). No tile waits in a list
//! for a serial assembly at the end, and the image's pages, allocated zeroed and untouched, are
//! first written by the workers while they render rather than by one thread afterwards (a
//! page's first touch is expensive on virtual machines, so the zeroing and the copy belong on
//! the workers).
//!
//! A render that keeps its sums (a job of a frame split across machines, written as a partial
//! file: docs/distributed.md) copies the tiles' fixed-point sums instead, and makes the image
//! from them at the end.

use super::{Framebuffer, PixelSum, Region, TraceStats};

/// What the tiles are copied into.
enum Film {
    /// The pixels' values (an ordinary render).
    Image(Framebuffer),
    /// The pixels' fixed-point sums, row-major over the region.
    Sums(Vec<PixelSum>),
}

/// What the tiles fill: the film, the rays per row, the counters.
struct Filled {
    film: Film,
    row_rays: Vec<u64>,
    stats: TraceStats,
}

pub(crate) struct TileSink {
    region: Region,
    image: std::sync::Mutex<Filled>,
}

impl TileSink {
    /// A sink for `region`'s pixels; with `keep_sums` it holds their fixed-point sums.
    pub fn new(region: Region, keep_sums: bool) -> Self {
        let film = if keep_sums {
            Film::Sums(bytemuck::zeroed_vec(region.width() as usize * region.height() as usize))
        } else {
            Film::Image(Framebuffer::new(region.width(), region.height()))
        };
        let filled = Filled { film, row_rays: vec![0; region.height() as usize], stats: TraceStats::default() };
        TileSink { region, image: std::sync::Mutex::new(filled) }
    }

    /// Puts `tile`'s pixel sums (row by row) into the image and adds its counters.
    pub fn put(&self, tile: Region, pixels: &[PixelSum], stats: TraceStats) {
        let (w, r) = (tile.width() as usize, self.region);
        assert_eq!(pixels.len(), w * tile.height() as usize, "a tile's pixels");
        let mut guard = self.image.lock().unwrap_or_else(|p| p.into_inner());
        let Filled { film, row_rays, stats: total } = &mut *guard;
        let stride = r.width() as usize;
        // The tile's rays spread over its rows, the remainder on the first.
        let (rays, rows) = (stats.rays.total(), tile.height() as u64);
        for (i, y) in (tile.y0..tile.y1).enumerate() {
            row_rays[(y - r.y0) as usize] += rays / rows + if i == 0 { rays % rows } else { 0 };
        }
        for (row, y) in pixels.chunks_exact(w).zip(tile.y0..tile.y1) {
            let start = (y - r.y0) as usize * stride + (tile.x0 - r.x0) as usize;
            match film {
                Film::Image(fb) => {
                    for (out, s) in fb.pixels[start..start + w].iter_mut().zip(row) {
                        *out = s.value();
                    }
                }
                Film::Sums(sums) => sums[start..start + w].copy_from_slice(row),
            }
        }
        *total += stats;
    }

    /// The image, the sums if they were kept, the rays per row and the counters.
    pub fn finish(self) -> (Framebuffer, Option<Vec<PixelSum>>, Vec<u64>, TraceStats) {
        let Filled { film, row_rays, stats } = self.image.into_inner().unwrap_or_else(|p| p.into_inner());
        match film {
            Film::Image(fb) => (fb, None, row_rays, stats),
            Film::Sums(sums) => {
                let (w, h) = (self.region.width(), self.region.height());
                let fb = Framebuffer { width: w, height: h, pixels: sums.iter().map(PixelSum::value).collect() };
                (fb, Some(sums), row_rays, stats)
            }
        }
    }
}
