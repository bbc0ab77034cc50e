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
//! where a glossy material's reflected term is the mean of its lobe's N² rays, and a
//! translucent one's refracted term likewise.
//! with Ka', Kd', Ks', Kr' the material colours after the texture environment.

use super::colors::shading_colors;
use super::direct_lighting::DirectLighting;
use super::geometry::HitGeometry;
use super::glossy_reflection::{LobeKind, Reflection};
use super::secondary::{reflect, refract};
use super::surface::SurfacePoint;
use crate::film::TraceStats;
use crate::sampling::{Branch, SampleKey};
use crate::scene::{Material, Scene};
use glam::Vec3;
use octoray_intersect::geometry::Hit;
use octoray_intersect::geometry::{Ray, Real, RealVec3, offset_ray_origin};

/// What kind of ray a traced ray is, for the counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RayKind {
    Camera,
    Reflection,
    Gloss,
    Refraction,
    Translucency,
}

/// A ray waiting to be traced, with everything its shading will need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathRay<R: Real = f32> {
    pub ray: Ray<R>,
    pub key: SampleKey,
    pub kind: RayKind,
    /// 1 for camera rays.
    pub depth: u32,
    /// Product of the coefficients and 1/N² factors from the camera to this ray.
    pub throughput: R::V3,
    /// Product of the 1/N² sample splits (gloss) in `throughput`: throughput / split is the
    /// product of the material coefficients alone, what the cutoff compares, so a glossy lobe
    /// is traced or cut as a whole whatever its sample count.
    pub split: R,
}

impl<R: Real> PathRay<R> {
    /// The camera ray `ray` of the sample `key` (throughput and split 1).
    #[inline]
    pub fn camera(ray: Ray<R>, key: SampleKey) -> Self {
        PathRay { ray, key, kind: RayKind::Camera, depth: 1, throughput: R::V3::ONE, split: R::ONE }
    }
}

/// Where shading puts its results; each engine implements it (the scalar engine in f32 and
/// f64, the packet engine in f32).
pub trait ShadeSink<R: Real = f32> {
    /// A finite contribution to the pixel, added now.
    fn add(&mut self, c: R::V3);
    /// A shadow ray: `c` is added to the pixel if nothing lies on `ray` within its tmax.
    fn shadow(&mut self, ray: Ray<R>, c: R::V3);
    /// A secondary ray to trace.
    fn spawn(&mut self, child: PathRay<R>);
    /// A shading point's reflected rays: by default the reference, one at a time through
    /// [`spawn`](Self::spawn).
    #[inline]
    fn reflect(&mut self, prims: &impl HitGeometry<R>, refl: &Reflection<R>, stats: &mut TraceStats)
    where
        Self: Sized,
    {
        refl.spawn(prims, self, stats);
    }
}

/// Adds `c` to the sink, or counts it as non-finite and drops it.
#[inline]
fn add_checked<R: Real, S: ShadeSink<R>>(sink: &mut S, c: R::V3, stats: &mut TraceStats) {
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
        RayKind::Translucency => stats.rays.translucency += 1,
    }
}

/// A secondary ray's hit on the primitive it leaves counts as a self hit when it lies closer to
/// the ray's origin than this many offsets (the distance [`offset_ray_origin`] moved the origin:
/// the hit point's error bound along the normal plus one ULP per coordinate). The offset exists
/// to clear such hits; a legitimate re-hit of one's own primitive cannot come that close: a
/// triangle is flat, and a ray leaving a sphere on either side meets it again only after a
/// chord of 2r·cos θ (unless cos θ is below offset/r: a ray grazing the sphere).
pub const SELF_HIT_STEPS: f32 = 2.0;

