//! The ray–primitive tests: each primitive's one-ray form beside its 8-ray form, in one file
//! per test, and the SoA batches of 8 primitives that the packet BVH's leaves hold.
//!
//! * `sphere`: spheres (Ray Tracing Gems ch. 7), and [`Spheres8`];
//! * `triangle_moeller`: Möller–Trumbore;
//! * `triangle_watertight`: Woop, Benthin and Wald's watertight test;
//! * `triangle_batch`: [`Triangles8`], 8 triangles in the form either test needs;
//! * `triangle_packed`: up to 8 triangles with their shared corners stored once, unpacked
//!   into a [`Triangles8`].
//!
//! Every 8-wide form performs the same IEEE operations in the same order as its scalar twin,
//! lane by lane, so packet results equal scalar results bit for bit (the kernel tests check it).

pub mod sphere;
pub mod triangle_batch;
pub mod triangle_moeller;
pub mod triangle_packed;
pub mod triangle_watertight;

pub use sphere::Spheres8;
pub use triangle_batch::Triangles8;

use crate::geometry::vec3x8::lane_min;
use crate::simd::f32x8;

/// Which ray–triangle test the aggregates run (both engines, scalar and 8-wide kernels alike).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TriangleTest {
    /// Möller–Trumbore on a vertex and two edges: fast, but rays aimed at shared edges and
    /// vertices can pass between neighbouring triangles.
    Moeller,
    /// Woop, Benthin and Wald (2013): no ray passes between triangles sharing an edge or vertex.
    #[default]
    Watertight,
}

impl TriangleTest {
    pub fn name(self) -> &'static str {
        match self {
            TriangleTest::Moeller => "moeller",
            TriangleTest::Watertight => "watertight",
        }
    }
}

/// The first lane (in batch order) with the smallest t among the hit lanes: the primitive a
/// sequential loop with a shrinking tmax would keep. (Hit lanes have t > tmin ≥ 0, never NaN.)
#[inline]
pub(crate) fn closest_lane(mask: f32x8, t: f32x8) -> Option<usize> {
    if mask.to_bitmask() == 0 {
        return None;
    }
    let tm = mask.select(t, f32x8::INFINITY);
    let nearest = tm.simd_eq(f32x8::splat(lane_min(tm))) & mask;
    Some(nearest.to_bitmask().trailing_zeros() as usize)
}

/// `LANES_BELOW[n]`: a mask of the first `n` lanes.
pub(crate) static LANES_BELOW: [f32x8; 9] = {
    let mut m = [f32x8::ZERO; 9];
    let mut n = 0;
    while n <= 8 {
        let mut a = [0.0f32; 8];
        let mut i = 0;
        while i < n {
            a[i] = f32::from_bits(u32::MAX);
            i += 1;
        }
        m[n] = f32x8::new(a);
        n += 1;
    }
    m
};

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(bits: u32) -> f32x8 {
        f32x8::from(std::array::from_fn::<f32, 8, _>(
            |i| if bits & (1 << i) != 0 { f32::from_bits(u32::MAX) } else { 0.0 },
        ))
    }

    #[test]
    fn closest_lane_keeps_the_first_of_equal_nearest_hits() {
        let t = f32x8::from([5.0, 2.0, 9.0, 2.0, 1.0, 2.0, 0.5, 3.0]);
        assert_eq!(closest_lane(mask(0), t), None);
        assert_eq!(closest_lane(mask(0xff), t), Some(6));
        assert_eq!(closest_lane(mask(0b0010_1110), t), Some(1)); // 2.0 in lanes 1, 3, 5
        assert_eq!(closest_lane(mask(0b0010_1000), t), Some(3));
        assert_eq!(closest_lane(mask(0b1000_0000), t), Some(7));
        for (n, m) in LANES_BELOW.iter().enumerate() {
            assert_eq!(m.to_bitmask(), (1u32 << n) - 1);
        }
    }
}
