//! Shading of one hit, shared by every engine: what a hit adds to its pixel at once (ambient,
//! background), which shadow rays it asks for (and what each adds if unoccluded), and which
//! secondary rays it spawns. Engines differ only in when they trace those rays.
//!
//! Every contribution is (path weight) × (local term), where the path weight is the AA weight
//! 1/N² times the product of the coefficients and 1/N² factors along the path. Per hit:
//!
//! ```text
//! ambient·Ka' + Σ_lights Σ_samples (1/N²)·visible·light·(Kd'·max(0, n·l) + Ks'·max(0, r·v)^shininess)
//!             + Kr'·reflected + Kt·refracted
//! ```
//! with Ka', Kd', Ks', Kr' the material colours after the texture environment.

use super::light_sampling::{gloss_direction_in, light_point_in};
use super::stats::TraceStats;
use super::surface::{SurfacePoint, surface_point};
use crate::accel::{Hit, PrimitiveSet};
use crate::geometry::{Ray, offset_ray_origin};
use crate::sampling::{Branch, SampleKey, SamplePattern};
use crate::scene::{CameraFrame, Material, Scene};
use glam::Vec3;

/// What kind of ray a traced ray is, for the counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RayKind {
    Camera,
    Reflection,
    Gloss,
    Refraction,
}

/// Mirror reflection of direction d about unit normal n.
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - n * (2.0 * d.dot(n))
}

/// Snell refraction of unit direction d through unit normal n (facing d's origin side) with
/// relative index eta = n_from / n_to; None on total internal reflection.
#[inline]
pub fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return None;
    }
    Some((d * eta + n * (eta * cos_i - k.sqrt())).normalize())
}

/// Material colours after the texture environment at a surface point.
#[derive(Debug, Clone, Copy)]
pub struct ShadingColors {
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub reflectivity: Vec3,
}

#[inline]
pub fn shading_colors(scene: &Scene, m: &Material, sp: &SurfacePoint) -> ShadingColors {
    match m.texture {
        None => {
            ShadingColors { ambient: m.ambient, diffuse: m.diffuse, specular: m.specular, reflectivity: m.reflectivity }
        }
        Some(t) => {
            let tex = &scene.textures[t as usize];
            let ct = tex.lookup(sp.uv);
            ShadingColors {
                ambient: tex.apply(m.ambient, ct),
                diffuse: tex.apply(m.diffuse, ct),
                specular: tex.apply(m.specular, ct),
                reflectivity: tex.apply(m.reflectivity, ct),
            }
        }
    }
}

/// A ray waiting to be traced, with everything its shading will need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathRay {
    pub ray: Ray,
    pub key: SampleKey,
    pub kind: RayKind,
    /// 1 for camera rays.
    pub depth: u32,
    /// Product of the coefficients and 1/N² factors from the camera to this ray.
    pub throughput: Vec3,
}

/// Camera ray of AA sample `s` (of an `aa`×`aa` grid) of pixel (x, y) in an image `width`
/// pixels wide: the one definition both engines use, so their camera rays are the same bits.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn camera_ray(
    frame: &CameraFrame,
    seed: u64,
    width: u32,
    x: u32,
    y: u32,
    s: u32,
    aa: u32,
    pattern: SamplePattern,
) -> PathRay {
    let key = SampleKey::camera(seed, y * width + x, s);
    let off = pattern.point(s, aa, key.uniform2(0));
    let dir = frame.direction(x as f32 + off.x, y as f32 + off.y).normalize();
    PathRay { ray: Ray::new(frame.eye, dir), key, kind: RayKind::Camera, depth: 1, throughput: Vec3::ONE }
}

/// Where shading puts its results; each engine implements it.
pub trait ShadeSink {
    /// A finite contribution to the pixel, added now.
    fn add(&mut self, c: Vec3);
    /// A shadow ray: `c` is added to the pixel if nothing lies on `ray` within its tmax.
    fn shadow(&mut self, ray: Ray, c: Vec3);
    /// A secondary ray to trace.
    fn spawn(&mut self, child: PathRay);
}

/// Adds `c` to the sink, or counts it as non-finite and drops it.
#[inline]
fn add_checked<S: ShadeSink>(sink: &mut S, c: Vec3, stats: &mut TraceStats) {
    if c.is_finite() {
        sink.add(c);
    } else {
        stats.nonfinite_samples += 1;
    }
}

/// Counts a traced ray of `kind` (shadow rays are counted where they are traced).
#[inline]
pub fn count_ray(kind: RayKind, stats: &mut TraceStats) {
    match kind {
        RayKind::Camera => stats.rays.camera += 1,
        RayKind::Reflection => stats.rays.reflection += 1,
        RayKind::Gloss => stats.rays.gloss += 1,
        RayKind::Refraction => stats.rays.refraction += 1,
    }
}

