//! Directions of a glossy lobe: the mirror direction r perturbed on an N×N grid (jittered by
//! default, see [`SamplePattern`]) of the square [−radius, radius]² (in units of |r|)
//! perpendicular to r.

use crate::sampling::SamplePattern;
use octoray_intersect::geometry::{Real, RealVec3};

/// The mirror direction r perturbed for gloss sample k of an N×N grid (the tests' one-sample
/// reference for the lobes of `GlossLobe`): a point of the jittered
/// grid on the square [−radius, radius]² (in units of |r|) perpendicular to r.
#[cfg(test)]
#[inline]
pub fn gloss_direction<R: Real<V3 = V>, V: RealVec3<R>>(r: V, radius: f32, k: u32, n: u32, xi: (f32, f32)) -> V {
    gloss_direction_in(SamplePattern::Jittered, r, radius, k, n, xi)
}

/// [`gloss_direction`] with the grid of `pattern`.
#[cfg(test)]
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
        self.direction_at(pattern.point(k, n, xi))
    }

    /// The direction through point `p` of the unit square ((0.5, 0.5) is r's direction).
    #[inline]
    pub fn direction_at(&self, p: glam::Vec2) -> V {
        let c = p * 2.0 - 1.0;
        (self.r + (self.u * R::from_f32(c.x) + self.v * R::from_f32(c.y)) * self.half).normalize()
    }

    /// The one ray of a lobe the gloss budget lowered to N = 1: a uniform random point of the
    /// whole square (the grid's one cell), or its centre for the regular pattern.
    #[inline]
    pub fn single_direction(&self, pattern: SamplePattern, xi: (f32, f32)) -> V {
        let p = match pattern {
            SamplePattern::Regular => glam::Vec2::splat(0.5),
            SamplePattern::Jittered | SamplePattern::Uniform => glam::Vec2::new(xi.0, xi.1),
        };
        self.direction_at(p)
    }
}
