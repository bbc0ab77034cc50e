//! Scalar Möller–Trumbore ray–triangle intersection.
//!
//! "Fast, Minimum Storage Ray/Triangle Intersection" (1997). The triangle is stored as a vertex
//! and two edges (e1 = v1 − v0, e2 = v2 − v0); returns t in (tmin, tmax) and the barycentrics
//! (u, v) of v1 and v2, so a hit point is v0 + u·e1 + v·e2. Rays parallel to the plane
//! (det = 0) and non-finite results miss.
//!
//! The triple products are arranged as in Embree's Möller test (the normal e1 × e2 and the
//! ray-relative vector (v0 − o) × d each serve two of them), and every dot and cross product
//! uses fused multiply-adds where the target has them (`RealVec3::dot_fused`): 27 arithmetic
//! operations for the products instead of 41 (21 in the packet kernel, which computes n once
//! per 8-triangle leaf). The 8-ray form ([`intersect8`]) does the same operations in the
//! same order, lane for lane, so both give the same bits.

use crate::geometry::real::{Real, RealVec3};
use crate::geometry::vec3x8::Vec3x8;
use crate::geometry::{Hit, Hit8, Ray, Ray8};
use crate::simd::f32x8;

/// Möller–Trumbore's precomputed form of one triangle: v0 and the two edges from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleEdges<R: Real = f32> {
    pub v0: R::V3,
    pub e1: R::V3,
    pub e2: R::V3,
}

/// One ray against triangle `primitive` (v0 and its edges e1, e2): its hit within
/// (tmin, tmax), if any.
#[inline(always)]
pub fn intersect_triangle<R: Real>(ray: &Ray<R>, primitive: u32, v0: R::V3, e1: R::V3, e2: R::V3) -> Option<Hit<R>> {
    // Cramer's rule on o + t·d = v0 + u·e1 + v·e2 in the form Embree uses, whose triple
    // products share two vectors: with n = e1 × e2, c = v0 − o and r = c × d,
    // det = n·d, u = r·e2 / det, v = −(r·e1) / det, t = c·n / det.
    let n = e1.cross_fused(e2);
    let det = n.dot_fused(ray.dir);
    if det == R::ZERO || !det.is_finite() {
        return None;
    }
    let inv_det = R::ONE / det;
    let c = v0 - ray.origin;
    let r = c.cross_fused(ray.dir);
    let u = r.dot_fused(e2) * inv_det;
    if !(u >= R::ZERO && u <= R::ONE) {
        return None;
    }
    let v = -r.dot_fused(e1) * inv_det;
    if !(v >= R::ZERO && u + v <= R::ONE) {
        return None;
    }
    let t = c.dot_fused(n) * inv_det;
    (t > ray.tmin && t < ray.tmax).then_some(Hit::new(t, u, v, primitive))
}

/// 8 rays against the triangles (v0, e1, e2) of lanes 0–7 (one triangle broadcast, or 8 for
/// one ray broadcast), numbered `primitive`.
#[inline(always)]
pub fn intersect8(r: &Ray8, v0: Vec3x8, e1: Vec3x8, e2: Vec3x8, primitive: [u32; 8]) -> Hit8 {
    intersect8_normal(r, v0, e1, e2, e1.cross_fused(e2), primitive)
}

/// [`intersect8`] with the triangles' normals `n` = e1 × e2 (`cross_fused`) given: a batch
/// computes its 8 normals once for all its tests.
#[inline(always)]
pub fn intersect8_normal(r: &Ray8, v0: Vec3x8, e1: Vec3x8, e2: Vec3x8, n: Vec3x8, primitive: [u32; 8]) -> Hit8 {
    let det = n.dot_fused(r.dir);
    let ok_det = !det.simd_eq(f32x8::ZERO) & det.is_finite();
    let inv_det = f32x8::splat(1.0) / det;
    let c = v0 - r.origin;
    let rc = c.cross_fused(r.dir);
    let u = rc.dot_fused(e2) * inv_det;
    let ok_u = u.simd_ge(f32x8::ZERO) & u.simd_le(f32x8::splat(1.0));
    let v = -rc.dot_fused(e1) * inv_det;
    let ok_v = v.simd_ge(f32x8::ZERO) & (u + v).simd_le(f32x8::splat(1.0));
    let t = c.dot_fused(n) * inv_det;
    let ok_t = t.simd_gt(r.tmin) & t.simd_lt(r.tmax);
    Hit8 { mask: ok_det & ok_u & ok_v & ok_t, t, u, v, geometry: [0; 8], primitive }
}
