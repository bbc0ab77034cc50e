//! Comparing two images: the figures `octoray diff` prints and the engine-equality tests use.

use crate::film::Framebuffer;
use glam::Vec3;

/// Differences between two images of equal size, channels compared as linear values. A pixel
/// with a NaN or infinite channel in either image is counted apart ([`nonfinite_pixels`]) and
/// left out of the mean, largest difference, RMSE and PSNR, which it would otherwise make NaN
/// or infinite whatever the rest of the image; it differs unless both images hold the same
/// values there (NaN matching NaN).
///
/// [`nonfinite_pixels`]: ImageDiff::nonfinite_pixels
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageDiff {
    /// Over the finite pixels.
    pub mean_abs: f64,
    pub max_abs: f32,
    pub rmse: f64,
    /// Peak signal-to-noise ratio for a peak of 1.0; infinite for equal images.
    pub psnr: f64,
    /// Pixels that differ in some channel (non-finite ones included).
    pub differing_pixels: usize,
    /// Pixels whose largest channel difference exceeds 1/255 (visible in 8-bit output).
    pub pixels_over_1_255: usize,
    pub pixels: usize,
    /// Pixels with a NaN or infinite channel in the first image, and in the second.
    pub nonfinite: [usize; 2],
    /// Pixels with a NaN or infinite channel in either image.
    pub nonfinite_pixels: usize,
}

impl ImageDiff {
    /// Whether every pixel is the same in both (channel by channel, NaN matching NaN).
    pub fn identical(&self) -> bool {
        self.differing_pixels == 0
    }
}

/// Whether channel values `x` and `y` count as the same: equal, or both NaN.
fn same(x: f32, y: f32) -> bool {
    x == y || (x.is_nan() && y.is_nan())
}

pub fn compare(a: &Framebuffer, b: &Framebuffer) -> ImageDiff {
    let (mut sum, mut sq, mut max, mut differing, mut over) = (0.0f64, 0.0f64, 0.0f32, 0usize, 0usize);
    let (mut nonfinite, mut either) = ([0usize; 2], 0usize);
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        let (pf, qf) = (p.is_finite(), q.is_finite());
        if !(pf && qf) {
            nonfinite[0] += !pf as usize;
            nonfinite[1] += !qf as usize;
            either += 1;
            differing += !(same(p.x, q.x) && same(p.y, q.y) && same(p.z, q.z)) as usize;
            continue;
        }
        let d = (*p - *q).abs();
        if d != Vec3::ZERO {
            differing += 1;
        }
        max = max.max(d.max_element());
        over += (d.max_element() > 1.0 / 255.0) as usize;
        sum += (d.x + d.y + d.z) as f64;
        sq += (d.x * d.x + d.y * d.y + d.z * d.z) as f64;
    }
    let n = (a.pixels.len() - either).max(1) as f64 * 3.0;
    let mse = sq / n;
    ImageDiff {
        mean_abs: sum / n,
        max_abs: max,
        rmse: mse.sqrt(),
        psnr: if mse > 0.0 { -10.0 * mse.log10() } else { f64::INFINITY },
        differing_pixels: differing,
        pixels_over_1_255: over,
        pixels: a.pixels.len(),
        nonfinite,
        nonfinite_pixels: either,
    }
}

/// The same figures after both images are quantised to 8 bits as PNG output is.
pub fn compare_8bit(a: &Framebuffer, b: &Framebuffer) -> ImageDiff {
    let q = |f: &Framebuffer| Framebuffer {
        width: f.width,
        height: f.height,
        pixels: f
            .pixels
            .iter()
            .map(|p| Vec3::from(p.to_array().map(|c| Framebuffer::to_u8(c) as f32 / 255.0)))
            .collect(),
    };
    compare(&q(a), &q(b))
}
