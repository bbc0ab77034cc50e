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

use super::Ray;
use super::triangle_intersector_moeller::TriangleHit;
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
pub fn intersect_triangle_watertight(ray: &Ray, v0: Vec3, v1: Vec3, v2: Vec3) -> Option<TriangleHit> {
    intersect_sheared(&ShearedRay::new(ray), v0, v1, v2)
}

/// The test for a ray already in the sheared frame (see [`ShearedRay`]).
#[inline]
pub fn intersect_sheared(r: &ShearedRay, v0: Vec3, v1: Vec3, v2: Vec3) -> Option<TriangleHit> {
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
    (t > r.tmin && t < r.tmax).then_some(TriangleHit { t, u: v * inv_det, v: w * inv_det })
}
