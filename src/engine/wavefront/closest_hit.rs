//! The closest-hit stage: a queue's rays traced in packets of 8, their hits kept beside them
//! for the shading stage.

use super::TileEngine;
use super::queues::{RayQueue, packet_of};
use crate::film::Stage;
use crate::sampling::time::sample_time;
use octoray_intersect::accel::Coherence;
use octoray_intersect::geometry::Hit8;
use octoray_intersect::geometry::vec3x8::lane_mask;
use octoray_intersect::simd::f32x8;

impl TileEngine<'_, '_> {
    /// The closest hits of every ray of `queue` (rays of depth d + 1), into `queue.hits`.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn closest_hit_stage(&mut self, queue: &mut RayQueue, d: usize) {
        let timer = self.clock.start();
        let n = queue.len();
        let mut start = 0;
        while start < n {
            let lanes = (n - start).min(8);
            let mut packet = packet_of(&queue.origin, &queue.dir, None, start, lanes);
            let mut hits = Hit8::NONE;
            self.geo.intersect8(&mut packet, &mut hits, Coherence::Auto);
            // The distances are the rays' shortened tmax; lanes past the queue's end dropped.
            let mut hits = Hit8 { mask: hits.mask & lane_mask((1 << lanes) - 1), t: packet.tmax, ..hits };
            if let Some(moving) = self.geo.moving_groups() {
                // The moving groups, 8 lanes at their 8 paths' times (from their keys: a path's
                // rays share their camera sample's pixel and sample), beyond which each lane's
                // static hit (packet.tmax) stands, as the reference's `AtTime` traces them.
                let s = &self.scene.settings;
                let mut times = [0.0f32; 8];
                for (l, t) in times.iter_mut().enumerate().take(lanes) {
                    *t = sample_time(&self.scene.motion.shutter, queue.key(start + l, s.seed), s.aa, s.pattern);
                }
                moving.closest8(&packet, f32x8::from(times), &mut hits);
                self.stats.moving_rays += lanes as u64;
            }
            queue.hits[start / 8] = hits;
            start += lanes;
        }
        self.clock.stop(if d == 0 { Stage::ClosestHit } else { Stage::Secondary }, timer);
    }
}
