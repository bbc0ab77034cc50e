//! The packet engine: wavefront stages over an image tile, with a ray queue per depth and
//! shadow-ray queues, one per light (the shape of pbrt-v4's wavefront integrator).
//!
//! Per tile: the camera stage fills the depth-1 queue with rays from the jittered pixel grid,
//! a 4×2 pixel block's rays of one sub-sample to a packet. Processing a queue traces it in
//! packets of 8 (closest hit), then shades the rays 8 at a time, as the scalar engine's
//! [`shade`] shades each ray and bit-equal to it (tests/engine_equality.rs): surface points
//! ([`surface_points8`]), the ambient term, ray offsets and point lights ([`point_lights8`],
//! one shadow ray per shading point per light) 8 lanes wide; the disk lights' samples of the
//! 8 points 8 at a time, one point's next to each other ([`disk_lights8`]); mirror and
//! refracted rays 8 lanes wide ([`Parents8`]), a glossy lobe per lane, 8 directions at a time
//! ([`Reflection::directions8`]).
//! Contributions go straight into the tile's framebuffer, shadow rays into their light's
//! shadow queue (traced as packets with any-hit early exit; one light's rays to a packet, so
//! its directions agree), reflection, gloss and refraction rays into the next depth's queue,
//! the 8 lanes' mirror rays, then their refracted rays, next to each other so packets stay
//! coherent.
//! When self hits are counted, each ray is shaded by [`shade`] itself.
//!
//! Stages are built only when a worker needs them: the queue of depth d + 1 is made the first
//! time a ray of that depth is spawned, so a scene without reflective or transmissive materials
//! has one ray queue (and no secondary stage) per worker. Each stage is timed once per queue it
//! processes (not per ray), nested stages subtracted from the stage that triggered them: see
//! [`StageClock`].
//!
//! Every queue has a fixed capacity: a full queue is processed before more rays are added
//! (a full next-depth queue is processed first, depth first), so the memory per worker is
//! bounded by `QUEUE_CAPACITY × (max depth + 1 + shadow queues)` rays, whatever the sample
//! counts ([`arena_bound`]). Queues live in a bumpalo arena per worker, made with the worker
//! and emptied (lengths set to 0, nothing cleared) between the tiles it takes: nothing in the
//! stage loop allocates from the global heap. (Made per tile, zero-filled, they were 17% of
//! soft_shadow's instructions.)

use super::direct_lighting::{Receivers8, ShadowRays8, disk_lights8, point_lights8};
use super::framebuffer::{PixelSum, to_fixed8};
use super::glossy_reflection::Reflection;
use super::light_sampling::has_disk;
use super::secondary8::{Parents8, SecondaryRays8};
use super::shading::{
    CameraRays8, PathRay, RayKind, ShadeSink, camera_ray, camera_rays8, count_ray, reflection, shade,
    shading_colors_with,
};
use super::stats::{Stage, StageTimes, TraceStats};
use super::surface8::{Hits8, offset_ray_origin8, surface_points8};
use super::texture_lookup8::texels8;
use super::tile_queue::TileQueue;
use super::tile_sink::TileSink;
use super::{Region, RenderOptions};
use crate::accel::{PacketBvh, PrimitiveSet};
use crate::geometry::Ray;
use crate::packet::ray_packet::{Vec3x8, lane_mask, lanes_in, store_packed, store_packed_u32};
use crate::packet::{HitPacket, RayPacket};
use crate::sampling::SampleKey;
use crate::scene::{CameraFrame, Scene};
use bumpalo::Bump;
use bumpalo::collections::Vec as BVec;
use glam::Vec3;
use rayon::prelude::*;
use std::time::Instant;
use wide::f32x8;

/// Rays per queue before it is processed. Measured: see PERF.md.
pub const QUEUE_CAPACITY: usize = 1024;

/// Bytes left unused after each queue column (one cache line).
const COLUMN_SLACK: usize = 64;

/// Shadow queues per worker at most: light i's shadow rays go to queue i mod this, so a
/// packet holds one light's rays (rays toward two lights fail the coherence test and go lane
/// by lane). Measured: see PERF.md.
pub const SHADOW_QUEUES: usize = 4;

/// The shadow queues a worker has for `scene`: one per light, at most [`SHADOW_QUEUES`].
pub fn shadow_queues(scene: &Scene) -> usize {
    scene.lights.len().clamp(1, SHADOW_QUEUES)
}

/// Set in a shadow ray's slot when it starts at a secondary ray's hit: such rays land all over
/// the scene, and their packets are traced by [`PacketBvh::occluded8_scattered`]. (Slots stay
/// below it: a tile holds fewer than 2³¹ pixels, checked in [`render_region`].)
const FROM_SECONDARY: u32 = 1 << 31;

/// A fixed-capacity column of a queue, allocated in the worker's arena, with a cache line of
/// slack after it. A column of 1024 f32s is 4 KiB, and the L1 set of an address is its bits
/// 6–11: columns allocated back to back would put element i of every column in one set, and a
/// queue's 11 to 15 columns (8 ways) would evict each other at every push and every read.
/// Staggered, they fall in neighbouring sets. (valgrind's cache simulation, cols238: ~13 L1
/// misses per secondary ray pushed, one per column.)
fn column<T: Copy + Default>(bump: &Bump, cap: usize) -> &mut [T] {
    let slack = COLUMN_SLACK.div_ceil(std::mem::size_of::<T>());
    &mut bump.alloc_slice_fill_copy(cap + slack, T::default())[..cap]
}