/// True when `ray`, leaving primitive `prim` at surface point `p`, hits `prim` itself within
/// [`SELF_HIT_STEPS`] offsets of its origin (self-intersection: what shows as shadow acne). One
/// primitive test per secondary ray.
#[inline]
pub fn self_hit<R: Real>(prims: &impl HitGeometry<R>, prim: u32, ray: &Ray<R>, p: R::V3) -> bool {
    let reach = R::from_f32(SELF_HIT_STEPS) * (ray.origin - p).length();
    let near = Ray { tmax: ray.tmax.min(reach), ..*ray };
    prims.meets(prim, &near)
}

/// Shades the result of tracing `pr`: `hit` is its closest hit, or None when it escaped. The
/// same code in f32 (both engines) and f64 (the scalar reference in double precision); the
/// scene's f32 colours and the f32 samples convert exactly.
#[inline]
pub fn shade<R: Real, S: ShadeSink<R>>(
    scene: &Scene,
    prims: &impl HitGeometry<R>,
    pr: &PathRay<R>,
    hit: Option<Hit<R>>,
    aa_weight: R,
    sink: &mut S,
    stats: &mut TraceStats,
) {
    let col = R::V3::from_vec3;
    let count_self_hits = scene.settings.count_self_hits;
    let ray = &pr.ray;
    let key = pr.key;
    let w = pr.throughput * aa_weight;
    let Some(hit) = hit else {
        add_checked(sink, w * col(scene.background), stats);
        return;
    };
    if pr.kind == RayKind::Camera {
        stats.camera_hits += 1;
    }
    let sp = prims.surface_point(scene, &hit, ray);
    let m = &scene.materials[sp.material as usize];
    let c = shading_colors(scene, m, sp.uv);
    let (diffuse, specular) = (col(c.diffuse), col(c.specular));
    let view = -ray.dir;

    add_checked(sink, w * col(scene.ambient) * col(c.ambient), stats);
    // Where shadow and reflected rays start: offset from the surface along ng.
    let above = offset_ray_origin(sp.p, sp.p_error, sp.ng);

    // Gated on the colours after the texture: GL_BLEND can turn a black coefficient on.
    if c.diffuse.max_element() > 0.0 || c.specular.max_element() > 0.0 {
        let dl = DirectLighting {
            origin: above,
            p: sp.p,
            ns: sp.ns,
            ng: sp.ng,
            view,
            diffuse,
            specular,
            has_specular: c.specular.max_element() > 0.0,
            shininess: R::from_f32(m.shininess),
            w,
            key,
            count_self_hits_of: count_self_hits.then_some(hit.primitive),
        };
        dl.sample(scene, prims, sink, stats);
    }

    spawn_secondaries(scene, prims, pr, &sp, m, c.reflectivity, above, hit.primitive, sink, stats);
}

