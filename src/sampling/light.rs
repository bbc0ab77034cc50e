//! Points on lights: a point light is itself; a sphere light is the disk of its radius facing
//! the shaded point, sampled on an N×N grid (jittered by default, see [`SamplePattern`]) mapped
//! concentrically onto the disk.

use crate::sampling::{SamplePattern, concentric_disk};
use crate::scene::Light;
use octoray_intersect::geometry::{Real, RealVec3};

/// Sample k of the light's N×N jittered grid as seen from `p`, with jitter `xi`, in p's precision (the
/// disk sample itself is made in f32 and converted, so both precisions sample the same points).
#[cfg(test)]
#[inline]
pub fn light_point<R: Real<V3 = V>, V: RealVec3<R>>(light: &Light, k: u32, xi: (f32, f32), p: V) -> V {
    light_point_in(SamplePattern::Jittered, light, k, xi, p)
}

/// Sample k of the light's N×N grid of `pattern` as seen from `p`, with random numbers `xi`.
#[cfg(test)]
#[inline]
pub fn light_point_in<R: Real<V3 = V>, V: RealVec3<R>>(
    pattern: SamplePattern,
    light: &Light,
    k: u32,
    xi: (f32, f32),
    p: V,
) -> V {
    LightFrame::new(light, p).point(pattern, k, xi)
}

/// True when `light` is sampled on a disk facing the shading point (a sphere light of N > 1);
/// false when every sample is its centre (a point light, a one-sample sphere light).
#[inline]
pub fn has_disk(light: &Light) -> bool {
    matches!(light, Light::Sphere { .. }) && light.grid_n() > 1
}

/// A light as one shading point sees it: what every sample of that point shares (the disk's
/// centre and its two axes), computed once for the point's N² samples.
#[derive(Debug, Clone, Copy)]
pub struct LightFrame<R, V> {
    center: V,
    /// Two unit axes spanning the disk (perpendicular to the direction to the shaded point);
    /// None for a point light or a one-sample light, which are sampled at their centre.
    axes: Option<(V, V)>,
    radius: R,
    n: u32,
}

impl<R: Real<V3 = V>, V: RealVec3<R>> LightFrame<R, V> {
    #[inline]
    pub fn new(light: &Light, p: V) -> Self {
        match *light {
            Light::Point { position, .. } => {
                LightFrame { center: V::from_vec3(position), axes: None, radius: R::ZERO, n: 1 }
            }
            Light::Sphere { center, radius, .. } => {
                let (center, radius) = (V::from_vec3(center), R::from_f32(radius));
                let n = light.grid_n();
                if !has_disk(light) {
                    return LightFrame { center, axes: None, radius, n };
                }
                let axis = (center - p).normalize_or_zero();
                let axes = if axis == V::ZERO {
                    (V::new(R::ONE, R::ZERO, R::ZERO), V::new(R::ZERO, R::ONE, R::ZERO))
                } else {
                    axis.any_orthonormal_pair()
                };
                LightFrame { center, axes: Some(axes), radius, n }
            }
        }
    }

    /// The light's centre: the point every sample of a point light or one-sample light is.
    #[inline]
    pub fn center(&self) -> V {
        self.center
    }

    /// The disk's two unit axes and its radius, when the light is sampled on a disk.
    #[inline]
    pub fn disk(&self) -> Option<(V, V, R)> {
        self.axes.map(|(u, v)| (u, v, self.radius))
    }

    /// Sample k of the N×N grid of `pattern`, with random numbers `xi`.
    #[inline]
    pub fn point(&self, pattern: SamplePattern, k: u32, xi: (f32, f32)) -> V {
        match self.axes {
            None => self.center,
            Some((u, v)) => {
                let d = concentric_disk(pattern.point(k, self.n, xi));
                self.center + (u * R::from_f32(d.x) + v * R::from_f32(d.y)) * self.radius
            }
        }
    }
}
