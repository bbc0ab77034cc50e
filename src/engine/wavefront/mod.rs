//! The packet engine: wavefront stages over an image tile, with a ray queue per depth and
//! shadow-ray queues, one per light (the shape of pbrt-v4's wavefront integrator).
//!
//! Per tile, the stages run in this order (`TileEngine::render_tile`, `TileEngine::process`):
//! - `camera`: rays from the jittered pixel grid into the depth-1 queue, a 4×2 pixel block's
//!   rays of one sub-sample to a packet;
//! - per depth, shallowest first: `closest_hit` traces the queue in packets of 8; `escaped`
//!   adds the background for its rays that hit nothing; `shading` shades the others 8 at a
//!   time, as the scalar engine's `shade` shades each and bit-equal to it (tests/engines):
//!   contributions go straight into the tile's framebuffer, shadow rays into their light's
//!   shadow queue, reflection, gloss and refraction rays into the next depth's queue (the 8
//!   lanes' mirror rays, then their refracted rays, next to each other so packets stay
//!   coherent);
//! - `shadow`: the shadow queues traced as packets with any-hit early exit (one light's rays to
//!   a packet, so its directions agree), the unoccluded rays' contributions added.
//!
//! Stages hand work on only through `enqueue`, one method per work item (camera rays, mirror
//! and refracted rays, a glossy lobe, a reference path ray, shadow rays), which makes room
//! first: a full ray queue runs its stages at once, a full shadow queue is traced.
//!
//! Stages are built only when a worker needs them: the queue of depth d + 1 is made the first
//! time a ray of that depth is spawned, so a scene without reflective or transmissive materials
//! has one ray queue (and no secondary stage) per worker. Each stage is timed once per queue it
//! processes (not per ray), nested stages subtracted from the stage that triggered them: see
//! `clock`.
//!
//! Every queue has a fixed capacity: a full queue is processed before more rays are added
//! (a full next-depth queue is processed first, depth first), so the memory per worker is
//! bounded by `QUEUE_CAPACITY × (max depth + 1 + shadow queues)` rays, whatever the sample
//! counts ([`arena_bound`]). Queues live in a bumpalo arena per worker, made with the worker
//! and emptied (lengths set to 0, nothing cleared) between the tiles it takes: nothing in the
//! stage loop allocates from the global heap (queues made per tile and zero-filled would cost
//! a large share of a render's instructions).

mod camera;
mod clock;
mod closest_hit;
mod enqueue;
mod escaped;
mod memory;
mod queues;
mod shading;
mod shadow;

pub use memory::{QUEUE_CAPACITY, QueueMemory, arena_bound, shadow_queues};

use crate::engine::PacketGeometry;
use crate::engine::RenderOptions;
use crate::engine::tiles::TileQueue;
use crate::film::tile_sink::TileSink;
use crate::film::{PixelSum, Region, SampleRange, StageTimes, TraceStats};
use crate::sampling::light::has_disk;
use crate::scene::{CameraFrame, Scene};
use bumpalo::Bump;
use bumpalo::collections::Vec as BVec;
use clock::StageClock;
use queues::{RayQueue, ShadowQueue};
use rayon::prelude::*;

/// Set in a shadow ray's slot when it starts at a secondary ray's hit: such rays land all over
/// the scene, and their packets are traced with [`Coherence::Scattered`](octoray_intersect::accel::Coherence::Scattered). (Slots stay
/// below it: a tile holds fewer than 2³¹ pixels, checked in [`render_region`].)
const FROM_SECONDARY: u32 = 1 << 31;

struct TileEngine<'a, 'b> {
    scene: &'a Scene,
    geo: &'a PacketGeometry<'a>,
    aa_weight: f32,
    /// The AA samples rendered (all of the grid, or a job's range).
    samples: SampleRange,
    capacity: usize,
    /// queues[d] holds rays of depth d + 1.
    queues: BVec<'b, RayQueue<'b>>,
    /// Shadow rays, light i's in queue i mod [`SHADOW_QUEUES`].
    shadows: BVec<'b, ShadowQueue<'b>>,
    fb: BVec<'b, PixelSum>,
    /// The scene has lights sampled at their centre / on a disk (which light stages run).
    has_point_lights: bool,
    has_disk_lights: bool,
    stats: TraceStats,
    /// Longest any queue of this tile got (rays).
    peak_queue: usize,
    clock: StageClock,
    bump: &'b Bump,
}

