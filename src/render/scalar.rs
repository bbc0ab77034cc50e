//! The scalar reference engine: one ray at a time, depth first. Shadow rays are traced the
//! moment shading asks for them and secondary rays recursively, so a pixel's contributions are
//! produced in one fixed order: ambient, each light sample in turn, then each child's subtree
//! (the pixel's fixed-point sum makes the order irrelevant to the result).
//!
//! Generic over the float type R: f32 is the reference the packet engine must match bit for
//! bit; f64 (`--engine scalar64`) measures what f32 costs (PERF.md section 7).

use super::framebuffer::PixelSum;
use super::shading::{PathRay, ShadeSink, count_ray, shade};
use super::stats::TraceStats;
use crate::accel::{Aggregate, PrimitiveSet};
use crate::geometry::{Ray, Real};
use crate::scene::Scene;

pub use super::shading::{RayKind, ShadingColors, reflect, refract, shading_colors};

pub struct ScalarTracer<'a, A: Aggregate<R>, R: Real = f32> {
    pub scene: &'a Scene,
    pub prims: &'a PrimitiveSet<R>,
    pub agg: &'a A,
}

struct DepthFirst<'t, 'a, A: Aggregate<R>, R: Real> {
    tracer: &'t ScalarTracer<'a, A, R>,
    aa_weight: R,
    acc: &'t mut PixelSum,
    stats: &'t mut TraceStats,
}

impl<A: Aggregate<R>, R: Real> ShadeSink<R> for DepthFirst<'_, '_, A, R> {
    #[inline]
    fn add(&mut self, c: R::V3) {
        self.acc.add(c);
    }
    #[inline]
    fn shadow(&mut self, ray: Ray<R>, c: R::V3) {
        self.stats.rays.shadow += 1;
        if !self.tracer.agg.occluded(&ray) {
            self.acc.add(c);
        }
    }
    #[inline]
    fn spawn(&mut self, child: PathRay<R>) {
        self.tracer.trace(&child, self.aa_weight, self.acc, self.stats);
    }
}

impl<A: Aggregate<R>, R: Real> ScalarTracer<'_, A, R> {
    /// Traces `pr` and adds its contributions (scaled by `aa_weight` and its throughput) to `acc`.
    pub fn trace(&self, pr: &PathRay<R>, aa_weight: R, acc: &mut PixelSum, stats: &mut TraceStats) {
        count_ray(pr.kind, stats);
        let hit = self.agg.intersect(&pr.ray);
        // The sink needs `stats` too: shade through a local copy and merge it back.
        let mut local = TraceStats::default();
        let mut sink = DepthFirst { tracer: self, aa_weight, acc, stats: &mut local };
        shade(self.scene, self.prims, pr, hit, aa_weight, &mut sink, stats);
        *stats += local;
    }
}
