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
    GlossLobe::new(r, radius).direction(pattern, k, n, xi)
}

/// What every sample of one glossy lobe shares: the mirror direction r, the two axes
/// perpendicular to it and the square's half size radius·|r|, computed once for N² samples.
#[derive(Debug, Clone, Copy)]
pub struct GlossLobe<R, V> {
    r: V,
    u: V,
    v: V,
    half: R,
}

impl<R: Real<V3 = V>, V: RealVec3<R>> GlossLobe<R, V> {
    #[inline]
    pub fn new(r: V, radius: f32) -> Self {
        let (u, v) = r.normalize().any_orthonormal_pair();
        GlossLobe { r, u, v, half: R::from_f32(radius) * r.length() }
    }

    /// The two axes and the square's half size: what 8-wide code needs of the lobe.
    #[inline]
    pub fn parts(&self) -> (V, V, R) {
        (self.u, self.v, self.half)
    }

    /// Sample k of the N×N grid of `pattern` (N > 1), with random numbers `xi`.
    #[inline]
    pub fn direction(&self, pattern: SamplePattern, k: u32, n: u32, xi: (f32, f32)) -> V {
        let c = pattern.point(k, n, xi) * 2.0 - 1.0;
        (self.r + (self.u * R::from_f32(c.x) + self.v * R::from_f32(c.y)) * self.half).normalize()
    }
}
