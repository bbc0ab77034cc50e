//! `render --target-psnr`: the smallest sample counts (AA, light, gloss) whose preview reaches
//! a PSNR against a preview reference, over the whole image AND over each effect's region, so
//! an effect confined to a few pixels (a blurred reflection, a penumbra) is never chosen
//! away because the rest of the image is right.
//!
//! The preview is the scene at a low resolution, same framing ([`preview_of`]). The reference
//! is the preview with every effect at N = `reference` (jittered), lowered where it would cost
//! more than [`REFERENCE_MULTIPLE`] times the preview with every effect at N = 1 (in rays, by
//! [`estimate_rays`]): the search's cost is a stated multiple of the preview's, whatever the
//! scene. Each effect's region is where the preview with that effect alone at the reference's N
//! differs from the all-1 preview by more than 1/255 ([`effect_region`]): the penumbrae for
//! light, the blurred reflections for gloss, the edges for AA.

use super::{Vary, effect_region, error, render_once_with};
use crate::engine::estimate::short;
use crate::engine::{Engine, PacketScene, RenderOptions, estimate_rays, with_threads};
use crate::film::Framebuffer;
use crate::sampling::SamplePattern;
use crate::scene::Scene;
use crate::{Error, Result};
use std::time::Instant;

/// The most the preview reference may cost, in estimated rays, as a multiple of the preview
/// with every effect at N = 1.
pub const REFERENCE_MULTIPLE: f64 = 1024.0;

/// The N a search steps through.
const LADDER: [u32; 10] = [1, 2, 3, 4, 5, 6, 8, 10, 12, 16];

/// What `--target-psnr` is asked.
#[derive(Debug, Clone, Copy)]
pub struct TargetConfig {
    /// dB, over the image and over each effect's region.
    pub target_psnr: f64,
    /// The preview's width (the scene's, if smaller).
    pub preview_width: u32,
    /// N of every effect in the preview reference, before the cost cap.
    pub reference: u32,
    pub threads: Option<usize>,
}

/// One effect's region on the preview and the PSNR the choice reaches there.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RegionScore {
    pub effect: &'static str,
    pub pixels: usize,
    /// dB; infinite when equal to the reference there.
    pub psnr: f64,
}

/// The sample counts `render --target-psnr` picked, and what they reached on the preview.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SampleChoice {
    /// N per effect that the scene has (AA always; light and gloss when they apply).
    pub settings: Vec<(&'static str, u32)>,
    /// PSNR of the preview at these settings against the preview reference, whole image (dB).
    pub psnr: f64,
    /// The same over each effect's region (effects whose region is empty left out).
    pub regions: Vec<RegionScore>,
    /// Whether the image and every region reach the target.
    pub reached: bool,
    pub preview_width: u32,
    pub preview_height: u32,
    pub preview_renders: u32,
    /// N per effect of the preview reference (the asked N, lowered to the cost cap).
    pub reference: Vec<(&'static str, u32)>,
    /// The reference's estimated rays over the all-1 preview's.
    pub reference_multiple: f64,
}

impl SampleChoice {
    /// Applies the chosen counts to `scene`.
    pub fn apply(&self, scene: &mut Scene) {
        for &(name, n) in &self.settings {
            Vary::parse(name).expect("a sweep name").apply(scene, n);
        }
    }

    /// The lowest of the image's and the regions' PSNR.
    pub fn worst_psnr(&self) -> f64 {
        self.regions.iter().map(|r| r.psnr).fold(self.psnr, f64::min)
    }
}

/// `scene` at a preview size: `width` pixels wide (or the scene's width if smaller), same framing.
pub fn preview_of(scene: &Scene, width: u32) -> Scene {
    let mut s = scene.clone();
    let (w, h) = (scene.camera.width, scene.camera.height);
    if w > width {
        s.camera.width = width;
        s.camera.height = ((h as u64 * width as u64 + w as u64 / 2) / w as u64).max(1) as u32;
    }
    s
}

/// `ns` as "aa 2, light 1, gloss 3".
fn describe(dims: &[Vary], ns: &[u32]) -> String {
    dims.iter().zip(ns).map(|(v, n)| format!("{} {n}", v.name())).collect::<Vec<_>>().join(", ")
}

/// The measures of one candidate: whole image, then each region's PSNR.
struct Measures {
    image: f64,
    regions: Vec<f64>,
}

impl Measures {
    /// dB missing to the target, summed over the image and the regions.
    fn shortfall(&self, target: f64) -> f64 {
        std::iter::once(self.image).chain(self.regions.iter().copied()).map(|p| (target - p).max(0.0)).sum()
    }
}

/// The search's state: the preview, its effects, the reference and the regions.
struct Search<'a> {
    preview: Scene,
    dims: Vec<Vary>,
    opts: RenderOptions,
    reference: Framebuffer,
    regions: Vec<(Vary, Vec<bool>)>,
    renders: u32,
    progress: &'a mut dyn FnMut(&str),
}

