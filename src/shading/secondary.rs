//! The directions of secondary rays: mirror reflection and Snell refraction (their 8-lane
//! twins, with the rays' origins, throughputs and keys, are in `secondary8`).

use octoray_intersect::geometry::{Real, RealVec3};

/// Mirror reflection of direction d about unit normal n.
#[inline]
pub fn reflect<R: Real<V3 = V>, V: RealVec3<R>>(d: V, n: V) -> V {
    d - n * (R::from_f32(2.0) * d.dot(n))
}

/// Snell refraction of unit direction d through unit normal n (facing d's origin side) with
/// relative index eta = n_from / n_to; None on total internal reflection.
#[inline]
pub fn refract<R: Real<V3 = V>, V: RealVec3<R>>(d: V, n: V, eta: R) -> Option<V> {
    let cos_i = -d.dot(n);
    let k = R::ONE - eta * eta * (R::ONE - cos_i * cos_i);
    if k < R::ZERO {
        return None;
    }
    Some((d * eta + n * (eta * cos_i - k.sqrt())).normalize())
}
