//! The camera: eye, look-at point, up vector and vertical field of view, a pinhole or a thin
//! lens (depth of field).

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
    /// The lens; [`Lens::PINHOLE`] for none.
    pub lens: Lens,
}

/// A thin lens (Cook, Porter and Carpenter 1984; pbrt's `lensradius` and `focaldistance`): a
/// camera ray leaves a point of the disk of `radius` around the eye, perpendicular to the view
/// direction, toward the point where the pinhole's ray through the same image position meets
/// the plane of focus, `focus_distance` from the eye along the view direction. Points on that
/// plane are sharp; a point at distance z along the view direction is a disk of radius
/// `radius`·|1/focus_distance − 1/z| on the image plane at distance 1 (the circle of
/// confusion). Radius 0 is the pinhole.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lens {
    /// ≥ 0 (world units).
    pub radius: f32,
    /// > 0 (world units).
    pub focus_distance: f32,
}

impl Lens {
    /// No lens: every camera ray leaves the eye.
    pub const PINHOLE: Lens = Lens { radius: 0.0, focus_distance: 1.0 };

    /// Whether rays leave a disk (radius > 0), not the eye.
    pub fn is_thin_lens(&self) -> bool {
        self.radius > 0.0
    }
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
    /// The thin lens, None for a pinhole.
    pub lens: Option<LensFrame>,
}

/// A thin lens in the camera's frame: what every lens sample of a render shares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LensFrame {
    /// The lens disk's two axes (the image's right and up), each as long as its radius.
    pub u: Vec3,
    pub v: Vec3,
    /// The distance of the plane of focus along the view direction.
    pub focus: f32,
}

impl Camera {
    pub fn frame(&self) -> CameraFrame {
        let forward = (self.look_at - self.eye).normalize();
        // Right-handed world, as NFF: right = forward × up.
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        let half_h = (self.vfov_deg.to_radians() * 0.5).tan();
        let half_w = half_h * self.width as f32 / self.height as f32;
        let lens = self.lens.is_thin_lens().then(|| LensFrame {
            u: right * self.lens.radius,
            v: up * self.lens.radius,
            focus: self.lens.focus_distance,
        });
        CameraFrame {
            eye: self.eye,
            forward,
            right: right * half_w,
            up: up * half_h,
            width: self.width,
            height: self.height,
            lens,
        }
    }

    /// The focus distance that puts the plane of focus through `p`: its distance from the eye
    /// along the view direction (≤ 0 for a point beside or behind the eye).
    pub fn focus_distance_of(&self, p: Vec3) -> f32 {
        (p - self.eye).dot((self.look_at - self.eye).normalize())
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
