//! The escaped stage: the rays of a queue that hit nothing add the background, weighted by
//! their throughput and the AA weight, 8 lanes at a time, as the reference's `shade` adds it
//! for a ray without a hit.

use super::TileEngine;
use super::queues::{RayQueue, load8};
use crate::film::{Stage, TraceStats};
use octoray_intersect::geometry::Vec3x8;
use octoray_intersect::simd::f32x8;

impl TileEngine<'_, '_> {
    /// Adds the background for every ray of `queue` without a closest hit (its hits are in
    /// `queue.hits`). Timed as shading. When self hits are counted, `shade` itself adds it.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn escaped_stage(&mut self, queue: &RayQueue) {
        if self.scene.settings.count_self_hits {
            return;
        }
        let timer = self.clock.start();
        let background = Vec3x8::splat(self.scene.background);
        let weight = f32x8::splat(self.aa_weight);
        let n = queue.len();
        let mut st = TraceStats::default();
        for start in (0..n).step_by(8) {
            let lanes = (n - start).min(8);
            let escaped = ((1u32 << lanes) - 1) & !queue.hits[start / 8].lanes();
            if escaped == 0 {
                continue;
            }
            let t = &queue.throughput;
            let throughput =
                Vec3x8 { x: load8(t[0], start, lanes), y: load8(t[1], start, lanes), z: load8(t[2], start, lanes) };
            let mut slots = [0u32; 8];
            slots[..lanes].copy_from_slice(&queue.slot[start..start + lanes]);
            self.add8(&slots, throughput.scale(weight) * background, escaped, &mut st);
        }
        self.stats += st;
        self.clock.stop(Stage::Shading, timer);
    }
}
