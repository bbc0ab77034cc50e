//! Points on lights: a point light is itself; a sphere light is the disk of its radius facing
//! the shaded point, sampled on an N×N grid (jittered by default, see [`SamplePattern`]) mapped
//! concentrically onto the disk.

use crate::sampling::{SamplePattern, concentric_disk};
use crate::scene::Light;
use glam::Vec3;

/// Sample k of the light's N×N jittered grid as seen from `p`, with jitter `xi`.
#[inline]
pub fn light_point(light: &Light, k: u32, xi: (f32, f32), p: Vec3) -> Vec3 {
    light_point_in(SamplePattern::Jittered, light, k, xi, p)
}

/// Sample k of the light's N×N grid of `pattern` as seen from `p`, with random numbers `xi`.
#[inline]
pub fn light_point_in(pattern: SamplePattern, light: &Light, k: u32, xi: (f32, f32), p: Vec3) -> Vec3 {
    match *light {
        Light::Point { position, .. } => position,
        Light::Sphere { center, radius, .. } => {
            let n = light.grid_n();
            if n == 1 {
                return center;
            }
            let axis = (center - p).normalize_or_zero();
            let (u, v) = if axis == Vec3::ZERO { (Vec3::X, Vec3::Y) } else { axis.any_orthonormal_pair() };
            let d = concentric_disk(pattern.point(k, n, xi));
            center + (u * d.x + v * d.y) * radius
        }
    }
}

/// The mirror direction r perturbed for gloss sample k of an N×N grid: a point of the jittered
/// grid on the square [−radius, radius]² (in units of |r|) perpendicular to r.
#[inline]
pub fn gloss_direction(r: Vec3, radius: f32, k: u32, n: u32, xi: (f32, f32)) -> Vec3 {
    gloss_direction_in(SamplePattern::Jittered, r, radius, k, n, xi)
}

/// [`gloss_direction`] with the grid of `pattern`.
#[inline]
pub fn gloss_direction_in(pattern: SamplePattern, r: Vec3, radius: f32, k: u32, n: u32, xi: (f32, f32)) -> Vec3 {
    if n == 1 {
        return r;
    }
    let (u, v) = r.normalize().any_orthonormal_pair();
    let c = pattern.point(k, n, xi) * 2.0 - 1.0;
    let len = r.length();
    (r + (u * c.x + v * c.y) * (radius * len)).normalize()
}
