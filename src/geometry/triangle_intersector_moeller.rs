//! Scalar Möller–Trumbore ray–triangle intersection.
//!
//! "Fast, Minimum Storage Ray/Triangle Intersection" (1997). The triangle is stored as a vertex
//! and two edges (e1 = v1 − v0, e2 = v2 − v0); returns t in (tmin, tmax) and the barycentrics
//! (u, v) of v1 and v2, so a hit point is v0 + u·e1 + v·e2. Rays parallel to the plane
//! (det = 0) and non-finite results miss.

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
    let pvec = ray.dir.cross(e2);
    let det = e1.dot(pvec);
    if det == R::ZERO || !det.is_finite() {
        return None;
    }
    let inv_det = R::ONE / det;
    let tvec = ray.origin - v0;
    let u = tvec.dot(pvec) * inv_det;
    if !(u >= R::ZERO && u <= R::ONE) {
        return None;
    }
    let qvec = tvec.cross(e1);
    let v = ray.dir.dot(qvec) * inv_det;
    if !(v >= R::ZERO && u + v <= R::ONE) {
        return None;
    }
    let t = e2.dot(qvec) * inv_det;
    (t > ray.tmin && t < ray.tmax).then_some(TriangleHit { t, u, v })
}
