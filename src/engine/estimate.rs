//! How many rays a render will trace, estimated before it runs, cheaply whatever the frame
//! costs: Knuth's estimator of the size of a tree ("Estimating the efficiency of backtrack
//! programs", 1975) on the tree of rays of each of a few thousand probe camera samples.
//!
//! A probe traces its camera ray, shades the hit as the engines do (`shading::shade`, the same code,
//! so the same cutoff, depth limit, gloss budget and light samples), counts the shadow rays and
//! children that hit asks for, then follows ONE child picked at random, weighted by the number
//! of children: the expected count of rays at each depth is then exactly the tree's. A probe
//! costs one ray per depth, not the tree's size, so the estimate of a frame that would never
//! finish takes as long as one of a frame that takes a second. The probes' camera samples are
//! stratified over the region's pixels and samples; the counts are scaled by the frame's
//! camera rays over the probes'. Everything is a pure function of the scene and options (the
//! random choices are hashed from the probe's index), so the estimate is the same every run.
//!
//! Its spread is reported with it: the standard error of the mean over the probes. Trees of
//! very unequal size (a few pixels whose paths branch far more than the rest) make it wide;
//! the accuracy on every scene in scenes/ is in docs/estimate.md.

use super::{PacketScene, RenderOptions};
use crate::film::{RayCounts, Region, TraceStats};
use crate::sampling::pixel::camera_ray;
use crate::scene::Scene;
use crate::shading::geometry::HitGeometry;
use crate::shading::shade::{PathRay, RayKind, ShadeSink, shade};
use crate::{Error, Result};
use glam::Vec3;
use octoray_intersect::accel::Aggregate;
use octoray_intersect::geometry::Ray;
use rayon::prelude::*;

/// Probe camera samples per estimate (fewer when the render has fewer camera rays).
pub const PROBES: u64 = 4096;

/// Probes per parallel chunk: the chunks are summed in order, so the sum does not depend on
/// the thread count.
const CHUNK: usize = 64;

/// The rays a render is expected to trace.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RayEstimate {
    /// Expected rays of each kind at each depth: index 0 is depth 1 (the camera rays and the
    /// shadow rays of their hits), index d the rays of depth d + 1 and their hits' shadow rays.
    pub by_depth: Vec<[f64; 5]>,
    /// The camera rays the render traces (exact).
    pub camera_rays: u64,
    /// Probe camera samples traced.
    pub probes: u64,
    /// Standard error of the estimated total, over the probes (0 when every camera ray is a
    /// probe whose tree has no branch).
    pub std_error: f64,
}

/// Index of each kind in [`RayEstimate::by_depth`]'s entries.
const CAMERA: usize = 0;
const SHADOW: usize = 1;
const REFLECTION: usize = 2;
const GLOSS: usize = 3;
const REFRACTION: usize = 4;