/// Shades the result of tracing `pr`: `hit` is its closest hit, or None when it escaped.
#[inline]
pub fn shade<S: ShadeSink>(
    scene: &Scene,
    prims: &PrimitiveSet,
    pr: &PathRay,
    hit: Option<Hit>,
    aa_weight: f32,
    sink: &mut S,
    stats: &mut TraceStats,
) {
    let ray = &pr.ray;
    let (key, depth, throughput) = (pr.key, pr.depth, pr.throughput);
    let w = throughput * aa_weight;
    let Some(hit) = hit else {
        add_checked(sink, w * scene.background, stats);
        return;
    };
    if pr.kind == RayKind::Camera {
        stats.camera_hits += 1;
    }
    let sp = surface_point(scene, prims, &hit, ray);
    let m = &scene.materials[sp.material as usize];
    let c = shading_colors(scene, m, &sp);
    let view = -ray.dir;
    let pattern = scene.settings.pattern;

    add_checked(sink, w * scene.ambient * c.ambient, stats);

    // Gated on the colours after the texture: GL_BLEND can turn a black coefficient on.
    if c.diffuse.max_element() > 0.0 || c.specular.max_element() > 0.0 {
        let shadow_origin = offset_ray_origin(sp.p, sp.ng);
        for (li, light) in scene.lights.iter().enumerate() {
            // A black light adds nothing: no shadow rays.
            if light.color().max_element() <= 0.0 {
                continue;
            }
            let n = light.grid_n();
            let weight = light.color() * (1.0 / (n * n) as f32);
            for k in 0..n * n {
                // Only a random pattern on an area light reads the key (point lights: no hashing).
                let xi = if pattern.is_random(n) {
                    key.child(Branch::Light { light: li as u32, sample: k }).uniform2(0)
                } else {
                    (0.5, 0.5)
                };
                let q = light_point_in(pattern, light, k, xi, sp.p);
                let to_light = q - shadow_origin;
                let dist = to_light.length();
                if !(dist > 0.0) {
                    continue;
                }
                let l = to_light / dist;
                let ndotl = sp.ns.dot(l);
                // Lights behind the shading normal or under the true surface send no ray.
                if ndotl <= 0.0 || sp.ng.dot(l) <= 0.0 {
                    continue;
                }
                let mut local = c.diffuse * ndotl;
                if c.specular.max_element() > 0.0 {
                    let rv = reflect(-l, sp.ns).dot(view);
                    if rv > 0.0 {
                        local += c.specular * rv.powf(m.shininess);
                    }
                }
                let contribution = w * weight * local;
                if contribution.is_finite() {
                    sink.shadow(Ray::segment(shadow_origin, l, dist), contribution);
                } else {
                    stats.nonfinite_samples += 1;
                }
            }
        }
    }

    if depth >= scene.settings.max_depth {
        return;
    }
    let cutoff = scene.settings.cutoff;
    if c.reflectivity.max_element() > 0.0 {
        let r = reflect(ray.dir, sp.ns);
        let n = m.gloss.grid_n();
        let t = throughput * c.reflectivity * (1.0 / (n * n) as f32);
        if t.max_element() < cutoff {
            stats.cutoff_rays += (n * n) as u64;
        } else {
            let origin = offset_ray_origin(sp.p, sp.ng);
            for k in 0..n * n {
                let (ckey, dir, kind) = if n == 1 {
                    (key.child(Branch::Reflect), r, RayKind::Reflection)
                } else {
                    let ckey = key.child(Branch::Gloss(k));
                    let mut d = gloss_direction_in(pattern, r, m.gloss.radius, k, n, ckey.uniform2(0));
                    // A perturbed direction below the surface is folded back above it.
                    let below = d.dot(sp.ng);
                    if below < 0.0 {
                        d = (d - sp.ng * (2.0 * below)).normalize();
                    }
                    (ckey, d, RayKind::Gloss)
                };
                sink.spawn(PathRay { ray: Ray::new(origin, dir), key: ckey, kind, depth: depth + 1, throughput: t });
            }
        }
    }
    if m.transmits() {
        let t = throughput * m.transmission;
        if t.max_element() < cutoff {
            stats.cutoff_rays += 1;
        } else {
            let eta = if sp.entering { 1.0 / m.ior } else { m.ior };
            // Total internal reflection: the transmitted share is reflected instead.
            let (origin, d) = match refract(ray.dir, sp.ns, eta) {
                Some(d) => (offset_ray_origin(sp.p, -sp.ng), d),
                None => (offset_ray_origin(sp.p, sp.ng), reflect(ray.dir, sp.ns)),
            };
            let key = key.child(Branch::Refract);
            sink.spawn(PathRay {
                ray: Ray::new(origin, d),
                key,
                kind: RayKind::Refraction,
                depth: depth + 1,
                throughput: t,
            });
        }
    }
}
