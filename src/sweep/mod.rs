//! Accuracy against time: render a scene at a ladder of sample counts for one effect (pixel AA,
//! sphere-light samples, gloss samples, lens samples or translucency samples), and measure each
//! render's time, rays and error against a high-sample reference of the same scene.
//!
//! Error: RMSE over all channels of the image clamped to [0, 1] (what an 8-bit output shows),
//! and PSNR = −10·log10(MSE) for a peak of 1. Both are measured over the whole image and over
//! the **effect region**: the pixels where the reference and the 1-sample render of the same
//! scene differ by more than one 8-bit level (1/255) in some channel. For light samples that
//! is the penumbra (a 1-sample sphere light is a point light at its centre), for gloss the
//! blurred reflections, for translucency the blurred refractions, for AA the edges and
//! sub-pixel detail. The lens's samples are the pixel's (each AA sample has its own lens
//! stratum), so its 1-sample render is the pinhole's, and its region is instead the defocused
//! pixels: where the reference differs from the same reference through a pinhole. Everywhere
//! else every setting gives the reference's value, so the whole-image error mostly measures
//! how big the region is.
//!
//! The reference always uses the jittered grid (whatever pattern the rows use): it is the
//! converged image all patterns should reach. Convergence rates are least-squares slopes of
//! log(RMSE) against log(samples) ([`fit_slope`]).

pub mod plot;
pub mod target;

pub use target::{SampleChoice, TargetConfig, choose_samples};

use crate::engine::estimate::short;
use crate::engine::{Engine, PacketScene, RayEstimate, RenderOptions, estimate_rays, render, with_threads};
use crate::film::{Framebuffer, RayCounts, StageTimes};
use crate::sampling::SamplePattern;
use crate::scene::{Lens, Light, Scene, Shutter};
use crate::{Error, Result};

/// The effect whose sample count a sweep varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vary {
    /// N×N samples per pixel.
    Aa,
    /// N×N samples of every sphere light.
    Light,
    /// N×N rays of every glossy material.
    Gloss,
    /// N×N lens samples: the pixel's N×N samples (the AA grid), each with its own lens stratum.
    Lens,
    /// N×N rays of every translucent material (glossy transmission).
    Transmission,
    /// N² shutter times: the pixel's N×N samples (the AA grid), each with its own shutter
    /// stratum (motion blur).
    Time,
}

impl Vary {
    pub fn name(self) -> &'static str {
        match self {
            Vary::Aa => "aa",
            Vary::Light => "light",
            Vary::Gloss => "gloss",
            Vary::Lens => "lens",
            Vary::Transmission => "transmission",
            Vary::Time => "time",
        }
    }

    pub fn parse(s: &str) -> Result<Vary> {
        match s {
            "aa" => Ok(Vary::Aa),
            "light" => Ok(Vary::Light),
            "gloss" => Ok(Vary::Gloss),
            "lens" => Ok(Vary::Lens),
            "transmission" => Ok(Vary::Transmission),
            "time" => Ok(Vary::Time),
            _ => Err(Error::msg(format!(
                "--vary `{s}`: expected `aa`, `light`, `gloss`, `lens`, `transmission` or `time`"
            ))),
        }
    }

    /// Sets the sample count N of this effect in `scene`.
    pub fn apply(self, scene: &mut Scene, n: u32) {
        match self {
            Vary::Aa | Vary::Lens | Vary::Time => scene.settings.aa = n,
            Vary::Light => {
                for l in &mut scene.lights {
                    if let Light::Sphere { samples, .. } = l {
                        *samples = n;
                    }
                }
            }
            Vary::Gloss => {
                for m in &mut scene.materials {
                    m.gloss.samples = n;
                }
            }
            Vary::Transmission => {
                for m in &mut scene.materials {
                    m.translucency.samples = n;
                }
            }
        }
    }

    /// Whether changing this effect's samples can change the image of `scene`.
    pub fn applies_to(self, scene: &Scene) -> bool {
        let used = scene.used_materials();
        match self {
            Vary::Aa => true,
            Vary::Light => scene.lights.iter().any(
                |l| matches!(l, Light::Sphere { radius, color, .. } if *radius > 0.0 && color.max_element() > 0.0),
            ),
            Vary::Gloss => scene.materials.iter().zip(&used).any(|(m, u)| *u && m.reflects() && m.gloss.radius > 0.0),
            Vary::Lens => scene.camera.lens.is_thin_lens(),
            Vary::Time => scene.motion.blurs(),
            Vary::Transmission => {
                scene.materials.iter().zip(&used).any(|(m, u)| *u && m.transmits() && m.translucency.radius > 0.0)
            }
        }
    }
}

