//! Eight 3-vectors in structure-of-arrays form (`crate::simd::f32x8` per component), and the lane
//! operations the packet code shares: masks, horizontal min/max, packing and permuting lanes.

use crate::geometry::real::fmadd;
use crate::simd::f32x8;
use glam::Vec3;

/// Three f32x8 lanes: x, y and z of eight vectors.
#[derive(Debug, Clone, Copy)]
pub struct Vec3x8 {
    pub x: f32x8,
    pub y: f32x8,
    pub z: f32x8,
}

impl Vec3x8 {
    #[inline(always)]
    pub fn splat(v: Vec3) -> Self {
        Vec3x8 { x: f32x8::splat(v.x), y: f32x8::splat(v.y), z: f32x8::splat(v.z) }
    }
    /// Eight vectors, lane i the i-th.
    #[inline(always)]
    pub fn from_lanes(v: [Vec3; 8]) -> Self {
        Vec3x8 { x: f32x8::from(v.map(|v| v.x)), y: f32x8::from(v.map(|v| v.y)), z: f32x8::from(v.map(|v| v.z)) }
    }
    /// Dot product, summed left to right as glam's `Vec3::dot`.
    #[inline(always)]
    pub fn dot(self, o: Vec3x8) -> f32x8 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product, in glam's operand order.
    #[inline(always)]
    pub fn cross(self, o: Vec3x8) -> Vec3x8 {
        Vec3x8 { x: self.y * o.z - o.y * self.z, y: self.z * o.x - o.z * self.x, z: self.x * o.y - o.x * self.y }
    }
    /// Dot product with fused multiply-adds, lane for lane as `RealVec3::dot_fused` for f32.
    #[inline(always)]
    pub fn dot_fused(self, o: Vec3x8) -> f32x8 {
        fmadd(self.z, o.z, fmadd(self.y, o.y, self.x * o.x))
    }
    /// Cross product with fused multiply-subtracts, lane for lane as `RealVec3::cross_fused`.
    #[inline(always)]
    pub fn cross_fused(self, o: Vec3x8) -> Vec3x8 {
        Vec3x8 {
            x: fmadd(self.y, o.z, -(self.z * o.y)),
            y: fmadd(self.z, o.x, -(self.x * o.z)),
            z: fmadd(self.x, o.y, -(self.y * o.x)),
        }
    }
    /// Component-wise absolute value.
    #[inline(always)]
    pub fn abs(self) -> Vec3x8 {
        Vec3x8 { x: self.x.abs(), y: self.y.abs(), z: self.z.abs() }
    }
    #[inline(always)]
    pub fn scale(self, s: f32x8) -> Vec3x8 {
        Vec3x8 { x: self.x * s, y: self.y * s, z: self.z * s }
    }
    pub fn lane(&self, i: usize) -> Vec3 {
        Vec3::new(self.x.as_array()[i], self.y.as_array()[i], self.z.as_array()[i])
    }
    /// Lane i is lane `idx[i]` of `self` ([`gather_lanes`] of each component).
    #[inline(always)]
    pub fn gather(&self, idx: &[u32; 8]) -> Vec3x8 {
        Vec3x8 { x: gather_lanes(self.x, idx), y: gather_lanes(self.y, idx), z: gather_lanes(self.z, idx) }
    }
}

