//! The closest hit of one ray.

use super::Real;

/// Closest hit: distance, primitive id and the barycentrics (u, v) of a triangle's second and
/// third vertex (0 for spheres), in the ray's precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit<R: Real = f32> {
    pub t: R,
    pub prim: u32,
    pub u: R,
    pub v: R,
}
