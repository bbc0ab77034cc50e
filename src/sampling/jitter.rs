//! The N×N jittered grid, and the square-to-disk map that keeps its cells.

use glam::Vec2;

/// Sample k (k = j·N + i) of an N×N jittered grid on [0, 1)²: one point at offset `xi` inside
/// cell (i, j). N = 1 is the centre, not jittered.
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
        let (i, j) = (k % n, k / n);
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
#[inline]
pub fn concentric_disk(p: Vec2) -> Vec2 {
    let a = 2.0 * p.x - 1.0;
    let b = 2.0 * p.y - 1.0;
    if a == 0.0 && b == 0.0 {
        return Vec2::ZERO;
    }
    let (r, phi) = if a.abs() > b.abs() {
        (a, std::f32::consts::FRAC_PI_4 * (b / a))
    } else {
        (b, std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (a / b))
    };
    Vec2::new(r * phi.cos(), r * phi.sin())
}
