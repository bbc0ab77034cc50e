//! The stage queues: rays of one depth, and shadow rays, as structure-of-arrays columns of one
//! fixed capacity in the worker's arena, and the packets of 8 read from them. Each work item a
//! stage hands on has its own push: camera rays (one, or a block's 8), mirror and refracted rays
//! 8 lanes wide, a glossy lobe's rays 8 directions at a time, a reference path ray; shadow rays
//! 8 lanes wide or one. Pushes never check room: the engine's `enqueue` methods make it first.

use crate::sampling::SampleKey;
use crate::sampling::pixel::CameraRays8;
use crate::shading::direct_lighting8::ShadowRays8;
use crate::shading::glossy_reflection::{GlossRays8, Reflection};
use crate::shading::secondary8::SecondaryRays8;
use crate::shading::shade::{PathRay, RayKind};
use bumpalo::Bump;
use glam::Vec3;
use octoray_intersect::geometry::Hit8;
use octoray_intersect::geometry::vec3x8::{store_packed, store_packed_u32};
use octoray_intersect::geometry::{Ray, Ray8, Vec3x8};
use octoray_intersect::simd::f32x8;
use octoray_intersect::simd::set_lanes;

/// Bytes left unused after each queue column (one cache line).
pub(super) const COLUMN_SLACK: usize = 64;

/// A fixed-capacity column of a queue, allocated in the worker's arena, with a cache line of
/// slack after it. A column of 1024 f32s is 4 KiB, and the L1 set of an address is its bits
/// 6–11: columns allocated back to back would put element i of every column in one set, and a
/// queue's 11 to 15 columns (8 ways) would evict each other at every push and every read.
/// Staggered, they fall in neighbouring sets (otherwise every push misses L1 once per column).
pub(super) fn column<T: Copy + Default>(bump: &Bump, cap: usize) -> &mut [T] {
    let slack = COLUMN_SLACK.div_ceil(std::mem::size_of::<T>());
    &mut bump.alloc_slice_fill_copy(cap + slack, T::default())[..cap]
}

fn columns3(bump: &Bump, cap: usize) -> [&mut [f32]; 3] {
    [column(bump, cap), column(bump, cap), column(bump, cap)]
}

