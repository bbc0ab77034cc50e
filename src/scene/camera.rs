//! Pinhole camera: eye, look-at point, up vector and vertical field of view.

use glam::Vec3;
use octoray_intersect::geometry::{Real, RealVec3};

#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub look_at: Vec3,
    pub up: Vec3,
    /// Full vertical field of view in degrees, in (0, 180).
    pub vfov_deg: f32,
    pub width: u32,
    pub height: u32,
}

/// The camera's orthonormal frame and image-plane extents, computed once per render.
#[derive(Debug, Clone, Copy)]
pub struct CameraFrame {
    pub eye: Vec3,
    /// Unit view direction.
    pub forward: Vec3,
    /// Right on the image plane, scaled to half the plane's width at distance 1.
    pub right: Vec3,
    /// Up on the image plane, scaled to half the plane's height at distance 1.
    pub up: Vec3,
    pub width: u32,
    pub height: u32,
}

impl Camera {
    pub fn frame(&self) -> CameraFrame {
        let forward = (self.look_at - self.eye).normalize();
        // Right-handed world, as NFF: right = forward × up.
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        let half_h = (self.vfov_deg.to_radians() * 0.5).tan();
        let half_w = half_h * self.width as f32 / self.height as f32;
        CameraFrame {
            eye: self.eye,
            forward,
            right: right * half_w,
            up: up * half_h,
            width: self.width,
            height: self.height,
        }
    }
}

impl CameraFrame {
    /// Unnormalised direction through image position (x, y) in pixels, (0, 0) the top-left
    /// corner of the image, (width, height) the bottom-right.
    #[inline]
    pub fn direction(&self, x: f32, y: f32) -> Vec3 {
        self.direction_in(x, y)
    }
    /// [`Self::direction`] computed in precision R (the frame's f32 vectors converted exactly).
    #[inline]
    pub fn direction_in<R: Real>(&self, x: R, y: R) -> R::V3 {
        let two = R::from_f32(2.0);
        let sx = two * x / R::from_u32(self.width) - R::ONE;
        let sy = R::ONE - two * y / R::from_u32(self.height);
        let v = R::V3::from_vec3;
        v(self.forward) + v(self.right) * sx + v(self.up) * sy
    }
}
