//! The shadow stage: shadow rays queued per light (so a packet aims at one light), traced as
//! packets with any-hit early exit, and the contributions of the unoccluded ones added to
//! their pixels.

use super::queues::{load8, packet_of};
use super::{FROM_SECONDARY, TileEngine};
use crate::film::Stage;
use crate::film::framebuffer::{add_fixed_lanes, to_fixed8};
use glam::Vec3;
use octoray_intersect::accel::Coherence;

impl TileEngine<'_, '_> {
    /// Traces shadow queue `k` and adds the contributions of its unoccluded rays.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn shadow_stage(&mut self, k: usize) {
        let timer = self.clock.start();
        let q = &mut self.shadows[k];
        let n = q.len;
        let mut start = 0;
        while start < n {
            let lanes = (n - start).min(8);
            let mut packet = packet_of(&q.origin, &q.dir, Some(&*q.tmax), start, lanes);
            let scattered = q.slot[start..start + lanes].iter().fold(0, |a, s| a | s) & FROM_SECONDARY != 0;
            let mut occluded =
                self.geo.occluded8(&mut packet, if scattered { Coherence::Scattered } else { Coherence::Auto });
            if let Some(moving) = self.geo.moving_groups() {
                // The moving groups, 8 lanes at their paths' times, where the static tree let
                // the rays through.
                let live = !occluded & ((1u32 << lanes) - 1);
                if live != 0 {
                    let rays = packet_of(&q.origin, &q.dir, Some(&*q.tmax), start, lanes);
                    let coherence = if scattered { Coherence::Scattered } else { Coherence::Auto };
                    occluded |= moving.occluded8(&rays, load8(q.time, start, lanes), live, coherence);
                }
                self.stats.moving_rays += lanes as u64;
            }
            if lanes == 8 {
                // A full packet's contributions made fixed point 8 at a time, then added.
                let c = |k: usize| <&[f32; 8]>::try_from(&q.contribution[k][start..start + 8]).expect("8 lanes");
                let f = [to_fixed8(c(0)), to_fixed8(c(1)), to_fixed8(c(2))];
                let lit = !occluded & 0xFF;
                let slots = &q.slot[start..start + 8];
                add_fixed_lanes(&mut self.fb, &f, lit, |l| (slots[l] & !FROM_SECONDARY) as usize);
            } else {
                for lane in 0..lanes {
                    if occluded & (1 << lane) == 0 {
                        let i = start + lane;
                        let c = Vec3::new(q.contribution[0][i], q.contribution[1][i], q.contribution[2][i]);
                        self.fb[(q.slot[i] & !FROM_SECONDARY) as usize].add(c);
                    }
                }
            }
            start += lanes;
        }
        self.stats.rays.shadow += n as u64;
        q.len = 0;
        self.clock.stop(Stage::Shadow, timer);
    }
}
