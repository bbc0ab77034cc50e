//! Points on the camera's lens (depth of field), paired with the pixel's AA samples as Cook
//! pairs them: AA sample k of a pixel's N×N grid gets stratum σ(k) of an N×N grid on the lens
//! (jittered by default, see [`SamplePattern`]), σ a permutation of the N² strata that the
//! pixel's key picks. So N×N AA samples give N×N lens strata, one sample in each, with no
//! product of counts, and the pairing of pixel cell and lens cell differs from pixel to pixel
//! (a fixed pairing would correlate where a sample lands with where it crosses the lens). The
//! point inside the stratum is the jitter of the camera key's child along [`Branch::Lens`],
//! and the square is mapped onto the unit disk concentrically (equal areas: each stratum is
//! one N²-th of the lens).

use super::key::{LENS_PATH, uniform2_of};
use super::{Branch, SampleKey, SamplePattern, concentric_disk, concentric_disk8, mix64};
use glam::Vec2;
use octoray_intersect::simd::f32x8;

/// The sample index no AA sample has (a grid has at most 64² samples): the pixel's shuffle
/// is hashed from its key of this sample.
const SHUFFLE_SAMPLE: u32 = u32::MAX;

/// Kensler's hashed permutation ("Correlated Multi-Jittered Sampling", Pixar technical memo
/// 13-01, 2013): the image of `i` under the permutation of [0, l) that `p` picks, in O(1) (a
/// bijection on the smallest power-of-two range holding l, walked until it lands below l,
/// then rotated by p). Every step is invertible on the low bits, so for each p it is a
/// permutation of [0, l) (tested for every l up to 4096).
#[inline]
pub fn permute(mut i: u32, l: u32, p: u32) -> u32 {
    debug_assert!(i < l);
    let mut w = l - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170_893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | p >> 27);
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < l {
            break;
        }
    }
    ((i as u64 + p as u64) % l as u64) as u32
}

/// A pixel's shuffle for one dimension paired with its AA samples: the high 32 bits of the
/// prefix of its key of `sample` (an index no AA sample has, one per dimension), from
/// `seed_hash` = mix64(seed).
#[inline]
pub fn pixel_shuffle(seed_hash: u64, pixel: u32, sample: u32) -> u32 {
    (SampleKey::prefix_of(seed_hash, pixel, sample) >> 32) as u32
}

/// The pixel's lens shuffle: its [`pixel_shuffle`] of [`SHUFFLE_SAMPLE`].
#[inline]
pub fn shuffle_of(seed_hash: u64, pixel: u32) -> u32 {
    pixel_shuffle(seed_hash, pixel, SHUFFLE_SAMPLE)
}

/// The stratum (of N²) that AA sample `k` of an N×N grid gets in a pixel of shuffle `shuffle`:
/// on the lens, k' = j·N + i of its N×N grid; on the shutter, the k'-th of N² intervals.
#[inline]
pub fn paired_stratum(k: u32, n: u32, shuffle: u32) -> u32 {
    permute(k, n * n, shuffle)
}

/// The point on the unit disk of the camera sample `key` (its AA sample of an N×N grid, N > 1),
/// where `prefix` is the key's [`prefix`](SampleKey::prefix).
#[inline]
pub fn lens_disk(key: SampleKey, prefix: u64, n: u32, pattern: SamplePattern) -> Vec2 {
    debug_assert_eq!(key.child(Branch::Lens).path, LENS_PATH);
    let stratum = paired_stratum(key.sample, n, shuffle_of(mix64(key.seed), key.pixel));
    let xi = if pattern.is_random(n) { uniform2_of(mix64(mix64(prefix ^ LENS_PATH))) } else { (0.5, 0.5) };
    concentric_disk(pattern.point(stratum, n, xi))
}

/// [`lens_disk`] of AA sample `s` of 8 pixels' keys at once (their `prefixes`), each lane the
/// scalar point's bits.
#[inline(always)]
pub fn lens_disks8(
    seed_hash: u64,
    pixels: [u32; 8],
    prefixes: [u64; 8],
    s: u32,
    n: u32,
    pattern: SamplePattern,
) -> (f32x8, f32x8) {
    let shuffles = SampleKey::prefix_of8(seed_hash, pixels, SHUFFLE_SAMPLE);
    let strata: [u32; 8] = std::array::from_fn(|l| paired_stratum(s, n, (shuffles[l] >> 32) as u32));
    let xi = if pattern.is_random(n) {
        SampleKey::uniform2x8_of(prefixes, [LENS_PATH; 8], 0)
    } else {
        (f32x8::splat(0.5), f32x8::splat(0.5))
    };
    let (px, py) = pattern.points8(strata.map(|k| k % n), strata.map(|k| k / n), n, xi);
    concentric_disk8(px, py)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_is_a_permutation_for_every_length_up_to_4096() {
        let mut seen = Vec::new();
        for l in 1..=4096u32 {
            for p in [0u32, 1, 0xdead_beef, u32::MAX] {
                seen.clear();
                seen.resize(l as usize, false);
                for i in 0..l {
                    let j = permute(i, l, p) as usize;
                    assert!(!seen[j], "l {l}, p {p}: {j} twice");
                    seen[j] = true;
                }
            }
        }
    }

    #[test]
    fn pixels_pair_aa_samples_with_lens_strata_differently() {
        let (n, h) = (4, mix64(7));
        let pairing = |pixel| (0..n * n).map(|k| paired_stratum(k, n, shuffle_of(h, pixel))).collect::<Vec<_>>();
        let first = pairing(0);
        assert!((1..50).filter(|&p| pairing(p) == first).count() < 2);
    }
}