impl RayEstimate {
    /// The kinds' names, in the order of [`RayEstimate::by_depth`]'s entries.
    pub const KINDS: [&'static str; 5] = ["camera", "shadow", "reflection", "gloss", "refraction"];

    /// Expected rays of each kind (summed over depths), each as a whole number.
    pub fn counts(&self) -> RayCounts {
        let k = |i: usize| self.by_depth.iter().map(|d| d[i]).sum::<f64>().round() as u64;
        RayCounts {
            camera: k(CAMERA),
            shadow: k(SHADOW),
            reflection: k(REFLECTION),
            gloss: k(GLOSS),
            refraction: k(REFRACTION),
        }
    }

    /// Expected rays in all.
    pub fn total(&self) -> f64 {
        self.by_depth.iter().flatten().sum()
    }

    /// The relative standard error of [`total`](Self::total) (0 for an empty render).
    pub fn relative_error(&self) -> f64 {
        let t = self.total();
        if t > 0.0 { self.std_error / t } else { 0.0 }
    }

    /// "1.23e8 rays (± 2%: 1.1e6 camera, ...)", for messages.
    pub fn describe(&self) -> String {
        let c = self.counts();
        let kinds = [c.camera, c.shadow, c.reflection, c.gloss, c.refraction];
        let parts: Vec<String> = Self::KINDS
            .iter()
            .zip(kinds)
            .filter(|(_, v)| *v > 0)
            .map(|(n, v)| format!("{} {n}", short(v as f64)))
            .collect();
        format!(
            "{} rays (± {:.0}%: {})",
            short(self.total()),
            100.0 * self.relative_error(),
            if parts.is_empty() { "none".into() } else { parts.join(", ") }
        )
    }
}

/// A count in 3 significant digits: 950, 1.23e4, 4.5e12.
pub fn short(v: f64) -> String {
    if v < 1e4 { format!("{v:.0}") } else { format!("{v:.2e}") }
}

/// What one shading asks for: its shadow rays (counted, not traced) and its children.
#[derive(Default)]
struct ProbeSink {
    shadows: u64,
    children: Vec<PathRay>,
}

impl ShadeSink for ProbeSink {
    #[inline]
    fn add(&mut self, _c: Vec3) {}
    #[inline]
    fn shadow(&mut self, _ray: Ray, _c: Vec3) {
        self.shadows += 1;
    }
    #[inline]
    fn spawn(&mut self, child: PathRay) {
        self.children.push(child);
    }
}

/// SplitMix64: the probes' random numbers, a pure function of the probe's index.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) from `h`.
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

fn kind_index(k: RayKind) -> usize {
    match k {
        RayKind::Camera => CAMERA,
        RayKind::Reflection => REFLECTION,
        RayKind::Gloss => GLOSS,
        RayKind::Refraction => REFRACTION,
    }
}

/// One probe's walk from the camera ray `pr`: the expected rays per depth it stands for (per
/// camera sample), added into `out`.
fn walk<A: Aggregate>(
    scene: &Scene,
    prims: &impl HitGeometry,
    agg: &A,
    mut pr: PathRay,
    probe: u64,
    out: &mut Vec<[f64; 5]>,
) {
    let mut weight = 1.0f64;
    let mut stats = TraceStats::default();
    let mut sink = ProbeSink::default();
    for step in 0u64.. {
        let d = (pr.depth - 1) as usize;
        if out.len() <= d {
            out.resize(d + 1, [0.0; 5]);
        }
        out[d][kind_index(pr.kind)] += weight;
        let hit = agg.intersect(&pr.ray);
        sink.shadows = 0;
        sink.children.clear();
        shade(scene, prims, &pr, hit, 1.0, &mut sink, &mut stats);
        out[d][SHADOW] += weight * sink.shadows as f64;
        let n = sink.children.len();
        if n == 0 {
            return;
        }
        let pick = (unit(mix(probe ^ mix(step + 1))) * n as f64) as usize;
        pr = sink.children[pick.min(n - 1)];
        weight *= n as f64;
    }
}

/// The estimate for rendering `scene` with `opts`, on the geometry `built` holds (the same
/// scene, or a variant of it with other settings, materials or light samples: the geometry
/// must be `built`'s). Runs on the current rayon pool.
pub fn estimate_rays(built: &PacketScene, scene: &Scene, opts: &RenderOptions) -> RayEstimate {
    let geo = built.geometry();
    let frame = opts.frame(scene);
    let region = opts.region.unwrap_or(Region::full(frame.width, frame.height));
    let (aa, seed, pattern) = (scene.settings.aa, scene.settings.seed, scene.settings.pattern);
    let samples = opts.sample_range(aa);
    let (rw, pixels) = (region.width() as u64, region.width() as u64 * region.height() as u64);
    let camera_rays = pixels * samples.len() as u64;
    let probes = camera_rays.min(PROBES);
    if probes == 0 {
        return RayEstimate { by_depth: Vec::new(), camera_rays, probes, std_error: 0.0 };
    }
    // Probe i takes camera sample ⌊(i + u)·C/P⌋ of the C in (pixel, sample) order.
    let probe = |i: u64, out: &mut Vec<[f64; 5]>| {
        let c = (((i as f64 + unit(mix(i))) * camera_rays as f64 / probes as f64) as u64).min(camera_rays - 1);
        let (p, s) = (c / samples.len() as u64, samples.start + (c % samples.len() as u64) as u32);
        let (x, y) = (region.x0 + (p % rw) as u32, region.y0 + (p / rw) as u32);
        let (ray, key) = camera_ray::<f32>(&frame, seed, frame.width, x, y, s, aa, pattern);
        walk(scene, geo, geo, PathRay::camera(ray, key), i, out);
    };
    let chunks: Vec<(Vec<[f64; 5]>, Vec<f64>)> = (0..probes.div_ceil(CHUNK as u64))
        .into_par_iter()
        .map(|c| {
            let (mut sum, mut totals) = (Vec::new(), Vec::with_capacity(CHUNK));
            for i in c * CHUNK as u64..((c + 1) * CHUNK as u64).min(probes) {
                let mut one = Vec::new();
                probe(i, &mut one);
                totals.push(one.iter().flatten().sum());
                add_into(&mut sum, &one);
            }
            (sum, totals)
        })
        .collect();
    let (mut sum, mut totals) = (Vec::new(), Vec::with_capacity(probes as usize));
    for (s, t) in &chunks {
        add_into(&mut sum, s);
        totals.extend_from_slice(t);
    }
    let scale = camera_rays as f64 / probes as f64;
    let by_depth = sum.iter().map(|d| d.map(|v| v * scale)).collect();
    RayEstimate { by_depth, camera_rays, probes, std_error: camera_rays as f64 * std_error_of_mean(&totals) }
}

/// Adds `b` into `a`, depth by depth.
fn add_into(a: &mut Vec<[f64; 5]>, b: &[[f64; 5]]) {
    if a.len() < b.len() {
        a.resize(b.len(), [0.0; 5]);
    }
    for (x, y) in a.iter_mut().zip(b) {
        for k in 0..5 {
            x[k] += y[k];
        }
    }
}

/// The standard error of the mean of `v` (0 for fewer than two values).
fn std_error_of_mean(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    if v.len() < 2 {
        return 0.0;
    }
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (var / n).sqrt()
}

/// [`estimate_rays`] for `scene` alone: builds its geometry first (on the current pool).
pub fn estimate_scene(scene: &Scene, opts: &RenderOptions) -> RayEstimate {
    let built = PacketScene::build(scene, opts.triangle_test);
    estimate_rays(&built, scene, opts)
}

impl std::ops::AddAssign<&RayEstimate> for RayEstimate {
    /// The estimate of two renders together (their errors independent).
    fn add_assign(&mut self, o: &RayEstimate) {
        add_into(&mut self.by_depth, &o.by_depth);
        self.camera_rays += o.camera_rays;
        self.probes += o.probes;
        self.std_error = self.std_error.hypot(o.std_error);
    }
}

/// Refuses `what` (e.g. "this render") when `estimate` passes `max_rays` (`--max-rays`), with
/// the estimate and the flag value that would let it run.
pub fn check_max_rays(what: &str, estimate: &RayEstimate, max_rays: f64) -> Result<()> {
    let total = estimate.total();
    if total <= max_rays {
        return Ok(());
    }
    // Room for the estimate's spread: twice its standard error, rounded up to 2 digits.
    let enough = (total + 2.0 * estimate.std_error) * 1.01;
    Err(Error::msg(format!(
        "{what} is estimated at {}, more than --max-rays {} allows; lower the samples (--aa, \
         --light-samples, --gloss-samples, --gloss-budget), --max-depth or the size, or pass \
         --max-rays {} (or inf) to run it anyway",
        estimate.describe(),
        short(max_rays),
        round_up(enough)
    )))
}

/// `v` rounded up to two significant digits, as a flag value: 3.2e12.
fn round_up(v: f64) -> String {
    if !v.is_finite() || v <= 0.0 {
        return "inf".into();
    }
    let mut e = v.log10().floor() as i32 - 1;
    let mut m = (v / 10f64.powi(e)).ceil();
    if m >= 100.0 {
        (m, e) = (10.0, e + 1);
    }
    format!("{}e{}", m / 10.0, e + 1)
}

#[cfg(test)]
mod tests {
    use super::{round_up, short};

    #[test]
    fn rounds_up_to_two_digits() {
        assert_eq!(round_up(3.14e12), "3.2e12");
        assert_eq!(round_up(1.0e10), "1e10");
        assert_eq!(round_up(9.91e3), "1e4");
        assert_eq!(short(950.0), "950");
        assert_eq!(short(12345.0), "1.23e4");
    }
}
