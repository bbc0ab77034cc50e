//! The flags `render` and `sweep` share, with one name each: what they override in the scene
//! file, the threads, and the most rays a run may be estimated to trace.

use super::args::{number_in, positive, whole_u32, whole_u64, whole_usize};
use octoray::engine::RayEstimate;
use octoray::scene::{DEFAULT_GLOSS_BUDGET, Light, MAX_GLOSS_BUDGET, Scene};
use octoray::{Error, Result};

/// Most worker threads `--threads` may ask for: far more than any machine's cores, and few
/// enough to start in a moment.
pub(crate) const MAX_THREADS: usize = 1024;

/// The largest image side in pixels (the scene format's limit).
const MAX_SIDE: u32 = 32768;

/// `--max-rays`' default: about minutes of work on a small machine.
pub(crate) const DEFAULT_MAX_RAYS: &str = "1e10";

#[derive(clap::Args, Clone)]
pub struct Overrides {
    /// Anti-aliasing: N×N jittered samples per pixel, 1 to 64. Overrides the scene file's
    /// `[render] aa` (whose default is 1).
    #[arg(long, value_name = "N", value_parser = whole_u32(1, 64))]
    pub aa: Option<u32>,
    /// N×N shadow rays of every sphere light, 1 to 64. Overrides each light's `samples` in the
    /// scene file (whose default is 1).
    #[arg(long, value_name = "N", value_parser = whole_u32(1, 64))]
    pub light_samples: Option<u32>,
    /// N×N rays of every glossy material, 1 to 64. Overrides each material's gloss `samples`
    /// in the scene file (whose default is 1: a mirror).
    #[arg(long, value_name = "N", value_parser = whole_u32(1, 64))]
    pub gloss_samples: Option<u32>,
    /// Most gloss rays one camera sample's path may fan out into, 1 to 16777216: a path's
    /// first glossy lobe keeps its N×N, the lobes behind it get the largest N that keeps the
    /// product of the N² along the path within this (N = 1: one ray at a random point of the
    /// lobe). Not a scene-file setting.
    #[arg(long, value_name = "RAYS", default_value_t = DEFAULT_GLOSS_BUDGET, value_parser = whole_u32(1, MAX_GLOSS_BUDGET))]
    pub gloss_budget: u32,
    /// Longest ray path, 1 (camera rays only) to 64. Overrides the scene file's
    /// `[render] max_depth` (whose default is 5).
    #[arg(long, value_name = "D", value_parser = whole_u32(1, 64))]
    pub max_depth: Option<u32>,
    /// Throughput cutoff, 0 <= C < 1: secondary rays whose path coefficient falls below it are
    /// not traced. Overrides the scene file's `[render] cutoff` (whose default is 1/255).
    #[arg(long, value_name = "C", value_parser = number_in(0.0, 1.0, "a number in [0, 1)"))]
    pub cutoff: Option<f32>,
    /// Image width in pixels, 1 to 32768. Overrides the scene file's `[camera] width` (whose
    /// default is 800); given alone, the height follows to keep the scene's aspect ratio.
    #[arg(long, value_name = "W", value_parser = whole_u32(1, MAX_SIDE))]
    pub width: Option<u32>,
    /// Image height in pixels, 1 to 32768. Overrides the scene file's `[camera] height` (whose
    /// default is 600); given alone, the width follows to keep the scene's aspect ratio.
    #[arg(long, value_name = "H", value_parser = whole_u32(1, MAX_SIDE))]
    pub height: Option<u32>,
    /// Seed of every random number, 0 to 9223372036854775807 (the image is a pure function of
    /// it). Overrides the scene file's `[render] seed` (whose default is 0).
    #[arg(long, value_name = "S", value_parser = whole_u64(0, i64::MAX as u64))]
    pub seed: Option<u64>,
    /// Worker threads, 1 to 1024 (default: one per core).
    #[arg(long, value_name = "T", value_parser = whole_usize(1, MAX_THREADS))]
    pub threads: Option<usize>,
    /// Refuse to start when the rays estimated before rendering pass this: a number such as
    /// 1e10, or `inf` for no limit.
    #[arg(long, value_name = "RAYS", default_value = DEFAULT_MAX_RAYS, value_parser = positive("a positive number of rays, e.g. 1e10, or inf"))]
    pub max_rays: f64,
}

impl Overrides {
    /// Applies the overrides to a loaded scene.
    pub fn apply(&self, scene: &mut Scene) -> Result<()> {
        if let Some(n) = self.aa {
            scene.settings.aa = n;
        }
        if let Some(n) = self.light_samples {
            for l in &mut scene.lights {
                if let Light::Sphere { samples, .. } = l {
                    *samples = n;
                }
            }
        }
        if let Some(n) = self.gloss_samples {
            for m in &mut scene.materials {
                m.gloss.samples = n;
            }
        }
        scene.settings.gloss_budget = self.gloss_budget;
        if let Some(d) = self.max_depth {
            scene.settings.max_depth = d;
        }
        if let Some(c) = self.cutoff {
            scene.settings.cutoff = c;
        }
        if let Some(s) = self.seed {
            scene.settings.seed = s;
        }
        let (w, h) = self.size(scene.camera.width, scene.camera.height)?;
        (scene.camera.width, scene.camera.height) = (w, h);
        Ok(())
    }

    /// The image size for a scene of `w0`×`h0`: both flags as given; one alone keeps the
    /// aspect ratio (the other side rounded, at least 1).
    pub fn size(&self, w0: u32, h0: u32) -> Result<(u32, u32)> {
        let follow = |given: u32, num: u32, den: u32, flag: &str, other: &str| -> Result<u32> {
            let v = ((given as u64 * num as u64 + den as u64 / 2) / den as u64).max(1);
            if v > MAX_SIDE as u64 {
                return Err(Error::msg(format!(
                    "--{flag} {given}: keeping the scene's {w0}x{h0} aspect ratio makes the {other} {v}, more than \
                     {MAX_SIDE}; give --{other} too"
                )));
            }
            Ok(v as u32)
        };
        Ok(match (self.width, self.height) {
            (Some(w), Some(h)) => (w, h),
            (Some(w), None) => (w, follow(w, h0, w0, "width", "height")?),
            (None, Some(h)) => (follow(h, w0, h0, "height", "width")?, h),
            (None, None) => (w0, h0),
        })
    }

    /// Refuses `what` when `estimate` passes `--max-rays`.
    pub fn check_rays(&self, what: &str, estimate: &RayEstimate) -> Result<()> {
        octoray::engine::estimate::check_max_rays(what, estimate, self.max_rays)
    }
}
