//! The camera stage: per AA sub-sample of the render's range, the tile's 4×2 pixel blocks, one
//! packet of camera rays each (from the eye, or from the lens), into the depth-1 queue.

use super::TileEngine;
use crate::film::{Region, Stage};
use crate::sampling::SampleKey;
use crate::sampling::pixel::{camera_ray, camera_rays8};
use crate::scene::CameraFrame;
use crate::shading::shade::PathRay;
use glam::Vec3;
use octoray_intersect::geometry::Ray;

impl TileEngine<'_, '_> {
    /// Fills the depth-1 queue with the camera rays of `tile` (processing it whenever full).
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(super) fn camera_stage(&mut self, frame: &CameraFrame, tile: Region) {
        let scene = self.scene;
        let (aa, seed, width, pattern) = (scene.settings.aa, scene.settings.seed, frame.width, scene.settings.pattern);
        let w = tile.width();
        let timer = self.clock.start();
        let samples = self.samples;
        let lens = frame.lens.is_some() && aa > 1;
        for s in samples.start..samples.end {
            for by in (tile.y0..tile.y1).step_by(2) {
                for bx in (tile.x0..tile.x1).step_by(4) {
                    if bx + 4 <= tile.x1 && by + 2 <= tile.y1 {
                        // A whole block: its 8 rays made 8 lanes at once, in the same order.
                        let xs = std::array::from_fn(|i| bx + (i as u32 % 4));
                        let ys = std::array::from_fn(|i| by + (i as u32 / 4));
                        let rays = camera_rays8(frame, seed, width, &xs, &ys, s, aa, pattern);
                        let slots = std::array::from_fn(|i| (ys[i] - tile.y0) * w + (xs[i] - tile.x0));
                        self.enqueue_camera8(frame.eye, &rays, &slots);
                    } else {
                        let mut edge =
                            [(PathRay::camera(Ray::new(Vec3::ZERO, Vec3::X), SampleKey::camera(0, 0, 0)), 0); 8];
                        let mut n = 0;
                        for y in by..(by + 2).min(tile.y1) {
                            for x in bx..(bx + 4).min(tile.x1) {
                                let (ray, key) = camera_ray(frame, seed, width, x, y, s, aa, pattern);
                                edge[n] = (PathRay::camera(ray, key), (y - tile.y0) * w + (x - tile.x0));
                                n += 1;
                            }
                        }
                        self.enqueue_cameras(&edge[..n]);
                    }
                }
            }
        }
        if lens {
            self.stats.lens_rays += samples.len() as u64 * (tile.width() * tile.height()) as u64;
        }
        self.clock.stop(Stage::Camera, timer);
    }
}
