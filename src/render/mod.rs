//! Engines, tiles and the render entry point.

pub mod diff;
pub mod direct_lighting;
pub mod framebuffer;
pub mod glossy_reflection;
pub mod light_sampling;
pub mod scalar;
pub mod secondary8;
pub mod shading;
pub mod stats;
pub mod surface;
pub mod surface8;
pub mod texture_lookup8;
mod tile_queue;
mod tile_sink;
pub mod wavefront;

pub use framebuffer::{Framebuffer, PixelSum};
pub use stats::{RayCounts, Stage, StageTimes, TraceStats};

use crate::accel::{Aggregate, BruteForce, Bvh, PacketBvh, PrimitiveSet};
use crate::geometry::{Real, TriangleTest};
use crate::scene::Scene;
use crate::{Error, Result};
use rayon::prelude::*;
use scalar::ScalarTracer;
use std::time::Instant;
use tile_queue::TileQueue;
use tile_sink::TileSink;

/// A rectangle of the image, [x0, x1) × [y0, y1) in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Region {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Region {
    pub fn full(width: u32, height: u32) -> Self {
        Region { x0: 0, y0: 0, x1: width, y1: height }
    }
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }
    /// Parses `x0,y0,x1,y1` and checks it lies inside a `width`×`height` image.
    pub fn parse(s: &str, width: u32, height: u32) -> Result<Region> {
        let v: Vec<&str> = s.split(',').map(str::trim).collect();
        let nums: Option<Vec<u32>> = v.iter().map(|x| x.parse().ok()).collect();
        let bad = || {
            Error::msg(format!(
                "--region `{s}`: expected x0,y0,x1,y1 (four whole numbers, x0 < x1 <= {width}, y0 < y1 <= {height})"
            ))
        };
        match nums.as_deref() {
            Some(&[x0, y0, x1, y1]) if x0 < x1 && y0 < y1 && x1 <= width && y1 <= height => {
                Ok(Region { x0, y0, x1, y1 })
            }
            _ => Err(bad()),
        }
    }
}

/// Which acceleration the engine uses: the BVH, or every primitive for every ray (tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AccelKind {
    #[default]
    Bvh,
    BruteForce,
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
            let prims = PrimitiveSet::from_scene_with(scene, opts.triangle_test);
            let bvh = PacketBvh::build(&prims);
            stats.build_seconds = t0.elapsed().as_secs_f64();
            stats.bvh_nodes = bvh.nodes.len();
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

/// The scalar engine in precision R: its BVH (or brute force), then the tiles.
#[allow(clippy::too_many_arguments)]
fn render_scalar<R: Real>(
    scene: &Scene,
    prims: &PrimitiveSet<R>,
    region: Region,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
    t0: Instant,
    stats: &mut RenderStats,
    sink: &TileSink,
) {
    let bvh = Bvh::build(prims);
    stats.build_seconds = t0.elapsed().as_secs_f64();
    stats.bvh_nodes = bvh.nodes.len();
    stats.bvh_bytes = bvh.memory_bytes();
    let t1 = Instant::now();
    match opts.accel {
        AccelKind::Bvh => render_tiles(scene, prims, &bvh, region, opts, progress, sink),
        AccelKind::BruteForce => render_tiles(scene, prims, &BruteForce { prims }, region, opts, progress, sink),
    };
    stats.render_seconds = t1.elapsed().as_secs_f64();
}

fn render_tiles<R: Real, A: Aggregate<R>>(
    scene: &Scene,
    prims: &PrimitiveSet<R>,
    agg: &A,
    region: Region,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
    sink: &TileSink,
) {
    let cam = &scene.camera;
    let tracer = ScalarTracer { scene, prims, agg };
    let frame = cam.frame();
    let aa = scene.settings.aa;
    let aa_weight = R::ONE / R::from_u32(aa * aa);
    let seed = scene.settings.seed;
    let queue = TileQueue::new(region, opts.tile_size, opts.tile_order);
    (0..queue.workers()).into_par_iter().for_each(|_| {
        let mut px = Vec::new();
        while let Some(tile) = queue.next() {
            let mut stats = TraceStats::default();
            px.clear();
            for y in tile.y0..tile.y1 {
                for x in tile.x0..tile.x1 {
                    let mut acc = PixelSum::default();
                    for s in 0..aa * aa {
                        let pr = shading::camera_ray::<R>(&frame, seed, cam.width, x, y, s, aa, scene.settings.pattern);
                        tracer.trace(&pr, aa_weight, &mut acc, &mut stats);
                    }
                    px.push(acc.value());
                }
            }
            sink.put(tile, &px, stats);
            progress((tile.width() * tile.height()) as u64);
        }
    });
}
