//! The scalar reference engine: one ray at a time, depth first. Shadow rays are traced the
//! moment shading asks for them and secondary rays recursively, so a pixel's contributions are
//! produced in one fixed order: ambient, each light sample in turn, then each child's subtree
//! (the pixel's fixed-point sum makes the order irrelevant to the result).
//!
//! Generic over the float type R: f32 is the reference the packet engine must match bit for
//! bit; f64 (`--engine scalar64`) measures what f32 costs (PERF.md section 7).

use super::instanced::{Instanced, Placements};
use super::motion::{AtTime, Moving, MovingGroups};
use super::scene_primitives::mesh_primitive_set;
use super::tiles::TileQueue;
use super::{AccelKind, RenderOptions, RenderStats};
use crate::film::Region;
use crate::film::framebuffer::PixelSum;
use crate::film::stats::TraceStats;
use crate::film::tile_sink::TileSink;
use crate::sampling::pixel::camera_ray;
use crate::sampling::time::sample_time;
use crate::scene::Scene;
use crate::shading::geometry::HitGeometry;
use crate::shading::shade::{PathRay, ShadeSink, count_ray, shade};
use octoray_intersect::accel::{Aggregate, BruteForce, Bvh, PrimitiveSet};
use octoray_intersect::geometry::{Ray, Real};
use octoray_intersect::kernels::TriangleTest;
use rayon::prelude::*;
use std::time::Instant;

/// The scalar engine's moving groups: each group's primitives in precision R and its BVH.
pub type ScalarMoving<'a, R> = Moving<'a, 'a, PrimitiveSet<R>, Bvh<'a, R>>;

pub struct ScalarTracer<'a, A: Aggregate<R>, R: Real = f32, G: HitGeometry<R> = PrimitiveSet<R>> {
    pub scene: &'a Scene,
    pub prims: &'a G,
    pub agg: &'a A,
    /// The moving primitives (None: nothing moves, and tracing is as without motion).
    pub moving: Option<&'a ScalarMoving<'a, R>>,
    pub precision: std::marker::PhantomData<R>,
}

struct DepthFirst<'t, 'a, A: Aggregate<R>, R: Real, G: HitGeometry<R>> {
    tracer: &'t ScalarTracer<'a, A, R, G>,
    /// The path's time (its camera sample's).
    time: f32,
    aa_weight: R,
    acc: &'t mut PixelSum,
    stats: &'t mut TraceStats,
}

impl<A: Aggregate<R>, R: Real, G: HitGeometry<R>> ShadeSink<R> for DepthFirst<'_, '_, A, R, G> {
    #[inline]
    fn add(&mut self, c: R::V3) {
        self.acc.add(c);
    }
    #[inline]
    fn shadow(&mut self, ray: Ray<R>, c: R::V3) {
        self.stats.rays.shadow += 1;
        let blocked = match self.tracer.moving {
            None => self.tracer.agg.occluded(&ray),
            Some(m) => {
                self.stats.moving_rays += 1;
                self.tracer.agg.occluded(&ray) || m.occluded(&ray, self.time)
            }
        };
        if !blocked {
            self.acc.add(c);
        }
    }
    #[inline]
    fn spawn(&mut self, child: PathRay<R>) {
        // SAFETY: a tracer exists only inside `render_tiles`, after `isa::require`.
        unsafe { self.tracer.trace(&child, self.time, self.aa_weight, self.acc, self.stats) };
    }
}

impl<A: Aggregate<R>, R: Real, G: HitGeometry<R>> ScalarTracer<'_, A, R, G> {
    /// Traces `pr` (of a path at `time`) and adds its contributions (scaled by `aa_weight` and
    /// its throughput) to `acc`.
    ///
    /// # Safety
    /// Compiled for AVX2 (`simd::isa`): called from code compiled for it, or after
    /// `isa::require()`.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub fn trace(&self, pr: &PathRay<R>, time: f32, aa_weight: R, acc: &mut PixelSum, stats: &mut TraceStats) {
        count_ray(pr.kind, stats);
        // The sink needs `stats` too: shade through a local copy and merge it back.
        let mut local = TraceStats::default();
        match self.moving {
            None => {
                let hit = self.agg.intersect(&pr.ray);
                let mut sink = DepthFirst { tracer: self, time, aa_weight, acc, stats: &mut local };
                shade(self.scene, self.prims, pr, hit, aa_weight, &mut sink, stats);
            }
            Some(moving) => {
                stats.moving_rays += 1;
                let at = AtTime { agg: self.agg, geo: self.prims, moving, time };
                let hit = at.intersect(&pr.ray);
                let mut sink = DepthFirst { tracer: self, time, aa_weight, acc, stats: &mut local };
                shade(self.scene, &at, pr, hit, aa_weight, &mut sink, stats);
            }
        }
        *stats += local;
    }
}

