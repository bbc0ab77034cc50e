//! Scalar watertight ray–triangle intersection.
//!
//! Woop, Benthin and Wald, "Watertight Ray/Triangle Intersection", JCGT 2(1), 2013. The
//! vertices are moved into a frame where the ray starts at the origin and runs along +z (a
//! translation, an axis permutation and a shear, computed per ray), and the three 2D edge
//! functions U, V, W of the sheared vertices decide the hit.
//!
//! Guarantee: no ray passes between two triangles that share an edge or a vertex (given the
//! shared vertices are the same floats, as in an indexed mesh). Each edge function depends only
//! on its edge's two sheared vertices, and the neighbour across the edge evaluates exactly the
//! negated value (same products, swapped operands). A non-zero f32 edge function has the sign of
//! the exact one (the rounding of `a·b − c·d` is monotone); when one comes out exactly 0 the
//! three are recomputed in f64, where the products of f32 values are exact, so every sign is the
//! exact sign of the orientation of the sheared points. Both orientations hit (no culling); zero
//! edge functions count as inside (a ray through an edge hits both neighbours, at the same t).
//!
//! Zero-area (collinear) triangles are not rejected: their rounded, sheared image is a sliver
//! that a ray through the segment may hit, t then lying between the depths of its corners. A
//! closed mesh needs them: far from the origin, rounding to f32 makes many triangles of a fine
//! mesh degenerate, and the slivers close the surface (tests/watertight.rs, tests/degenerate.rs).
//!
//! Returns t in (tmin, tmax) and the barycentrics (u, v) of v1 and v2 (hit = v0 + u·(v1 − v0) +
//! v·(v2 − v0)), as the Möller–Trumbore kernel does.
//!
//! The 8-ray form ([`ShearedRays8`], [`intersect8`]) does the same operations in the same order,
//! lane by lane, so a lane hits exactly when the scalar kernel would, with the same t, u and v
//! bits, and is as watertight. Each lane has its own dominant axis; the per-lane axis
//! permutation is done with selects (exact), or by plain indexing when all lanes agree (always
//! so for one ray broadcast to 8 lanes). Lanes whose f32 edge functions have an exact zero redo
//! them with the scalar f64 fallback.

use crate::geometry::vec3x8::Vec3x8;
use crate::geometry::{Hit, Hit8, Ray, Ray8};
use crate::simd::f32x8;
use glam::Vec3;

/// The per-ray part of the test: axis permutation (kz: the dominant axis of the direction) and
/// shear constants. Computed once per ray, reused for every triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShearedRay {
    pub origin: Vec3,
    pub kx: usize,
    pub ky: usize,
    pub kz: usize,
    pub sx: f32,
    pub sy: f32,
    pub sz: f32,
    pub tmin: f32,
    pub tmax: f32,
}

/// The dominant axis of `d` (ties to the later axis: x only if |x| > |y| and |x| > |z|).
#[inline]
pub fn dominant_axis(d: Vec3) -> usize {
    let a = d.abs();
    if a.x > a.y {
        if a.x > a.z { 0 } else { 2 }
    } else if a.y > a.z {
        1
    } else {
        2
    }
}

impl ShearedRay {
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let kz = dominant_axis(ray.dir);
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        let d = ray.dir;
        ShearedRay {
            origin: ray.origin,
            kx,
            ky,
            kz,
            sx: d[kx] / d[kz],
            sy: d[ky] / d[kz],
            sz: 1.0 / d[kz],
            tmin: ray.tmin,
            tmax: ray.tmax,
        }
    }
}

/// The three edge functions, recomputed in f64 (exact products, one rounding each) when the
/// f32 values leave one at exactly zero. Shared with the 8-wide kernel, lane by lane.
#[inline]
pub fn edge_functions(ax: f32, ay: f32, bx: f32, by: f32, cx: f32, cy: f32) -> (f32, f32, f32) {
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || w == 0.0 { edge_functions_f64(ax, ay, bx, by, cx, cy) } else { (u, v, w) }
}

#[cold]
#[inline(never)]
pub fn edge_functions_f64(ax: f32, ay: f32, bx: f32, by: f32, cx: f32, cy: f32) -> (f32, f32, f32) {
    let (ax, ay, bx, by, cx, cy) = (ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64);
    ((cx * by - cy * bx) as f32, (ax * cy - ay * cx) as f32, (bx * ay - by * ax) as f32)
}

