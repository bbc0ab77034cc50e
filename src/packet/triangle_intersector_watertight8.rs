//! The watertight ray–triangle test of Woop, Benthin and Wald (JCGT 2013) for 8 rays at once.
//!
//! Same operations in the same order as `geometry::triangle_intersector_watertight`, lane by
//! lane, so a lane hits exactly when the scalar kernel would, with the same t, u and v bits,
//! and the packet kernel is as watertight as the scalar one. Each lane has its own dominant axis;
//! the per-lane axis permutation is done with selects (exact), or by plain indexing when all
//! lanes agree (always so for one ray broadcast to 8 lanes). Lanes whose f32 edge functions
//! have an exact zero redo them with the scalar f64 fallback.

use super::ray_packet::{RayPacket, Vec3x8};
use crate::geometry::triangle_intersector_watertight::{ShearedRay, edge_functions_f64};
use wide::f32x8;

/// Which component of a lane is its x, y and z in the sheared frame.
#[derive(Debug, Clone, Copy)]
enum Permutation {
    /// Every lane has this dominant axis.
    Uniform(usize),
    /// Per lane: masks of "dominant axis is x" and "dominant axis is y" (else z).
    Lanes { z_is_x: f32x8, z_is_y: f32x8 },
}

/// 8 rays in the watertight test's frame (the packet form of [`ShearedRay`]).
#[derive(Debug, Clone, Copy)]
pub struct ShearedRays8 {
    origin: Vec3x8,
    perm: Permutation,
    sx: f32x8,
    sy: f32x8,
    sz: f32x8,
}

#[inline]
fn component(v: &Vec3x8, k: usize) -> f32x8 {
    match k {
        0 => v.x,
        1 => v.y,
        _ => v.z,
    }
}

impl ShearedRays8 {
    /// The shear of each lane of `r`, computed as [`ShearedRay::new`] does.
    #[inline]
    pub fn new(r: &RayPacket) -> Self {
        let (ax, ay, az) = (r.dir.x.abs(), r.dir.y.abs(), r.dir.z.abs());
        let x_over_y = ax.simd_gt(ay);
        let z_is_x = x_over_y & ax.simd_gt(az);
        let z_is_y = !x_over_y & ay.simd_gt(az);
        let perm = match (z_is_x.to_bitmask(), z_is_y.to_bitmask()) {
            (0xff, _) => Permutation::Uniform(0),
            (_, 0xff) => Permutation::Uniform(1),
            (0, 0) => Permutation::Uniform(2),
            _ => Permutation::Lanes { z_is_x, z_is_y },
        };
        let mut s = ShearedRays8 { origin: r.origin, perm, sx: f32x8::ZERO, sy: f32x8::ZERO, sz: f32x8::ZERO };
        let (dx, dy, dz) = s.permute(&r.dir);
        s.sx = dx / dz;
        s.sy = dy / dz;
        s.sz = f32x8::splat(1.0) / dz;
        s
    }

    /// One ray in all 8 lanes (its scalar shear, broadcast).
    #[inline]
    pub fn splat(r: &ShearedRay) -> Self {
        ShearedRays8 {
            origin: Vec3x8::splat(r.origin),
            perm: Permutation::Uniform(r.kz),
            sx: f32x8::splat(r.sx),
            sy: f32x8::splat(r.sy),
            sz: f32x8::splat(r.sz),
        }
    }

    /// (x, y, z) of `v` in each lane's permuted axis order (kx, ky, kz).
    #[inline]
    fn permute(&self, v: &Vec3x8) -> (f32x8, f32x8, f32x8) {
        match self.perm {
            Permutation::Uniform(kz) => {
                let kx = (kz + 1) % 3;
                (component(v, kx), component(v, (kx + 1) % 3), component(v, kz))
            }
            Permutation::Lanes { z_is_x, z_is_y } => (
                z_is_x.select(v.y, z_is_y.select(v.z, v.x)),
                z_is_x.select(v.z, z_is_y.select(v.x, v.y)),
                z_is_x.select(v.x, z_is_y.select(v.y, v.z)),
            ),
        }
    }
}

