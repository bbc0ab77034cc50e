//! Where secondary rays start: the hit point pushed off the surface by an amount that scales
//! with the point's own floating-point magnitude, not a fixed epsilon.
//!
//! Wächter and Binder, "A Fast and Robust Method for Avoiding Self-Intersection", Ray Tracing
//! Gems ch. 6: move the point along the geometric normal by a fixed number of ULPs of each
//! coordinate (integer arithmetic on the float bits); near the origin, where ULPs vanish, by a
//! small absolute amount instead.
//!
//! The same rule serves f32 and f64 ([`Real::offset_coordinate`]), on the i32 or i64 bits of
//! each coordinate. f32 uses Wächter–Binder's constants; f64 2²¹ ULPs (the f32 step scaled by
//! 2⁻¹⁶) and 2⁻²⁸ near the origin (see geometry/real.rs for the reasoning).

use super::real::{Real, RealVec3};

/// Below this magnitude a coordinate moves by an absolute amount.
pub(crate) const ORIGIN: f32 = 1.0 / 32.0;
/// The absolute step near the origin (f32).
pub(crate) const FLOAT_SCALE: f32 = 1.0 / 65536.0;
/// ULPs of the coordinate per unit of the normal component.
pub(crate) const INT_SCALE: f32 = 256.0;

/// `p` moved off the surface to the side of `n` (n need not be normalised, but should be near
/// unit length).
#[inline]
pub fn offset_ray_origin<R: Real<V3 = V>, V: RealVec3<R>>(p: V, n: V) -> V {
    let (p, n) = (p.to_array(), n.to_array());
    V::new(R::offset_coordinate(p[0], n[0]), R::offset_coordinate(p[1], n[1]), R::offset_coordinate(p[2], n[2]))
}

/// The fixed-epsilon alternative Wächter–Binder replaces: `p + eps·n`. Kept for comparison
/// (PERF.md section 7) and tests; the renderer never uses it.
#[inline]
pub fn offset_ray_origin_fixed<R: Real<V3 = V>, V: RealVec3<R>>(p: V, n: V, eps: R) -> V {
    p + n * eps
}
