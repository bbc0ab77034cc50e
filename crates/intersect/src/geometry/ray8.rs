//! Eight rays in structure-of-arrays form: the 8-lane twin of [`Ray`] (their hits are
//! [`Hit8`]).

use super::Ray;
use super::vec3x8::Vec3x8;
use crate::geometry::{Hit, Hit8};
use crate::simd::{f32x8, transpose8};

/// Eight rays. Inactive lanes have tmax = −inf, so no test can report a hit for them.
#[derive(Debug, Clone, Copy)]
pub struct Ray8 {
    pub origin: Vec3x8,
    pub dir: Vec3x8,
    /// 1/dir per component (±inf for zero components), for slab tests.
    pub inv_dir: Vec3x8,
    pub tmin: f32x8,
    pub tmax: f32x8,
}

impl Default for Ray8 {
    /// Eight inactive rays ([`Ray8::set`] makes a lane a ray).
    fn default() -> Self {
        Ray8::from_rays(&[])
    }
}

impl Ray8 {
    /// Packs up to 8 rays; missing lanes are inactive.
    #[inline]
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
        Ray8 {
            origin: v(o),
            dir,
            inv_dir: Vec3x8 { x: one / dir.x, y: one / dir.y, z: one / dir.z },
            tmin: f32x8::from(tmin),
            tmax: f32x8::from(tmax),
        }
    }

    /// Eight rays from their SoA origins, directions and interval (all lanes active unless
    /// their tmax is below tmin).
    #[inline(always)]
    pub fn new(origin: Vec3x8, dir: Vec3x8, tmin: f32x8, tmax: f32x8) -> Self {
        let one = f32x8::splat(1.0);
        Ray8 { origin, dir, inv_dir: Vec3x8 { x: one / dir.x, y: one / dir.y, z: one / dir.z }, tmin, tmax }
    }

    /// One ray in all 8 lanes (for testing one ray against 8 primitives at once).
    pub fn splat(r: &Ray) -> Self {
        let one = f32x8::splat(1.0);
        let dir = Vec3x8::splat(r.dir);
        Ray8 {
            origin: Vec3x8::splat(r.origin),
            dir,
            inv_dir: Vec3x8 { x: one / dir.x, y: one / dir.y, z: one / dir.z },
            tmin: f32x8::splat(r.tmin),
            tmax: f32x8::splat(r.tmax),
        }
    }

    /// Sets lane `lane` to `ray` (its reciprocal direction too).
    pub fn set(&mut self, lane: usize, ray: &Ray) {
        for (c, (o, d)) in [
            (&mut self.origin.x, &mut self.dir.x),
            (&mut self.origin.y, &mut self.dir.y),
            (&mut self.origin.z, &mut self.dir.z),
        ]
        .into_iter()
        .enumerate()
        {
            o.as_mut_array()[lane] = ray.origin[c];
            d.as_mut_array()[lane] = ray.dir[c];
        }
        let inv = Vec3x8 { x: f32x8::ONE / self.dir.x, y: f32x8::ONE / self.dir.y, z: f32x8::ONE / self.dir.z };
        self.inv_dir = inv;
        self.tmin.as_mut_array()[lane] = ray.tmin;
        self.tmax.as_mut_array()[lane] = ray.tmax;
    }

    /// These rays with the lanes outside `valid` (bit i: lane i) made inactive (tmax = −∞).
    #[inline(always)]
    pub fn with_valid(mut self, valid: u8) -> Self {
        for (i, t) in self.tmax.as_mut_array().iter_mut().enumerate() {
            if valid & (1 << i) == 0 {
                *t = f32::NEG_INFINITY;
            }
        }
        self
    }

    /// Lanes still able to hit anything (tmin < tmax).
    #[inline(always)]
    pub fn active(&self) -> f32x8 {
        self.tmin.simd_lt(self.tmax)
    }
}

impl Ray8 {
    /// All eight lanes as single rays, inactive ones included: one transpose of the packet
    /// (24 shuffles), each ray then written whole by one 32-byte store, where [`Self::lane`]
    /// moves 16 floats for each lane. For a packet traced lane by lane.
    #[inline(always)]
    pub fn lanes(&self) -> [Ray; 8] {
        let cols = transpose8(self.rows());
        // SAFETY: `Ray<f32>` is repr(C) over eight f32 (glam's `Vec3` is repr(C) x, y, z) in
        // the order of `rows` (`transmute` refuses to compile for types of different sizes);
        // any bits are valid f32.
        cols.map(|c| unsafe { std::mem::transmute::<[f32; 8], Ray>(c.to_array()) })
    }

    /// Eight rays as a packet, by one transpose ([`Self::lanes`]'s inverse); the reciprocal
    /// directions as [`Self::new`] computes them.
    #[inline(always)]
    pub fn from_lanes(rays: &[Ray; 8]) -> Self {
        // SAFETY: as in `lanes`, the other way.
        let rows = rays.map(|r| f32x8::from(unsafe { std::mem::transmute::<Ray, [f32; 8]>(r) }));
        let [ox, oy, oz, dx, dy, dz, tmin, tmax] = transpose8(rows);
        Ray8::new(Vec3x8 { x: ox, y: oy, z: oz }, Vec3x8 { x: dx, y: dy, z: dz }, tmin, tmax)
    }

    /// Lane `lane` as a single ray.
    #[inline(always)]
    pub fn lane(&self, lane: usize) -> Ray {
        Ray {
            origin: self.origin.lane(lane),
            dir: self.dir.lane(lane),
            tmin: self.tmin.as_array()[lane],
            tmax: self.tmax.as_array()[lane],
        }
    }

    /// The packet as the rows of its rays' eight floats (`Ray`'s repr(C) order).
    #[inline(always)]
    fn rows(&self) -> [f32x8; 8] {
        let (o, d) = (self.origin, self.dir);
        [o.x, o.y, o.z, d.x, d.y, d.z, self.tmin, self.tmax]
    }
}

/// Puts a single ray's hit `found` (if any, from a search that ran against the lane's tmax)
/// back into lane `lane` where it comes first ([`Hit8::keep_lane`]): its primitive and
/// barycentrics become the lane's hit, the lane's tmax its search limit.
#[inline(always)]
pub fn set_lane_hit(rays: &mut Ray8, hits: &mut Hit8, lane: usize, found: Option<Hit>) {
    if let Some(h) = found {
        hits.keep_lane(&mut rays.tmax, lane, &h);
    }
}