/// Parses a comma-separated list of sample counts N (1 to 64), e.g. `1,2,3,4,6,8`.
pub fn parse_values(s: &str) -> Result<Vec<u32>> {
    let bad =
        |what: &str| Error::msg(format!("--values `{s}`: {what}; expected whole numbers from 1 to 64, e.g. 1,2,4,8"));
    let items: Vec<&str> = s.split(',').map(str::trim).filter(|x| !x.is_empty()).collect();
    if items.is_empty() {
        return Err(bad("no values"));
    }
    let mut v = Vec::new();
    for it in items {
        match it.parse::<u32>() {
            Ok(n) if (1..=64).contains(&n) => v.push(n),
            Ok(n) => return Err(bad(&format!("{n} is out of range"))),
            Err(_) => return Err(bad(&format!("`{it}` is not a whole number"))),
        }
    }
    v.sort_unstable();
    v.dedup();
    Ok(v)
}

/// Error of an image against a reference, over all pixels or a mask.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ErrorStats {
    pub rmse: f64,
    /// −10·log10(MSE), peak 1; infinite when equal; NaN over an empty mask.
    pub psnr: f64,
}

/// RMSE and PSNR of `img` against `reference`, channels clamped to [0, 1], over the pixels
/// where `mask` is true (all when None).
pub fn error(img: &Framebuffer, reference: &Framebuffer, mask: Option<&[bool]>) -> ErrorStats {
    let (mut sq, mut n) = (0.0f64, 0usize);
    for (i, (p, q)) in img.pixels.iter().zip(&reference.pixels).enumerate() {
        if mask.is_some_and(|m| !m[i]) {
            continue;
        }
        let d = p.clamp(glam::Vec3::ZERO, glam::Vec3::ONE) - q.clamp(glam::Vec3::ZERO, glam::Vec3::ONE);
        sq += d.as_dvec3().length_squared();
        n += 3;
    }
    if n == 0 {
        return ErrorStats { rmse: f64::NAN, psnr: f64::NAN };
    }
    let mse = sq / n as f64;
    ErrorStats { rmse: mse.sqrt(), psnr: if mse > 0.0 { -10.0 * mse.log10() } else { f64::INFINITY } }
}

/// Banding: the RMSE, over the pixels of `mask`, of the error image `img − reference` after a
/// 5×5 box filter. Noise (independent per pixel) averages out under the filter, by about 1/5 for
/// white noise; structured error (bands, a shifted shadow edge) survives it. So the ratio of
/// this to the plain region RMSE is near 0.2 for a noisy estimator and near 1 for banding.
pub fn lowpass_error(img: &Framebuffer, reference: &Framebuffer, mask: &[bool]) -> f64 {
    let (w, h) = (img.width as i64, img.height as i64);
    let clamp = |v: glam::Vec3| v.clamp(glam::Vec3::ZERO, glam::Vec3::ONE).as_dvec3();
    let diff: Vec<glam::DVec3> = img.pixels.iter().zip(&reference.pixels).map(|(p, q)| clamp(*p) - clamp(*q)).collect();
    let (mut sq, mut n) = (0.0f64, 0usize);
    for y in 0..h {
        for x in 0..w {
            if !mask[(y * w + x) as usize] {
                continue;
            }
            let (mut sum, mut k) = (glam::DVec3::ZERO, 0.0);
            for yy in (y - 2).max(0)..=(y + 2).min(h - 1) {
                for xx in (x - 2).max(0)..=(x + 2).min(w - 1) {
                    sum += diff[(yy * w + xx) as usize];
                    k += 1.0;
                }
            }
            sq += (sum / k).length_squared();
            n += 3;
        }
    }
    if n == 0 { f64::NAN } else { (sq / n as f64).sqrt() }
}