impl<'a, 'b> TileEngine<'a, 'b> {
    /// Runs the stages of queue `d` (rays of depth d + 1), in order; what they hand on goes to
    /// the shadow queues and to queue d + 1.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn process(&mut self, d: usize) {
        let mut queue = std::mem::replace(&mut self.queues[d], RayQueue::empty());
        self.closest_hit_stage(&mut queue, d);
        self.escaped_stage(&queue);
        self.shade_stage(&queue, d);
        queue.len = 0;
        self.queues[d] = queue;
    }

    /// Makes queue `d` (and any shallower one missing) the first time a ray of its depth appears.
    #[inline]
    fn make_queue(&mut self, d: usize) {
        while self.queues.len() <= d {
            let q = RayQueue::new(self.bump, self.capacity);
            self.queues.push(q);
        }
    }

    /// Renders one tile (every queue is empty before and after); its pixel sums, row by row,
    /// are left in `self.fb`. The stages: camera rays into the depth-1 queue; then depth by
    /// depth, each queue's closest hits, its escaped rays, its shading (which fills the shadow
    /// queues and the next depth's queue); last the shadow rays left in their queues. A queue
    /// that fills up on the way runs its stages at once (see `enqueue`).
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn render_tile(&mut self, frame: &CameraFrame, tile: Region) -> (TraceStats, QueueMemory, StageTimes) {
        self.fb.clear();
        self.fb.resize((tile.width() * tile.height()) as usize, PixelSum::default());
        self.stats = TraceStats::default();
        self.clock = StageClock::default();
        self.peak_queue = 0;
        self.camera_stage(frame, tile);
        // Shading queue d may make queue d + 1: the next depth is read after each.
        let mut d = 0;
        while d < self.queues.len() {
            if self.queues[d].len() > 0 {
                self.process(d);
            }
            d += 1;
        }
        for k in 0..self.shadows.len() {
            self.shadow_stage(k);
        }
        let memory = QueueMemory {
            peak_queue_rays: self.peak_queue,
            arena_bytes: self.bump.allocated_bytes(),
            ray_queues: self.queues.len(),
        };
        (self.stats, memory, self.clock.times)
    }

    /// A worker's engine: its queues live in `bump` for all the tiles it renders (only the
    /// camera rays' queue now; deeper ones are made when a ray is spawned into them).
    fn new(
        scene: &'a Scene,
        geo: &'a PacketGeometry<'a>,
        samples: SampleRange,
        capacity: usize,
        tile_pixels: usize,
        bump: &'b Bump,
    ) -> Self {
        octoray_intersect::simd::isa::require();
        let aa = scene.settings.aa;
        let depth = scene.settings.max_depth as usize;
        let mut queues = BVec::with_capacity_in(depth + 1, bump);
        queues.push(RayQueue::new(bump, capacity));
        TileEngine {
            scene,
            geo,
            aa_weight: 1.0 / (aa * aa) as f32,
            samples,
            capacity,
            queues,
            shadows: BVec::from_iter_in(
                (0..shadow_queues(scene)).map(|_| ShadowQueue::new(bump, capacity, geo.moving().is_some())),
                bump,
            ),
            fb: BVec::with_capacity_in(tile_pixels, bump),
            has_point_lights: scene.lights.iter().any(|l| !has_disk(l)),
            has_disk_lights: scene.lights.iter().any(has_disk),
            stats: TraceStats::default(),
            peak_queue: 0,
            clock: StageClock::default(),
            bump,
        }
    }
}

/// Renders `region` with the packet engine into `sink`.
pub(super) fn render_region(
    scene: &Scene,
    geo: &PacketGeometry,
    region: Region,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
    sink: &TileSink,
) -> (QueueMemory, StageTimes) {
    let frame = opts.frame(scene);
    // The camera stage adds 8 rays at a time, so a queue holds at least that.
    let queue_len = opts.queue_capacity.max(8);
    // One chunk big enough for the worst tile: the arena never grows after the first tile.
    let ts = opts.tile_size.max(1) as usize;
    assert!(ts * ts < FROM_SECONDARY as usize, "tile size {ts}: a tile must hold fewer than 2^31 pixels");
    let capacity = arena_bound(scene.settings.max_depth, queue_len, ts * ts, shadow_queues(scene));
    // Each worker takes the next tile until none is left (`TileQueue`), and keeps its arena
    // and queues from tile to tile (made once, not cleared and refilled per tile).
    let queue = TileQueue::new(region, opts.tile_size, opts.tile_order);
    (0..queue.workers())
        .into_par_iter()
        .map(|_| {
            let bump = Bump::with_capacity(capacity);
            let samples = opts.sample_range(scene.settings.aa);
            let mut engine = TileEngine::new(scene, geo, samples, queue_len, ts * ts, &bump);
            let (mut memory, mut times) = (QueueMemory::default(), StageTimes::default());
            while let Some(tile) = queue.next() {
                // SAFETY: a TileEngine exists only after `isa::require` (TileEngine::new).
                let (st, m, t) = unsafe { engine.render_tile(&frame, tile) };
                sink.put(tile, &engine.fb, st);
                progress((tile.width() * tile.height()) as u64);
                memory = memory.max(m);
                times += t;
            }
            (memory, times)
        })
        .reduce(
            || (QueueMemory::default(), StageTimes::default()),
            |(m, mut t), (m2, t2)| {
                t += t2;
                (m.max(m2), t)
            },
        )
}
