//! Where the stages hand on work: one method per work item, each making room in its queue
//! first. A ray queue without room is processed before the push (depth first: its rays are
//! traced and shaded now, which may fill deeper queues in turn); a shadow queue without room
//! is traced. The camera and shading stages reach the queues only through these.

use super::TileEngine;
use super::queues::RayQueue;
use crate::sampling::SampleKey;
use crate::sampling::pixel::CameraRays8;
use crate::shading::direct_lighting8::ShadowRays8;
use crate::shading::glossy_reflection::{GlossRays8, Reflection};
use crate::shading::secondary8::SecondaryRays8;
use crate::shading::shade::{PathRay, RayKind};
use glam::Vec3;
use octoray_intersect::geometry::Ray;

impl<'b> TileEngine<'_, 'b> {
    /// Queue `d` (rays of depth d + 1), made if new, with room for `n` more rays.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn room(&mut self, d: usize, n: usize) -> &mut RayQueue<'b> {
        self.make_queue(d);
        if self.queues[d].len() + n > self.capacity {
            self.process(d);
        }
        &mut self.queues[d]
    }

    /// Records the length of a queue just pushed to.
    #[inline]
    fn pushed(&mut self, len: usize) {
        self.peak_queue = self.peak_queue.max(len);
    }

    /// A block's 8 camera rays (from the eye or the lens), into the depth-1 queue.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn enqueue_camera8(&mut self, eye: Vec3, rays: &CameraRays8, slots: &[u32; 8]) {
        let q = self.room(0, 8);
        q.push_camera8(eye, rays, slots);
        let len = q.len();
        self.pushed(len);
    }

    /// A partial block's camera rays (at most 8: rays at the tile's edge), one at a time.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn enqueue_cameras(&mut self, rays: &[(PathRay, u32)]) {
        debug_assert!(rays.len() <= 8);
        let q = self.room(0, 8);
        for (pr, slot) in rays {
            q.push_path_ray(pr, *slot);
        }
        let len = q.len();
        self.pushed(len);
    }

    /// Mirror or refracted rays of 8 parents into queue `next` (`rays.mask` says which lanes).
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn enqueue_secondaries8(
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
        let q = self.room(next, 8);
        q.push_secondaries8(rays, kind, slots, pixel, sample);
        let len = q.len();
        self.pushed(len);
    }

    /// A glossy lobe's rays (gloss or translucency) for the pixel sample in `slot`, made 8
    /// directions at a time ([`Reflection::directions8`]) into queue `next`.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn enqueue_lobe(&mut self, next: usize, slot: u32, refl: &Reflection) {
        refl.directions8(|rays| self.push_lobe8(next, slot, refl, rays));
    }

    /// [`enqueue_lobe`](Self::enqueue_lobe) but for the lobe's lone last ray (odd N), which
    /// [`enqueue_last_rays8`](Self::enqueue_last_rays8) makes with other lobes' last rays.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn enqueue_lobe_head(&mut self, next: usize, slot: u32, refl: &Reflection) {
        refl.directions8_head(|rays| self.push_lobe8(next, slot, refl, rays));
    }

    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn push_lobe8(&mut self, next: usize, slot: u32, refl: &Reflection, rays: &GlossRays8) {
        let q = self.room(next, 8);
        q.push_lobe8(refl, rays, slot);
        let len = q.len();
        self.pushed(len);
    }

    /// The last rays of up to 8 glossy lobes of one odd N (`lobes[..n]`, for the pixel
    /// samples in `slots`), made 8 at once ([`Reflection::last_rays8`]), into queue `next`:
    /// the one ray of lobes the gloss budget lowered to N = 1, or the lone last ray that
    /// [`enqueue_lobe_head`](Self::enqueue_lobe_head) left.
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn enqueue_last_rays8(&mut self, next: usize, lobes: &[Reflection; 8], n: usize, slots: &[u32; 8]) {
        let rays = Reflection::last_rays8(lobes, n);
        let q = self.room(next, 8);
        for (l, refl) in lobes.iter().enumerate().take(n) {
            let ray = PathRay {
                ray: Ray::up_to(refl.origin, rays.dir.lane(l), f32::INFINITY),
                key: SampleKey { path: rays.path[l], ..refl.key },
                kind: refl.ray_kind(),
                depth: refl.depth,
                throughput: refl.throughput,
                split: refl.split,
            };
            q.push_path_ray(&ray, slots[l]);
        }
        let len = q.len();
        self.pushed(len);
    }

    /// One secondary ray as the reference made it, into queue `next`.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn enqueue_path_ray(&mut self, next: usize, ray: &PathRay, slot: u32) {
        let q = self.room(next, 1);
        q.push_path_ray(ray, slot);
        let len = q.len();
        self.pushed(len);
    }

    /// Shadow rays of 8 lanes toward light `light` (of paths at `times`), into its shadow queue.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn enqueue_shadows8(&mut self, light: usize, rays: &ShadowRays8, slots: &[u32; 8], times: &[f32; 8]) {
        // (One light, the common case: no division.)
        let n = self.shadows.len();
        let k = if n == 1 { 0 } else { light % n };
        if self.shadows[k].len + 8 > self.capacity {
            self.shadow_stage(k);
        }
        let q = &mut self.shadows[k];
        q.push8(rays, slots, times);
        let len = q.len;
        self.pushed(len);
    }

    /// One shadow ray of a path at `time`, into the first shadow queue (the reference's rays
    /// carry no light index).
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn enqueue_shadow(&mut self, ray: &Ray, c: Vec3, slot: u32, time: f32) {
        if self.shadows[0].len >= self.capacity {
            self.shadow_stage(0);
        }
        let q = &mut self.shadows[0];
        q.push(ray, c, slot, time);
        let len = q.len;
        self.pushed(len);
    }
}