/// The effect region: pixels where `reference` and `one` (the 1-sample render) differ by more
/// than 1/255 in some channel after clamping to [0, 1].
pub fn effect_region(reference: &Framebuffer, one: &Framebuffer) -> Vec<bool> {
    reference
        .pixels
        .iter()
        .zip(&one.pixels)
        .map(|(a, b)| {
            let d = a.clamp(glam::Vec3::ZERO, glam::Vec3::ONE) - b.clamp(glam::Vec3::ZERO, glam::Vec3::ONE);
            d.abs().max_element() > 1.0 / 255.0
        })
        .collect()
}

/// A slope for people: `-0.52`, or why there is none (fewer than two values of N above 1).
pub fn slope_text(slope: f64) -> String {
    if slope.is_finite() { format!("{slope:.2}") } else { "n/a: needs two values of N above 1".into() }
}

/// Least-squares slope of log(y) against log(x) over the points with x, y > 0 and finite;
/// NaN with fewer than two.
pub fn fit_slope(points: &[(f64, f64)]) -> f64 {
    let p: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if p.len() < 2 {
        return f64::NAN;
    }
    let n = p.len() as f64;
    let (mx, my) = (p.iter().map(|q| q.0).sum::<f64>() / n, p.iter().map(|q| q.1).sum::<f64>() / n);
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    if sxx > 0.0 { sxy / sxx } else { f64::NAN }
}

#[derive(Debug, Clone)]
pub struct SweepConfig {
    pub vary: Vary,
    pub values: Vec<u32>,
    /// N of the reference render (jittered).
    pub reference: u32,
    pub patterns: Vec<SamplePattern>,
    /// Renders per setting; the shortest time is kept (the image is the same every time).
    pub repeat: u32,
    pub threads: Option<usize>,
    pub engine: Engine,
    /// Refuse the sweep when its renders are estimated at more rays than this in all.
    pub max_rays: f64,
}

/// One rendered setting.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SweepRow {
    pub pattern: SamplePattern,
    /// N of the N×N grid.
    pub value: u32,
    /// N², the samples per pixel, light or gloss lobe.
    pub samples: u32,
    /// Shortest of the repeats: BVH build + render, in process.
    pub seconds: f64,
    pub rays: RayCounts,
    pub stages: StageTimes,
    pub image: ErrorStats,
    pub region: ErrorStats,
    /// [`lowpass_error`] over the effect region: the structured (banding) part of the error.
    pub region_lowpass_rmse: f64,
}

#[derive(Debug, Clone)]
pub struct Sweep {
    pub rows: Vec<SweepRow>,
    pub reference_seconds: f64,
    pub region_pixels: usize,
    pub pixels: usize,
    /// The rendered images, in the order of `rows`.
    pub images: Vec<Framebuffer>,
    pub reference: Framebuffer,
    pub region: Vec<bool>,
}

/// Renders `scene` once per repeat with `opts`; returns the image, the shortest build + render
/// seconds, rays and stage times.
pub(crate) fn render_once_with(
    scene: &Scene,
    opts: &RenderOptions,
    repeat: u32,
) -> Result<(Framebuffer, f64, RayCounts, StageTimes)> {
    let mut best: Option<(Framebuffer, f64, RayCounts, StageTimes)> = None;
    for _ in 0..repeat.max(1) {
        let out = render(scene, opts, &|_| {})?;
        let secs = out.stats.build_seconds + out.stats.render_seconds;
        if best.as_ref().is_none_or(|b| secs < b.1) {
            best = Some((out.image, secs, out.stats.trace.rays, out.stats.stages));
        }
    }
    Ok(best.expect("at least one render"))
}

