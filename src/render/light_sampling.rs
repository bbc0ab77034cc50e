//! Points on lights: a point light is itself; a sphere light is the disk of its radius facing
//! the shaded point, sampled on an N×N grid (jittered by default, see [`SamplePattern`]) mapped
//! concentrically onto the disk.

use crate::geometry::{Real, RealVec3};
use crate::sampling::{SamplePattern, concentric_disk};
use crate::scene::Light;

/// Sample k of the light's N×N jittered grid as seen from `p`, with jitter `xi`, in p's precision (the
/// disk sample itself is made in f32 and converted, so both precisions sample the same points).
#[inline]
pub fn light_point<R: Real<V3 = V>, V: RealVec3<R>>(light: &Light, k: u32, xi: (f32, f32), p: V) -> V {
    light_point_in(SamplePattern::Jittered, light, k, xi, p)
}

/// Sample k of the light's N×N grid of `pattern` as seen from `p`, with random numbers `xi`.
#[inline]
pub fn light_point_in<R: Real<V3 = V>, V: RealVec3<R>>(
    pattern: SamplePattern,
    light: &Light,
    k: u32,
    xi: (f32, f32),
    p: V,
) -> V {
    match *light {
        Light::Point { position, .. } => V::from_vec3(position),
        Light::Sphere { center, radius, .. } => {
            let center = V::from_vec3(center);
            let n = light.grid_n();
            if n == 1 {
                return center;
            }
            let axis = (center - p).normalize_or_zero();
            let (u, v) = if axis == V::ZERO {
                (V::new(R::ONE, R::ZERO, R::ZERO), V::new(R::ZERO, R::ONE, R::ZERO))
            } else {
                axis.any_orthonormal_pair()
            };
            let d = concentric_disk(pattern.point(k, n, xi));
            center + (u * R::from_f32(d.x) + v * R::from_f32(d.y)) * R::from_f32(radius)
        }
    }
}

/// The mirror direction r perturbed for gloss sample k of an N×N grid: a point of the jittered
/// grid on the square [−radius, radius]² (in units of |r|) perpendicular to r.
#[inline]
pub fn gloss_direction<R: Real<V3 = V>, V: RealVec3<R>>(r: V, radius: f32, k: u32, n: u32, xi: (f32, f32)) -> V {
    gloss_direction_in(SamplePattern::Jittered, r, radius, k, n, xi)
}

/// [`gloss_direction`] with the grid of `pattern`.
#[inline]
pub fn gloss_direction_in<R: Real<V3 = V>, V: RealVec3<R>>(
    pattern: SamplePattern,
    r: V,
    radius: f32,
    k: u32,
    n: u32,
    xi: (f32, f32),
) -> V {
    if n == 1 {
        return r;
    }
    let (u, v) = r.normalize().any_orthonormal_pair();
    let c = pattern.point(k, n, xi) * 2.0 - 1.0;
    let len = r.length();
    (r + (u * R::from_f32(c.x) + v * R::from_f32(c.y)) * (R::from_f32(radius) * len)).normalize()
}
