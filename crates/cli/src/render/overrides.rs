//! The command line's settings applied to a loaded scene, and `--target-psnr`'s choice.

use super::RenderArgs;
use octoray::Result;
use octoray::scene::Scene;
use octoray::sweep::{SampleChoice, TargetConfig};

/// Applies the command-line overrides to a loaded scene.
pub(super) fn apply_overrides(scene: &mut Scene, a: &RenderArgs) -> Result<()> {
    a.overrides.apply(scene)?;
    scene.settings.pattern = a.pattern.pattern();
    scene.settings.count_self_hits = a.self_hits;
    Ok(())
}

/// `--target-psnr`: picks the sample counts, reports them (and the search's steps, unless
/// quiet) and applies them to `scene`.
pub(super) fn choose_samples(scene: &mut Scene, a: &RenderArgs, p: f64) -> Result<SampleChoice> {
    let cfg = TargetConfig {
        target_psnr: p,
        preview_width: a.preview_width,
        reference: a.preview_reference,
        threads: a.overrides.threads,
    };
    let quiet = a.quiet;
    let c = octoray::sweep::choose_samples(scene, &cfg, &mut |line| {
        if !quiet {
            eprintln!("{line}");
        }
    })?;
    let picked: Vec<String> = c.settings.iter().map(|(n, v)| format!("{n} {v}")).collect();
    let verdict = if c.reached { "reaches" } else { "does not reach (at the reference's counts)" };
    let regions: Vec<String> = c.regions.iter().map(|r| format!("{} region {:.2} dB", r.effect, r.psnr)).collect();
    let reference: Vec<String> = c.reference.iter().map(|(n, v)| format!("{n} {v}")).collect();
    eprintln!(
        "target PSNR {p} dB: {} (a {}x{} preview {verdict} it: image {:.2} dB{}{} against a reference of {}; {} \
         preview renders)",
        picked.join(", "),
        c.preview_width,
        c.preview_height,
        c.psnr,
        if regions.is_empty() { "" } else { ", " },
        regions.join(", "),
        reference.join(", "),
        c.preview_renders
    );
    c.apply(scene);
    Ok(c)
}
