//! Scalar Möller–Trumbore ray–triangle intersection.
//!
//! "Fast, Minimum Storage Ray/Triangle Intersection" (1997). The triangle is stored as a vertex
//! and two edges (e1 = v1 − v0, e2 = v2 − v0); returns t in (tmin, tmax) and the barycentrics
//! (u, v) of v1 and v2, so a hit point is v0 + u·e1 + v·e2. Rays parallel to the plane
//! (det = 0) and non-finite results miss.

use super::Ray;
use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

#[inline]
pub fn intersect_triangle(ray: &Ray, v0: Vec3, e1: Vec3, e2: Vec3) -> Option<TriangleHit> {
    let pvec = ray.dir.cross(e2);
    let det = e1.dot(pvec);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv_det = 1.0 / det;
    let tvec = ray.origin - v0;
    let u = tvec.dot(pvec) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qvec = tvec.cross(e1);
    let v = ray.dir.dot(qvec) * inv_det;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    let t = e2.dot(qvec) * inv_det;
    (t > ray.tmin && t < ray.tmax).then_some(TriangleHit { t, u, v })
}
