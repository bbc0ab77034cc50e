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
//! per 8-triangle leaf). The packet kernel does the same operations in the same
//! order, so both give the same bits.

use super::Ray;
use super::real::{Real, RealVec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit<R: Real = f32> {
    pub t: R,
    pub u: R,
    pub v: R,
}

#[inline]
pub fn intersect_triangle<R: Real>(ray: &Ray<R>, v0: R::V3, e1: R::V3, e2: R::V3) -> Option<TriangleHit<R>> {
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
    (t > ray.tmin && t < ray.tmax).then_some(TriangleHit { t, u, v })
}