/// The scalar engine in precision R: its BVH (or brute force), then the tiles.
#[allow(clippy::too_many_arguments)]
pub(super) fn render_scalar<R: Real>(
    scene: &Scene,
    prims: &PrimitiveSet<R>,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
    t0: Instant,
    stats: &mut RenderStats,
    sink: &TileSink,
) {
    let bvh = Bvh::build(prims);
    // The moving groups' primitives and trees (none for a static scene).
    let groups = MovingGroups::of(scene);
    let sets: Vec<PrimitiveSet<R>> =
        groups.iter().flat_map(|g| &g.meshes).map(|&m| mesh_primitive_set::<R>(scene, m, opts.triangle_test)).collect();
    let trees: Vec<Bvh<R>> = sets.iter().map(Bvh::build).collect();
    let moving = groups.as_ref().map(|groups| Moving { groups, prims: &sets, accels: &trees });
    stats.build_seconds = t0.elapsed().as_secs_f64();
    stats.bvh_nodes = bvh.nodes.len() + trees.iter().map(|t| t.nodes.len()).sum::<usize>();
    stats.bvh_bytes = bvh.memory_bytes() + trees.iter().map(Bvh::memory_bytes).sum::<usize>();
    let t1 = Instant::now();
    let region = super::region_of(scene, opts);
    let moving = moving.as_ref();
    octoray_intersect::simd::isa::require();
    // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
    unsafe {
        match opts.accel {
            AccelKind::Bvh => render_tiles(scene, prims, &bvh, moving, region, opts, progress, sink),
            AccelKind::BruteForce => {
                render_tiles(scene, prims, &BruteForce { prims }, moving, region, opts, progress, sink)
            }
        }
    };
    stats.render_seconds = t1.elapsed().as_secs_f64();
}

/// The scalar engine on an instanced scene: each mesh's primitives in precision R and their
/// BVH (or brute force), the top-level tree over the placements, then the tiles.
pub(super) fn render_scalar_instanced<R: Real>(
    scene: &Scene,
    test: TriangleTest,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
    t0: Instant,
    stats: &mut RenderStats,
    sink: &TileSink,
) {
    let mut sets = vec![mesh_primitive_set::<R>(scene, scene.own_mesh(), test)];
    sets.extend(
        scene.prototypes.iter().map(|p| mesh_primitive_set::<R>(scene, crate::scene::MeshView::of_prototype(p), test)),
    );
    let placements = Placements::of(scene, &Placements::mesh_bounds(&sets));
    let bvhs: Vec<Bvh<R>> = sets.iter().map(Bvh::build).collect();
    stats.build_seconds = t0.elapsed().as_secs_f64();
    stats.bvh_nodes = bvhs.iter().map(|b| b.nodes.len()).sum::<usize>() + placements.tree.node_count();
    stats.bvh_bytes = bvhs.iter().map(Bvh::memory_bytes).sum::<usize>() + placements.tree.memory_bytes();
    let t1 = Instant::now();
    let region = super::region_of(scene, opts);
    octoray_intersect::simd::isa::require();
    // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
    unsafe {
        match opts.accel {
            AccelKind::Bvh => {
                let geo = Instanced { placements: &placements, prims: &sets, inner: &bvhs };
                render_tiles(scene, &geo, &geo, None, region, opts, progress, sink)
            }
            AccelKind::BruteForce => {
                let brute: Vec<BruteForce<R>> = sets.iter().map(|prims| BruteForce { prims }).collect();
                let geo = Instanced { placements: &placements, prims: &sets, inner: &brute };
                render_tiles(scene, &geo, &geo, None, region, opts, progress, sink)
            }
        }
    };
    stats.render_seconds = t1.elapsed().as_secs_f64();
}

#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
#[allow(clippy::too_many_arguments)]
fn render_tiles<R: Real, A: Aggregate<R>, G: HitGeometry<R>>(
    scene: &Scene,
    prims: &G,
    agg: &A,
    moving: Option<&ScalarMoving<R>>,
    region: Region,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
    sink: &TileSink,
) {
    let tracer = ScalarTracer { scene, prims, agg, moving, precision: std::marker::PhantomData };
    let shutter = scene.motion.shutter;
    let frame = opts.frame(scene);
    let width = frame.width;
    let aa = scene.settings.aa;
    let aa_weight = R::ONE / R::from_u32(aa * aa);
    let seed = scene.settings.seed;
    let samples = opts.sample_range(aa);
    let lens = frame.lens.is_some() && aa > 1;
    let queue = TileQueue::new(region, opts.tile_size, opts.tile_order);
    (0..queue.workers()).into_par_iter().for_each(|_| {
        let mut px = Vec::new();
        while let Some(tile) = queue.next() {
            let mut stats = TraceStats::default();
            px.clear();
            for y in tile.y0..tile.y1 {
                for x in tile.x0..tile.x1 {
                    let mut acc = PixelSum::default();
                    for s in samples.start..samples.end {
                        let (ray, key) = camera_ray::<R>(&frame, seed, width, x, y, s, aa, scene.settings.pattern);
                        let time =
                            if moving.is_some() { sample_time(&shutter, key, aa, scene.settings.pattern) } else { 0.0 };
                        tracer.trace(&PathRay::camera(ray, key), time, aa_weight, &mut acc, &mut stats);
                    }
                    px.push(acc);
                }
            }
            if lens {
                stats.lens_rays += samples.len() as u64 * (tile.width() * tile.height()) as u64;
            }
            sink.put(tile, &px, stats);
            progress((tile.width() * tile.height()) as u64);
        }
    });
}