fn render_once(scene: &Scene, cfg: &SweepConfig) -> Result<(Framebuffer, f64, RayCounts, StageTimes)> {
    let opts = RenderOptions { threads: cfg.threads, engine: cfg.engine, ..Default::default() };
    render_once_with(scene, &opts, cfg.repeat)
}

/// Each render's estimated rays (the reference, the 1-sample render, then the rows in order),
/// on one build of the scene; refused as a whole past `cfg.max_rays`.
fn estimates(scene: &Scene, cfg: &SweepConfig, at: &dyn Fn(u32, SamplePattern) -> Scene) -> Result<Vec<RayEstimate>> {
    let opts = RenderOptions { threads: cfg.threads, engine: cfg.engine, ..Default::default() };
    let mut scenes = vec![at(cfg.reference, SamplePattern::Jittered), region_scene(cfg, at)];
    for &p in &cfg.patterns {
        scenes.extend(cfg.values.iter().map(|&n| at(n, p)));
    }
    let est: Vec<RayEstimate> = with_threads(cfg.threads, || {
        let built = PacketScene::build(scene, opts.triangle_test);
        scenes.iter().map(|s| estimate_rays(&built, s, &opts)).collect()
    })?;
    let mut all = est[0].clone();
    for e in &est[1..] {
        all += e;
    }
    let what =
        format!("a sweep of {} renders ({} reference, 1-sample, {} rows)", est.len(), cfg.vary.name(), est.len() - 2);
    crate::engine::estimate::check_max_rays(&what, &all, cfg.max_rays)?;
    Ok(est)
}

/// The render the reference is compared with to find the effect region: the 1-sample render;
/// for the lens, whose 1-sample render is the pinhole's, the reference through a pinhole; for
/// time, whose 1-sample render is the middle of the shutter, the reference frozen there.
fn region_scene(cfg: &SweepConfig, at: &dyn Fn(u32, SamplePattern) -> Scene) -> Scene {
    match cfg.vary {
        Vary::Lens => {
            let mut s = at(cfg.reference, SamplePattern::Jittered);
            s.camera.lens = Lens::PINHOLE;
            s
        }
        Vary::Time => {
            let mut s = at(cfg.reference, SamplePattern::Jittered);
            let mid = s.motion.shutter.time(0.5);
            s.motion.shutter = Shutter { open: mid, close: mid };
            s
        }
        _ => at(1, SamplePattern::Jittered),
    }
}

/// "about 12 s left": the rays still to trace at the rate measured so far.
fn time_left(done_rays: u64, done_seconds: f64, left_rays: f64) -> String {
    if done_rays == 0 || done_seconds <= 0.0 {
        return String::new();
    }
    format!("; about {:.0} s left", left_rays * done_seconds / done_rays as f64)
}

