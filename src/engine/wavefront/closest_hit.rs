//! The closest-hit stage: a queue's rays traced in packets of 8, their hits kept beside them
//! for the shading stage.

use super::TileEngine;
use super::queues::{RayQueue, packet_of};
use crate::film::Stage;
use crate::shading::surface8::Hits8;
use octoray_intersect::accel::Coherence;
use octoray_intersect::geometry::HitPacket;

impl TileEngine<'_, '_> {
    /// The closest hits of every ray of `queue` (rays of depth d + 1), into `queue.hits`.
    pub(super) fn closest_hits(&mut self, queue: &mut RayQueue, d: usize) {
        let timer = self.clock.start();
        let n = queue.len();
        let mut start = 0;
        while start < n {
            let lanes = (n - start).min(8);
            let mut packet = packet_of(&queue.origin, &queue.dir, None, start, lanes);
            let mut hits = HitPacket::default();
            self.geo.intersect8(&mut packet, &mut hits, Coherence::Auto);
            let lanes_hit = hits.hit.to_bitmask() & ((1 << lanes) - 1);
            queue.hits[start / 8] = Hits8 { lanes: lanes_hit, t: packet.tmax, prim: hits.prim, u: hits.u, v: hits.v };
            start += lanes;
        }
        self.clock.stop(if d == 0 { Stage::ClosestHit } else { Stage::Secondary }, timer);
    }
}
