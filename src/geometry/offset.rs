//! Where secondary rays start: the hit point pushed off the surface by an amount that scales
//! with the point's own floating-point magnitude, not a fixed epsilon.
//!
//! Wächter and Binder, "A Fast and Robust Method for Avoiding Self-Intersection", Ray Tracing
//! Gems ch. 6: move the point along the geometric normal by a fixed number of ULPs of each
//! coordinate (integer arithmetic on the float bits); near the origin, where ULPs vanish, by a
//! small absolute amount instead.

use glam::Vec3;

const ORIGIN: f32 = 1.0 / 32.0;
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
const INT_SCALE: f32 = 256.0;

/// `p` moved off the surface to the side of `n` (n need not be normalised, but should be near
/// unit length).
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    #[inline]
    fn one(p: f32, n: f32) -> f32 {
        let of_i = (INT_SCALE * n) as i32;
        let bits = p.to_bits() as i32;
        let moved = f32::from_bits(bits.wrapping_add(if p < 0.0 { -of_i } else { of_i }) as u32);
        if p.abs() < ORIGIN { p + FLOAT_SCALE * n } else { moved }
    }
    Vec3::new(one(p.x, n.x), one(p.y, n.y), one(p.z, n.z))
}
