//! The packet engine's primitives and BVH built once for several renders of one scene: a
//! job's low-resolution preview (which balances the split of a frame) and then its band,
//! so a job pays for one build.

use super::PacketGeometry;
use super::{
    AccelLayout, Engine, RenderOptions, RenderOutput, check_options, film_pass, render_inner, wavefront, with_threads,
};
use crate::Result;
use crate::scene::Scene;
use octoray_intersect::kernels::TriangleTest;
use std::time::Instant;

/// A scene ready for the packet engine: its BVH over the scene's own primitives (no copy of
/// the triangles).
pub struct PacketScene<'s> {
    scene: &'s Scene,
    geo: PacketGeometry<'s>,
    triangle_test: TriangleTest,
    layout: AccelLayout,
    build_seconds: f64,
}

impl<'s> PacketScene<'s> {
    /// Builds the BVH of `scene` in the default layout (on the current rayon pool).
    pub fn build(scene: &'s Scene, triangle_test: TriangleTest) -> Self {
        Self::build_layout(scene, triangle_test, AccelLayout::default())
    }

    /// Builds the BVH of `scene` in `layout` (on the current rayon pool).
    pub fn build_layout(scene: &'s Scene, triangle_test: TriangleTest, layout: AccelLayout) -> Self {
        let t0 = Instant::now();
        let geo = PacketGeometry::build(scene, triangle_test, layout.packet_layout());
        PacketScene { scene, geo, triangle_test, layout, build_seconds: t0.elapsed().as_secs_f64() }
    }

    pub fn scene(&self) -> &'s Scene {
        self.scene
    }

    /// The scene's geometry and its trees (what [`estimate_rays`](super::estimate::estimate_rays)
    /// probes).
    pub fn geometry(&self) -> &PacketGeometry<'s> {
        &self.geo
    }

    /// Renders with the packet engine (whatever `opts.engine` says) on the current rayon pool;
    /// the triangle test and layout are the build's. The stats' build time is the build's, for
    /// every render of it.
    pub fn render(&self, opts: &RenderOptions, progress: &(dyn Fn(u64) + Sync)) -> RenderOutput {
        let opts = RenderOptions { triangle_test: self.triangle_test, layout: self.layout, ..*opts };
        film_pass(self.scene, &opts, |sink, stats| {
            stats.build_seconds = self.build_seconds;
            stats.build_stages = self.geo.build_stages();
            stats.bvh_nodes = self.geo.binary_nodes();
            stats.bvh_bytes = self.geo.memory_bytes();
            let t1 = Instant::now();
            let region = super::region_of(self.scene, &opts);
            let (queues, stages) = wavefront::render_region(self.scene, &self.geo, region, &opts, progress, sink);
            stats.render_seconds = t1.elapsed().as_secs_f64();
            stats.queues = queues;
            stats.stages = stages;
        })
    }

    /// [`Self::render`] after checking `opts` against the scene (region, samples).
    pub fn try_render(&self, opts: &RenderOptions, progress: &(dyn Fn(u64) + Sync)) -> Result<RenderOutput> {
        check_options(self.scene, opts)?;
        Ok(self.render(opts, progress))
    }
}

/// Renders `scene` with the options `plan` chooses, given the scene built for the packet
/// engine (for a preview): with the packet engine the render reuses that build; with a scalar
/// engine `plan` still gets the packet build (so that every engine plans alike) and the render
/// builds its own. Returns the options chosen and the render.
pub fn render_planned(
    scene: &Scene,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
    plan: &(dyn Fn(&PacketScene) -> Result<RenderOptions> + Sync),
) -> Result<(RenderOptions, RenderOutput)> {
    // Before the build: a scene whose placed primitives overflow their numbers cannot be built.
    super::instanced::check_instanced(scene)?;
    with_threads(opts.threads, || {
        let built = PacketScene::build_layout(scene, opts.triangle_test, opts.layout);
        let t0 = Instant::now();
        let chosen = plan(&built)?;
        let preview_seconds = t0.elapsed().as_secs_f64();
        check_options(scene, &chosen)?;
        let mut out = if chosen.engine == Engine::Packet {
            built.render(&chosen, progress)
        } else {
            let build_seconds = built.build_seconds;
            drop(built);
            let mut out = render_inner(scene, &chosen, progress);
            // Both builds were paid for.
            out.stats.build_seconds += build_seconds;
            out
        };
        out.stats.preview_seconds = preview_seconds;
        Ok((chosen, out))
    })?
}
