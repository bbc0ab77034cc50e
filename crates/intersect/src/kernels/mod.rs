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

/// The lane with the first hit among the hit lanes ([`Hit::precedes`](crate::geometry::Hit::precedes)):
/// the smallest t, and of equal smallest t the lowest primitive number (`primitive`, the
/// lanes' numbers). Hit lanes have t > tmin, never NaN.
#[inline(always)]
pub(crate) fn closest_lane(mask: f32x8, t: f32x8, primitive: &[u32; 8]) -> Option<usize> {
    if mask.to_bitmask() == 0 {
        return None;
    }
    let tm = mask.select(t, f32x8::INFINITY);
    let nearest = (tm.simd_eq(f32x8::splat(lane_min(tm))) & mask).to_bitmask();
    if nearest & (nearest - 1) == 0 {
        return Some(nearest.trailing_zeros() as usize);
    }
    Some(lowest_primitive(nearest, primitive))
}

/// Of the lanes in `lanes` (a tie: two or more), the one with the lowest primitive number.
#[cold]
fn lowest_primitive(lanes: u32, primitive: &[u32; 8]) -> usize {
    crate::simd::set_lanes(lanes).min_by_key(|&i| primitive[i]).unwrap_or(0)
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
    fn closest_lane_takes_the_nearest_and_of_equal_nearest_the_lowest_primitive() {
        let t = f32x8::from([5.0, 2.0, 9.0, 2.0, 1.0, 2.0, 0.5, 3.0]);
        let p = [0, 7, 1, 3, 2, 5, 6, 4];
        assert_eq!(closest_lane(mask(0), t, &p), None);
        assert_eq!(closest_lane(mask(0xff), t, &p), Some(6));
        assert_eq!(closest_lane(mask(0b0010_1110), t, &p), Some(3)); // 2.0 in lanes 1, 3, 5: primitives 7, 3, 5
        assert_eq!(closest_lane(mask(0b0010_0010), t, &p), Some(5)); // primitives 7, 5
        assert_eq!(closest_lane(mask(0b0010_1000), t, &p), Some(3));
        assert_eq!(closest_lane(mask(0b1000_0000), t, &p), Some(7));
        for (n, m) in LANES_BELOW.iter().enumerate() {
            assert_eq!(m.to_bitmask(), (1u32 << n) - 1);
        }
    }
}
