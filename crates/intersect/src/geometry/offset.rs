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
use super::vec3x8::Vec3x8;
use crate::simd::f32x8;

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

/// [`offset_ray_origin`] of 8 points: p moved by
/// |n|·p_error along n, then each coordinate one float further away from the surface.
#[inline(always)]
pub fn offset_ray_origin8(p: Vec3x8, p_error: Vec3x8, n: Vec3x8) -> Vec3x8 {
    let d = n.abs().dot(p_error);
    let po = p + n.scale(d);
    Vec3x8 { x: away8(po.x, n.x), y: away8(po.y, n.y), z: away8(po.z, n.z) }
}

/// Per lane: `x.next_up()` where n > 0, `x.next_down()` where n < 0, else x (on the bits:
/// one step toward +inf is +1 on a positive float's bits and −1 on a negative one's; ±0 steps
/// to the smallest float of the direction's sign; NaN and the infinity of the direction stay).
#[inline(always)]
fn away8(x: f32x8, n: f32x8) -> f32x8 {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: runs only in code compiled for AVX2, after `isa::require` (`simd::isa`); register operations only.
    unsafe {
        use std::arch::x86_64::*;
        let ld = |v: f32x8| _mm256_loadu_ps(v.as_array().as_ptr());
        let (xf, nf) = (ld(x), ld(n));
        let zero = _mm256_setzero_ps();
        let xb = _mm256_castps_si256(xf);
        let up = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(nf, zero));
        let down = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_LT_OQ>(nf, zero));
        let negative = _mm256_srai_epi32::<31>(xb);
        // +1 where the step and the sign agree (up on positive, down on negative), else −1.
        let plus = _mm256_xor_si256(up, negative);
        let one = _mm256_set1_epi32(1);
        let delta = _mm256_or_si256(_mm256_and_si256(plus, one), _mm256_andnot_si256(plus, _mm256_set1_epi32(-1)));
        let stepped = _mm256_add_epi32(xb, delta);
        let sign = _mm256_set1_epi32(i32::MIN);
        let is_zero = _mm256_cmpeq_epi32(_mm256_andnot_si256(sign, xb), _mm256_setzero_si256());
        let tiny = _mm256_blendv_epi8(_mm256_or_si256(sign, one), one, up);
        let v = _mm256_blendv_epi8(stepped, tiny, is_zero);
        let nan = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_UNORD_Q>(xf, xf));
        let inf = _mm256_set1_epi32(f32::INFINITY.to_bits() as i32);
        let neg_inf = _mm256_set1_epi32(f32::NEG_INFINITY.to_bits() as i32);
        let stays = _mm256_or_si256(
            _mm256_or_si256(nan, _mm256_andnot_si256(_mm256_or_si256(up, down), _mm256_set1_epi32(-1))),
            _mm256_or_si256(
                _mm256_and_si256(up, _mm256_cmpeq_epi32(xb, inf)),
                _mm256_and_si256(down, _mm256_cmpeq_epi32(xb, neg_inf)),
            ),
        );
        let mut out = [0.0f32; 8];
        _mm256_storeu_ps(out.as_mut_ptr(), _mm256_castsi256_ps(_mm256_blendv_epi8(v, xb, stays)));
        f32x8::from(out)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let (x, n) = (x.to_array(), n.to_array());
        f32x8::from(std::array::from_fn::<f32, 8, _>(|i| {
            if n[i] > 0.0 {
                x[i].next_up()
            } else if n[i] < 0.0 {
                x[i].next_down()
            } else {
                x[i]
            }
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn away8_is_next_up_and_next_down_lane_for_lane() {
        let xs = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::from_bits(1),
            f32::from_bits(SIGN_BIT | 1),
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            3.5e-3,
            -7.25e12,
        ];
        const SIGN_BIT: u32 = 0x8000_0000;
        for (k, ns) in [[1.0f32; 8], [-1.0; 8], [0.0; 8], [-0.0; 8], [f32::NAN; 8]].iter().enumerate() {
            for chunk in xs.chunks(8) {
                let x: [f32; 8] = chunk.try_into().unwrap();
                let got = away8(f32x8::from(x), f32x8::from(*ns)).to_array();
                for i in 0..8 {
                    let want = if ns[i] > 0.0 {
                        x[i].next_up()
                    } else if ns[i] < 0.0 {
                        x[i].next_down()
                    } else {
                        x[i]
                    };
                    assert_eq!(got[i].to_bits(), want.to_bits(), "x {:e}, normal case {k}", x[i]);
                }
            }
        }
    }
}
