//! Where secondary rays start: the hit point pushed off the surface by its own floating-point
//! error bound, not by a fixed epsilon or a fixed count of ULPs.
//!
//! pbrt-v4's `OffsetRayOrigin` (Pharr, Jakob, Humphreys, section 6.8.6): the surface code
//! computes, with the hit point p, a per-coordinate bound `p_error` on |p − p_exact| (Higham's
//! γ(n) forward error of the very operations that built p: see render/surface.rs). The exact
//! point lies in the box p ± p_error, so the plane through it with normal n lies at most
//! d = |n|·p_error from p along n; p + d·n is on or beyond that plane, and rounding each
//! coordinate of the sum one float further away from the surface (next_up / next_down by the
//! sign of n's component) makes it strictly beyond, whatever the rounding of the sum did.
//!
//! Guarantees: the origin lies strictly on the side of n of the exact tangent plane (for a
//! triangle, the plane itself), and the distance moved is d plus one ULP per coordinate — it
//! scales with the magnitudes that made p (the triangle's vertices, the sphere's centre and
//! radius), at any scene scale and position, in f32 and f64 alike. Nothing here depends on a
//! scene size: no near-origin special case (a point built from small numbers has a small
//! error). A zero bound in a coordinate (geometry exact there) would leave only the one-ULP
//! step, a denormal at 0, and denormal origins are slow: surface.rs gives triangles their
//! bound's largest coordinate in all three.

use super::real::{Real, RealVec3};

/// `p` (with per-coordinate error bound `p_error`) moved strictly to the side of `n` of the
/// exact surface through it. `n` is the geometric normal, of unit length (or zero: then only
/// the one-ULP rounding step, which is then also zero).
#[inline]
pub fn offset_ray_origin<R: Real<V3 = V>, V: RealVec3<R>>(p: V, p_error: V, n: V) -> V {
    let d = n.abs().dot(p_error);
    let po = (p + n * d).to_array();
    let n = n.to_array();
    let away = |i: usize| {
        if n[i] > R::ZERO {
            po[i].next_up()
        } else if n[i] < R::ZERO {
            po[i].next_down()
        } else {
            po[i]
        }
    };
    V::new(away(0), away(1), away(2))
}

/// The fixed-epsilon alternative the error bound replaces: `p + eps·n`. Kept for comparison
/// (PERF.md section 7) and tests; the renderer never uses it.
#[inline]
pub fn offset_ray_origin_fixed<R: Real<V3 = V>, V: RealVec3<R>>(p: V, n: V, eps: R) -> V {
    p + n * eps
}