/// The secondary rays of a hit of `pr` at `sp` (material `m`, Kr' `reflectivity`, on
/// primitive `prim`): its reflected rays from `above` (the point offset along ng) and its
/// refracted ray, each unless past the maximum depth or cut off. What [`shade`] does after
/// the direct lighting. The packet engine makes the same rays 8 lanes wide
/// ([`Parents8`](super::secondary8::Parents8)), a glossy lobe through [`reflection`].
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn spawn_secondaries<R: Real, S: ShadeSink<R>>(
    scene: &Scene,
    prims: &impl HitGeometry<R>,
    pr: &PathRay<R>,
    sp: &SurfacePoint<R>,
    m: &Material,
    reflectivity: Vec3,
    above: R::V3,
    prim: u32,
    sink: &mut S,
    stats: &mut TraceStats,
) {
    let col = R::V3::from_vec3;
    let count_self_hits = scene.settings.count_self_hits;
    let ray = &pr.ray;
    let (key, depth, throughput) = (pr.key, pr.depth, pr.throughput);
    if depth >= scene.settings.max_depth {
        return;
    }
    if let Some(refl) = reflection(scene, pr, sp, m, reflectivity, above, prim, stats) {
        sink.reflect(prims, &refl, stats);
    }
    let cutoff = R::from_f32(scene.settings.cutoff);
    if m.is_translucent() {
        if let Some(lobe) = translucency(scene, pr, sp, m, prim, stats) {
            sink.reflect(prims, &lobe, stats);
        }
    } else if m.transmits() {
        let t = throughput * col(m.transmission);
        if (t * (R::ONE / pr.split)).max_element() < cutoff {
            stats.cutoff_rays += 1;
        } else {
            let ior = R::from_f32(m.ior);
            let eta = if sp.entering { R::ONE / ior } else { ior };
            // Total internal reflection: the transmitted share is reflected instead.
            let (origin, d) = match refract(ray.dir, sp.ns, eta) {
                Some(d) => (offset_ray_origin(sp.p, sp.p_error, -sp.ng), d),
                None => (offset_ray_origin(sp.p, sp.p_error, sp.ng), reflect(ray.dir, sp.ns)),
            };
            let key = key.child(Branch::Refract);
            let ray = Ray::up_to(origin, d, R::INFINITY);
            if count_self_hits {
                stats.self_hits += self_hit(prims, prim, &ray, sp.p) as u64;
            }
            sink.spawn(PathRay {
                ray,
                key,
                kind: RayKind::Refraction,
                depth: depth + 1,
                throughput: t,
                split: pr.split,
            });
        }
    }
}

/// N of a glossy lobe of N×N `n` on a path whose gloss splits so far multiply to `split`
/// (1/(N₁²·N₂²·…)), under the per-path `budget` ([`RenderSettings::gloss_budget`]): the first
/// lobe of a path keeps its N (what the scene or `--gloss-samples` asks for); a lobe behind
/// others gets the largest N ≤ `n` with N²·N₁²·N₂²·… ≤ budget, at least 1. The splits' product
/// is the reciprocal of a whole number, rounded back to it (every N² is exact in f32, and
/// their products stay below 2^25 under any budget, so f32 and f64 paths agree).
///
/// [`RenderSettings::gloss_budget`]: crate::scene::RenderSettings::gloss_budget
#[inline]
pub fn budget_n<R: Real>(n: u32, split: R, budget: u32) -> u32 {
    if n <= 1 {
        return n;
    }
    let so_far = (1.0 / split.to_f64()).round().max(1.0) as u64;
    if so_far == 1 {
        return n;
    }
    let allowed = budget as u64 / so_far;
    if allowed >= (n * n) as u64 {
        return n;
    }
    (allowed.isqrt() as u32).clamp(1, n)
}

/// The reflected rays of a hit of `pr` at `sp` (material `m`, Kr' `reflectivity`), leaving
/// from `above` (the point offset along ng): the mirror ray or the glossy lobe, or None where
/// the material does not reflect or the lobe is cut off (its rays counted as cut).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn reflection<R: Real>(
    scene: &Scene,
    pr: &PathRay<R>,
    sp: &SurfacePoint<R>,
    m: &Material,
    reflectivity: Vec3,
    above: R::V3,
    prim: u32,
    stats: &mut TraceStats,
) -> Option<Reflection<R>> {
    // Not `<= 0`: a NaN maximum does not reflect either.
    let reflects = reflectivity.max_element() > 0.0;
    if !reflects {
        return None;
    }
    let r = reflect(pr.ray.dir, sp.ns);
    let glossy = m.gloss.grid_n() > 1;
    let n = budget_n(m.gloss.grid_n(), pr.split, scene.settings.gloss_budget);
    let lobe = pr.throughput * R::V3::from_vec3(reflectivity);
    let share = R::ONE / R::from_u32(n * n);
    let (t, split) = (lobe * share, pr.split * share);
    // The lobe's coefficients without this or any earlier sample split.
    if (lobe * (R::ONE / pr.split)).max_element() < R::from_f32(scene.settings.cutoff) {
        stats.cutoff_rays += (n * n) as u64;
        return None;
    }
    Some(Reflection {
        origin: above,
        p: sp.p,
        ng: sp.ng,
        r,
        n,
        glossy,
        radius: m.gloss.radius,
        pattern: scene.settings.pattern,
        key: pr.key,
        throughput: t,
        split,
        depth: pr.depth + 1,
        count_self_hits_of: scene.settings.count_self_hits.then_some(prim),
        kind: LobeKind::Reflection,
    })
}