impl std::ops::Sub for Vec3x8 {
    type Output = Vec3x8;
    #[inline(always)]
    fn sub(self, o: Vec3x8) -> Vec3x8 {
        Vec3x8 { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}

impl std::ops::Add for Vec3x8 {
    type Output = Vec3x8;
    #[inline(always)]
    fn add(self, o: Vec3x8) -> Vec3x8 {
        Vec3x8 { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}

/// Per lane: `a` where `m` is set, else `b`.
#[inline(always)]
pub fn select3(m: f32x8, a: Vec3x8, b: Vec3x8) -> Vec3x8 {
    Vec3x8 { x: m.select(a.x, b.x), y: m.select(a.y, b.y), z: m.select(a.z, b.z) }
}

/// A vector mask of the lanes set in `bits` (bits 0–7): all ones there, zero elsewhere.
#[inline(always)]
pub fn lane_mask(bits: u32) -> f32x8 {
    let m: [f32; 8] = std::array::from_fn(|i| if bits & (1 << i) != 0 { f32::from_bits(u32::MAX) } else { 0.0 });
    f32x8::from(m)
}

/// Component by component, as glam's `Vec3 * Vec3`.
impl std::ops::Mul for Vec3x8 {
    type Output = Vec3x8;
    #[inline(always)]
    fn mul(self, o: Vec3x8) -> Vec3x8 {
        Vec3x8 { x: self.x * o.x, y: self.y * o.y, z: self.z * o.z }
    }
}

impl std::ops::Neg for Vec3x8 {
    type Output = Vec3x8;
    #[inline(always)]
    fn neg(self) -> Vec3x8 {
        Vec3x8 { x: -self.x, y: -self.y, z: -self.z }
    }
}

/// The smallest lane of `v` (for NaN-free input: replace unused lanes by +inf first), by
/// three SIMD steps.
#[inline(always)]
pub fn lane_min(v: f32x8) -> f32 {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: runs only in code compiled for AVX2, after `isa::require` (`simd::isa`); the load reads 8 floats.
    unsafe {
        use std::arch::x86_64::*;
        let x = _mm256_loadu_ps(v.as_array().as_ptr());
        let m = _mm_min_ps(_mm256_castps256_ps128(x), _mm256_extractf128_ps::<1>(x));
        let m = _mm_min_ps(m, _mm_movehl_ps(m, m));
        _mm_cvtss_f32(_mm_min_ss(m, _mm_shuffle_ps::<1>(m, m)))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        v.to_array().into_iter().fold(f32::INFINITY, |a, b| if b < a { b } else { a })
    }
}

/// The largest lane of `v` (NaN-free input).
#[inline(always)]
pub fn lane_max(v: f32x8) -> f32 {
    -lane_min(-v)
}

/// For each 8-bit lane mask, the indices of its set lanes in order (then zeros): the
/// permutation that packs a mask's lanes to the front.
const LEFT_PACK: [[u32; 8]; 256] = {
    let mut t = [[0u32; 8]; 256];
    let mut m = 0;
    while m < 256 {
        let (mut lane, mut n) = (0, 0);
        while lane < 8 {
            if m & (1 << lane) != 0 {
                t[m][n] = lane as u32;
                n += 1;
            }
            lane += 1;
        }
        m += 1;
    }
    t
};

/// Stores the lanes of `v` whose bit is set in `mask` (bits 0–7), in lane order, at the start
/// of `dst`: a queue append of a packet's surviving lanes by one permute and one store. Writes
/// all of `dst[..8]` (what lies past the packed lanes is unspecified); `dst` must hold 8.
#[inline(always)]
pub fn store_packed(v: f32x8, mask: u32, dst: &mut [f32]) {
    let dst = &mut dst[..8];
    let idx = &LEFT_PACK[(mask & 0xFF) as usize];
    #[cfg(target_arch = "x86_64")]
    // SAFETY: runs only in code compiled for AVX2, after `isa::require` (`simd::isa`); the loads read 8 lanes of `v` and
    // of the table row, the store writes the 8 floats of `dst`, checked above.
    unsafe {
        use std::arch::x86_64::*;
        let x = _mm256_loadu_ps(v.as_array().as_ptr());
        let i = _mm256_loadu_si256(idx.as_ptr() as *const __m256i);
        _mm256_storeu_ps(dst.as_mut_ptr(), _mm256_permutevar8x32_ps(x, i));
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let a = v.as_array();
        for (d, &i) in dst.iter_mut().zip(idx) {
            *d = a[i as usize];
        }
    }
}

/// Lane i of the result is lane `idx[i]` of `v` (each index below 8): one permute, which
/// moves bits, so every lane keeps its value exactly.
#[inline(always)]
pub fn gather_lanes(v: f32x8, idx: &[u32; 8]) -> f32x8 {
    debug_assert!(idx.iter().all(|&i| i < 8));
    #[cfg(target_arch = "x86_64")]
    // SAFETY: runs only in code compiled for AVX2, after `isa::require` (`simd::isa`); the loads read the 8 lanes of `v`
    // and the 8 indices of `idx`; the result is a register.
    unsafe {
        use std::arch::x86_64::*;
        let x = _mm256_loadu_ps(v.as_array().as_ptr());
        let i = _mm256_loadu_si256(idx.as_ptr() as *const __m256i);
        let mut out = [0.0f32; 8];
        _mm256_storeu_ps(out.as_mut_ptr(), _mm256_permutevar8x32_ps(x, i));
        f32x8::from(out)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let a = v.as_array();
        f32x8::from(idx.map(|i| a[(i & 7) as usize]))
    }
}

/// [`store_packed`] of 8 integers.
#[inline(always)]
pub fn store_packed_u32(v: &[u32; 8], mask: u32, dst: &mut [u32]) {
    let dst = &mut dst[..8];
    let idx = &LEFT_PACK[(mask & 0xFF) as usize];
    #[cfg(target_arch = "x86_64")]
    // SAFETY: as in store_packed: 8 lanes of `v` and of the table row read, 8 of `dst` written.
    unsafe {
        use std::arch::x86_64::*;
        let x = _mm256_loadu_si256(v.as_ptr() as *const __m256i);
        let i = _mm256_loadu_si256(idx.as_ptr() as *const __m256i);
        _mm256_storeu_si256(dst.as_mut_ptr() as *mut __m256i, _mm256_permutevar8x32_epi32(x, i));
    }
    #[cfg(not(target_arch = "x86_64"))]
    for (d, &i) in dst.iter_mut().zip(idx) {
        *d = v[i as usize];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn store_packed_keeps_the_masked_lanes_in_order() {
        let v = f32x8::from([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        for mask in 0..256u32 {
            let mut out = [-1.0f32; 9];
            store_packed(v, mask, &mut out);
            let want: Vec<f32> = (0..8).filter(|l| mask & (1 << l) != 0).map(|l| l as f32).collect();
            assert_eq!(&out[..want.len()], &want[..], "mask {mask:#010b}");
            assert_eq!(out[8], -1.0, "wrote past 8 lanes");
        }
    }

    #[test]
    fn store_packed_u32_keeps_the_masked_lanes_in_order() {
        let v: [u32; 8] = std::array::from_fn(|i| 0xFFC0_0001 + i as u32 * 0x0101_0101);
        for mask in 0..256u32 {
            let mut out = [7u32; 9];
            store_packed_u32(&v, mask, &mut out);
            let want: Vec<u32> = (0..8).filter(|l| mask & (1 << l) != 0).map(|l| v[l]).collect();
            assert_eq!(&out[..want.len()], &want[..], "mask {mask:#010b}");
            assert_eq!(out[8], 7, "wrote past 8 lanes");
        }
    }

    #[test]
    fn gather_lanes_moves_each_lanes_bits() {
        // NaN payloads and signed zeros included: a permute, not arithmetic.
        let a = [f32::from_bits(0x7FC0_1234), -0.0, 1.5, f32::INFINITY, -3.25, 0.0, f32::MIN_POSITIVE, 7.0];
        let v = f32x8::from(a);
        let mut x = 0x9E37_79B9u32;
        for _ in 0..200 {
            let idx: [u32; 8] = std::array::from_fn(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                x % 8
            });
            let got = gather_lanes(v, &idx).to_array().map(f32::to_bits);
            assert_eq!(got, idx.map(|i| a[i as usize].to_bits()), "indices {idx:?}");
        }
    }

    #[test]
    fn transpose8_moves_lane_j_of_row_i_to_lane_i_of_row_j() {
        // Distinct bits everywhere, NaN payloads and signed zeros included: shuffles only.
        let m: [[f32; 8]; 8] = std::array::from_fn(|i| {
            std::array::from_fn(|j| match (i + j) % 5 {
                0 => f32::from_bits(0x7FC0_0000 | (i * 8 + j) as u32),
                1 => -((i * 8 + j) as f32),
                _ => (i * 8 + j) as f32 + 0.5,
            })
        });
        let t = crate::simd::transpose8(m.map(f32x8::from)).map(|r| r.to_array().map(f32::to_bits));
        for i in 0..8 {
            for j in 0..8 {
                assert_eq!(t[j][i], m[i][j].to_bits(), "row {i} lane {j}");
            }
        }
    }

    #[test]
    fn ray8_lanes_are_its_lanes_bit_for_bit() {
        use crate::geometry::{Ray, Ray8};
        let rays: Vec<Ray> = (0..7)
            .map(|i| {
                let f = i as f32;
                Ray {
                    origin: Vec3::new(f, -f - 0.5, f * 3.0),
                    dir: Vec3::new(1.0 - f, if i == 2 { -0.0 } else { f * 0.25 }, 2.0 + f),
                    tmin: f * 1e-3,
                    tmax: 10.0 + f,
                }
            })
            .collect();
        let r8 = Ray8::from_rays(&rays);
        let bits = |r: &Ray| {
            [r.origin.to_array(), r.dir.to_array()]
                .concat()
                .into_iter()
                .chain([r.tmin, r.tmax])
                .map(f32::to_bits)
                .collect::<Vec<_>>()
        };
        for (lane, got) in r8.lanes().iter().enumerate() {
            assert_eq!(bits(got), bits(&r8.lane(lane)), "lane {lane}");
        }
        // The eighth lane is inactive (tmax = -inf) and comes out so.
        assert_eq!(r8.lanes()[7].tmax, f32::NEG_INFINITY);
        // And back: the same packet, reciprocal directions included (-0.0 gives -inf).
        let back = Ray8::from_lanes(&r8.lanes());
        let fields = |p: &Ray8| {
            [p.origin, p.dir, p.inv_dir]
                .iter()
                .flat_map(|v| [v.x, v.y, v.z])
                .chain([p.tmin, p.tmax])
                .flat_map(|f| f.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(fields(&back), fields(&r8));
        assert_eq!(back.inv_dir.y.to_array()[2], f32::NEG_INFINITY);
    }

    #[test]
    fn lane_min_and_max_find_the_extremes_in_every_lane() {
        for k in 0..8 {
            let mut a = [3.0f32, 1.5, 2.0, 7.0, 4.0, 2.5, 6.0, 5.0];
            a[k] = -10.0;
            assert_eq!(lane_min(f32x8::from(a)), -10.0, "min in lane {k}");
            a[k] = 100.0;
            assert_eq!(lane_max(f32x8::from(a)), 100.0, "max in lane {k}");
        }
        let inf = [f32::INFINITY; 8];
        assert_eq!(lane_min(f32x8::from(inf)), f32::INFINITY);
        assert_eq!(lane_max(f32x8::from(inf.map(|x| -x))), f32::NEG_INFINITY);
    }
}
