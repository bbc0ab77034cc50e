//! Ray–sphere intersection in the numerically stable form of Haines, Günther and
//! Akenine-Möller, "Precision Improvements for Ray/Sphere Intersection" (Ray Tracing Gems
//! ch. 7): the discriminant is computed from the squared distance between the centre and the
//! ray's line (no cancellation between two large terms), and the second root from c/q (no
//! cancellation in −b ± √Δ). Returns the nearest root in (tmin, tmax).
//!
//! Three forms of one test, side by side: one ray ([`intersect_sphere`], in precision R), 8 rays
//! against one sphere ([`intersect8`]), and a SoA [`Spheres8`] of up to 8 spheres against
//! 8 rays or one ray. The 8-wide forms do the same operations in the same order as the scalar
//! one, lane for lane: a lane hits exactly when the scalar kernel would, with the same t bits.

use super::{LANES_BELOW, closest_lane};
use crate::geometry::Hit;
use crate::geometry::real::{Real, RealVec3};
use crate::geometry::vec3x8::Vec3x8;
use crate::geometry::{Hit8, Ray, Ray8};
use crate::simd::f32x8;
use crate::simd::set_lanes;
use glam::Vec3;

#[inline]
pub fn intersect_sphere<R: Real>(ray: &Ray<R>, primitive: u32, center: R::V3, radius: R) -> Option<Hit<R>> {
    let d = ray.dir;
    let a = d.dot(d);
    let f = ray.origin - center;
    let b = -f.dot(d); // half of −b in the textbook quadratic
    // Perpendicular offset of the centre from the ray's line: f + (b/a)·d.
    let l = f + d * (b / a);
    let r2 = radius * radius;
    let disc = a * (r2 - l.dot(l));
    if !(disc >= R::ZERO) {
        return None;
    }
    let c = f.dot(f) - r2;
    let q = b + b.signum() * disc.sqrt();
    let (t0, t1) = if q == R::ZERO {
        // Ray through the centre from the centre itself: roots ±r/|d|.
        let t = (r2 / a).sqrt();
        (-t, t)
    } else {
        let (x, y) = (c / q, q / a);
        if x <= y { (x, y) } else { (y, x) }
    };
    let t = if t0 > ray.tmin && t0 < ray.tmax {
        t0
    } else if t1 > ray.tmin && t1 < ray.tmax {
        t1
    } else {
        return None;
    };
    Some(Hit::new(t, R::ZERO, R::ZERO, primitive))
}

/// Up to 8 spheres in SoA form with their primitive ids.
#[derive(Debug, Clone, Copy)]
pub struct Spheres8 {
    pub center: [[f32; 8]; 3],
    pub radius: [f32; 8],
    pub primitive: [u32; 8],
    pub len: u32,
}

impl Spheres8 {
    pub fn new(spheres: &[(u32, Vec3, f32)]) -> Self {
        Self::collect(spheres.iter().copied())
    }

    /// The batch of (id, centre, radius) `spheres`, at most 8 (asserted).
    pub fn collect(spheres: impl IntoIterator<Item = (u32, Vec3, f32)>) -> Self {
        let mut b = Spheres8 { center: [[0.0; 8]; 3], radius: [0.0; 8], primitive: [u32::MAX; 8], len: 0 };
        for (i, (id, c, r)) in spheres.into_iter().enumerate() {
            assert!(i < 8, "a batch holds at most 8 spheres");
            for k in 0..3 {
                b.center[k][i] = c[k];
            }
            b.radius[i] = r;
            b.primitive[i] = id;
            b.len = i as u32 + 1;
        }
        b
    }

    #[inline]
    fn splat_center(&self, i: usize) -> Vec3x8 {
        Vec3x8 {
            x: f32x8::splat(self.center[0][i]),
            y: f32x8::splat(self.center[1][i]),
            z: f32x8::splat(self.center[2][i]),
        }
    }

    #[inline]
    pub fn intersect_packet(&self, rays: &mut Ray8, hits: &mut Hit8) {
        self.intersect_packet_with(rays, hits, u32::MAX);
    }

