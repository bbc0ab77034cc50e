//! How many rays a render will trace, estimated before it runs, cheaply whatever the frame
//! costs: Knuth's estimator of the size of a tree ("Estimating the efficiency of backtrack
//! programs", 1975), generalised to a population of paths, on the tree of rays of each of a
//! few thousand probe camera samples.
//!
//! A probe traces its camera ray, shades the hit as the engines do (`shading::shade`, the same
//! code, so the same cutoff, depth limit, gloss budget and light samples), counts the shadow
//! rays and children that hit asks for, and goes on down the children, depth by depth: every
//! one while there are at most [`POPULATION`] a depth, else that many resampled by their
//! weight and throughput and reweighted (`resample`), so the expected count of rays at each
//! depth is exactly the tree's. The probes' camera samples are stratified over the region's
//! pixels and samples; the counts are scaled by the frame's camera rays over the probes'. All
//! of it stops within a fixed budget of work ([`WORK_BUDGET`]), after which the estimate says
//! how far it got (and where a probe was cut short, that its counts are a lower bound).
//! Everything is a pure function of the scene and options (the random choices are hashed
//! from the probe's index), so the estimate is the same every run.
//!
//! Its spread is reported with it: the standard error of the mean over the probes. Trees of
//! very unequal size (a few pixels whose paths branch far more than the rest) make it wide;
//! the accuracy on every scene in scenes/ is in docs/estimate.md.

use super::motion::AtTime;
use super::{PacketScene, RenderOptions};
use crate::film::{RayCounts, Region, TraceStats};
use crate::sampling::pixel::camera_ray;
use crate::sampling::time::sample_time;
use crate::scene::Scene;
use crate::shading::geometry::HitGeometry;
use crate::shading::shade::{PathRay, RayKind, ShadeSink, shade};
use crate::{Error, Result};
use glam::Vec3;
use octoray_intersect::accel::Aggregate;
use octoray_intersect::geometry::Ray;
use rayon::prelude::*;

/// Probe camera samples per estimate (fewer when the render has fewer camera rays, or where
/// the budget stops it first).
pub const PROBES: u64 = 4096;

/// Probes per parallel chunk: the chunks are summed in order, so the sum does not depend on
/// the thread count.
const CHUNK: usize = 16;

/// The rays a render is expected to trace.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RayEstimate {
    /// Expected rays of each kind at each depth: index 0 is depth 1 (the camera rays and the
    /// shadow rays of their hits), index d the rays of depth d + 1 and their hits' shadow rays.
    pub by_depth: Vec<[f64; KINDS]>,
    /// The camera rays the render traces (exact).
    pub camera_rays: u64,
    /// Probe paths walked (fewer than [`planned`](Self::planned) where the estimate stopped
    /// at its work budget, [`WORK_BUDGET`]).
    pub probes: u64,
    /// Probe paths the estimate would walk within its budget.
    pub planned: u64,
    /// Probe paths cut short at their share of the budget: where there are any, the counts are
    /// a lower bound (the rays those paths would have gone on to trace are missing).
    pub cut: u64,
    /// The probes' work: rays traced, and shadow rays and children asked for (at most twice
    /// [`WORK_BUDGET`]).
    pub work: u64,
    /// Standard error of the estimated total, over the probes (0 when every probe's tree has
    /// no branch).
    pub std_error: f64,
}

/// Index of each kind in [`RayEstimate::by_depth`]'s entries.
const CAMERA: usize = 0;
const SHADOW: usize = 1;
const REFLECTION: usize = 2;
const GLOSS: usize = 3;
const REFRACTION: usize = 4;
const TRANSLUCENCY: usize = 5;
/// The kinds of ray counted.
const KINDS: usize = 6;

