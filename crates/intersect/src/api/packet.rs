//! 8 rays and their hits as plain arrays, structure of arrays (as Embree's `RTCRay8`).

use super::Hit;
use crate::geometry::{Ray, RayPacket, Vec3x8};
use crate::simd::f32x8;
use glam::Vec3;

/// Eight rays: lane i has origin (`origin[0][i]`, `origin[1][i]`, `origin[2][i]`), direction
/// likewise, over the interval (`tmin[i]`, `tmax[i]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray8 {
    pub origin: [[f32; 8]; 3],
    pub dir: [[f32; 8]; 3],
    pub tmin: [f32; 8],
    pub tmax: [f32; 8],
}

impl Default for Ray8 {
    /// Eight rays from the origin along +z over (0, ∞).
    fn default() -> Self {
        Ray8 { origin: [[0.0; 8]; 3], dir: [[0.0; 8], [0.0; 8], [1.0; 8]], tmin: [0.0; 8], tmax: [f32::INFINITY; 8] }
    }
}

impl Ray8 {
    /// Up to 8 rays into lanes 0.. (the others keep [`Ray8::default`]).
    pub fn from_rays(rays: &[Ray]) -> Self {
        assert!(rays.len() <= 8, "Ray8::from_rays: at most 8 rays");
        let mut r = Ray8::default();
        for (i, ray) in rays.iter().enumerate() {
            r.set(i, ray);
        }
        r
    }

    /// Sets lane `lane` to `ray`.
    pub fn set(&mut self, lane: usize, ray: &Ray) {
        for c in 0..3 {
            self.origin[c][lane] = ray.origin[c];
            self.dir[c][lane] = ray.dir[c];
        }
        self.tmin[lane] = ray.tmin;
        self.tmax[lane] = ray.tmax;
    }

    /// Lane `lane` as a single ray.
    pub fn lane(&self, lane: usize) -> Ray {
        let v = |a: &[[f32; 8]; 3]| Vec3::new(a[0][lane], a[1][lane], a[2][lane]);
        Ray { origin: v(&self.origin), dir: v(&self.dir), tmin: self.tmin[lane], tmax: self.tmax[lane] }
    }

    /// The packet the traversals read; lanes outside `valid` are inactive (tmax = −∞).
    pub(crate) fn packet(&self, valid: u8) -> RayPacket {
        let v = |a: &[[f32; 8]; 3]| Vec3x8 { x: f32x8::from(a[0]), y: f32x8::from(a[1]), z: f32x8::from(a[2]) };
        let tmax = std::array::from_fn(|i| if valid & (1 << i) != 0 { self.tmax[i] } else { f32::NEG_INFINITY });
        RayPacket::new(v(&self.origin), v(&self.dir), f32x8::from(self.tmin), f32x8::from(tmax))
    }
}

/// The closest hits of 8 rays: lanes set in `valid` hit; their t, barycentrics, geometry and
/// primitive are in the arrays (the other lanes hold 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Hit8 {
    pub valid: u8,
    pub t: [f32; 8],
    pub u: [f32; 8],
    pub v: [f32; 8],
    pub geometry: [u32; 8],
    pub primitive: [u32; 8],
}

impl Hit8 {
    /// Lane `lane`'s hit, if it has one.
    pub fn lane(&self, lane: usize) -> Option<Hit> {
        (self.valid & (1 << lane) != 0).then(|| Hit {
            t: self.t[lane],
            u: self.u[lane],
            v: self.v[lane],
            geometry: self.geometry[lane],
            primitive: self.primitive[lane],
        })
    }
}
