//! The command line's settings applied to a loaded scene.

use super::RenderArgs;
use crate::scene::{Light, Scene};
use crate::sweep::SampleChoice;
use crate::{Error, Result};

pub(super) fn check_range(name: &str, v: u32, lo: u32, hi: u32) -> Result<u32> {
    if v < lo || v > hi {
        return Err(Error::msg(format!("--{name} {v}: expected a whole number from {lo} to {hi}")));
    }
    Ok(v)
}

/// Most worker threads `--threads` may ask for: far more than any machine's cores, and few
/// enough to start in a moment.
pub(crate) const MAX_THREADS: usize = 1024;

/// `--threads N`: 1 to [`MAX_THREADS`].
pub(crate) fn check_threads(threads: Option<usize>) -> Result<()> {
    match threads {
        Some(n) if !(1..=MAX_THREADS).contains(&n) => {
            Err(Error::msg(format!("--threads {n}: expected a whole number from 1 to {MAX_THREADS}")))
        }
        _ => Ok(()),
    }
}

/// Applies the command-line overrides to a loaded scene.
pub(super) fn apply_overrides(scene: &mut Scene, a: &RenderArgs) -> Result<()> {
    if let Some(n) = a.aa {
        scene.settings.aa = check_range("aa", n, 1, 64)?;
    }
    if let Some(n) = a.light_samples {
        let n = check_range("light-samples", n, 1, 64)?;
        for l in &mut scene.lights {
            if let Light::Sphere { samples, .. } = l {
                *samples = n;
            }
        }
    }
    if let Some(n) = a.gloss_samples {
        let n = check_range("gloss-samples", n, 1, 64)?;
        for m in &mut scene.materials {
            m.gloss.samples = n;
        }
    }
    if let Some(d) = a.max_depth {
        scene.settings.max_depth = check_range("max-depth", d, 1, 64)?;
    }
    if let Some(w) = a.width {
        scene.camera.width = check_range("width", w, 1, 32768)?;
    }
    if let Some(h) = a.height {
        scene.camera.height = check_range("height", h, 1, 32768)?;
    }
    if let Some(s) = a.seed {
        scene.settings.seed = s;
    }
    if let Some(p) = a.pattern {
        scene.settings.pattern = p.pattern();
    }
    scene.settings.count_self_hits = a.self_hits;
    Ok(())
}

/// `--target-psnr`: picks the sample counts, reports them and applies them to `scene`.
pub(super) fn choose_samples(scene: &mut Scene, a: &RenderArgs, p: f64) -> Result<SampleChoice> {
    check_range("preview-width", a.preview_width, 1, 32768)?;
    check_range("preview-reference", a.preview_reference, 1, 64)?;
    let c = crate::sweep::choose_samples(scene, p, a.preview_width, a.preview_reference, a.threads)?;
    let picked: Vec<String> = c.settings.iter().map(|(n, v)| format!("{n} {v}")).collect();
    let verdict = if c.reached { "reaches" } else { "does not reach (at the reference's counts)" };
    eprintln!(
        "target PSNR {p} dB: {} (a {}x{} preview {verdict} it: {:.2} dB against a {}x{} reference, {} preview renders)",
        picked.join(", "),
        c.preview_width,
        c.preview_height,
        c.psnr,
        a.preview_reference,
        a.preview_reference,
        c.preview_renders
    );
    c.apply(scene);
    Ok(c)
}
