//! What a ray meets: [`Hit`] for one ray, [`Hit8`] for the 8 lanes of a [`Ray8`](super::Ray8).
//! Every kernel, traversal and query returns one of these two.

use super::Real;
use crate::simd::f32x8;

/// The closest hit of one ray: its distance, the barycentrics (u, v) of a triangle's second and
/// third vertex (0 for spheres), so the hit point is v0 + u·(v1 − v0) + v·(v2 − v0), and which
/// primitive, in the ray's precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit<R: Real = f32> {
    pub t: R,
    pub u: R,
    pub v: R,
    /// The geometry: its number in the order geometries were added to an `Accel` (from 0); 0
    /// in a tree built over one primitive set (the renderer's).
    pub geometry: u32,
    /// The primitive: its index in its geometry (the triangle's in the index buffer, the
    /// sphere's in the centre and radius buffers), or in the tree's one primitive set.
    pub primitive: u32,
}

impl<R: Real> Hit<R> {
    /// A hit of primitive `primitive` of geometry 0.
    #[inline(always)]
    pub fn new(t: R, u: R, v: R, primitive: u32) -> Self {
        Hit { t, u, v, geometry: 0, primitive }
    }
}

/// The closest hits of 8 rays, lane by lane as [`Hit`]; lanes outside `mask` have no hit (and
/// hold what they held before).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit8 {
    /// Lanes with a hit: all bits set, or zero.
    pub mask: f32x8,
    pub t: f32x8,
    pub u: f32x8,
    pub v: f32x8,
    pub geometry: [u32; 8],
    pub primitive: [u32; 8],
}

impl Default for Hit8 {
    fn default() -> Self {
        Hit8::NONE
    }
}

impl Hit8 {
    /// No lane hit.
    pub const NONE: Hit8 = Hit8 {
        mask: f32x8::ZERO,
        t: f32x8::INFINITY,
        u: f32x8::ZERO,
        v: f32x8::ZERO,
        geometry: [0; 8],
        primitive: [u32::MAX; 8],
    };

    /// The lanes with a hit, as bits (bit i: lane i).
    #[inline(always)]
    pub fn lanes(&self) -> u32 {
        self.mask.to_bitmask()
    }

    /// Lane `lane`'s hit, if it has one.
    #[inline(always)]
    pub fn lane(&self, lane: usize) -> Option<Hit> {
        (self.lanes() & (1 << lane) != 0).then(|| Hit {
            t: self.t.as_array()[lane],
            u: self.u.as_array()[lane],
            v: self.v.as_array()[lane],
            geometry: self.geometry[lane],
            primitive: self.primitive[lane],
        })
    }

    /// Records primitive `primitive` (of geometry 0) at `t`, `u`, `v` for the lanes in `mask`.
    #[inline(always)]
    pub fn record(&mut self, mask: f32x8, primitive: u32, t: f32x8, u: f32x8, v: f32x8) {
        let bits = mask.to_bitmask();
        if bits == 0 {
            return;
        }
        // Branch-free per lane (a blend once vectorised): which lanes a triangle hits is
        // data, not a pattern the branch predictor learns.
        let m: [f32; 8] = mask.to_array();
        for (p, m) in self.primitive.iter_mut().zip(m) {
            let keep = !m.to_bits(); // mask lanes are all ones or all zeros
            *p = (*p & keep) | (primitive & !keep);
        }
        self.t = mask.select(t, self.t);
        self.u = mask.select(u, self.u);
        self.v = mask.select(v, self.v);
        self.mask |= mask;
    }

    /// Records `hit` in lane `lane`.
    #[inline(always)]
    pub fn set_lane(&mut self, lane: usize, hit: &Hit) {
        self.mask.as_mut_array()[lane] = f32::from_bits(u32::MAX);
        self.t.as_mut_array()[lane] = hit.t;
        self.u.as_mut_array()[lane] = hit.u;
        self.v.as_mut_array()[lane] = hit.v;
        self.geometry[lane] = hit.geometry;
        self.primitive[lane] = hit.primitive;
    }
}
