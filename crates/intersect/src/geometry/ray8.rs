//! Eight rays in structure-of-arrays form, and their closest hits: the packet twin of
//! [`Ray`] and [`Hit`].

use super::Ray;
use super::vec3x8::Vec3x8;
use crate::geometry::Hit;
use crate::simd::f32x8;

/// Eight rays. Inactive lanes have tmax = −inf, so no test can report a hit for them.
#[derive(Debug, Clone, Copy)]
pub struct RayPacket {
    pub origin: Vec3x8,
    pub dir: Vec3x8,
    /// 1/dir per component (±inf for zero components), for slab tests.
    pub inv_dir: Vec3x8,
    pub tmin: f32x8,
    pub tmax: f32x8,
}

impl RayPacket {
    /// Packs up to 8 rays; missing lanes are inactive.
    pub fn from_rays(rays: &[Ray]) -> Self {
        assert!(rays.len() <= 8, "a packet holds at most 8 rays");
        let mut o = [[0.0f32; 8]; 3];
        let mut d = [[1.0f32; 8]; 3];
        let mut tmin = [0.0f32; 8];
        let mut tmax = [f32::NEG_INFINITY; 8];
        for (i, r) in rays.iter().enumerate() {
            for c in 0..3 {
                o[c][i] = r.origin[c];
                d[c][i] = r.dir[c];
            }
            tmin[i] = r.tmin;
            tmax[i] = r.tmax;
        }
        let v = |a: [[f32; 8]; 3]| Vec3x8 { x: f32x8::from(a[0]), y: f32x8::from(a[1]), z: f32x8::from(a[2]) };
        let dir = v(d);
        let one = f32x8::splat(1.0);
        RayPacket {
            origin: v(o),
            dir,
            inv_dir: Vec3x8 { x: one / dir.x, y: one / dir.y, z: one / dir.z },
            tmin: f32x8::from(tmin),
            tmax: f32x8::from(tmax),
        }
    }

    /// Eight rays from their SoA origins, directions and interval (all lanes active unless
    /// their tmax is below tmin).
    #[inline]
    pub fn new(origin: Vec3x8, dir: Vec3x8, tmin: f32x8, tmax: f32x8) -> Self {
        let one = f32x8::splat(1.0);
        RayPacket { origin, dir, inv_dir: Vec3x8 { x: one / dir.x, y: one / dir.y, z: one / dir.z }, tmin, tmax }
    }

    /// One ray in all 8 lanes (for testing one ray against 8 primitives at once).
    pub fn splat(r: &Ray) -> Self {
        let one = f32x8::splat(1.0);
        let dir = Vec3x8::splat(r.dir);
        RayPacket {
            origin: Vec3x8::splat(r.origin),
            dir,
            inv_dir: Vec3x8 { x: one / dir.x, y: one / dir.y, z: one / dir.z },
            tmin: f32x8::splat(r.tmin),
            tmax: f32x8::splat(r.tmax),
        }
    }

    /// Lanes still able to hit anything (tmin < tmax).
    #[inline]
    pub fn active(&self) -> f32x8 {
        self.tmin.simd_lt(self.tmax)
    }
}

/// Closest hits of a packet: t (= the packet's tmax once hit), primitive id and barycentrics.
#[derive(Debug, Clone, Copy)]
pub struct HitPacket {
    pub prim: [u32; 8],
    pub u: f32x8,
    pub v: f32x8,
    /// Lanes with a hit (all bits set) or without (zero).
    pub hit: f32x8,
}

impl Default for HitPacket {
    fn default() -> Self {
        HitPacket { prim: [u32::MAX; 8], u: f32x8::ZERO, v: f32x8::ZERO, hit: f32x8::ZERO }
    }
}

impl HitPacket {
    /// Records primitive `prim` for the lanes in `mask`.
    #[inline]
    pub fn record(&mut self, mask: f32x8, prim: u32, u: f32x8, v: f32x8) {
        let bits = mask.to_bitmask();
        if bits == 0 {
            return;
        }
        // Branch-free per lane (a blend once vectorised): which lanes a triangle hits is
        // data, not a pattern the branch predictor learns.
        let m: [f32; 8] = mask.to_array();
        for (p, m) in self.prim.iter_mut().zip(m) {
            let keep = !m.to_bits(); // mask lanes are all ones or all zeros
            *p = (*p & keep) | (prim & !keep);
        }
        self.u = mask.select(u, self.u);
        self.v = mask.select(v, self.v);
        self.hit |= mask;
    }
}

impl RayPacket {
    /// Lane `lane` as a single ray.
    #[inline]
    pub fn lane(&self, lane: usize) -> Ray {
        Ray {
            origin: self.origin.lane(lane),
            dir: self.dir.lane(lane),
            tmin: self.tmin.as_array()[lane],
            tmax: self.tmax.as_array()[lane],
        }
    }
}

/// The lanes whose bits are set in `bits`, in increasing order (one step per set bit, not
/// per lane).
#[inline(always)]
pub(crate) fn set_lanes(mut bits: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (bits != 0).then(|| {
            let lane = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            lane
        })
    })
}

/// Puts a single ray's hit `found` (if any) back into lane `lane`: its t becomes the lane's
/// tmax, its primitive and barycentrics the lane's hit.
#[inline]
pub fn set_lane_hit(rays: &mut RayPacket, hits: &mut HitPacket, lane: usize, found: Option<Hit>) {
    if let Some(h) = found {
        let mut t = rays.tmax.to_array();
        t[lane] = h.t;
        rays.tmax = f32x8::from(t);
        let mut lane_mask = [0.0f32; 8];
        lane_mask[lane] = f32::from_bits(u32::MAX);
        let m = f32x8::from(lane_mask);
        hits.record(m, h.prim, f32x8::splat(h.u), f32x8::splat(h.v));
    }
}