/// Secondary or camera rays of one depth, structure of arrays: columns of one fixed capacity
/// and one length (a push is one store per field, no per-column length or capacity check).
pub(super) struct RayQueue<'b> {
    pub(super) len: usize,
    pub(super) origin: [&'b mut [f32]; 3],
    pub(super) dir: [&'b mut [f32]; 3],
    pub(super) throughput: [&'b mut [f32]; 3],
    pub(super) split: &'b mut [f32],
    /// Index of the pixel in the tile's framebuffer.
    pub(super) slot: &'b mut [u32],
    /// The sampling key's pixel, sample and path (the seed is the scene's).
    pub(super) key_pixel: &'b mut [u32],
    pub(super) key_sample: &'b mut [u32],
    pub(super) key_path: &'b mut [u64],
    pub(super) kind: &'b mut [u8],
    /// Closest hits of the rays, a packet's 8 at a time (`hits[i / 8]` holds ray i's), filled
    /// by the closest-hit stage.
    pub(super) hits: &'b mut [Hit8],
}

/// Every ray kind in declaration order: a queued kind is stored as `kind as u8`, its index here.
pub(super) const KINDS: [RayKind; 5] =
    [RayKind::Camera, RayKind::Reflection, RayKind::Gloss, RayKind::Refraction, RayKind::Translucency];
const _: () = assert!(
    matches!(KINDS[RayKind::Camera as usize], RayKind::Camera)
        && matches!(KINDS[RayKind::Reflection as usize], RayKind::Reflection)
        && matches!(KINDS[RayKind::Gloss as usize], RayKind::Gloss)
        && matches!(KINDS[RayKind::Refraction as usize], RayKind::Refraction)
        && matches!(KINDS[RayKind::Translucency as usize], RayKind::Translucency)
);

impl<'b> RayQueue<'b> {
    pub(super) fn new(bump: &'b Bump, cap: usize) -> Self {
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
            hits: bump.alloc_slice_fill_copy(cap.div_ceil(8), Hit8::NONE),
        }
    }
    /// A queue of no capacity (holds the place of one being processed).
    pub(super) fn empty() -> Self {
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
    pub(super) fn len(&self) -> usize {
        self.len
    }
    /// Appends a path ray (a camera ray, or a secondary ray the reference made), for the pixel
    /// of `slot`.
    #[inline]
    pub(super) fn push_path_ray(&mut self, pr: &PathRay, slot: u32) {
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
    /// Appends 8 camera rays from `eye` or the lens (throughput and split 1), as 8
    /// [`push_path_ray`](Self::push_path_ray)s of the rays [`camera_ray`] makes would.
    ///
    /// [`camera_ray`]: crate::sampling::pixel::camera_ray
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn push_camera8(&mut self, eye: Vec3, rays: &CameraRays8, slots: &[u32; 8]) {
        let i = self.len;
        let dir = [rays.dir.x.to_array(), rays.dir.y.to_array(), rays.dir.z.to_array()];
        for c in 0..3 {
            match &rays.origin {
                None => self.origin[c][i..i + 8].fill(eye[c]),
                Some(o) => self.origin[c][i..i + 8].copy_from_slice([&o.x, &o.y, &o.z][c].as_array()),
            }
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
    /// Appends the mirror or refracted rays of `rays.mask`, lane i's for the pixel of `slots[i]`
    /// with the key of (`pixel[i]`, `sample[i]`, `rays.path[i]`), as their
    /// [`push_path_ray`](Self::push_path_ray)s in lane order would.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn push_secondaries8(
        &mut self,
        rays: &SecondaryRays8,
        kind: RayKind,
        slots: &[u32; 8],
        pixel: &[u32; 8],
        sample: &[u32; 8],
    ) {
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
        for (j, l) in set_lanes(m & 0xff).enumerate() {
            path[j] = rays.path[l];
        }
        self.kind[i..i + 8].fill(kind as u8);
        self.len = i + m.count_ones() as usize;
    }
    /// Appends `rays.n` rays of a glossy lobe (gloss or translucency) from `refl`'s origin, for
    /// the pixel of `slot`, as the reference's spawns of the same samples would.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn push_lobe8(&mut self, refl: &Reflection, rays: &GlossRays8, slot: u32) {
        let (i, n) = (self.len, rays.n);
        for (c, d) in [rays.dir.x, rays.dir.y, rays.dir.z].iter().enumerate() {
            self.origin[c][i..i + 8].fill(refl.origin[c]);
            self.dir[c][i..i + 8].copy_from_slice(d.as_array());
            self.throughput[c][i..i + 8].fill(refl.throughput[c]);
        }
        self.split[i..i + 8].fill(refl.split);
        self.slot[i..i + 8].fill(slot);
        self.key_pixel[i..i + 8].fill(refl.key.pixel);
        self.key_sample[i..i + 8].fill(refl.key.sample);
        self.key_path[i..i + 8].copy_from_slice(&rays.path);
        self.kind[i..i + 8].fill(refl.ray_kind() as u8);
        self.len = i + n;
    }
    #[inline]
    pub(super) fn key(&self, i: usize, seed: u64) -> SampleKey {
        SampleKey { seed, pixel: self.key_pixel[i], sample: self.key_sample[i], path: self.key_path[i] }
    }
    #[inline]
    pub(super) fn path_ray(&self, i: usize, seed: u64, depth: u32) -> PathRay {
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
pub(super) struct ShadowQueue<'b> {
    pub(super) len: usize,
    pub(super) origin: [&'b mut [f32]; 3],
    pub(super) dir: [&'b mut [f32]; 3],
    pub(super) tmax: &'b mut [f32],
    pub(super) contribution: [&'b mut [f32]; 3],
    pub(super) slot: &'b mut [u32],
    /// The time of each ray's path (motion blur; empty where nothing moves).
    pub(super) time: &'b mut [f32],
}

impl<'b> ShadowQueue<'b> {
    /// A queue of `cap` rays, with a time column when `moving`.
    pub(super) fn new(bump: &'b Bump, cap: usize, moving: bool) -> Self {
        ShadowQueue {
            len: 0,
            origin: columns3(bump, cap),
            dir: columns3(bump, cap),
            tmax: column(bump, cap),
            contribution: columns3(bump, cap),
            slot: column(bump, cap),
            time: if moving { column(bump, cap) } else { &mut [] },
        }
    }
    /// Appends the shadow rays of `rays.mask`, lane i's for the pixel of `slots[i]` and of a
    /// path at `times[i]` (kept where something moves).
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn push8(&mut self, rays: &ShadowRays8, slots: &[u32; 8], times: &[f32; 8]) {
        let (i, m) = (self.len, rays.mask);
        let (o, dir, c) = (&rays.origin, &rays.dir, &rays.contribution);
        for (k, (o, (d, c))) in [(o.x, (dir.x, c.x)), (o.y, (dir.y, c.y)), (o.z, (dir.z, c.z))].into_iter().enumerate()
        {
            store_packed(o, m, &mut self.origin[k][i..]);
            store_packed(d, m, &mut self.dir[k][i..]);
            store_packed(c, m, &mut self.contribution[k][i..]);
        }
        store_packed(rays.dist, m, &mut self.tmax[i..]);
        store_packed_u32(slots, m, &mut self.slot[i..]);
        if !self.time.is_empty() {
            store_packed(f32x8::from(*times), m, &mut self.time[i..]);
        }
        self.len = i + m.count_ones() as usize;
    }
    /// Appends one shadow ray adding `c` to the pixel of `slot` when unoccluded, of a path at
    /// `time`.
    #[inline]
    pub(super) fn push(&mut self, ray: &Ray, c: Vec3, slot: u32, time: f32) {
        let i = self.len;
        for k in 0..3 {
            self.origin[k][i] = ray.origin[k];
            self.dir[k][i] = ray.dir[k];
            self.contribution[k][i] = c[k];
        }
        self.tmax[i] = ray.tmax;
        self.slot[i] = slot;
        if let Some(t) = self.time.get_mut(i) {
            *t = time;
        }
        self.len = i + 1;
    }
}

/// Elements `start..start + lanes` (lanes ≤ 8) of a column as 8 lanes, the missing ones 0.
#[inline(always)]
pub(super) fn load8(a: &[f32], start: usize, lanes: usize) -> f32x8 {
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
pub(super) fn packet_of(
    origin: &[&mut [f32]; 3],
    dir: &[&mut [f32]; 3],
    tmax: Option<&[f32]>,
    start: usize,
    n: usize,
) -> Ray8 {
    if n == 8 {
        let load = |a: &[f32]| f32x8::from(<[f32; 8]>::try_from(&a[start..start + 8]).expect("8 lanes"));
        let v = |a: &[&mut [f32]; 3]| Vec3x8 { x: load(a[0]), y: load(a[1]), z: load(a[2]) };
        let tmax = tmax.map_or(f32x8::INFINITY, load);
        return Ray8::new(v(origin), v(dir), f32x8::ZERO, tmax);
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
    Ray8::from_rays(&rays[..n])
}
