//! Where the N×N samples of a pixel, a sphere light or a gloss lobe go in [0, 1)²: the
//! jittered grid (the default), uniform random points, or the regular grid of cell centres.
//!
//! Every pattern is a pure function of (k, N, ξ) with ξ the key's `uniform2(0)`, so switching
//! patterns keeps images independent of threads, tiles and engine. `Jittered` is exactly
//! [`jittered_cell`](super::jitter::jittered_cell), so the default path's bits do not change. For every pattern N = 1 is the
//! centre: one sample is the pixel centre, the light's centre, the mirror direction.
//!
//! For an integrand with a discontinuity (an edge, a shadow boundary) the error of N² samples
//! falls as N^-2 (samples^-1) for uniform random points, as about N^-3 (samples^-1.5) for the
//! jittered grid (stratification keeps the variance of each cell), and the regular grid is
//! deterministic: no noise but aliasing, visible as bands of N+1 levels (Mitchell 1987,
//! Shirley 1991).

use super::jitter::JitterCell;
pub use crate::scene::SamplePattern;
use glam::Vec2;
use octoray_intersect::simd::{f32x8, i32x8, u32x8};

impl SamplePattern {
    /// Sample k (k = j·N + i) of N² on [0, 1)², from the key's numbers `xi`.
    #[inline]
    pub fn point(self, k: u32, n: u32, xi: (f32, f32)) -> Vec2 {
        self.cell(k, n).point(xi)
    }

    /// Sample k's cell: what [`point`](Self::point) computes from (k, N) alone, made once for
    /// many samples of the same k.
    #[inline]
    pub fn cell(self, k: u32, n: u32) -> PatternCell {
        self.cell_at(k % n, k / n, n)
    }

    /// Cell (i, j) of the N×N grid: [`cell`](Self::cell) of k = j·N + i.
    #[inline]
    pub fn cell_at(self, i: u32, j: u32, n: u32) -> PatternCell {
        match self {
            _ if n == 1 => PatternCell::Fixed(Vec2::splat(0.5)),
            SamplePattern::Jittered => PatternCell::Jittered(JitterCell::at(i, j, n)),
            SamplePattern::Uniform => PatternCell::Uniform,
            SamplePattern::Regular => {
                PatternCell::Fixed(Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32))
            }
        }
    }

    /// [`cell_at`](Self::cell_at)`(i[l], j[l], n).point(ξ)` in each lane l, with ξ lane l of
    /// `xi`: 8 samples of the N×N grid at once, each lane the scalar point's bits.
    #[inline(always)]
    pub fn points8(self, i: [u32; 8], j: [u32; 8], n: u32, xi: (f32x8, f32x8)) -> (f32x8, f32x8) {
        // Cells are below N, far below 2^24: the i32 conversion (one instruction for 8 lanes) is
        // the scalar `as f32`, and adding 1 after it is exact.
        #[inline(always)]
        fn f(a: [u32; 8]) -> f32x8 {
            i32x8::from(a.map(|v| v as i32)).round_float()
        }
        match self {
            _ if n == 1 => (f32x8::splat(0.5), f32x8::splat(0.5)),
            SamplePattern::Jittered => {
                // JitterCell::at and point: min((i + ξ)·inv, next_down((i + 1)·inv)), where
                // (i + 1)·inv is positive and finite, so next_down is one less on its bits.
                let inv = f32x8::splat(1.0 / n as f32);
                let one = f32x8::splat(1.0);
                #[inline(always)]
                fn axis(c: [u32; 8], x: f32x8, inv: f32x8, one: f32x8) -> f32x8 {
                    let c = f(c);
                    let top: u32x8 = bytemuck::cast((c + one) * inv);
                    let top: f32x8 = bytemuck::cast(top - u32x8::splat(1));
                    let p = (c + x) * inv;
                    p.simd_lt(top).select(p, top)
                }
                (axis(i, xi.0, inv, one), axis(j, xi.1, inv, one))
            }
            SamplePattern::Uniform => xi,
            SamplePattern::Regular => {
                let n = f32x8::splat(n as f32);
                ((f(i) + f32x8::splat(0.5)) / n, (f(j) + f32x8::splat(0.5)) / n)
            }
        }
    }

    /// True when the pattern reads the key's numbers (the caller can skip hashing otherwise).
    #[inline]
    pub fn is_random(self, n: u32) -> bool {
        n > 1 && self != SamplePattern::Regular
    }
}

/// The cells of an N×N grid row by row (k = j·N + i), 8 at a time, without dividing: each item
/// is (k0, lanes, i, j), cell k0 + l being (`i[l]`, `j[l]`) for l < lanes (the other lanes 0).
pub fn grid_cells8(n: u32) -> impl Iterator<Item = (u32, u32, [u32; 8], [u32; 8])> {
    let total = n * n;
    let (mut i, mut j, mut k0) = (0, 0, 0);
    std::iter::from_fn(move || {
        if k0 >= total {
            return None;
        }
        let lanes = (total - k0).min(8);
        let (mut ci, mut cj) = ([0u32; 8], [0u32; 8]);
        for l in 0..lanes as usize {
            (ci[l], cj[l]) = (i, j);
            i += 1;
            if i == n {
                (i, j) = (0, j + 1);
            }
        }
        let item = (k0, lanes, ci, cj);
        k0 += lanes;
        Some(item)
    })
}

/// One sample's place in its pattern, before the random numbers: see [`SamplePattern::cell`].
#[derive(Debug, Clone, Copy)]
pub enum PatternCell {
    /// The same point whatever the numbers: N = 1's centre, a regular grid's cell centre.
    Fixed(Vec2),
    Jittered(JitterCell),
    Uniform,
}

impl PatternCell {
    /// The sample for the key's numbers `xi`.
    #[inline]
    pub fn point(&self, xi: (f32, f32)) -> Vec2 {
        match self {
            PatternCell::Fixed(p) => *p,
            PatternCell::Jittered(c) => c.point(xi),
            PatternCell::Uniform => Vec2::new(xi.0, xi.1),
        }
    }
}