/// The translucency rays of a hit of `pr` at `sp` on primitive `prim` (a material `m` that
/// transmits, with a translucency lobe of N > 1): the lobe around the refracted direction,
/// leaving from the point offset along −ng, or, past the critical angle, around the mirror
/// direction from the point offset along ng (the transmitted share reflected, as for clear
/// glass); None where the lobe is cut off (its rays counted as cut). Its N is lowered by the
/// gloss budget as a glossy lobe's is, and its rays split the path as gloss rays do.
#[inline]
pub fn translucency<R: Real>(
    scene: &Scene,
    pr: &PathRay<R>,
    sp: &SurfacePoint<R>,
    m: &Material,
    prim: u32,
    stats: &mut TraceStats,
) -> Option<Reflection<R>> {
    let n = budget_n(m.translucency.grid_n(), pr.split, scene.settings.gloss_budget);
    let lobe = pr.throughput * R::V3::from_vec3(m.transmission);
    if (lobe * (R::ONE / pr.split)).max_element() < R::from_f32(scene.settings.cutoff) {
        stats.cutoff_rays += (n * n) as u64;
        return None;
    }
    let ior = R::from_f32(m.ior);
    let eta = if sp.entering { R::ONE / ior } else { ior };
    let (origin, r, side) = match refract(pr.ray.dir, sp.ns, eta) {
        Some(d) => (offset_ray_origin(sp.p, sp.p_error, -sp.ng), d, -sp.ng),
        None => (offset_ray_origin(sp.p, sp.p_error, sp.ng), reflect(pr.ray.dir, sp.ns), sp.ng),
    };
    let share = R::ONE / R::from_u32(n * n);
    Some(Reflection {
        origin,
        p: sp.p,
        ng: side,
        r,
        n,
        glossy: true,
        radius: m.translucency.radius,
        pattern: scene.settings.pattern,
        key: pr.key,
        throughput: lobe * share,
        split: pr.split * share,
        depth: pr.depth + 1,
        count_self_hits_of: scene.settings.count_self_hits.then_some(prim),
        kind: LobeKind::Translucency,
    })
}

#[cfg(test)]
mod tests {
    use super::budget_n;
    use crate::scene::MAX_GLOSS_BUDGET;

    #[test]
    fn a_lobe_behind_others_gets_the_largest_n_within_the_budget() {
        // The first lobe of a path keeps its N whatever the budget.
        assert_eq!(budget_n(8, 1.0f32, 1), 8);
        assert_eq!(budget_n(3, 1.0f64, 81), 3);
        // Behind a 3x3 lobe (split 1/9): 81/9 = 9 rays, a 3x3 lobe fits; behind 81 only 1.
        assert_eq!(budget_n(3, 1.0f32 / 9.0, 81), 3);
        assert_eq!(budget_n(4, 1.0f32 / 9.0, 81), 3);
        assert_eq!(budget_n(3, 1.0f32 / 81.0, 81), 1);
        assert_eq!(budget_n(5, 1.0f32 / 16.0, 81), 2);
        // A mirror stays a mirror; a huge budget changes nothing.
        assert_eq!(budget_n(1, 1.0f32 / 81.0, 1), 1);
        assert_eq!(budget_n(64, 1.0f32 / 4096.0, MAX_GLOSS_BUDGET), 64);
        let split = (1.0f32 / 4096.0) * (1.0 / 4096.0);
        assert_eq!(budget_n(64, split, MAX_GLOSS_BUDGET), 1);
    }
}
