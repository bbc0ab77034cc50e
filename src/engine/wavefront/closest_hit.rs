//! The closest-hit stage: a queue's rays traced in packets of 8, their hits kept beside them
//! for the shading stage.

use super::TileEngine;
use super::queues::{RayQueue, packet_of};
use crate::film::Stage;
use crate::sampling::time::sample_time;
use glam::Vec3;
use octoray_intersect::accel::Coherence;
use octoray_intersect::geometry::Hit8;
use octoray_intersect::geometry::Ray;
use octoray_intersect::geometry::vec3x8::lane_mask;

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
            if let Some(moving) = self.geo.moving() {
                // The moving groups, one ray at a time at its path's time (from its key: a
                // path's rays share their camera sample's pixel and sample), as the
                // reference's `AtTime` traces them after the static tree.
                let s = &self.scene.settings;
                for l in 0..lanes {
                    let i = start + l;
                    let time = sample_time(&self.scene.motion.shutter, queue.key(i, s.seed), s.aa, s.pattern);
                    let v = |a: &[&mut [f32]; 3]| Vec3::new(a[0][i], a[1][i], a[2][i]);
                    let ray = Ray::new(v(&queue.origin), v(&queue.dir));
                    if let Some(h) = moving.closest(&ray, time, hits.lane(l)) {
                        hits.set_lane(l, &h);
                    }
                }
                self.stats.moving_rays += lanes as u64;
            }
            queue.hits[start / 8] = hits;
            start += lanes;
        }
        self.clock.stop(if d == 0 { Stage::ClosestHit } else { Stage::Secondary }, timer);
    }
}
