//! Counters every engine keeps per tile and sums at the end.

use serde::Serialize;

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct RayCounts {
    pub camera: u64,
    pub shadow: u64,
    pub reflection: u64,
    pub gloss: u64,
    pub refraction: u64,
}

impl RayCounts {
    pub fn total(&self) -> u64 {
        self.camera + self.shadow + self.reflection + self.gloss + self.refraction
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TraceStats {
    pub rays: RayCounts,
    /// Camera rays that hit something.
    pub camera_hits: u64,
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
        self.camera_hits += o.camera_hits;
        self.nonfinite_samples += o.nonfinite_samples;
        self.cutoff_rays += o.cutoff_rays;
        self.self_hits += o.self_hits;
    }
}