impl Search<'_> {
    fn at(&self, ns: &[u32], pattern: SamplePattern) -> Scene {
        let mut s = self.preview.clone();
        for (v, n) in self.dims.iter().zip(ns) {
            v.apply(&mut s, *n);
        }
        s.settings.pattern = pattern;
        s
    }

    /// Renders the preview at `ns` (the scene's pattern) and measures it; returns its rays too.
    fn measure(&mut self, ns: &[u32]) -> Result<(Measures, u64)> {
        self.renders += 1;
        let (img, _, rays, _) = render_once_with(&self.at(ns, self.preview.settings.pattern), &self.opts, 1)?;
        let regions = self.regions.iter().map(|(_, m)| error(&img, &self.reference, Some(m)).psnr).collect();
        Ok((Measures { image: error(&img, &self.reference, None).psnr, regions }, rays.total()))
    }
}

/// The reference's N per effect: `top` for each, lowered (the step that saves the most
/// estimated rays first) until it costs at most [`REFERENCE_MULTIPLE`] times `base` rays.
fn capped_reference(
    built: &PacketScene,
    at: &dyn Fn(&[u32]) -> Scene,
    opts: &RenderOptions,
    dims: usize,
    top: u32,
    base: f64,
) -> (Vec<u32>, f64) {
    let cost = |ns: &[u32]| estimate_rays(built, &at(ns), opts).total();
    let down = |n: u32| LADDER.iter().rev().copied().find(|&m| m < n).unwrap_or(1);
    let mut ns = vec![top; dims];
    let mut c = cost(&ns);
    while c > REFERENCE_MULTIPLE * base {
        let best = (0..dims)
            .filter(|&d| ns[d] > 1)
            .map(|d| {
                let mut cand = ns.clone();
                cand[d] = down(ns[d]);
                let cc = cost(&cand);
                (cc, cand)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        match best {
            Some((cc, cand)) => (c, ns) = (cc, cand),
            None => break,
        }
    }
    (ns, c / base.max(1.0))
}

/// Picks small sample counts that reach `cfg.target_psnr` (dB) over the whole preview and
/// over each effect's region, against the preview reference. Greedy: from N = 1 for every
/// effect the scene has, it repeatedly takes the one step up the ladder 1, 2, 3, 4, 5, 6, 8,
/// 10, 12, 16 (not past the reference's N) that removes the most dB of shortfall (summed over
/// the image and the regions) per added ray; rays, not seconds, so the choice is
/// deterministic. With every effect at the reference's N the preview is the reference, so the
/// search always ends. `progress` is told each step.
pub fn choose_samples(scene: &Scene, cfg: &TargetConfig, progress: &mut dyn FnMut(&str)) -> Result<SampleChoice> {
    let target = cfg.target_psnr;
    if !(target.is_finite() && target > 0.0) {
        return Err(Error::msg(format!("--target-psnr {target}: expected a positive number of dB, e.g. 40")));
    }
    let t0 = Instant::now();
    let preview = preview_of(scene, cfg.preview_width.max(1));
    let dims: Vec<Vary> = [Vary::Aa, Vary::Light, Vary::Gloss].into_iter().filter(|v| v.applies_to(scene)).collect();
    let opts = RenderOptions { threads: cfg.threads, engine: Engine::Packet, ..Default::default() };
    let at = |ns: &[u32]| {
        let mut s = preview.clone();
        for (v, n) in dims.iter().zip(ns) {
            v.apply(&mut s, *n);
        }
        s.settings.pattern = SamplePattern::Jittered;
        s
    };
    let ones = vec![1u32; dims.len()];
    let top = cfg.reference.clamp(1, 64);
    let (ref_ns, multiple) = with_threads(cfg.threads, || {
        let built = PacketScene::build(&preview, opts.triangle_test);
        let base = estimate_rays(&built, &at(&ones), &opts).total();
        capped_reference(&built, &at, &opts, dims.len(), top, base)
    })?;
    let (w, h) = (preview.camera.width, preview.camera.height);
    progress(&format!(
        "target PSNR {target} dB on a {w}x{h} preview: reference {} ({multiple:.0}x the rays of the 1-sample preview, \
         at most {REFERENCE_MULTIPLE:.0}x)",
        describe(&dims, &ref_ns)
    ));
    let (reference, ..) = render_once_with(&at(&ref_ns), &opts, 1)?;
    let (one, ..) = render_once_with(&at(&ones), &opts, 1)?;
    // Each effect's region: where raising it alone to the reference's N changes the image.
    let mut regions = Vec::new();
    for (d, v) in dims.iter().enumerate() {
        let mut ns = ones.clone();
        ns[d] = ref_ns[d];
        let mask = if ns == ones {
            vec![false; one.pixels.len()]
        } else {
            effect_region(&render_once_with(&at(&ns), &opts, 1)?.0, &one)
        };
        if mask.iter().any(|m| *m) {
            regions.push((*v, mask));
        }
    }
    let region_note: Vec<String> =
        regions.iter().map(|(v, m)| format!("{} {}", v.name(), m.iter().filter(|x| **x).count())).collect();
    progress(&format!(
        "reference and effect regions rendered in {:.2} s (region pixels: {})",
        t0.elapsed().as_secs_f64(),
        if region_note.is_empty() { "none".into() } else { region_note.join(", ") }
    ));
    let mut s = Search { preview, dims, opts, reference, regions, renders: 2 + dims_len_hint(&ref_ns), progress };
    let mut cur = ones;
    let (mut m, mut rays) = s.measure(&cur)?;
    let next = |n: u32, top: u32| LADDER.iter().copied().find(|&x| x > n).unwrap_or(top).min(top);
    let mut step = 0;
    while m.shortfall(target) > 0.0 {
        let mut best: Option<(f64, Vec<u32>, Measures, u64)> = None;
        for d in 0..s.dims.len() {
            if cur[d] >= ref_ns[d] {
                continue;
            }
            let mut cand = cur.clone();
            cand[d] = next(cur[d], ref_ns[d]).max(cur[d] + 1).min(ref_ns[d]);
            let (cm, cr) = s.measure(&cand)?;
            let score = (m.shortfall(target) - cm.shortfall(target)) / (cr.saturating_sub(rays).max(1) as f64);
            if best.as_ref().is_none_or(|b| score > b.0) {
                best = Some((score, cand, cm, cr));
            }
        }
        let Some((_, cand, cm, cr)) = best else { break };
        (cur, m, rays) = (cand, cm, cr);
        step += 1;
        let regions: Vec<String> =
            s.regions.iter().zip(&m.regions).map(|((v, _), p)| format!("{} region {p:.1} dB", v.name())).collect();
        let line = format!(
            "step {step}: {}: image {:.1} dB{}{}; {} preview rays, {:.1} s",
            describe(&s.dims, &cur),
            m.image,
            if regions.is_empty() { "" } else { ", " },
            regions.join(", "),
            short(rays as f64),
            t0.elapsed().as_secs_f64()
        );
        (s.progress)(&line);
    }
    let regions = s
        .regions
        .iter()
        .zip(&m.regions)
        .map(|((v, mask), p)| RegionScore { effect: v.name(), pixels: mask.iter().filter(|x| **x).count(), psnr: *p })
        .collect();
    Ok(SampleChoice {
        settings: s.dims.iter().map(|v| v.name()).zip(cur).collect(),
        psnr: m.image,
        regions,
        reached: m.shortfall(target) <= 0.0,
        preview_width: w,
        preview_height: h,
        preview_renders: s.renders,
        reference: s.dims.iter().map(|v| v.name()).zip(ref_ns).collect(),
        reference_multiple: multiple,
    })
}

/// The region renders made before the search (one per effect raised above 1).
fn dims_len_hint(ref_ns: &[u32]) -> u32 {
    ref_ns.iter().filter(|n| **n > 1).count() as u32
}
