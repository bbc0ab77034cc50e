//! The N×N jittered grid, and the square-to-disk map that keeps its cells.

use glam::Vec2;
use octoray_intersect::simd::f32x8;

/// Sample k (k = j·N + i) of an N×N jittered grid on [0, 1)²: one point at offset `xi` inside
/// cell (i, j). N = 1 is the centre, not jittered.
#[cfg(test)]
#[inline]
pub fn jittered_cell(k: u32, n: u32, xi: (f32, f32)) -> Vec2 {
    if n == 1 {
        return Vec2::splat(0.5);
    }
    JitterCell::new(k, n).point(xi)
}

/// Cell k (k = j·N + i) of an N×N grid, N > 1: what every jittered sample in it shares (made
/// once when many samples fall in one cell: the 8 camera rays of a pixel block's sub-sample).
#[derive(Debug, Clone, Copy)]
pub struct JitterCell {
    i: f32,
    j: f32,
    inv: f32,
    /// The largest coordinates still inside the cell.
    max: Vec2,
}

impl JitterCell {
    #[inline]
    pub fn new(k: u32, n: u32) -> Self {
        Self::at(k % n, k / n, n)
    }

    /// Cell (i, j) of the N×N grid (cell k = j·N + i of [`new`](Self::new)), for a caller
    /// that walks the grid row by row without dividing.
    #[inline]
    pub fn at(i: u32, j: u32, n: u32) -> Self {
        let inv = 1.0 / n as f32;
        // Clamped below the cell's upper edge: rounding of (i + ξ)/N must never put a sample
        // on the next cell's edge (or on 1).
        let max = Vec2::new(((i + 1) as f32 * inv).next_down(), ((j + 1) as f32 * inv).next_down());
        JitterCell { i: i as f32, j: j as f32, inv, max }
    }

    /// The sample at offset `xi` inside the cell.
    #[inline]
    pub fn point(&self, xi: (f32, f32)) -> Vec2 {
        Vec2::new(((self.i + xi.0) * self.inv).min(self.max.x), ((self.j + xi.1) * self.inv).min(self.max.y))
    }
}

/// Shirley and Chiu's concentric map of [0, 1)² onto the unit disk ("A Low Distortion Map
/// Between Disk and Square", 1997): continuous and area-preserving up to a constant, so the N×N
/// cells become N² disk regions of equal area, one sample in each.
///
/// The angle is π/4·(b/a) from the major axis (a for |a| > |b|, else b, where the second
/// octant pair's cos(π/2 − x) and sin(π/2 − x) are sin x and cos x), so only |x| ≤ π/4 is ever
/// evaluated, by [`sin_cos_quarter`]: the same operations as [`concentric_disk8`] does 8 lanes
/// at a time, so both give the same bits.
#[inline]
pub fn concentric_disk(p: Vec2) -> Vec2 {
    let a = 2.0 * p.x - 1.0;
    let b = 2.0 * p.y - 1.0;
    if a == 0.0 && b == 0.0 {
        return Vec2::ZERO;
    }
    if a.abs() > b.abs() {
        let (s, c) = sin_cos_quarter(std::f32::consts::FRAC_PI_4 * (b / a));
        Vec2::new(a * c, a * s)
    } else {
        let (s, c) = sin_cos_quarter(std::f32::consts::FRAC_PI_4 * (a / b));
        Vec2::new(b * s, b * c)
    }
}

/// [`concentric_disk`] of 8 points (x, y) at once, lane for lane the same bits.
#[inline(always)]
pub fn concentric_disk8(x: f32x8, y: f32x8) -> (f32x8, f32x8) {
    let (one, two) = (f32x8::splat(1.0), f32x8::splat(2.0));
    let a = two * x - one;
    let b = two * y - one;
    let major_a = a.abs().simd_gt(b.abs());
    let (num, r) = (major_a.select(b, a), major_a.select(a, b));
    let (s, c) = sin_cos_quarter8(f32x8::splat(std::f32::consts::FRAC_PI_4) * (num / r));
    let (rc, rs) = (r * c, r * s);
    // The centre (a = b = 0) gave 0/0 above.
    let centre = a.simd_eq(f32x8::ZERO) & b.simd_eq(f32x8::ZERO);
    let zero = f32x8::ZERO;
    (centre.select(zero, major_a.select(rc, rs)), centre.select(zero, major_a.select(rs, rc)))
}

// Minimax polynomials for sin and cos on [−π/4, π/4] (the coefficients of Cephes' sinf and
// cosf): about 1 ulp there. Plain × and + (no fused multiply-add, which a target without FMA
// would round differently in the scalar and the vector code).
const SIN: [f32; 3] = [-1.951_529_6e-4, 8.332_161e-3, -1.666_665_5e-1];
const COS: [f32; 3] = [2.443_315_7e-5, -1.388_731_6e-3, 4.166_664_6e-2];

/// (sin x, cos x) for |x| ≤ π/4.
#[inline]
pub fn sin_cos_quarter(x: f32) -> (f32, f32) {
    let z = x * x;
    let s = ((SIN[0] * z + SIN[1]) * z + SIN[2]) * z * x + x;
    let c = ((COS[0] * z + COS[1]) * z + COS[2]) * z * z - 0.5 * z + 1.0;
    (s, c)
}

/// [`sin_cos_quarter`] of 8 lanes, in its operation order.
#[inline(always)]
pub fn sin_cos_quarter8(x: f32x8) -> (f32x8, f32x8) {
    let k = f32x8::splat;
    let z = x * x;
    let s = ((k(SIN[0]) * z + k(SIN[1])) * z + k(SIN[2])) * z * x + x;
    let c = ((k(COS[0]) * z + k(COS[1])) * z + k(COS[2])) * z * z - k(0.5) * z + k(1.0);
    (s, c)
}
