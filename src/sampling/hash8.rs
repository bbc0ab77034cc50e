//! The sampling hash 8 lanes at a time: [`mix64`] of 8 keys and [`uniform2`]'s two 24-bit
//! numbers of each, for the packet engine's light, gloss and pattern samples. AVX2 has no
//! 64-bit multiply, so the product's low 64 bits are made from three 32 × 32 → 64 products
//! (`vpmuludq`); every lane is the scalar function's value, bit for bit (tested below).
//!
//! [`mix64`]: super::key::mix64
//! [`uniform2`]: super::key::SampleKey::uniform2

#[cfg(any(test, not(target_arch = "x86_64")))]
use super::key::mix64;
use super::key::uniform2_of;
use octoray_intersect::simd::f32x8;

/// [`mix64`] of each of 8 values.
#[inline(always)]
pub fn mix64x8(z: [u64; 8]) -> [u64; 8] {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: called only from AVX2 code (`isa`); the loads read the 8 values of `z`, the stores
    // write the 8 of `out`.
    unsafe {
        use std::arch::x86_64::*;
        // The low 64 bits of a·b in each 64-bit lane.
        #[inline(always)]
        unsafe fn mul_lo(a: __m256i, b: __m256i) -> __m256i {
            // SAFETY: as `mix64x8`'s.
            unsafe {
                let lo = _mm256_mul_epu32(a, b);
                let cross = _mm256_add_epi64(
                    _mm256_mul_epu32(_mm256_srli_epi64::<32>(a), b),
                    _mm256_mul_epu32(a, _mm256_srli_epi64::<32>(b)),
                );
                _mm256_add_epi64(lo, _mm256_slli_epi64::<32>(cross))
            }
        }
        #[inline(always)]
        unsafe fn mix(z: __m256i) -> __m256i {
            // SAFETY: as `mix64x8`'s.
            unsafe {
                let z = _mm256_add_epi64(z, _mm256_set1_epi64x(0x9E37_79B9_7F4A_7C15_u64 as i64));
                let z = mul_lo(
                    _mm256_xor_si256(z, _mm256_srli_epi64::<30>(z)),
                    _mm256_set1_epi64x(0xBF58_476D_1CE4_E5B9_u64 as i64),
                );
                let z = mul_lo(
                    _mm256_xor_si256(z, _mm256_srli_epi64::<27>(z)),
                    _mm256_set1_epi64x(0x94D0_49BB_1331_11EB_u64 as i64),
                );
                _mm256_xor_si256(z, _mm256_srli_epi64::<31>(z))
            }
        }
        let p = z.as_ptr() as *const __m256i;
        let (a, b) = (mix(_mm256_loadu_si256(p)), mix(_mm256_loadu_si256(p.add(1))));
        let mut out = [0u64; 8];
        let q = out.as_mut_ptr() as *mut __m256i;
        _mm256_storeu_si256(q, a);
        _mm256_storeu_si256(q.add(1), b);
        out
    }
    #[cfg(not(target_arch = "x86_64"))]
    z.map(mix64)
}

/// The two numbers in [0, 1) that [`uniform2`](super::key::SampleKey::uniform2) makes of each
/// of 8 hashes, as two vectors.
#[inline(always)]
pub fn uniform2x8(b: [u64; 8]) -> (f32x8, f32x8) {
    // Each number has 24 bits: its i32 → f32 conversion and the scale by 2^-24 are exact, as
    // the scalar u32 → f32 conversion and scale are.
    let (mut x, mut y) = ([0.0f32; 8], [0.0f32; 8]);
    for i in 0..8 {
        (x[i], y[i]) = uniform2_of(b[i]);
    }
    (f32x8::from(x), f32x8::from(y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mix64x8_is_mix64_in_every_lane() {
        let mut z = [0u64, 1, u64::MAX, 1 << 63, 0x9E37_79B9_7F4A_7C15, 0xFFFF_FFFF, 1 << 32, 12345];
        for round in 0..2000 {
            let got = mix64x8(z);
            for i in 0..8 {
                assert_eq!(got[i], mix64(z[i]), "round {round}, lane {i}, z {:#x}", z[i]);
            }
            z = got.map(|x| x ^ (x >> 7).rotate_left(round % 64));
        }
    }

    #[test]
    fn uniform2x8_is_uniform2_in_every_lane() {
        let b: [u64; 8] = std::array::from_fn(|i| mix64(i as u64) | if i == 0 { u64::MAX } else { 0 });
        let (x, y) = uniform2x8(b);
        for (i, &b) in b.iter().enumerate() {
            let (ex, ey) = uniform2_of(b);
            assert_eq!((x.as_array()[i].to_bits(), y.as_array()[i].to_bits()), (ex.to_bits(), ey.to_bits()));
        }
    }
}
