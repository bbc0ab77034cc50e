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

use super::direct_lighting::DirectLighting;
use super::glossy_reflection::Reflection;
use super::stats::TraceStats;
use super::surface::{SurfacePoint, surface_point};
use crate::accel::{Hit, PrimitiveSet};
use crate::geometry::{Ray, Real, RealVec3, offset_ray_origin};
use crate::packet::ray_packet::Vec3x8;
use crate::sampling::{Branch, SampleKey, SamplePattern, mix64};
use crate::scene::texture::Texture;
use crate::scene::{CameraFrame, Material, Scene};
use glam::{Vec2, Vec3};
use wide::f32x8;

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

/// Material colours after the texture environment at a surface point.
#[derive(Debug, Clone, Copy)]
pub struct ShadingColors {
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub reflectivity: Vec3,
}

#[inline]
pub fn shading_colors(scene: &Scene, m: &Material, uv: Vec2) -> ShadingColors {
    let texel = m.texture.map(|t| {
        let tex = &scene.textures[t as usize];
        (tex, tex.lookup(uv))
    });
    shading_colors_with(m, texel)
}

/// [`shading_colors`] given the material's texture and the texel looked up in it (None for an
/// untextured material).
#[inline]
pub fn shading_colors_with(m: &Material, texel: Option<(&Texture, Vec3)>) -> ShadingColors {
    match texel {
        None => {
            ShadingColors { ambient: m.ambient, diffuse: m.diffuse, specular: m.specular, reflectivity: m.reflectivity }
        }
        Some((tex, ct)) => ShadingColors {
            ambient: tex.apply(m.ambient, ct),
            diffuse: tex.apply(m.diffuse, ct),
            specular: tex.apply(m.specular, ct),
            reflectivity: tex.apply(m.reflectivity, ct),
        },
    }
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

/// Camera ray of AA sample `s` (of an `aa`×`aa` grid) of pixel (x, y) in an image `width`
/// pixels wide: the one definition both engines use, so their camera rays are the same bits.
/// In precision R: the jitter is made in f32 (both precisions sample the same positions), the
/// pixel position and direction in R.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn camera_ray<R: Real>(
    frame: &CameraFrame,
    seed: u64,
    width: u32,
    x: u32,
    y: u32,
    s: u32,
    aa: u32,
    pattern: SamplePattern,
) -> PathRay<R> {
    let key = SampleKey::camera(seed, y * width + x, s);
    let off = pattern.point(s, aa, key.uniform2(0));
    let dir = frame.direction_in(R::from_u32(x) + R::from_f32(off.x), R::from_u32(y) + R::from_f32(off.y)).normalize();
    let ray = Ray::up_to(R::V3::from_vec3(frame.eye), dir, R::INFINITY);
    PathRay { ray, key, kind: RayKind::Camera, depth: 1, throughput: R::V3::ONE, split: R::ONE }
}

/// The directions and keys of 8 camera rays (their origin is the eye; throughput and split 1).
#[derive(Debug, Clone, Copy)]
pub struct CameraRays8 {
    pub dir: Vec3x8,
    pub keys: [SampleKey; 8],
}

/// [`camera_ray`] (in f32) for AA sample `s` of the 8 pixels `(xs[i], ys[i])` at once: the
/// keys and jitter per lane, the pixel position, direction and normalisation 8 lanes wide, in
/// the scalar code's operation order (IEEE +, −, ×, ÷ and √ round the same in every lane), so
/// each lane's direction has the bits of the scalar ray's (tested in tests/engine_equality.rs).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn camera_rays8(
    frame: &CameraFrame,
    seed: u64,
    width: u32,
    xs: &[u32; 8],
    ys: &[u32; 8],
    s: u32,
    aa: u32,
    pattern: SamplePattern,
) -> CameraRays8 {
    let keys: [SampleKey; 8] = std::array::from_fn(|i| SampleKey::camera(seed, ys[i] * width + xs[i], s));
    // The keys' numbers 8 at once (prefix_of, then uniform2_after of dimension 0), and the
    // sub-sample's cell of the pattern, which the 8 lanes share.
    let prefixes = SampleKey::prefix_of8(mix64(seed), keys.map(|k| k.pixel), s);
    let xi = SampleKey::uniform2x8_of(prefixes, keys.map(|k| k.path), 0);
    let (off_x, off_y) = pattern.points8([s % aa; 8], [s / aa; 8], aa, xi);
    let f = |a: &[u32; 8]| f32x8::from(a.map(|v| v as f32));
    let (px, py) = (f(xs) + off_x, f(ys) + off_y);
    // CameraFrame::direction_in, then glam's normalize: d · (1 / √((x·x + y·y) + z·z)).
    let (one, two) = (f32x8::splat(1.0), f32x8::splat(2.0));
    let sx = two * px / f32x8::splat(frame.width as f32) - one;
    let sy = one - two * py / f32x8::splat(frame.height as f32);
    let d = Vec3x8::splat(frame.forward) + Vec3x8::splat(frame.right).scale(sx) + Vec3x8::splat(frame.up).scale(sy);
    let dir = d.scale(one / d.dot(d).sqrt());
    CameraRays8 { dir, keys }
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
    fn reflect(&mut self, prims: &PrimitiveSet<R>, refl: &Reflection<R>, stats: &mut TraceStats)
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
pub fn self_hit<R: Real>(prims: &PrimitiveSet<R>, prim: u32, ray: &Ray<R>, p: R::V3) -> bool {
    let reach = R::from_f32(SELF_HIT_STEPS) * (ray.origin - p).length();
    let near = Ray { tmax: ray.tmax.min(reach), ..*ray };
    prims.intersect(prim, &near).is_some()
}

/// Shades the result of tracing `pr`: `hit` is its closest hit, or None when it escaped. The
/// same code in f32 (both engines) and f64 (the scalar reference in double precision); the
/// scene's f32 colours and the f32 samples convert exactly.
#[inline]
pub fn shade<R: Real, S: ShadeSink<R>>(
    scene: &Scene,
    prims: &PrimitiveSet<R>,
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
    let sp = surface_point(scene, prims, &hit, ray);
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
            count_self_hits_of: count_self_hits.then_some(hit.prim),
        };
        dl.sample(scene, prims, sink, stats);
    }

    spawn_secondaries(scene, prims, pr, &sp, m, c.reflectivity, above, hit.prim, sink, stats);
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
    prims: &PrimitiveSet<R>,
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
    if m.transmits() {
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

/// The reflected rays of a hit of `pr` at `sp` (material `m`, Kr' `reflectivity`), leaving
/// from `above` (the point offset along ng): the mirror ray or the glossy lobe, or None where
/// the material does not reflect or the lobe is cut off (its rays counted as cut).
#[inline]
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
    let n = m.gloss.grid_n();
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
        radius: m.gloss.radius,
        pattern: scene.settings.pattern,
        key: pr.key,
        throughput: t,
        split,
        depth: pr.depth + 1,
        count_self_hits_of: scene.settings.count_self_hits.then_some(prim),
    })
}