/// One ray against the triangle (v0, v1, v2).
#[inline]
pub fn intersect_triangle_watertight(ray: &Ray, primitive: u32, v0: Vec3, v1: Vec3, v2: Vec3) -> Option<Hit> {
    intersect_sheared(&ShearedRay::new(ray), primitive, v0, v1, v2)
}

/// The test for a ray already in the sheared frame (see [`ShearedRay`]).
#[inline]
pub fn intersect_sheared(r: &ShearedRay, primitive: u32, v0: Vec3, v1: Vec3, v2: Vec3) -> Option<Hit> {
    let a = v0 - r.origin;
    let b = v1 - r.origin;
    let c = v2 - r.origin;
    let (kx, ky, kz) = (r.kx, r.ky, r.kz);
    let ax = a[kx] - r.sx * a[kz];
    let ay = a[ky] - r.sy * a[kz];
    let bx = b[kx] - r.sx * b[kz];
    let by = b[ky] - r.sy * b[kz];
    let cx = c[kx] - r.sx * c[kz];
    let cy = c[ky] - r.sy * c[kz];
    let (u, v, w) = edge_functions(ax, ay, bx, by, cx, cy);
    // Mixed signs: the ray passes outside an edge. NaN (non-finite input) falls through and
    // fails the t test below.
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let az = r.sz * a[kz];
    let bz = r.sz * b[kz];
    let cz = r.sz * c[kz];
    let t_scaled = u * az + v * bz + w * cz;
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    (t > r.tmin && t < r.tmax).then_some(Hit::new(t, v * inv_det, w * inv_det, primitive))
}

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
    #[inline(always)]
    pub fn new(r: &Ray8) -> Self {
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
    #[inline(always)]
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

/// 8 rays against the triangles (v0, v1, v2) of lanes 0–7 (one triangle broadcast, or 8 for
/// one ray broadcast), numbered `primitive`, within (tmin, tmax).
#[inline(always)]
pub fn intersect8(
    r: &ShearedRays8,
    tmin: f32x8,
    tmax: f32x8,
    v0: Vec3x8,
    v1: Vec3x8,
    v2: Vec3x8,
    primitive: [u32; 8],
) -> Hit8 {
    // The permutation chosen once per call, each case a copy of the test with its own
    // (kx, ky, kz): a runtime axis index would cost a match per vertex component. Inlined into
    // the batch loop: no call passing 9 vertex vectors through memory.
    let v = [v0, v1, v2];
    match r.perm {
        Permutation::Uniform(0) => intersect8_in::<0>(r, tmin, tmax, v, primitive),
        Permutation::Uniform(1) => intersect8_in::<1>(r, tmin, tmax, v, primitive),
        Permutation::Uniform(_) => intersect8_in::<2>(r, tmin, tmax, v, primitive),
        Permutation::Lanes { .. } => intersect8_in::<LANES>(r, tmin, tmax, v, primitive),
    }
}

/// [`intersect8_in`]'s permutation for each lane's own axis order.
const LANES: u8 = 3;

/// `v` in the axis order `P`: kz = `P` (x, y or z) for all lanes, or [`LANES`]: each lane's
/// own ([`ShearedRays8::permute`]).
#[inline(always)]
fn permuted<const P: u8>(r: &ShearedRays8, v: &Vec3x8) -> (f32x8, f32x8, f32x8) {
    match P {
        0 => (v.y, v.z, v.x),
        1 => (v.z, v.x, v.y),
        2 => (v.x, v.y, v.z),
        _ => r.permute(v),
    }
}

/// [`intersect8`] with the rays' axis permutation `P` ([`permuted`]).
#[inline(always)]
fn intersect8_in<const P: u8>(
    r: &ShearedRays8,
    tmin: f32x8,
    tmax: f32x8,
    [v0, v1, v2]: [Vec3x8; 3],
    primitive: [u32; 8],
) -> Hit8 {
    let (a0, a1, a2) = permuted::<P>(r, &(v0 - r.origin));
    let (b0, b1, b2) = permuted::<P>(r, &(v1 - r.origin));
    let (c0, c1, c2) = permuted::<P>(r, &(v2 - r.origin));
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
        return Hit8 { mask: zero, t: zero, u: zero, v: zero, geometry: [0; 8], primitive };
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
    Hit8 { mask: ok & ok_t, t, u: v * inv_det, v: w * inv_det, geometry: [0; 8], primitive }
}