/// Runs the sweep; `progress` is told about each finished render.
pub fn run(scene: &Scene, cfg: &SweepConfig, progress: &mut dyn FnMut(&str)) -> Result<Sweep> {
    if !cfg.vary.applies_to(scene) {
        let what = match cfg.vary {
            Vary::Aa => "",
            Vary::Light => "it has no sphere light with a radius and a colour",
            Vary::Gloss => "it has no reflective material with a gloss radius",
            Vary::Lens => "its camera has no lens (`camera.aperture` is 0)",
            Vary::Transmission => "it has no transmitting material with a translucency radius",
            Vary::Time => "nothing moves while the shutter is open (`velocity` and `camera.shutter`)",
        };
        return Err(Error::file(&scene.source, format!("--vary {}: nothing to vary, {what}", cfg.vary.name())));
    }
    if cfg.values.is_empty() {
        return Err(Error::msg("--values: no values"));
    }
    let at = |n: u32, pattern: SamplePattern| {
        let mut s = scene.clone();
        cfg.vary.apply(&mut s, n);
        s.settings.pattern = pattern;
        s
    };
    let est = estimates(scene, cfg, &at)?;
    let total: f64 = est.iter().map(RayEstimate::total).sum();
    progress(&format!(
        "{} renders of {}x{}: estimated {} rays in all, the {}={} reference {}",
        est.len(),
        scene.camera.width,
        scene.camera.height,
        short(total),
        cfg.vary.name(),
        cfg.reference,
        est[0].describe()
    ));
    let (mut done_rays, mut done_seconds, mut left) = (0u64, 0.0f64, total);
    let mut tick = |i: usize, rays: &RayCounts, seconds: f64| {
        done_rays += rays.total();
        done_seconds += seconds * cfg.repeat.max(1) as f64;
        left -= est[i].total();
        time_left(done_rays, done_seconds, left.max(0.0))
    };
    let (reference, reference_seconds, rays, _) = render_once(&at(cfg.reference, SamplePattern::Jittered), cfg)?;
    let eta = tick(0, &rays, reference_seconds);
    progress(&format!(
        "reference {}={}: {:.3} s, {} rays{eta}",
        cfg.vary.name(),
        cfg.reference,
        reference_seconds,
        rays.total()
    ));
    // N = 1 is the same image for every pattern (the centre sample).
    let (one, one_seconds, rays, _) = render_once(&region_scene(cfg, &at), cfg)?;
    let eta = tick(1, &rays, one_seconds);
    if cfg.vary == Vary::Lens {
        progress(&format!("reference through a pinhole (the effect region): {one_seconds:.3} s{eta}"));
    } else if cfg.vary == Vary::Time {
        progress(&format!("reference frozen mid-shutter (the effect region): {one_seconds:.3} s{eta}"));
    } else {
        progress(&format!("1-sample {}: {one_seconds:.3} s{eta}", cfg.vary.name()));
    }
    let region = effect_region(&reference, &one);
    let region_pixels = region.iter().filter(|r| **r).count();
    let mut rows = Vec::new();
    let mut images = Vec::new();
    for &pattern in &cfg.patterns {
        for &n in &cfg.values {
            let (img, seconds, rays, stages) = render_once(&at(n, pattern), cfg)?;
            let row = SweepRow {
                pattern,
                value: n,
                samples: n * n,
                seconds,
                rays,
                stages,
                image: error(&img, &reference, None),
                region: error(&img, &reference, Some(&region)),
                region_lowpass_rmse: lowpass_error(&img, &reference, &region),
            };
            let eta = tick(2 + rows.len(), &rays, seconds);
            progress(&format!(
                "{} {}={n}: {:.3} s, {} rays, region rmse {:.5} psnr {:.2} dB{eta}",
                pattern.name(),
                cfg.vary.name(),
                seconds,
                rays.total(),
                row.region.rmse,
                row.region.psnr
            ));
            rows.push(row);
            images.push(img);
        }
    }
    Ok(Sweep { rows, reference_seconds, region_pixels, pixels: reference.pixels.len(), images, reference, region })
}

pub const CSV_HEADER: &str = "scene,vary,pattern,value,samples,seconds,rays_camera,rays_shadow,rays_reflection,\
rays_gloss,rays_refraction,rays_translucency,rays_total,stage_camera_s,stage_closest_hit_s,stage_shading_s,stage_shadow_s,\
stage_secondary_s,rmse_image,psnr_image,rmse_region,psnr_region,rmse_region_lowpass,region_pixels,pixels";

