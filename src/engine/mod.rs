//! The engines and the render entry point: the scalar reference (`scalar`, one ray at a time,
//! depth first) and the packet engine (`wavefront`, SIMD packets through wavefront stages), both
//! taking tiles from one queue (`tiles`) and summing pixels into the film.

pub mod scalar;
pub mod tiles;
pub mod wavefront;

use crate::accel::config::{LeafLayout, NodeLayout, PacketLayout};
use crate::accel::{BuildOptions, PacketBvh, PrimitiveSet, ScenePrimitives};
use crate::film::tile_sink::TileSink;
use crate::film::{Framebuffer, Region, StageTimes, TraceStats};
use crate::kernels::TriangleTest;
use crate::scene::Scene;
use crate::{Error, Result};
use scalar::render_scalar;
use std::time::Instant;

/// Which acceleration the engine uses: the BVH, or every primitive for every ray (tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AccelKind {
    #[default]
    Bvh,
    BruteForce,
}

/// How the packet engine's acceleration structure stores its leaves (PERF.md section 5). Both
/// give the same images, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AccelLayout {
    /// Leaves of SoA batches of 8 triangles, ready for the SIMD kernels: the faster.
    #[default]
    Fast,
    /// Leaves with their triangles' shared corners stored once (`LeafLayout::Packed`), unpacked
    /// when a ray reaches them, and 8-wide nodes with their child boxes quantised to bytes
    /// (`NodeLayout::Quantised`): about 55% of the memory, a little slower.
    Compact,
}

impl AccelLayout {
    pub fn name(self) -> &'static str {
        match self {
            AccelLayout::Fast => "fast",
            AccelLayout::Compact => "compact",
        }
    }

    pub(crate) fn packet_layout(self) -> PacketLayout {
        match self {
            AccelLayout::Fast => PacketLayout::default(),
            AccelLayout::Compact => {
                PacketLayout { leaves: LeafLayout::Packed, nodes: NodeLayout::Quantised, keep_binary: false }
            }
        }
    }
}

/// Which engine renders: the SIMD packet engine (default), the scalar reference, or the scalar
/// reference in double precision (what f32 costs: PERF.md section 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    #[default]
    Packet,
    Scalar,
    /// The scalar engine instantiated for f64: primitives, rays, traversal and shading in
    /// double precision (BVH boxes stay f32, rounded outward; samples are the same f32 ones).
    Scalar64,
}

impl Engine {
    pub fn name(self) -> &'static str {
        match self {
            Engine::Packet => "packet",
            Engine::Scalar => "scalar",
            Engine::Scalar64 => "scalar64",
        }
    }
}

/// The order tiles are handed to the workers (the image must not depend on it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TileOrder {
    #[default]
    RowMajor,
    Reversed,
    /// A fixed pseudo-random permutation.
    Shuffled(u64),
}

#[derive(Debug, Clone, Copy)]
pub struct RenderOptions {
    /// Worker threads; None uses rayon's global pool (all cores).
    pub threads: Option<usize>,
    pub region: Option<Region>,
    pub tile_size: u32,
    pub tile_order: TileOrder,
    /// Packet engine: rays each stage queue holds before it is traced (at least 8).
    pub queue_capacity: usize,
    /// Acceleration of the scalar engine (the packet engine always uses its packet BVH).
    pub accel: AccelKind,
    /// Layout of the packet engine's packet BVH.
    pub layout: AccelLayout,
    pub engine: Engine,
    /// Ray–triangle test of both engines' aggregates.
    pub triangle_test: TriangleTest,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            threads: None,
            region: None,
            tile_size: 16,
            tile_order: TileOrder::RowMajor,
            queue_capacity: wavefront::QUEUE_CAPACITY,
            accel: AccelKind::Bvh,
            layout: AccelLayout::Fast,
            engine: Engine::Packet,
            triangle_test: TriangleTest::default(),
        }
    }
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RenderStats {
    pub trace: TraceStats,
    pub build_seconds: f64,
    pub render_seconds: f64,
    pub bvh_nodes: usize,
    pub bvh_bytes: usize,
    /// Packet engine: the largest queue and arena any worker needed for a tile.
    pub queues: wavefront::QueueMemory,
    /// Packet engine: seconds per stage, summed over workers (0 for the scalar engine).
    pub stages: StageTimes,
}

impl RenderStats {
    pub fn mrays_per_second(&self) -> f64 {
        if self.render_seconds > 0.0 { self.trace.rays.total() as f64 / self.render_seconds / 1e6 } else { 0.0 }
    }
}

pub struct RenderOutput {
    pub image: Framebuffer,
    pub stats: RenderStats,
}

/// Renders `scene` (or its region) with the scalar reference engine. `progress` is called with
/// the number of pixels each finished tile covered.
pub fn render(scene: &Scene, opts: &RenderOptions, progress: &(dyn Fn(u64) + Sync)) -> Result<RenderOutput> {
    with_threads(opts.threads, || render_inner(scene, opts, progress))
}

/// Runs `f` on a rayon pool of `threads` threads (None: rayon's global pool, all cores).
pub fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T> {
    match threads {
        None => Ok(f()),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| Error::msg(format!("cannot start {n} threads: {e}")))?;
            Ok(pool.install(f))
        }
    }
}

fn render_inner(scene: &Scene, opts: &RenderOptions, progress: &(dyn Fn(u64) + Sync)) -> RenderOutput {
    let t0 = Instant::now();
    let region = opts.region.unwrap_or(Region::full(scene.camera.width, scene.camera.height));
    let mut stats = RenderStats::default();
    let sink = TileSink::new(region);
    match opts.engine {
        Engine::Packet => {
            // The packet engine reads the triangles from the scene: no copy of them.
            let prims = ScenePrimitives::new(scene, opts.triangle_test);
            let bvh = PacketBvh::build_layout(&prims, BuildOptions::PACKET, opts.layout.packet_layout());
            stats.build_seconds = t0.elapsed().as_secs_f64();
            stats.bvh_nodes = bvh.binary_nodes();
            stats.bvh_bytes = bvh.memory_bytes();
            let t1 = Instant::now();
            let (queues, stages) = wavefront::render_region(scene, &prims, &bvh, region, opts, progress, &sink);
            stats.render_seconds = t1.elapsed().as_secs_f64();
            stats.queues = queues;
            stats.stages = stages;
        }
        Engine::Scalar => {
            let prims = PrimitiveSet::<f32>::from_scene_in(scene, opts.triangle_test);
            render_scalar(scene, &prims, region, opts, progress, t0, &mut stats, &sink)
        }
        Engine::Scalar64 => {
            let prims = PrimitiveSet::<f64>::from_scene_in(scene, opts.triangle_test);
            render_scalar(scene, &prims, region, opts, progress, t0, &mut stats, &sink)
        }
    };
    let (image, trace) = sink.finish();
    stats.trace = trace;
    RenderOutput { image, stats }
}
