//! Motion blur: the camera's shutter interval and the primitives that move while it is open.
//! A moving primitive translates linearly: at time t it is where the scene file puts it,
//! moved by velocity·t. Primitives of one velocity form one [`MovingGroup`]; lights do not
//! move.

use super::{MeshView, Sphere, Triangle};
use glam::Vec3;

/// The interval of time the shutter is open: every camera sample's time lies in
/// [open, close] (docs/sampling.md). A zero-length shutter (the default, [0, 0]) freezes the
/// scene at `open`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shutter {
    pub open: f32,
    pub close: f32,
}

impl Shutter {
    /// The default: open and closed at time 0 (no motion blur).
    pub const INSTANT: Shutter = Shutter { open: 0.0, close: 0.0 };

    /// Whether the shutter stays open for some time (close > open).
    pub fn is_open(&self) -> bool {
        self.close > self.open
    }

    /// The time of the point u ∈ [0, 1) of the interval: open + (close − open)·u.
    #[inline]
    pub fn time(&self, u: f32) -> f32 {
        self.open + (self.close - self.open) * u
    }
}

impl Default for Shutter {
    fn default() -> Self {
        Shutter::INSTANT
    }
}

/// Spheres and triangles (over the scene's vertex pool, where they are at time 0) that move
/// with one velocity: at time t they are translated by `velocity`·t.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MovingGroup {
    pub velocity: Vec3,
    pub spheres: Vec<Sphere>,
    pub triangles: Vec<Triangle>,
}

impl MovingGroup {
    pub fn mesh(&self) -> MeshView<'_> {
        MeshView { spheres: &self.spheres, triangles: &self.triangles }
    }
    pub fn len(&self) -> usize {
        self.spheres.len() + self.triangles.len()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A scene's motion: the shutter and the moving groups (none: a static scene, traced as if
/// motion did not exist).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Motion {
    pub shutter: Shutter,
    pub groups: Vec<MovingGroup>,
}

impl Motion {
    /// Whether any primitive moves (then the engines trace the moving groups beside the
    /// static tree).
    pub fn has_moving(&self) -> bool {
        self.groups.iter().any(|g| !g.is_empty())
    }
    /// Whether the image shows motion blur: something moves while the shutter is open.
    pub fn blurs(&self) -> bool {
        self.shutter.is_open() && self.has_moving()
    }
    /// Moving primitives in all groups.
    pub fn primitive_count(&self) -> usize {
        self.groups.iter().map(MovingGroup::len).sum()
    }
    /// The group of `velocity` (exact bits), made if new; its number.
    pub fn group_of(&mut self, velocity: Vec3) -> usize {
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        if let Some(i) = self.groups.iter().position(|g| bits(g.velocity) == bits(velocity)) {
            return i;
        }
        self.groups.push(MovingGroup { velocity, ..MovingGroup::default() });
        self.groups.len() - 1
    }
}
