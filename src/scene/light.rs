//! Lights: point lights and spherical lights sampled on an N×N jittered disk.

use glam::Vec3;

#[derive(Debug, Clone, PartialEq)]
pub enum Light {
    Point {
        position: Vec3,
        color: Vec3,
    },
    /// A sphere of `radius` around `center`, seen from a shaded point as the disk of that radius
    /// facing it, sampled on a `samples`×`samples` jittered grid (weights 1/samples²).
    Sphere {
        center: Vec3,
        radius: f32,
        color: Vec3,
        samples: u32,
    },
}

impl Light {
    pub fn position(&self) -> Vec3 {
        match *self {
            Light::Point { position, .. } => position,
            Light::Sphere { center, .. } => center,
        }
    }
    pub fn color(&self) -> Vec3 {
        match *self {
            Light::Point { color, .. } | Light::Sphere { color, .. } => color,
        }
    }
    /// N of the N×N grid actually traced: a sphere light of radius 0 or N = 1 is a point light.
    pub fn grid_n(&self) -> u32 {
        match *self {
            Light::Point { .. } => 1,
            Light::Sphere { radius, samples, .. } => {
                if radius == 0.0 {
                    1
                } else {
                    samples
                }
            }
        }
    }
    /// True when the light is sampled over an area (more than one distinct shadow ray).
    pub fn is_area(&self) -> bool {
        self.grid_n() > 1
    }
}