/// 8 rays against one triangle (v0, v1, v2), within (tmin, tmax): (hit mask, t, u, v).
#[inline(always)]
pub fn intersect8(
    r: &ShearedRays8,
    tmin: f32x8,
    tmax: f32x8,
    v0: Vec3x8,
    v1: Vec3x8,
    v2: Vec3x8,
) -> (f32x8, f32x8, f32x8, f32x8) {
    // The permutation chosen once per call, each case a copy of the test with its own
    // (kx, ky, kz): per vertex component, a runtime axis index cost ~15% of the test's
    // instructions (soft_shadow's shadow rays, callgrind). Inlined into the batch loop (no
    // call passing 9 vertex vectors through memory): soft_shadow 400×300 234.0 M → 223.0 M
    // instructions, cols238 461.0 M → 452.3 M.
    match r.perm {
        Permutation::Uniform(0) => intersect8_in(r, tmin, tmax, [v0, v1, v2], |v| (v.y, v.z, v.x)),
        Permutation::Uniform(1) => intersect8_in(r, tmin, tmax, [v0, v1, v2], |v| (v.z, v.x, v.y)),
        Permutation::Uniform(_) => intersect8_in(r, tmin, tmax, [v0, v1, v2], |v| (v.x, v.y, v.z)),
        Permutation::Lanes { .. } => intersect8_in(r, tmin, tmax, [v0, v1, v2], |v| r.permute(v)),
    }
}

/// [`intersect8`] with the rays' axis permutation `perm` ([`ShearedRays8::permute`]).
#[inline(always)]
fn intersect8_in(
    r: &ShearedRays8,
    tmin: f32x8,
    tmax: f32x8,
    [v0, v1, v2]: [Vec3x8; 3],
    perm: impl Fn(&Vec3x8) -> (f32x8, f32x8, f32x8),
) -> (f32x8, f32x8, f32x8, f32x8) {
    let (a0, a1, a2) = perm(&(v0 - r.origin));
    let (b0, b1, b2) = perm(&(v1 - r.origin));
    let (c0, c1, c2) = perm(&(v2 - r.origin));
    let ax = a0 - r.sx * a2;
    let ay = a1 - r.sy * a2;
    let bx = b0 - r.sx * b2;
    let by = b1 - r.sy * b2;
    let cx = c0 - r.sx * c2;
    let cy = c1 - r.sy * c2;
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    let zero = f32x8::ZERO;
    let exact_zero_mask = u.simd_eq(zero) | v.simd_eq(zero) | w.simd_eq(zero);
    // Most tests miss: when no lane can pass the sign test (a lane with an exact zero might,
    // after the f64 recomputation), stop before the fallback, the division and t.
    let mixed =
        (u.simd_lt(zero) | v.simd_lt(zero) | w.simd_lt(zero)) & (u.simd_gt(zero) | v.simd_gt(zero) | w.simd_gt(zero));
    if (!mixed | exact_zero_mask).to_bitmask() == 0 {
        return (zero, zero, zero, zero);
    }
    let exact_zero = exact_zero_mask.to_bitmask();
    if exact_zero != 0 {
        let (mut ua, mut va, mut wa) = (u.to_array(), v.to_array(), w.to_array());
        let l = |x: f32x8, i: usize| x.as_array()[i];
        for i in (0..8).filter(|i| exact_zero & (1 << i) != 0) {
            (ua[i], va[i], wa[i]) = edge_functions_f64(l(ax, i), l(ay, i), l(bx, i), l(by, i), l(cx, i), l(cy, i));
        }
        (u, v, w) = (f32x8::from(ua), f32x8::from(va), f32x8::from(wa));
    }
    let any_neg = u.simd_lt(zero) | v.simd_lt(zero) | w.simd_lt(zero);
    let any_pos = u.simd_gt(zero) | v.simd_gt(zero) | w.simd_gt(zero);
    let det = u + v + w;
    let ok = !(any_neg & any_pos) & !det.simd_eq(zero);
    let az = r.sz * a2;
    let bz = r.sz * b2;
    let cz = r.sz * c2;
    let t_scaled = u * az + v * bz + w * cz;
    let inv_det = f32x8::splat(1.0) / det;
    let t = t_scaled * inv_det;
    let ok_t = t.simd_gt(tmin) & t.simd_lt(tmax);
    (ok & ok_t, t, v * inv_det, w * inv_det)
}