impl Sweep {
    /// The CSV: [`CSV_HEADER`] and one line per row.
    pub fn csv(&self, scene_name: &str, vary: Vary) -> String {
        let mut s = String::from(CSV_HEADER);
        s.push('\n');
        for r in &self.rows {
            let st = r.stages.as_array();
            let f = |v: f64| if v.is_finite() { format!("{v:.6}") } else { format!("{v}") };
            s.push_str(&format!(
                "{scene_name},{},{},{},{},{:.6},{},{},{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{},{},{}\n",
                vary.name(),
                r.pattern.name(),
                r.value,
                r.samples,
                r.seconds,
                r.rays.camera,
                r.rays.shadow,
                r.rays.reflection,
                r.rays.gloss,
                r.rays.refraction,
                r.rays.translucency,
                r.rays.total(),
                st[0],
                st[1],
                st[2],
                st[3],
                st[4],
                f(r.image.rmse),
                f(r.image.psnr),
                f(r.region.rmse),
                f(r.region.psnr),
                f(r.region_lowpass_rmse),
                self.region_pixels,
                self.pixels
            ));
        }
        s
    }

    fn patterns(&self) -> Vec<SamplePattern> {
        let mut p: Vec<SamplePattern> = Vec::new();
        for r in &self.rows {
            if !p.contains(&r.pattern) {
                p.push(r.pattern);
            }
        }
        p
    }

    /// Slope of log(region RMSE) against log(samples) per pattern, over the rows with N > 1
    /// (N = 1 is the centre sample for every pattern, a different estimator).
    pub fn slopes(&self) -> Vec<(SamplePattern, f64)> {
        self.patterns()
            .into_iter()
            .map(|p| {
                let pts: Vec<(f64, f64)> = self
                    .rows
                    .iter()
                    .filter(|r| r.pattern == p && r.value > 1)
                    .map(|r| (r.samples as f64, r.region.rmse))
                    .collect();
                (p, fit_slope(&pts))
            })
            .collect()
    }

    /// Error against time, log-log: region and image RMSE per pattern, points labelled with N.
    pub fn time_plot(&self, scene_name: &str, vary: Vary) -> plot::Plot {
        let mut series = Vec::new();
        for p in self.patterns() {
            let rows: Vec<&SweepRow> = self.rows.iter().filter(|r| r.pattern == p).collect();
            let labels: Vec<String> = rows.iter().map(|r| format!("{}", r.value)).collect();
            let suffix = if self.patterns().len() > 1 { format!(" {}", p.name()) } else { String::new() };
            series.push(plot::Series {
                name: format!("region{suffix}"),
                points: rows.iter().map(|r| (r.seconds, r.region.rmse)).collect(),
                labels: labels.clone(),
            });
            series.push(plot::Series {
                name: format!("image{suffix}"),
                points: rows.iter().map(|r| (r.seconds, r.image.rmse)).collect(),
                labels: Vec::new(),
            });
        }
        plot::Plot {
            title: format!("{scene_name}: {} samples N×N", vary.name()),
            x_label: "seconds (build + render, log)".into(),
            y_label: "RMSE against the reference (log)".into(),
            series,
        }
    }

    /// Region error against samples per pattern, log-log, with each pattern's slope.
    pub fn samples_plot(&self, scene_name: &str, vary: Vary) -> plot::Plot {
        let slopes = self.slopes();
        let series = self
            .patterns()
            .into_iter()
            .map(|p| {
                let rows: Vec<&SweepRow> = self.rows.iter().filter(|r| r.pattern == p).collect();
                let slope = slopes.iter().find(|s| s.0 == p).map_or(f64::NAN, |s| s.1);
                plot::Series {
                    name: format!("{} (slope {})", p.name(), slope_text(slope)),
                    points: rows.iter().map(|r| (r.samples as f64, r.region.rmse)).collect(),
                    labels: rows.iter().map(|r| format!("{}", r.value)).collect(),
                }
            })
            .collect();
        plot::Plot {
            title: format!("{scene_name}: {} region error", vary.name()),
            x_label: "samples N×N (log)".into(),
            y_label: "region RMSE (log)".into(),
            series,
        }
    }
}
