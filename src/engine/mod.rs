//! The engines and the render entry point: the scalar reference (`scalar`, one ray at a time,
//! depth first) and the packet engine (`wavefront`, SIMD packets through wavefront stages), both
//! taking tiles from one queue (`tiles`) and summing pixels into the film.

pub mod estimate;
pub mod instanced;
pub mod motion;
mod packet_geometry;
mod prepared;
pub mod scalar;
mod scene_primitives;
pub mod tiles;
pub mod wavefront;

pub use estimate::{RayEstimate, estimate_rays};
pub use octoray_intersect::AccelLayout;
pub use packet_geometry::PacketGeometry;
pub use prepared::{PacketScene, render_planned};
pub use scene_primitives::{ScenePrimitiveSet, ScenePrimitives};

use octoray_intersect::accel::{BuildStages, PrimitiveSet};

use crate::film::tile_sink::TileSink;
use crate::film::{Framebuffer, PixelSum, Region, SampleRange, StageTimes, TraceStats};
use crate::scene::{CameraFrame, Scene};
use crate::{Error, Result};
use octoray_intersect::kernels::TriangleTest;
use scalar::{render_scalar, render_scalar_instanced};
use std::time::Instant;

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

/// How a scene is rendered, beside what the scene file sets (its camera and
/// [`crate::scene::RenderSettings`]): the engine, threads, region or AA samples, tiles and the
/// acceleration structure. Every choice gives the same image but for `engine` scalar64 (double
/// precision), `triangle_test`, `region` (a crop) and `samples` (a share of the AA grid).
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
    /// Render only these AA samples of each pixel's grid (None: all of them), each weighted
    /// 1/aa² as in the whole render, so that renders of ranges add up to it.
    pub samples: Option<SampleRange>,
    /// Keep the pixels' fixed-point sums in [`RenderOutput::sums`] (for a partial file).
    pub keep_sums: bool,
    /// Render through this view instead of the scene camera's: the same framing at another
    /// resolution, for the low-resolution preview that balances a frame's jobs
    /// (`distributed::jobs`). Pixels are numbered in it, so its image is not a crop of the
    /// camera's.
    pub view: Option<CameraFrame>,
}

impl RenderOptions {
    /// The AA samples to render for an `aa`×`aa` grid.
    pub fn sample_range(&self, aa: u32) -> SampleRange {
        self.samples.unwrap_or(SampleRange::all(aa))
    }
    /// The view rendered: [`Self::view`] or the scene's camera.
    pub fn frame(&self, scene: &Scene) -> CameraFrame {
        self.view.unwrap_or_else(|| scene.camera.frame())
    }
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
            samples: None,
            keep_sums: false,
            view: None,
        }
    }
}

/// What a render did and how long it took: the rays traced per kind, the phases' seconds, the
/// tree built, and for the packet engine its queues and per-stage seconds.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RenderStats {
    pub trace: TraceStats,
    pub build_seconds: f64,
    /// Packet engine: seconds of each stage of the BVH build (zero for the scalar engine).
    #[serde(skip)]
    pub build_stages: BuildStages,
    /// Planning a job's share on the build (its preview) before the render; 0 without one.
    pub preview_seconds: f64,
    pub render_seconds: f64,
    pub bvh_nodes: usize,
    pub bvh_bytes: usize,
    /// Packet engine: the largest queue and arena any worker needed for a tile.
    pub queues: wavefront::QueueMemory,
    /// Packet engine: seconds per stage, summed over workers (0 for the scalar engine).
    pub stages: StageTimes,
}

impl RenderStats {
    /// Rays traced per second of the render, in millions (0 for a render that took no time).
    pub fn mrays_per_second(&self) -> f64 {
        if self.render_seconds > 0.0 { self.trace.rays.total() as f64 / self.render_seconds / 1e6 } else { 0.0 }
    }
}

/// A render's result: the image (of its region), and what the render did.
pub struct RenderOutput {
    pub image: Framebuffer,
    /// With [`RenderOptions::keep_sums`]: the region's pixel sums, row-major.
    pub sums: Option<Vec<PixelSum>>,
    /// Rays traced per row of the region, top row first (a tile's rays spread evenly over its
    /// rows, the remainder on its first): what the preview of a split measures.
    pub row_rays: Vec<u64>,
    pub stats: RenderStats,
}

/// Renders `scene` (or `opts.region` of it) with the engine `opts.engine` names: the packet
/// engine by default, or the scalar reference (f32 or f64); the packet engine and the f32
/// reference give the same image bit for bit. `progress` is called with the number of pixels
/// each finished tile covered.
pub fn render(scene: &Scene, opts: &RenderOptions, progress: &(dyn Fn(u64) + Sync)) -> Result<RenderOutput> {
    if let Some(why) = octoray_intersect::simd::isa::unsupported() {
        return Err(Error::msg(why));
    }
    check_options(scene, opts)?;
    with_threads(opts.threads, || render_inner(scene, opts, progress))
}

/// The sample range and region of `opts` fit the scene's grid and view.
fn check_options(scene: &Scene, opts: &RenderOptions) -> Result<()> {
    let (aa, cam) = (scene.settings.aa, opts.frame(scene));
    if let Some(s) = opts.samples
        && (s.is_empty() || s.end > aa * aa)
    {
        return Err(Error::msg(format!("samples {s}: expected a range A..B with A < B <= {} (aa {aa})", aa * aa)));
    }
    if let Some(r) = opts.region
        && (r.x0 >= r.x1 || r.y0 >= r.y1 || r.x1 > cam.width || r.y1 > cam.height)
    {
        let (w, h) = (cam.width, cam.height);
        return Err(Error::msg(format!("region {r:?} is empty or outside the {w}x{h} image")));
    }
    instanced::check_instanced(scene)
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
    match opts.engine {
        Engine::Packet => PacketScene::build_layout(scene, opts.triangle_test, opts.layout).render(opts, progress),
        Engine::Scalar if scene.is_instanced() => film_pass(scene, opts, |sink, stats| {
            render_scalar_instanced::<f32>(scene, opts.triangle_test, opts, progress, t0, stats, sink)
        }),
        Engine::Scalar64 if scene.is_instanced() => film_pass(scene, opts, |sink, stats| {
            render_scalar_instanced::<f64>(scene, opts.triangle_test, opts, progress, t0, stats, sink)
        }),
        Engine::Scalar => {
            let prims = PrimitiveSet::<f32>::from_scene_in(scene, opts.triangle_test);
            film_pass(scene, opts, |sink, stats| render_scalar(scene, &prims, opts, progress, t0, stats, sink))
        }
        Engine::Scalar64 => {
            let prims = PrimitiveSet::<f64>::from_scene_in(scene, opts.triangle_test);
            film_pass(scene, opts, |sink, stats| render_scalar(scene, &prims, opts, progress, t0, stats, sink))
        }
    }
}

/// The region `opts` renders: its region, or the whole view.
fn region_of(scene: &Scene, opts: &RenderOptions) -> Region {
    let f = opts.frame(scene);
    opts.region.unwrap_or(Region::full(f.width, f.height))
}

/// Runs `render` into a fresh film of `opts`' region and collects the output.
fn film_pass(scene: &Scene, opts: &RenderOptions, render: impl FnOnce(&TileSink, &mut RenderStats)) -> RenderOutput {
    let sink = TileSink::new(region_of(scene, opts), opts.keep_sums);
    let mut stats = RenderStats::default();
    render(&sink, &mut stats);
    let (image, sums, row_rays, trace) = sink.finish();
    stats.trace = trace;
    RenderOutput { image, sums, row_rays, stats }
}
