//! Scalar ray–sphere intersection, numerically stable form.
//!
//! Haines, Günther and Akenine-Möller, "Precision Improvements for Ray/Sphere Intersection"
//! (Ray Tracing Gems ch. 7): the discriminant is computed from the squared distance between the
//! centre and the ray's line (no cancellation between two large terms), and the second root
//! from c/q (no cancellation in −b ± √Δ). Returns the nearest root in (tmin, tmax).

use super::Ray;
use super::real::{Real, RealVec3};

#[inline]
pub fn intersect_sphere<R: Real>(ray: &Ray<R>, center: R::V3, radius: R) -> Option<R> {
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
    if t0 > ray.tmin && t0 < ray.tmax {
        Some(t0)
    } else if t1 > ray.tmin && t1 < ray.tmax {
        Some(t1)
    } else {
        None
    }
}