    /// [`intersect_packet`](Self::intersect_packet) for the spheres in `spheres` only (bit i:
    /// lane i).
    #[inline]
    pub fn intersect_packet_with(&self, rays: &mut Ray8, hits: &mut Hit8, spheres: u32) {
        for i in set_lanes(spheres & ((1 << self.len) - 1)) {
            let h = intersect8(rays, self.splat_center(i), f32x8::splat(self.radius[i]), [self.primitive[i]; 8]);
            hits.record(&mut rays.tmax, h.mask, self.primitive[i], h.t, h.u, h.v);
        }
    }

    #[inline]
    pub fn occluded_packet(&self, rays: &Ray8, occluded: &mut f32x8) {
        self.occluded_packet_with(rays, occluded, u32::MAX);
    }

    /// [`occluded_packet`](Self::occluded_packet) for the spheres in `spheres` only.
    #[inline]
    pub fn occluded_packet_with(&self, rays: &Ray8, occluded: &mut f32x8, spheres: u32) {
        for i in set_lanes(spheres & ((1 << self.len) - 1)) {
            *occluded |=
                intersect8(rays, self.splat_center(i), f32x8::splat(self.radius[i]), [self.primitive[i]; 8]).mask;
        }
    }
}

/// 8 rays against the spheres of lanes 0–7 (one sphere broadcast, or 8 for one ray
/// broadcast), numbered `primitive`: the nearest root in (tmin, tmax) (t is meaningful only in
/// the hit lanes; u and v are 0).
///
/// Where every lane's line misses the sphere (most tests in a leaf) it stops after the
/// discriminant, as the scalar kernel does per ray, and the rare centre case's square root and
/// division are computed only when some lane has it: 1 division instead of 4, and no square
/// root instead of 2 (the divider is what limits this kernel). The lanes' bits do not change.
#[inline(always)]
pub fn intersect8(r: &Ray8, center: Vec3x8, radius: f32x8, primitive: [u32; 8]) -> Hit8 {
    let d = r.dir;
    let a = d.dot(d);
    let f = r.origin - center;
    let b = -f.dot(d);
    let l = f + d.scale(b / a);
    let r2 = radius * radius;
    let disc = a * (r2 - l.dot(l));
    let ok = disc.simd_ge(f32x8::ZERO);
    if !ok.any() {
        return Hit8 { mask: ok, t: f32x8::ZERO, u: f32x8::ZERO, v: f32x8::ZERO, geometry: [0; 8], primitive };
    }
    let c = f.dot(f) - r2;
    // b.signum(): ±1 with b's sign (NaN stays NaN through the product below, as in scalar).
    let sign = f32x8::splat(1.0).copysign(b);
    let q = b + sign * disc.sqrt();
    let q_zero = q.simd_eq(f32x8::ZERO);
    let x = c / q;
    let y = q / a;
    let lo = x.simd_le(y).select(x, y);
    let hi = x.simd_le(y).select(y, x);
    let (t0, t1) = if q_zero.any() {
        // q = 0: the ray starts at the centre; roots ±sqrt(r²/a).
        let tc = (r2 / a).sqrt();
        (q_zero.select(-tc, lo), q_zero.select(tc, hi))
    } else {
        (lo, hi)
    };
    let in0 = t0.simd_gt(r.tmin) & t0.simd_lt(r.tmax);
    let in1 = t1.simd_gt(r.tmin) & t1.simd_lt(r.tmax);
    let t = in0.select(t0, t1);
    Hit8 { mask: ok & (in0 | in1), t, u: f32x8::ZERO, v: f32x8::ZERO, geometry: [0; 8], primitive }
}

impl Spheres8 {
    /// One ray (broadcast in `packet`) against the 8 spheres at once: the closest hit below
    /// `tmax` (of equal t, the lowest primitive number).
    #[inline(always)]
    pub fn intersect1(&self, packet: &Ray8, tmax: f32) -> Option<Hit> {
        let b = self;
        let c = Vec3x8 { x: f32x8::from(b.center[0]), y: f32x8::from(b.center[1]), z: f32x8::from(b.center[2]) };
        let r = Ray8 { tmax: f32x8::splat(tmax), ..*packet };
        let h = intersect8(&r, c, f32x8::from(b.radius), b.primitive);
        closest_lane(h.mask & LANES_BELOW[b.len as usize], h.t, &b.primitive)
            .map(|i| Hit::new(h.t.as_array()[i], 0.0, 0.0, b.primitive[i]))
    }
}
