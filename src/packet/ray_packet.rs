//! Eight rays in structure-of-arrays form, and their closest hits.

use crate::geometry::Ray;
use glam::Vec3;
use wide::f32x8;

/// Three f32x8 lanes: x, y and z of eight vectors.
#[derive(Debug, Clone, Copy)]
pub struct Vec3x8 {
    pub x: f32x8,
    pub y: f32x8,
    pub z: f32x8,
}

impl Vec3x8 {
    #[inline]
    pub fn splat(v: Vec3) -> Self {
        Vec3x8 { x: f32x8::splat(v.x), y: f32x8::splat(v.y), z: f32x8::splat(v.z) }
    }
    /// Dot product, summed left to right as glam's `Vec3::dot`.
    #[inline]
    pub fn dot(self, o: Vec3x8) -> f32x8 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product, in glam's operand order.
    #[inline]
    pub fn cross(self, o: Vec3x8) -> Vec3x8 {
        Vec3x8 { x: self.y * o.z - o.y * self.z, y: self.z * o.x - o.z * self.x, z: self.x * o.y - o.x * self.y }
    }
    #[inline]
    pub fn scale(self, s: f32x8) -> Vec3x8 {
        Vec3x8 { x: self.x * s, y: self.y * s, z: self.z * s }
    }
    pub fn lane(&self, i: usize) -> Vec3 {
        Vec3::new(self.x.as_array()[i], self.y.as_array()[i], self.z.as_array()[i])
    }
}

impl std::ops::Sub for Vec3x8 {
    type Output = Vec3x8;
    #[inline]
    fn sub(self, o: Vec3x8) -> Vec3x8 {
        Vec3x8 { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}

impl std::ops::Add for Vec3x8 {
    type Output = Vec3x8;
    #[inline]
    fn add(self, o: Vec3x8) -> Vec3x8 {
        Vec3x8 { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}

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
        for (i, p) in self.prim.iter_mut().enumerate() {
            if bits & (1 << i) != 0 {
                *p = prim;
            }
        }
        self.u = mask.select(u, self.u);
        self.v = mask.select(v, self.v);
        self.hit |= mask;
    }
}