impl RayEstimate {
    /// The kinds' names, in the order of [`RayEstimate::by_depth`]'s entries.
    pub const KINDS: [&'static str; KINDS] = ["camera", "shadow", "reflection", "gloss", "refraction", "translucency"];

    /// Expected rays of each kind (summed over depths), each as a whole number.
    pub fn counts(&self) -> RayCounts {
        let k = |i: usize| self.by_depth.iter().map(|d| d[i]).sum::<f64>().round() as u64;
        RayCounts {
            camera: k(CAMERA),
            shadow: k(SHADOW),
            reflection: k(REFLECTION),
            gloss: k(GLOSS),
            refraction: k(REFRACTION),
            translucency: k(TRANSLUCENCY),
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

    /// Whether the counts are a lower bound: probe paths were cut short at the budget.
    pub fn is_lower_bound(&self) -> bool {
        self.cut > 0
    }

    /// "4096 probe paths", or where the budget stopped it, how far it got: "1200 of 4096 probe
    /// paths (the estimate's work budget stopped it; 3 paths cut short)".
    pub fn probes_text(&self) -> String {
        let cut = match self.cut {
            0 => String::new(),
            1 => "; 1 path cut short".into(),
            n => format!("; {n} paths cut short"),
        };
        if self.probes < self.planned || self.cut > 0 {
            format!(
                "{} of {} probe paths (the estimate's work budget of {} ray steps stopped it{cut})",
                self.probes,
                self.planned,
                short(WORK_BUDGET as f64)
            )
        } else {
            format!("{} probe paths", self.probes)
        }
    }

    /// "1.23e8 rays (± 2%: 1.1e6 camera, ...)", or for a lower bound "at least 4.1e8 rays
    /// (3072 camera, ...)", for messages.
    pub fn describe(&self) -> String {
        let c = self.counts();
        let kinds = [c.camera, c.shadow, c.reflection, c.gloss, c.refraction, c.translucency];
        let parts: Vec<String> = Self::KINDS
            .iter()
            .zip(kinds)
            .filter(|(_, v)| *v > 0)
            .map(|(n, v)| format!("{} {n}", short(v as f64)))
            .collect();
        let parts = if parts.is_empty() { "none".into() } else { parts.join(", ") };
        if self.is_lower_bound() {
            return format!("at least {} rays ({parts})", short(self.total()));
        }
        format!("{} rays (± {:.0}%: {parts})", short(self.total()), 100.0 * self.relative_error())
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
        RayKind::Translucency => TRANSLUCENCY,
    }
}

/// The share of a candidate's resampling score that does not depend on its throughput
/// (defensive importance sampling: no candidate's chance falls far below the others').
const UNIFORM_SHARE: f64 = 0.1;

/// Paths a probe follows at each depth. Knuth's estimator is 1: one path, one child picked at
/// every hit, its weight multiplied by the children's number; a tree that branches (glass: a
/// reflection and a refraction at every hit) then makes a few paths stand for subtrees far
/// larger than the rest. With more, every branch is followed until there are this many, and
/// beyond that the children are resampled to this many (`resample`): the weights stay
/// within a small multiple of each other instead of multiplying along a path.
pub const POPULATION: usize = 16;

/// The throughput a child carries: its coefficients without the gloss splits (what the
/// cutoff compares, and what the size of the tree below it grows with); 0 where unusable.
fn mass(c: &PathRay) -> f64 {
    let m = (c.throughput * (1.0 / c.split)).max_element() as f64;
    if m.is_finite() && m > 0.0 { m } else { 0.0 }
}

/// Keeps [`POPULATION`] of the weighted children `cand` (more than that many), in place: each
/// with a chance π proportional to its score (its weight times its throughput, mixed with a
/// uniform share), at most 1, the chances summing to the population; a kept one is reweighted
/// by 1/π, so each child's expected weight stays what it was (systematic sampling from the
/// one offset `u` in [0, 1)).
fn resample(cand: &mut Vec<(PathRay, f64)>, u: f64) {
    let masses: Vec<f64> = cand.iter().map(|(c, _)| mass(c)).collect();
    let mean = masses.iter().sum::<f64>() / cand.len() as f64;
    let useful = mean > 0.0 && mean.is_finite();
    let score: Vec<f64> = cand
        .iter()
        .zip(&masses)
        .map(|((_, w), m)| w * if useful { UNIFORM_SHARE * mean + (1.0 - UNIFORM_SHARE) * m } else { 1.0 })
        .collect();
    // Chances min(1, c·score), c such that they sum to the population: candidates whose
    // chance reaches 1 are kept for sure, and the others share what is left.
    let mut sure = vec![false; cand.len()];
    let mut scale = 0.0;
    for _ in 0..=POPULATION {
        let kept = sure.iter().filter(|&&f| f).count();
        let rest: f64 = score.iter().zip(&sure).filter(|(_, f)| !**f).map(|(s, _)| s).sum();
        scale = if rest > 0.0 { (POPULATION - kept) as f64 / rest } else { 0.0 };
        let mut more = false;
        for (f, s) in sure.iter_mut().zip(&score) {
            if !*f && s * scale >= 1.0 {
                (*f, more) = (true, true);
            }
        }
        if !more {
            break;
        }
    }
    let mut kept = Vec::with_capacity(POPULATION + 1);
    let (mut next, mut acc) = (u, 0.0);
    for (((c, w), s), sure) in cand.iter().zip(&score).zip(&sure) {
        if *sure {
            kept.push((*c, *w));
            continue;
        }
        let pi = s * scale;
        acc += pi;
        if acc > next {
            next += 1.0;
            kept.push((*c, w / pi));
        }
    }
    *cand = kept;
}

/// Work (rays traced, and shadow rays and children asked for, each about the cost of a ray's
/// set-up) after which the estimate walks no more probes. The probes are walked in rounds of
/// 64 (`ROUND`), each probe within its share of the budget (`PROBE_WORK`), and the budget is
/// looked at between rounds: all of them take at most twice it, a few tenths of a second on
/// one core where a frame's rays are many per camera sample (a sphere light of 64×64 samples
/// seen 64 bounces deep); an ordinary frame's 4096 probes take a few thousandths of it.
pub const WORK_BUDGET: u64 = 1 << 22;

/// Probes walked between two looks at the budget: a fixed number (not one per thread), so
/// where the estimate stops does not depend on the thread count.
const ROUND: u64 = 64;

/// Work one probe may take: a round's share of the budget, so that a round takes at most the
/// budget.
const PROBE_WORK: u64 = WORK_BUDGET / ROUND;

/// One probe's walk: its work, and whether it was cut short at [`PROBE_WORK`].
struct Walk {
    work: u64,
    cut: bool,
}

/// The most work one shading can ask for in `scene`: the ray, every light's N×N shadow rays
/// and the largest glossy lobe's N×N children (with a mirror's and a refraction's).
fn step_bound(scene: &Scene) -> u64 {
    let shadows: u64 = scene.lights.iter().map(|l| (l.grid_n() as u64).pow(2)).sum();
    let lobe = |g: &crate::scene::Gloss| (g.grid_n() as u64).pow(2);
    // A hit spawns a reflection lobe (or mirror ray) and a transmission lobe (or refracted ray).
    let lobes = scene.materials.iter().map(|m| lobe(&m.gloss) + lobe(&m.translucency)).max().unwrap_or(2);
    1 + shadows + lobes + 2
}

/// One probe's walk from the camera ray `pr`, depth by depth with at most [`POPULATION`]
/// paths a depth: the expected rays per depth it stands for (per camera sample), added into
/// `out`. It stops before a shading that could take it past [`PROBE_WORK`] (`step_work` bounds
/// one shading's work).
fn walk<A: Aggregate>(
    scene: &Scene,
    prims: &impl HitGeometry,
    agg: &A,
    pr: PathRay,
    (probe, step_work): (u64, u64),
    out: &mut Vec<[f64; KINDS]>,
) -> Walk {
    let mut stats = TraceStats::default();
    let mut sink = ProbeSink::default();
    let mut work = 0u64;
    let (mut paths, mut children) = (vec![(pr, 1.0f64)], Vec::new());
    for level in 1u64.. {
        for &(pr, weight) in &paths {
            let d = (pr.depth - 1) as usize;
            if out.len() <= d {
                out.resize(d + 1, [0.0; KINDS]);
            }
            out[d][kind_index(pr.kind)] += weight;
            if work + step_work > PROBE_WORK {
                return Walk { work: work + 1, cut: true };
            }
            let hit = agg.intersect(&pr.ray);
            sink.shadows = 0;
            sink.children.clear();
            shade(scene, prims, &pr, hit, 1.0, &mut sink, &mut stats);
            out[d][SHADOW] += weight * sink.shadows as f64;
            work += 1 + sink.shadows + sink.children.len() as u64;
            children.extend(sink.children.iter().map(|&c| (c, weight)));
        }
        if children.is_empty() {
            break;
        }
        if children.len() > POPULATION {
            resample(&mut children, unit(mix(probe ^ mix(level))));
        }
        std::mem::swap(&mut paths, &mut children);
        children.clear();
    }
    Walk { work, cut: false }
}

/// A stride coprime to `n` near n/φ: positions 0, 1, 2, ... times it (mod n) visit every probe
/// once, and any run of them from the start is spread over the whole frame (so an estimate
/// stopped at its budget still sees all of it).
fn spread_stride(n: u64) -> u64 {
    fn gcd(a: u64, b: u64) -> u64 {
        if b == 0 { a } else { gcd(b, a % b) }
    }
    let mut s = ((n as f64 * 0.618_033_988_749_895) as u64).max(1);
    while gcd(s, n) != 1 {
        s += 1;
    }
    s
}

/// What the probes of one chunk give: their summed counts, each one's total, their work and
/// how many were cut short.
struct ChunkOut {
    sum: Vec<[f64; KINDS]>,
    totals: Vec<f64>,
    work: u64,
    cut: u64,
}

/// The estimate for rendering `scene` with `opts`, on the geometry `built` holds (the same
/// scene, or a variant of it with other settings, materials or light samples: the geometry
/// must be `built`'s). Runs on the current rayon pool, within [`WORK_BUDGET`]: the probes are
/// walked in rounds spread over the frame, and the estimate stops after the round that
/// reaches the budget (its counts then come from the probes walked, as [`RayEstimate::probes`]
/// says; a probe cut short makes them a lower bound).
pub fn estimate_rays(built: &PacketScene, scene: &Scene, opts: &RenderOptions) -> RayEstimate {
    let geo = built.geometry();
    let frame = opts.frame(scene);
    let region = opts.region.unwrap_or(Region::full(frame.width, frame.height));
    let (aa, seed, pattern) = (scene.settings.aa, scene.settings.seed, scene.settings.pattern);
    let samples = opts.sample_range(aa);
    let (rw, pixels) = (region.width() as u64, region.width() as u64 * region.height() as u64);
    let camera_rays = pixels * samples.len() as u64;
    let planned = camera_rays.min(PROBES);
    let empty = RayEstimate { by_depth: Vec::new(), camera_rays, probes: 0, planned, cut: 0, work: 0, std_error: 0.0 };
    if planned == 0 {
        return empty;
    }
    let step_work = step_bound(scene);
    // Probe i takes camera sample ⌊(i + u)·C/P⌋ of the C in (pixel, sample) order.
    let probe = |i: u64, out: &mut Vec<[f64; KINDS]>| {
        let c = (((i as f64 + unit(mix(i))) * camera_rays as f64 / planned as f64) as u64).min(camera_rays - 1);
        let (p, s) = (c / samples.len() as u64, samples.start + (c % samples.len() as u64) as u32);
        let (x, y) = (region.x0 + (p % rw) as u32, region.y0 + (p / rw) as u32);
        let (ray, key) = camera_ray::<f32>(&frame, seed, frame.width, x, y, s, aa, pattern);
        let pr = PathRay::camera(ray, key);
        match geo.moving() {
            None => walk(scene, geo, geo, pr, (i, step_work), out),
            // The probe's path sees the scene at its camera sample's time, as the render's does.
            Some(moving) => {
                let time = sample_time(&scene.motion.shutter, key, aa, pattern);
                let at = AtTime { agg: geo, geo, moving: &moving, time };
                walk(scene, &at, &at, pr, (i, step_work), out)
            }
        }
    };
    let stride = spread_stride(planned);
    let chunk = |c: u64, end: u64| {
        let mut o = ChunkOut { sum: Vec::new(), totals: Vec::with_capacity(CHUNK), work: 0, cut: 0 };
        for j in c * CHUNK as u64..((c + 1) * CHUNK as u64).min(end) {
            let mut one = Vec::new();
            let w = probe(j * stride % planned, &mut one);
            o.totals.push(one.iter().flatten().sum());
            add_into(&mut o.sum, &one);
            (o.work, o.cut) = (o.work + w.work, o.cut + w.cut as u64);
        }
        o
    };
    let (mut sum, mut totals) = (Vec::new(), Vec::with_capacity(planned as usize));
    let (mut done, mut work, mut cut) = (0u64, 0u64, 0u64);
    while done < planned && work < WORK_BUDGET {
        let end = (done + ROUND).min(planned);
        let chunks: Vec<ChunkOut> =
            (done / CHUNK as u64..end.div_ceil(CHUNK as u64)).into_par_iter().map(|c| chunk(c, end)).collect();
        for o in &chunks {
            add_into(&mut sum, &o.sum);
            totals.extend_from_slice(&o.totals);
            (work, cut) = (work + o.work, cut + o.cut);
        }
        done = end;
    }
    let scale = camera_rays as f64 / done as f64;
    let by_depth = sum.iter().map(|d| d.map(|v| v * scale)).collect();
    let std_error = camera_rays as f64 * std_error_of_mean(&totals);
    RayEstimate { by_depth, probes: done, cut, work, std_error, ..empty }
}

/// Adds `b` into `a`, depth by depth.
fn add_into(a: &mut Vec<[f64; KINDS]>, b: &[[f64; KINDS]]) {
    if a.len() < b.len() {
        a.resize(b.len(), [0.0; KINDS]);
    }
    for (x, y) in a.iter_mut().zip(b) {
        for k in 0..KINDS {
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
        self.planned += o.planned;
        self.cut += o.cut;
        self.work += o.work;
        self.std_error = self.std_error.hypot(o.std_error);
    }
}

/// Refuses `what` (e.g. "this render") when `estimate` passes `max_rays` (`--max-rays`), with
/// the estimate and the flag value that would let it run; and, unless `max_rays` is infinite,
/// when the estimate is only a lower bound (its probes were cut short at its budget): the
/// render's cost is then unknown beyond it.
pub fn check_max_rays(what: &str, estimate: &RayEstimate, max_rays: f64) -> Result<()> {
    let total = estimate.total();
    const LOWER: &str = "lower the samples (--aa, --light-samples, --gloss-samples, --gloss-budget), --max-depth or \
                         the size";
    if estimate.is_lower_bound() && max_rays < f64::INFINITY {
        let beyond = if total > max_rays { "" } else { "and perhaps " };
        return Err(Error::msg(format!(
            "{what} traces {}, {beyond}more than --max-rays {} allows: its estimate stopped at the work budget of \
             {} ray steps after {} of {} probe paths, {} of them cut short, whose rays further down are not counted; \
             {LOWER}, or pass --max-rays inf to run it anyway",
            estimate.describe(),
            short(max_rays),
            short(WORK_BUDGET as f64),
            estimate.probes,
            estimate.planned,
            estimate.cut
        )));
    }
    if total <= max_rays {
        return Ok(());
    }
    // Room for the estimate's spread: twice its standard error, rounded up to 2 digits.
    let enough = (total + 2.0 * estimate.std_error) * 1.01;
    Err(Error::msg(format!(
        "{what} is estimated at {}, more than --max-rays {} allows; {LOWER}, or pass --max-rays {} (or inf) to run \
         it anyway",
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
