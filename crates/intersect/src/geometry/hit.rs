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

    /// Whether this hit comes before `other` along the ray: nearer, or at exactly the same t
    /// with the lower (geometry, primitive). The tie rule: every engine, traversal and vector
    /// width keeps the first hit in this order, so which of two primitives at one distance a
    /// ray reports (a ray through a shared edge, two coincident triangles) never depends on
    /// the order a traversal meets them in.
    #[inline(always)]
    pub fn precedes(&self, other: &Hit<R>) -> bool {
        self.t < other.t || (self.t == other.t && (self.geometry, self.primitive) < (other.geometry, other.primitive))
    }

    /// Whether this hit is the new closest: `best` is empty or this precedes it.
    #[inline(always)]
    pub fn improves(&self, best: &Option<Hit<R>>) -> bool {
        best.as_ref().is_none_or(|b| self.precedes(b))
    }

    /// The tmax a closest-hit search goes on with once this is its best hit: a little beyond
    /// t ([`SEARCH_MARGIN`]), so every primitive hit at exactly t is still tested (and kept if
    /// it precedes); what it finds beyond t is not kept.
    #[inline(always)]
    pub fn search_limit(&self) -> R {
        search_limit(self.t)
    }
}

/// [`Hit::search_limit`] of a best hit at distance `t`.
#[inline(always)]
pub fn search_limit<R: Real>(t: R) -> R {
    t + (t.abs() * R::from_f32(SEARCH_MARGIN) + R::from_f32(TINY))
}

/// How far beyond its best hit, relative to t, a closest-hit search still looks. A primitive
/// hit at exactly the best t must still be tested, and the boxes that hold it are entered at a
/// distance that rounding may put beyond that t: the slab test's entry is rounded (3 operations,
/// γ(3) relative) and so is the primitive test's t (relative to the distance of the
/// triangle's farthest corner: a triangle up to about a thousand times larger than its distance
/// stays within 2⁻¹²). Boxes entered in the margin behind the hit cost one more visit.
pub const SEARCH_MARGIN: f32 = 1.0 / 4096.0;

/// The smallest positive f32, added to the margin so that the limit lies above t for every
/// t: 0 and subnormals included (for a normal t, |t|·margin is at least a unit in its last
/// place).
const TINY: f32 = f32::from_bits(1);

/// [`Hit::search_limit`] of 8 lanes' t (the product and the sum of the margin fused).
#[inline(always)]
fn search_limit8(t: f32x8) -> f32x8 {
    t + t.abs().mul_add(f32x8::splat(SEARCH_MARGIN), f32x8::splat(TINY))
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

    /// Records primitive `primitive` (of geometry 0) at `t`, `u`, `v` for the lanes of `mask`
    /// that come before the lane's hit ([`Hit::precedes`]: nearer, or at its t with a lower
    /// primitive); their `tmax` becomes the search limit ([`Hit::search_limit`]).
    #[inline(always)]
    pub fn record(&mut self, tmax: &mut f32x8, mask: f32x8, primitive: u32, t: f32x8, u: f32x8, v: f32x8) {
        if mask.to_bitmask() == 0 {
            return;
        }
        // Tests run to the search limit, a little beyond each lane's hit: keep what is nearer.
        let tie = (mask & self.mask & t.simd_eq(self.t)).to_bitmask();
        let mut mask = mask & (t.simd_lt(self.t) | !self.mask);
        if tie != 0 {
            mask |= super::vec3x8::lane_mask(self.lower_primitive(tie, primitive));
        }
        if mask.to_bitmask() == 0 {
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
        *tmax = mask.select(search_limit8(t), *tmax);
    }

    /// The lanes of `tie` (hit at their own t again) whose primitive is numbered above
    /// `primitive`, which wins them.
    #[cold]
    fn lower_primitive(&self, tie: u32, primitive: u32) -> u32 {
        crate::simd::set_lanes(tie).filter(|&l| primitive < self.primitive[l]).fold(0, |m, l| m | 1 << l)
    }

    /// `found` becomes lane `lane`'s hit if it comes before the lane's own ([`Hit::precedes`]),
    /// from a one-ray search that ran against the lane's `tmax`, which becomes its search limit.
    #[inline(always)]
    pub fn keep_lane(&mut self, tmax: &mut f32x8, lane: usize, found: &Hit) {
        if self.lane(lane).is_none_or(|h| found.precedes(&h)) {
            tmax.as_mut_array()[lane] = found.search_limit();
            self.set_lane(lane, found);
        }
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
