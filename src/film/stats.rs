//! Counters every engine keeps per tile and sums at the end.

use serde::Serialize;

/// Rays traced, per kind (camera, shadow, reflection, gloss, refraction).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct RayCounts {
    pub camera: u64,
    pub shadow: u64,
    pub reflection: u64,
    pub gloss: u64,
    pub refraction: u64,
    /// Glossy transmission (translucency) rays.
    pub translucency: u64,
}

impl RayCounts {
    /// Rays of every kind.
    pub fn total(&self) -> u64 {
        self.camera + self.shadow + self.reflection + self.gloss + self.refraction + self.translucency
    }
}

/// The counters of a render, summed over its tiles: rays per kind, camera hits, dropped
/// non-finite samples, rays cut off, and (when counted) self-hits.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TraceStats {
    pub rays: RayCounts,
    /// Camera rays that hit something.
    pub camera_hits: u64,
    /// Camera rays that left a point of the lens (depth of field): all of them with a lens and
    /// more than one sample a pixel, none otherwise.
    pub lens_rays: u64,
    /// Rays of any kind (shadow rays included) that were tested against the moving
    /// primitives (motion blur): every ray of a scene where something moves, none otherwise.
    pub moving_rays: u64,
    /// Contributions that came out NaN or infinite and were dropped (should be 0).
    pub nonfinite_samples: u64,
    /// Secondary rays not traced because their throughput fell below the cutoff.
    pub cutoff_rays: u64,
    /// Secondary rays (shadow, reflection, gloss, refraction) that hit the primitive they leave
    /// within two offset steps of their origin: self-intersection, shadow acne (should be 0).
    /// Counted only with `RenderSettings::count_self_hits`.
    pub self_hits: u64,
}

impl std::ops::AddAssign for TraceStats {
    fn add_assign(&mut self, o: TraceStats) {
        self.rays.camera += o.rays.camera;
        self.rays.shadow += o.rays.shadow;
        self.rays.reflection += o.rays.reflection;
        self.rays.gloss += o.rays.gloss;
        self.rays.refraction += o.rays.refraction;
        self.rays.translucency += o.rays.translucency;
        self.camera_hits += o.camera_hits;
        self.lens_rays += o.lens_rays;
        self.moving_rays += o.moving_rays;
        self.nonfinite_samples += o.nonfinite_samples;
        self.cutoff_rays += o.cutoff_rays;
        self.self_hits += o.self_hits;
    }
}

/// The stages of the packet engine, in the order a ray meets them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Generating camera rays into the first queue.
    Camera,
    /// Tracing camera rays to their closest hit.
    ClosestHit,
    /// Shading every hit (all depths): contributions, shadow and secondary rays queued.
    Shading,
    /// Tracing shadow rays (any hit).
    Shadow,
    /// Tracing reflection, gloss, refraction and translucency rays to their closest hit.
    Secondary,
}

/// Seconds spent in each stage, summed over workers (so they add up to about threads × the
/// render's wall time). The packet engine times each stage once per queue it processes; the
/// scalar engine, depth first, has no stages and leaves these at 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimes {
    pub camera: f64,
    pub closest_hit: f64,
    pub shading: f64,
    pub shadow: f64,
    pub secondary: f64,
}

impl StageTimes {
    pub const NAMES: [&'static str; 5] = ["camera", "closest_hit", "shading", "shadow", "secondary"];

    pub fn get_mut(&mut self, s: Stage) -> &mut f64 {
        match s {
            Stage::Camera => &mut self.camera,
            Stage::ClosestHit => &mut self.closest_hit,
            Stage::Shading => &mut self.shading,
            Stage::Shadow => &mut self.shadow,
            Stage::Secondary => &mut self.secondary,
        }
    }
    /// The five times in the order of [`StageTimes::NAMES`].
    pub fn as_array(&self) -> [f64; 5] {
        [self.camera, self.closest_hit, self.shading, self.shadow, self.secondary]
    }
    pub fn total(&self) -> f64 {
        self.as_array().iter().sum()
    }
}

impl std::ops::AddAssign for StageTimes {
    fn add_assign(&mut self, o: StageTimes) {
        self.camera += o.camera;
        self.closest_hit += o.closest_hit;
        self.shading += o.shading;
        self.shadow += o.shadow;
        self.secondary += o.secondary;
    }
}