fn columns3(bump: &Bump, cap: usize) -> [&mut [f32]; 3] {
    [column(bump, cap), column(bump, cap), column(bump, cap)]
}

/// Secondary or camera rays of one depth, structure of arrays: columns of one fixed capacity
/// and one length (a push is one store per field, no per-column length or capacity check).
struct RayQueue<'b> {
    len: usize,
    origin: [&'b mut [f32]; 3],
    dir: [&'b mut [f32]; 3],
    throughput: [&'b mut [f32]; 3],
    split: &'b mut [f32],
    /// Index of the pixel in the tile's framebuffer.
    slot: &'b mut [u32],
    /// The sampling key's pixel, sample and path (the seed is the scene's).
    key_pixel: &'b mut [u32],
    key_sample: &'b mut [u32],
    key_path: &'b mut [u64],
    kind: &'b mut [u8],
    /// Closest hits of the rays, a packet's 8 at a time (`hits[i / 8]` holds ray i's), filled
    /// by the closest-hit stage.
    hits: &'b mut [Hits8],
}

/// Every ray kind in declaration order: a queued kind is stored as `kind as u8`, its index here.
const KINDS: [RayKind; 4] = [RayKind::Camera, RayKind::Reflection, RayKind::Gloss, RayKind::Refraction];
const _: () = assert!(
    matches!(KINDS[RayKind::Camera as usize], RayKind::Camera)
        && matches!(KINDS[RayKind::Reflection as usize], RayKind::Reflection)
        && matches!(KINDS[RayKind::Gloss as usize], RayKind::Gloss)
        && matches!(KINDS[RayKind::Refraction as usize], RayKind::Refraction)
);

impl<'b> RayQueue<'b> {
    fn new(bump: &'b Bump, cap: usize) -> Self {
        RayQueue {
            len: 0,
            origin: columns3(bump, cap),
            dir: columns3(bump, cap),
            throughput: columns3(bump, cap),
            split: column(bump, cap),
            slot: column(bump, cap),
            key_pixel: column(bump, cap),
            key_sample: column(bump, cap),
            key_path: column(bump, cap),
            kind: column(bump, cap),
            hits: bump.alloc_slice_fill_copy(cap.div_ceil(8), Hits8::NONE),
        }
    }
    /// A queue of no capacity (holds the place of one being processed).
    fn empty() -> Self {
        RayQueue {
            len: 0,
            origin: [&mut [], &mut [], &mut []],
            dir: [&mut [], &mut [], &mut []],
            throughput: [&mut [], &mut [], &mut []],
            split: &mut [],
            slot: &mut [],
            key_pixel: &mut [],
            key_sample: &mut [],
            key_path: &mut [],
            kind: &mut [],
            hits: &mut [],
        }
    }
    fn len(&self) -> usize {
        self.len
    }
    /// Appends a ray; the caller has processed a full queue first.
    #[inline]
    fn push(&mut self, pr: &PathRay, slot: u32) {
        let i = self.len;
        for c in 0..3 {
            self.origin[c][i] = pr.ray.origin[c];
            self.dir[c][i] = pr.ray.dir[c];
            self.throughput[c][i] = pr.throughput[c];
        }
        self.split[i] = pr.split;
        self.slot[i] = slot;
        self.key_pixel[i] = pr.key.pixel;
        self.key_sample[i] = pr.key.sample;
        self.key_path[i] = pr.key.path;
        self.kind[i] = pr.kind as u8;
        self.len = i + 1;
    }
    /// Appends 8 camera rays from `eye` (throughput and split 1), as 8 [`push`](Self::push)es
    /// of the rays [`camera_ray`] makes would.
    #[inline]
    fn push_camera8(&mut self, eye: Vec3, rays: &CameraRays8, slots: &[u32; 8]) {
        let i = self.len;
        let dir = [rays.dir.x.to_array(), rays.dir.y.to_array(), rays.dir.z.to_array()];
        for c in 0..3 {
            self.origin[c][i..i + 8].fill(eye[c]);
            self.dir[c][i..i + 8].copy_from_slice(&dir[c]);
            self.throughput[c][i..i + 8].fill(1.0);
        }
        self.split[i..i + 8].fill(1.0);
        self.slot[i..i + 8].copy_from_slice(slots);
        for (l, key) in rays.keys.iter().enumerate() {
            self.key_pixel[i + l] = key.pixel;
            self.key_sample[i + l] = key.sample;
            self.key_path[i + l] = key.path;
        }
        self.kind[i..i + 8].fill(RayKind::Camera as u8);
        self.len = i + 8;
    }
    /// Appends the rays of `rays.mask`, lane i's for the pixel of `slots[i]` with the key of
    /// (`pixel[i]`, `sample[i]`, `rays.path[i]`), as their [`push`](Self::push)es in lane order
    /// would; the caller has left room for 8.
    #[inline]
    fn push8(&mut self, rays: &SecondaryRays8, kind: RayKind, slots: &[u32; 8], pixel: &[u32; 8], sample: &[u32; 8]) {
        let (i, m) = (self.len, rays.mask);
        let (o, d, t) = (&rays.origin, &rays.dir, &rays.throughput);
        for (c, (o, (d, t))) in [(o.x, (d.x, t.x)), (o.y, (d.y, t.y)), (o.z, (d.z, t.z))].into_iter().enumerate() {
            store_packed(o, m, &mut self.origin[c][i..]);
            store_packed(d, m, &mut self.dir[c][i..]);
            store_packed(t, m, &mut self.throughput[c][i..]);
        }
        store_packed(rays.split, m, &mut self.split[i..]);
        store_packed_u32(slots, m, &mut self.slot[i..]);
        store_packed_u32(pixel, m, &mut self.key_pixel[i..]);
        store_packed_u32(sample, m, &mut self.key_sample[i..]);
        let path = &mut self.key_path[i..i + 8];
        for (j, l) in lanes_in(m, 8).enumerate() {
            path[j] = rays.path[l];
        }
        self.kind[i..i + 8].fill(kind as u8);
        self.len = i + m.count_ones() as usize;
    }
    #[inline]
    fn key(&self, i: usize, seed: u64) -> SampleKey {
        SampleKey { seed, pixel: self.key_pixel[i], sample: self.key_sample[i], path: self.key_path[i] }
    }
    #[inline]
    fn path_ray(&self, i: usize, seed: u64, depth: u32) -> PathRay {
        let v = |a: &[&'b mut [f32]; 3]| Vec3::new(a[0][i], a[1][i], a[2][i]);
        PathRay {
            ray: Ray::new(v(&self.origin), v(&self.dir)),
            key: self.key(i, seed),
            kind: KINDS[self.kind[i] as usize],
            depth,
            throughput: v(&self.throughput),
            split: self.split[i],
        }
    }
}

/// Shadow rays and what each adds to its pixel when unoccluded (columns as [`RayQueue`]).
struct ShadowQueue<'b> {
    len: usize,
    origin: [&'b mut [f32]; 3],
    dir: [&'b mut [f32]; 3],
    tmax: &'b mut [f32],
    contribution: [&'b mut [f32]; 3],
    slot: &'b mut [u32],
}

impl<'b> ShadowQueue<'b> {
    fn new(bump: &'b Bump, cap: usize) -> Self {
        ShadowQueue {
            len: 0,
            origin: columns3(bump, cap),
            dir: columns3(bump, cap),
            tmax: column(bump, cap),
            contribution: columns3(bump, cap),
            slot: column(bump, cap),
        }
    }
}

/// Elements `start..start + lanes` (lanes ≤ 8) of a column as 8 lanes, the missing ones 0.
#[inline(always)]
fn load8(a: &[f32], start: usize, lanes: usize) -> f32x8 {
    if lanes == 8 {
        return f32x8::from(<[f32; 8]>::try_from(&a[start..start + 8]).expect("8 lanes"));
    }
    let mut x = [0.0f32; 8];
    x[..lanes].copy_from_slice(&a[start..start + lanes]);
    f32x8::from(x)
}

/// Packs rays `start..start + n` (n ≤ 8) of a queue's columns into a packet; a full packet is
/// loaded straight from the columns.
#[inline(always)]
fn packet_of(
    origin: &[&mut [f32]; 3],
    dir: &[&mut [f32]; 3],
    tmax: Option<&[f32]>,
    start: usize,
    n: usize,
) -> RayPacket {
    if n == 8 {
        let load = |a: &[f32]| f32x8::from(<[f32; 8]>::try_from(&a[start..start + 8]).expect("8 lanes"));
        let v = |a: &[&mut [f32]; 3]| Vec3x8 { x: load(a[0]), y: load(a[1]), z: load(a[2]) };
        let tmax = tmax.map_or(f32x8::INFINITY, load);
        return RayPacket::new(v(origin), v(dir), f32x8::ZERO, tmax);
    }
    let mut rays = [Ray::new(Vec3::ZERO, Vec3::X); 8];
    for (l, r) in rays.iter_mut().enumerate().take(n) {
        let i = start + l;
        *r = Ray {
            origin: Vec3::new(origin[0][i], origin[1][i], origin[2][i]),
            dir: Vec3::new(dir[0][i], dir[1][i], dir[2][i]),
            tmin: 0.0,
            tmax: tmax.map_or(f32::INFINITY, |t| t[i]),
        };
    }
    RayPacket::from_rays(&rays[..n])
}

/// Seconds per stage of one worker. A stage's time excludes the stages it triggers (a full
/// shadow queue flushed from shading counts as shadow time, not shading time): each timed
/// section subtracts what was attributed to any stage while it ran.
#[derive(Default)]
struct StageClock {
    times: StageTimes,
    /// Seconds attributed to any stage so far.
    attributed: f64,
}

impl StageClock {
    #[inline]
    fn start(&self) -> (Instant, f64) {
        (Instant::now(), self.attributed)
    }
    #[inline]
    fn stop(&mut self, stage: Stage, (t0, before): (Instant, f64)) {
        let own = (t0.elapsed().as_secs_f64() - (self.attributed - before)).max(0.0);
        *self.times.get_mut(stage) += own;
        self.attributed += own;
    }
}

struct TileEngine<'a, 'b> {
    scene: &'a Scene,
    prims: &'a PrimitiveSet,
    bvh: &'a PacketBvh,
    aa_weight: f32,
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

/// The sink of one shading call: which pixel and which depth the results belong to.
struct Sink<'e, 'a, 'b> {
    engine: &'e mut TileEngine<'a, 'b>,
    slot: u32,
    depth: usize,
}

impl Sink<'_, '_, '_> {
    /// The index of the next depth's queue, built the first time a ray of that depth appears.
    #[inline]
    fn next_queue(&mut self) -> usize {
        let next = self.depth + 1;
        self.engine.make_queue(next);
        next
    }
}

impl ShadeSink for Sink<'_, '_, '_> {
    #[inline]
    fn add(&mut self, c: Vec3) {
        self.engine.fb[self.slot as usize].add(c);
    }
    /// (Only when self hits are counted, which shades a ray at a time: no light index here,
    /// so every such ray goes to the first queue.)
    #[inline]
    fn shadow(&mut self, ray: Ray, c: Vec3) {
        let e = &mut *self.engine;
        if e.shadows[0].len >= e.capacity {
            e.flush_shadows(0);
        }
        let q = &mut e.shadows[0];
        let i = q.len;
        for k in 0..3 {
            q.origin[k][i] = ray.origin[k];
            q.dir[k][i] = ray.dir[k];
            q.contribution[k][i] = c[k];
        }
        q.tmax[i] = ray.tmax;
        q.slot[i] = self.slot | if self.depth > 0 { FROM_SECONDARY } else { 0 };
        q.len = i + 1;
        e.peak_queue = e.peak_queue.max(q.len);
    }
    /// A glossy lobe's rays made 8 at a time ([`Reflection::directions8`]) and stored 8 at a
    /// time into the next depth's queue; the mirror ray, and every ray when self hits are
    /// counted, as the reference makes them.
    #[inline]
    fn reflect(&mut self, prims: &PrimitiveSet, refl: &Reflection, stats: &mut TraceStats) {
        if refl.n == 1 || refl.count_self_hits_of.is_some() {
            return refl.spawn(prims, self, stats);
        }
        let next = self.next_queue();
        let (e, slot) = (&mut *self.engine, self.slot);
        refl.directions8(|rays| {
            if e.queues[next].len() + 8 > e.capacity {
                e.process(next);
            }
            let q = &mut e.queues[next];
            let (i, n) = (q.len, rays.n);
            for (c, d) in [rays.dir.x, rays.dir.y, rays.dir.z].iter().enumerate() {
                q.origin[c][i..i + 8].fill(refl.origin[c]);
                q.dir[c][i..i + 8].copy_from_slice(d.as_array());
                q.throughput[c][i..i + 8].fill(refl.throughput[c]);
            }
            q.split[i..i + 8].fill(refl.split);
            q.slot[i..i + 8].fill(slot);
            q.key_pixel[i..i + 8].fill(refl.key.pixel);
            q.key_sample[i..i + 8].fill(refl.key.sample);
            q.key_path[i..i + 8].copy_from_slice(&rays.path);
            q.kind[i..i + 8].fill(RayKind::Gloss as u8);
            q.len = i + n;
            e.peak_queue = e.peak_queue.max(q.len);
        });
    }
    #[inline]
    fn spawn(&mut self, child: PathRay) {
        let next = self.next_queue();
        if self.engine.queues[next].len() >= self.engine.capacity {
            self.engine.process(next);
        }
        let q = &mut self.engine.queues[next];
        q.push(&child, self.slot);
        self.engine.peak_queue = self.engine.peak_queue.max(q.len());
    }
}

impl<'a, 'b> TileEngine<'a, 'b> {
    /// Traces and shades queue `d` (rays of depth d + 1); its children go to queue d + 1.
    fn process(&mut self, d: usize) {
        let mut queue = std::mem::replace(&mut self.queues[d], RayQueue::empty());
        let seed = self.scene.settings.seed;
        let (scene, prims, aa_weight) = (self.scene, self.prims, self.aa_weight);
        let n = queue.len();

        // Closest hit: the whole queue in packets of 8.
        let timer = self.clock.start();
        let mut start = 0;
        while start < n {
            let lanes = (n - start).min(8);
            let mut packet = packet_of(&queue.origin, &queue.dir, None, start, lanes);
            let mut hits = HitPacket::default();
            self.bvh.intersect8(&mut packet, &mut hits);
            let lanes_hit = hits.hit.to_bitmask() & ((1 << lanes) - 1);
            queue.hits[start / 8] = Hits8 { lanes: lanes_hit, t: packet.tmax, prim: hits.prim, u: hits.u, v: hits.v };
            start += lanes;
        }
        self.clock.stop(if d == 0 { Stage::ClosestHit } else { Stage::Secondary }, timer);

        // Shading: every ray of the queue with its hit, 8 at a time; the reference's shade a
        // ray at a time when self hits are counted.
        let timer = self.clock.start();
        // The queue's counters, merged once (the sink borrows the engine, and with it its own).
        let mut st = TraceStats::default();
        if scene.settings.count_self_hits {
            for i in 0..n {
                let pr = queue.path_ray(i, seed, d as u32 + 1);
                count_ray(pr.kind, &mut st);
                let hit = queue.hits[i / 8].lane(i % 8);
                let mut sink = Sink { engine: self, slot: queue.slot[i], depth: d };
                shade(scene, prims, &pr, hit, aa_weight, &mut sink, &mut st);
            }
        } else {
            // Rays per kind and camera hits, counted per queue (no branch per ray).
            let (mut kinds, mut camera_hits) = ([0u64; 4], 0u64);
            for start in (0..n).step_by(8) {
                self.shade8(&queue, start, (n - start).min(8), d, &mut kinds, &mut camera_hits, &mut st);
            }
            let r = &mut st.rays;
            for (kind, count) in KINDS.into_iter().zip(kinds) {
                *match kind {
                    RayKind::Camera => &mut r.camera,
                    RayKind::Reflection => &mut r.reflection,
                    RayKind::Gloss => &mut r.gloss,
                    RayKind::Refraction => &mut r.refraction,
                } += count;
            }
            st.camera_hits += camera_hits;
        }
        self.stats += st;
        self.clock.stop(Stage::Shading, timer);
        queue.len = 0;
        self.queues[d] = queue;
    }

    /// Shades rays `start..start + lanes` (lanes ≤ 8) of `queue` (depth d + 1), as [`shade`]
    /// shades each: surface points, ambient, ray offsets and point lights 8 lanes wide, disk
    /// lights 8 samples at a time, mirror and refracted rays 8 lanes wide, glossy lobes per lane.
    #[allow(clippy::too_many_arguments)]
    fn shade8(
        &mut self,
        queue: &RayQueue,
        start: usize,
        lanes: usize,
        d: usize,
        kinds: &mut [u64; 4],
        camera_hits: &mut u64,
        st: &mut TraceStats,
    ) {
        let (scene, prims) = (self.scene, self.prims);
        let load3 = |a: &[&mut [f32]; 3]| Vec3x8 {
            x: load8(a[0], start, lanes),
            y: load8(a[1], start, lanes),
            z: load8(a[2], start, lanes),
        };
        let (origin, dir, throughput) = (load3(&queue.origin), load3(&queue.dir), load3(&queue.throughput));
        let mut slots = [0u32; 8];
        slots[..lanes].copy_from_slice(&queue.slot[start..start + lanes]);
        let hits = &queue.hits[start / 8];
        let hit_bits = hits.lanes;
        for l in 0..lanes {
            let kind = queue.kind[start + l];
            kinds[kind as usize] += 1;
            *camera_hits += (kind == RayKind::Camera as u8 && hit_bits & (1 << l) != 0) as u64;
        }
        let w = throughput.scale(f32x8::splat(self.aa_weight));
        let escaped = ((1u32 << lanes) - 1) & !hit_bits;
        if escaped != 0 {
            self.add8(&slots, w * Vec3x8::splat(scene.background), escaped, st);
        }
        if hit_bits == 0 {
            return;
        }
        let sp = surface_points8(scene, prims, hits, origin, dir);
        let prim = hits.prim;

        // The material colours after the texture, lane by lane.
        let (mut ambient, mut diffuse, mut specular) = ([[0.0f32; 8]; 3], [[0.0f32; 8]; 3], [[0.0f32; 8]; 3]);
        let mut reflectivity = [[0.0f32; 8]; 3];
        let mut shininess = [0.0f32; 8];
        let (mut lit, mut shiny, mut secondary) = (0u32, 0u32, 0u32);
        let textured = sp.textured & hit_bits;
        let texels = if textured != 0 { texels8(scene, &sp.material, &sp.uv, textured) } else { [Vec3::ZERO; 8] };
        let mut rest = hit_bits;
        while rest != 0 {
            let l = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            let m = &scene.materials[sp.material[l] as usize];
            let c = shading_colors_with(m, m.texture.map(|t| (&scene.textures[t as usize], texels[l])));
            for a in 0..3 {
                (ambient[a][l], diffuse[a][l], specular[a][l]) = (c.ambient[a], c.diffuse[a], c.specular[a]);
                reflectivity[a][l] = c.reflectivity[a];
            }
            shininess[l] = m.shininess;
            // Gated on the colours after the texture: GL_BLEND can turn a black coefficient on.
            let has_specular = c.specular.max_element() > 0.0;
            lit |= ((c.diffuse.max_element() > 0.0 || has_specular) as u32) << l;
            shiny |= (has_specular as u32) << l;
            secondary |= ((c.reflectivity.max_element() > 0.0 || m.transmits()) as u32) << l;
        }
        let cols = |a: [[f32; 8]; 3]| Vec3x8 { x: f32x8::from(a[0]), y: f32x8::from(a[1]), z: f32x8::from(a[2]) };
        self.add8(&slots, w * Vec3x8::splat(scene.ambient) * cols(ambient), hit_bits, st);
        // Where shadow and reflected rays start: offset from the surface along ng.
        let above = offset_ray_origin8(sp.p, sp.p_error, sp.ng);

        if lit != 0 {
            let shadow_slots = if d == 0 { slots } else { slots.map(|s| s | FROM_SECONDARY) };
            let rx = Receivers8 {
                origin: above,
                ns: sp.ns,
                ng: sp.ng,
                view: -dir,
                diffuse: cols(diffuse),
                specular: cols(specular),
                has_specular: lane_mask(shiny),
                shininess,
            };
            if self.has_point_lights {
                point_lights8(scene, &rx, w, lit, st, |li, rays| self.push_shadows8(li, rays, &shadow_slots));
            }
            if self.has_disk_lights {
                let seed = scene.settings.seed;
                let key = |l: usize| queue.key(start + l, seed);
                disk_lights8(scene, &rx, sp.p, w, key, lit, st, |li, rays, of| {
                    self.push_shadows8(li, rays, &of.map(|l| shadow_slots[l as usize]))
                });
            }
        }

        if d as u32 + 1 >= scene.settings.max_depth {
            return;
        }
        // Which secondary rays each lane spawns, as spawn_secondaries decides: a mirror ray or
        // a glossy lobe where Kr' > 0, a refracted ray where the material transmits.
        let (mut mirror, mut glossy, mut transmit) = (0u32, 0u32, 0u32);
        let (mut transmission, mut eta) = ([[0.0f32; 8]; 3], [0.0f32; 8]);
        for l in lanes_in(secondary & hit_bits, 8) {
            let m = &scene.materials[sp.material[l] as usize];
            let kr = Vec3::new(reflectivity[0][l], reflectivity[1][l], reflectivity[2][l]);
            if kr.max_element() > 0.0 {
                *if m.gloss.grid_n() == 1 { &mut mirror } else { &mut glossy } |= 1 << l;
            }
            if m.transmits() {
                transmit |= 1 << l;
                for (a, t) in transmission.iter_mut().enumerate() {
                    t[l] = m.transmission[a];
                }
                eta[l] = if sp.entering & (1 << l) != 0 { 1.0 / m.ior } else { m.ior };
            }
        }
        let seed = scene.settings.seed;
        // Glossy lobes per lane, 8 directions at a time (Sink::reflect).
        for l in lanes_in(glossy, 8) {
            let pr = queue.path_ray(start + l, seed, d as u32 + 1);
            let (spl, kr) = (sp.lane(l), Vec3::new(reflectivity[0][l], reflectivity[1][l], reflectivity[2][l]));
            let m = &scene.materials[spl.material as usize];
            if let Some(refl) = reflection(scene, &pr, &spl, m, kr, above.lane(l), prim[l], st) {
                Sink { engine: self, slot: slots[l], depth: d }.reflect(prims, &refl, st);
            }
        }
        if mirror | transmit == 0 {
            return;
        }
        // Mirror and refracted rays 8 lanes wide.
        let (mut pixel, mut sample, mut path) = ([0u32; 8], [0u32; 8], [0u64; 8]);
        for l in 0..lanes {
            (pixel[l], sample[l], path[l]) =
                (queue.key_pixel[start + l], queue.key_sample[start + l], queue.key_path[start + l]);
        }
        let parents = Parents8 {
            dir,
            throughput,
            split: load8(queue.split, start, lanes),
            path,
            p: sp.p,
            p_error: sp.p_error,
            ng: sp.ng,
            ns: sp.ns,
            above,
        };
        let cutoff = scene.settings.cutoff;
        if mirror != 0 {
            let (rays, cut) = parents.mirror8(cols(reflectivity), mirror, cutoff);
            st.cutoff_rays += cut.count_ones() as u64;
            self.push_secondaries8(d + 1, &rays, RayKind::Reflection, &slots, &pixel, &sample);
        }
        if transmit != 0 {
            let (rays, cut) = parents.refraction8(cols(transmission), f32x8::from(eta), transmit, cutoff);
            st.cutoff_rays += cut.count_ones() as u64;
            self.push_secondaries8(d + 1, &rays, RayKind::Refraction, &slots, &pixel, &sample);
        }
    }

    /// Makes queue `d` (and any shallower one missing) the first time a ray of its depth appears.
    #[inline]
    fn make_queue(&mut self, d: usize) {
        while self.queues.len() <= d {
            let q = RayQueue::new(self.bump, self.capacity);
            self.queues.push(q);
        }
    }

    /// Appends `rays` to queue `next` (rays of depth next + 1), made if new and processed
    /// first if it has no room for 8.
    #[inline]
    fn push_secondaries8(
        &mut self,
        next: usize,
        rays: &SecondaryRays8,
        kind: RayKind,
        slots: &[u32; 8],
        pixel: &[u32; 8],
        sample: &[u32; 8],
    ) {
        if rays.mask == 0 {
            return;
        }
        self.make_queue(next);
        if self.queues[next].len() + 8 > self.capacity {
            self.process(next);
        }
        let q = &mut self.queues[next];
        q.push8(rays, kind, slots, pixel, sample);
        self.peak_queue = self.peak_queue.max(q.len());
    }

    /// Adds contribution lane i of `c` to the pixel of `slots[i]`, for the lanes of `lanes`;
    /// a non-finite one is counted and dropped (the reference's add, 8 lanes at a time).
    #[inline]
    fn add8(&mut self, slots: &[u32; 8], c: Vec3x8, lanes: u32, st: &mut TraceStats) {
        let finite = (c.x.is_finite() & c.y.is_finite() & c.z.is_finite()).to_bitmask();
        st.nonfinite_samples += (lanes & !finite).count_ones() as u64;
        let mut rest = lanes & finite;
        // One or two lanes (an escaped ray or two): the scalar conversion, not three 8-lane
        // ones (the threshold is a guess, not measured).
        if rest.count_ones() < 3 {
            while rest != 0 {
                let l = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                self.fb[slots[l] as usize].add(c.lane(l));
            }
            return;
        }
        // Non-finite lanes zeroed: to_fixed8 reads every lane.
        let ok = lane_mask(rest);
        let f = [c.x, c.y, c.z].map(|x| to_fixed8(ok.select(x, f32x8::ZERO).as_array()));
        while rest != 0 {
            let l = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            self.fb[slots[l] as usize].add_fixed([f[0][l], f[1][l], f[2][l]]);
        }
    }

    /// Appends the rays of `rays` toward light `light` to its shadow queue, lane i's for the
    /// pixel of `slots[i]` (with [`FROM_SECONDARY`] where it starts at a secondary ray's hit).
    #[inline]
    fn push_shadows8(&mut self, light: usize, rays: &ShadowRays8, slots: &[u32; 8]) {
        // (One light, the common case: no division.)
        let n = self.shadows.len();
        let k = if n == 1 { 0 } else { light % n };
        if self.shadows[k].len + 8 > self.capacity {
            self.flush_shadows(k);
        }
        let q = &mut self.shadows[k];
        let (i, m) = (q.len, rays.mask);
        let (o, dir, c) = (&rays.origin, &rays.dir, &rays.contribution);
        for (k, (o, (d, c))) in [(o.x, (dir.x, c.x)), (o.y, (dir.y, c.y)), (o.z, (dir.z, c.z))].into_iter().enumerate()
        {
            store_packed(o, m, &mut q.origin[k][i..]);
            store_packed(d, m, &mut q.dir[k][i..]);
            store_packed(c, m, &mut q.contribution[k][i..]);
        }
        store_packed(rays.dist, m, &mut q.tmax[i..]);
        store_packed_u32(slots, m, &mut q.slot[i..]);
        let i = i + m.count_ones() as usize;
        q.len = i;
        self.peak_queue = self.peak_queue.max(i);
    }

    /// Traces shadow queue `k` and adds the contributions of its unoccluded rays.
    fn flush_shadows(&mut self, k: usize) {
        let timer = self.clock.start();
        let q = &mut self.shadows[k];
        let n = q.len;
        let mut start = 0;
        while start < n {
            let lanes = (n - start).min(8);
            let mut packet = packet_of(&q.origin, &q.dir, Some(&*q.tmax), start, lanes);
            let scattered = q.slot[start..start + lanes].iter().fold(0, |a, s| a | s) & FROM_SECONDARY != 0;
            let occluded =
                if scattered { self.bvh.occluded8_scattered(&mut packet) } else { self.bvh.occluded8_mut(&mut packet) };
            if lanes == 8 {
                // A full packet's contributions made fixed point 8 at a time, then added.
                let c = |k: usize| <&[f32; 8]>::try_from(&q.contribution[k][start..start + 8]).expect("8 lanes");
                let f = [to_fixed8(c(0)), to_fixed8(c(1)), to_fixed8(c(2))];
                let mut lit = !occluded & 0xFF;
                while lit != 0 {
                    let lane = lit.trailing_zeros() as usize;
                    lit &= lit - 1;
                    let slot = q.slot[start + lane] & !FROM_SECONDARY;
                    self.fb[slot as usize].add_fixed([f[0][lane], f[1][lane], f[2][lane]]);
                }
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

    /// Processes every queue, shallowest first (processing one only fills deeper ones).
    fn drain(&mut self) {
        // Processing queue d may build queue d + 1: read the length each time.
        let mut d = 0;
        while d < self.queues.len() {
            if self.queues[d].len() > 0 {
                self.process(d);
            }
            d += 1;
        }
        for k in 0..self.shadows.len() {
            self.flush_shadows(k);
        }
    }

    /// A worker's engine: its queues live in `bump` for all the tiles it renders (only the
    /// camera rays' queue now; deeper ones are made when a ray is spawned into them).
    fn new(
        scene: &'a Scene,
        prims: &'a PrimitiveSet,
        bvh: &'a PacketBvh,
        capacity: usize,
        tile_pixels: usize,
        bump: &'b Bump,
    ) -> Self {
        let aa = scene.settings.aa;
        let depth = scene.settings.max_depth as usize;
        let mut queues = BVec::with_capacity_in(depth + 1, bump);
        queues.push(RayQueue::new(bump, capacity));
        TileEngine {
            scene,
            prims,
            bvh,
            aa_weight: 1.0 / (aa * aa) as f32,
            capacity,
            queues,
            shadows: BVec::from_iter_in((0..shadow_queues(scene)).map(|_| ShadowQueue::new(bump, capacity)), bump),
            fb: BVec::with_capacity_in(tile_pixels, bump),
            has_point_lights: scene.lights.iter().any(|l| !has_disk(l)),
            has_disk_lights: scene.lights.iter().any(has_disk),
            stats: TraceStats::default(),
            peak_queue: 0,
            clock: StageClock::default(),
            bump,
        }
    }

    /// Renders one tile (every queue is empty before and after); its pixels, row by row, go
    /// to `pixels`.
    fn render_tile(
        &mut self,
        frame: &CameraFrame,
        tile: Region,
        pixels: &mut Vec<Vec3>,
    ) -> (TraceStats, QueueMemory, StageTimes) {
        let (scene, capacity) = (self.scene, self.capacity);
        let aa = scene.settings.aa;
        let (w, h) = (tile.width(), tile.height());
        self.fb.clear();
        self.fb.resize((w * h) as usize, PixelSum::default());
        self.stats = TraceStats::default();
        self.clock = StageClock::default();
        self.peak_queue = 0;
        let e = self;
        let seed = scene.settings.seed;
        let width = scene.camera.width;
        // Camera stage: per sub-sample, 4×2 pixel blocks, one packet each.
        let timer = e.clock.start();
        for s in 0..aa * aa {
            for by in (tile.y0..tile.y1).step_by(2) {
                for bx in (tile.x0..tile.x1).step_by(4) {
                    if e.queues[0].len() + 8 > capacity {
                        e.process(0);
                    }
                    let pattern = scene.settings.pattern;
                    if bx + 4 <= tile.x1 && by + 2 <= tile.y1 {
                        // A whole block: its 8 rays made 8 lanes at once, in the same order.
                        let xs = std::array::from_fn(|i| bx + (i as u32 % 4));
                        let ys = std::array::from_fn(|i| by + (i as u32 / 4));
                        let rays = camera_rays8(frame, seed, width, &xs, &ys, s, aa, pattern);
                        let slots = std::array::from_fn(|i| (ys[i] - tile.y0) * w + (xs[i] - tile.x0));
                        e.queues[0].push_camera8(frame.eye, &rays, &slots);
                    } else {
                        for y in by..(by + 2).min(tile.y1) {
                            for x in bx..(bx + 4).min(tile.x1) {
                                let pr = camera_ray(frame, seed, width, x, y, s, aa, pattern);
                                e.queues[0].push(&pr, (y - tile.y0) * w + (x - tile.x0));
                            }
                        }
                    }
                    e.peak_queue = e.peak_queue.max(e.queues[0].len());
                }
            }
        }
        e.clock.stop(Stage::Camera, timer);
        e.drain();
        let memory = QueueMemory {
            peak_queue_rays: e.peak_queue,
            arena_bytes: e.bump.allocated_bytes(),
            ray_queues: e.queues.len(),
        };
        pixels.clear();
        pixels.extend(e.fb.iter().map(PixelSum::value));
        (e.stats, memory, e.clock.times)
    }
}

/// What one worker's queues used, read after each tile it rendered.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct QueueMemory {
    /// Longest any queue got during the tile (at most [`QUEUE_CAPACITY`]).
    pub peak_queue_rays: usize,
    /// Bytes the worker's arena held: its queues and the tile's pixel sums.
    pub arena_bytes: usize,
    /// Ray queues (depths) the worker has built so far: 1 when no secondary ray was spawned.
    pub ray_queues: usize,
}

impl QueueMemory {
    pub fn max(self, o: QueueMemory) -> QueueMemory {
        QueueMemory {
            peak_queue_rays: self.peak_queue_rays.max(o.peak_queue_rays),
            arena_bytes: self.arena_bytes.max(o.arena_bytes),
            ray_queues: self.ray_queues.max(o.ray_queues),
        }
    }
}

/// The most a worker's arena can need for one tile: (max depth + 1) ray queues and
/// `shadow_queues` shadow queues of `capacity` rays each, and the tile's pixel sums;
/// independent of sample counts.
pub fn arena_bound(max_depth: u32, capacity: usize, tile_pixels: usize, shadow_queues: usize) -> usize {
    // origin, dir, throughput, split; slot, key pixel, key sample; path; kind (15 columns,
    // each with its slack); and the closest hits, a packet's at a time
    let ray = 10 * 4 + 3 * 4 + 8 + 1;
    let queue = capacity * ray + capacity.div_ceil(8) * std::mem::size_of::<Hits8>() + 15 * COLUMN_SLACK;
    // origin, dir, tmax, contribution; slot (11 columns)
    let shadow = capacity * (10 * 4 + 4) + 11 * COLUMN_SLACK;
    let pixels = tile_pixels * std::mem::size_of::<PixelSum>();
    // 4096: the arena's own chunk headers and alignment.
    (max_depth as usize + 1) * queue + shadow_queues * shadow + pixels + 4096
}

/// Renders `region` with the packet engine into `sink`.
pub(super) fn render_region(
    scene: &Scene,
    prims: &PrimitiveSet,
    bvh: &PacketBvh,
    region: Region,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
    sink: &TileSink,
) -> (QueueMemory, StageTimes) {
    let frame = scene.camera.frame();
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
            let mut engine = TileEngine::new(scene, prims, bvh, queue_len, ts * ts, &bump);
            let (mut memory, mut times) = (QueueMemory::default(), StageTimes::default());
            let mut pixels = Vec::with_capacity(ts * ts);
            while let Some(tile) = queue.next() {
                let (st, m, t) = engine.render_tile(&frame, tile, &mut pixels);
                sink.put(tile, &pixels, st);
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
