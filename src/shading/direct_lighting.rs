//! Direct lighting of one shading point: its shadow rays (one per point light, N² per sphere
//! light) and what each adds to the pixel if nothing occludes it:
//!
//! ```text
//! (path weight)·(light colour / N²)·(Kd'·max(0, n·l) + Ks'·max(0, r·v)^shininess)
//! ```
//!
//! [`DirectLighting::sample`] is the reference, one light sample at a time (both precisions of
//! the scalar engine); the packet engine's 8-lane twin, bit-equal to it, is in
//! `direct_lighting8`.

use super::geometry::HitGeometry;
use super::secondary::reflect;
use super::shade::{ShadeSink, self_hit};
use crate::film::TraceStats;
use crate::sampling::light::LightFrame;
use crate::sampling::{SampleKey, light_dim};
use crate::scene::{Light, Scene};
use octoray_intersect::geometry::{Ray, Real, RealVec3};

/// What every light sample of one shading point shares.
#[derive(Debug, Clone, Copy)]
pub struct DirectLighting<R: Real = f32> {
    /// The shadow rays' origin: the surface point offset along the geometric normal.
    pub origin: R::V3,
    /// The surface point, from where each light's disk is seen.
    pub p: R::V3,
    /// Shading and geometric normals, on the side the ray came from.
    pub ns: R::V3,
    pub ng: R::V3,
    /// Toward the viewer (the incoming ray's −d).
    pub view: R::V3,
    /// Kd' and Ks' after the texture environment.
    pub diffuse: R::V3,
    pub specular: R::V3,
    /// Ks' is not black: the specular term is evaluated.
    pub has_specular: bool,
    pub shininess: R,
    /// The path weight: throughput × AA weight.
    pub w: R::V3,
    pub key: SampleKey,
    /// The primitive the shadow rays leave, when self hits are counted.
    pub count_self_hits_of: Option<u32>,
}

/// One light sample's shadow ray and what it adds if unoccluded.
enum LightSample<R: Real> {
    /// No ray: the light is behind the shading normal or under the surface, or at distance 0.
    None,
    /// A contribution that is not finite (counted, dropped).
    NonFinite,
    Ray(Ray<R>, R::V3),
}

/// The random numbers of sample k of light `li` from the shading point key's stream (None: a
/// pattern that reads none).
#[inline]
fn light_xi(stream: Option<u64>, li: usize, k: u32) -> (f32, f32) {
    match stream {
        Some(stream) => SampleKey::uniform2_in(stream, light_dim(li as u32, k)),
        None => (0.5, 0.5),
    }
}

/// A light's factor of the path weight per sample, colour / N²; None for a black light, which
/// sends no shadow rays.
#[inline]
pub(super) fn light_share<R: Real>(light: &Light) -> Option<R::V3> {
    if light.color().max_element() <= 0.0 {
        return None;
    }
    let n = light.grid_n();
    Some(R::V3::from_vec3(light.color()) * (R::ONE / R::from_u32(n * n)))
}

/// A light's share of the path weight per sample, w·(colour / N²); None for a black light.
#[inline]
fn sample_weight<R: Real>(w: R::V3, light: &Light) -> Option<R::V3> {
    light_share::<R>(light).map(|share| w * share)
}

impl<R: Real> DirectLighting<R> {
    /// Every light sample, one at a time, into `sink` (the reference).
    pub fn sample<S: ShadeSink<R>>(
        &self,
        scene: &Scene,
        prims: &impl HitGeometry<R>,
        sink: &mut S,
        stats: &mut TraceStats,
    ) {
        let pattern = scene.settings.pattern;
        for (li, light) in scene.lights.iter().enumerate() {
            let Some(ww) = sample_weight::<R>(self.w, light) else { continue };
            let n = light.grid_n();
            let frame = LightFrame::new(light, self.p);
            // Only a random pattern on an area light reads the key (point lights: no hashing).
            let stream = pattern.is_random(n).then(|| self.key.stream_after(self.key.prefix()));
            for k in 0..n * n {
                let q = frame.point(pattern, k, light_xi(stream, li, k));
                match self.toward(q, ww) {
                    LightSample::None => {}
                    LightSample::NonFinite => stats.nonfinite_samples += 1,
                    LightSample::Ray(shadow, c) => {
                        if let Some(prim) = self.count_self_hits_of {
                            stats.self_hits += self_hit(prims, prim, &shadow, self.p) as u64;
                        }
                        sink.shadow(shadow, c);
                    }
                }
            }
        }
    }

    /// The shadow ray toward light point `q` of weight `ww`.
    #[inline]
    fn toward(&self, q: R::V3, ww: R::V3) -> LightSample<R> {
        let to_light = q - self.origin;
        let dist = to_light.length();
        if !(dist > R::ZERO) {
            return LightSample::None;
        }
        let l = to_light / dist;
        let ndotl = self.ns.dot(l);
        // Lights behind the shading normal or under the true surface send no ray.
        if ndotl <= R::ZERO || self.ng.dot(l) <= R::ZERO {
            return LightSample::None;
        }
        let mut local = self.diffuse * ndotl;
        if self.has_specular {
            let rv = reflect(-l, self.ns).dot(self.view);
            if rv > R::ZERO {
                local += self.specular * rv.powf(self.shininess);
            }
        }
        let c = ww * local;
        if c.is_finite() { LightSample::Ray(Ray::up_to(self.origin, l, dist), c) } else { LightSample::NonFinite }
    }
}
