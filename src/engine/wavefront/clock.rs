//! Seconds per stage of a worker, each stage's own time without the stages it triggered.

use crate::film::{Stage, StageTimes};
use std::time::Instant;

/// Seconds per stage of one worker. A stage's time excludes the stages it triggers (a full
/// shadow queue flushed from shading counts as shadow time, not shading time): each timed
/// section subtracts what was attributed to any stage while it ran.
#[derive(Default)]
pub(super) struct StageClock {
    pub(super) times: StageTimes,
    /// Seconds attributed to any stage so far.
    pub(super) attributed: f64,
}

impl StageClock {
    #[inline]
    pub(super) fn start(&self) -> (Instant, f64) {
        (Instant::now(), self.attributed)
    }
    #[inline]
    pub(super) fn stop(&mut self, stage: Stage, (t0, before): (Instant, f64)) {
        let own = (t0.elapsed().as_secs_f64() - (self.attributed - before)).max(0.0);
        *self.times.get_mut(stage) += own;
        self.attributed += own;
    }
}
