//! The time of a camera sample in the shutter interval (motion blur), paired with the pixel's
//! AA samples as the lens points are ([`lens`](super::lens)): AA sample k of a pixel's N×N
//! grid gets stratum τ(k) of N² equal strata of the shutter, τ a permutation that the
//! pixel's key picks (its own, not the lens's σ: a sample's time and lens point are not
//! correlated). The point inside the stratum is the jitter of the camera key's child along
//! [`Branch::Time`]; with one sample a pixel (or the regular pattern) it is the stratum's
//! middle, so aa = 1 freezes the scene at the middle of the shutter. A path's time is its
//! camera sample's: every ray of the path (secondary and shadow rays alike) sees the scene at
//! that time.

use super::key::{TIME_PATH, uniform2_of};
use super::lens::{paired_stratum, pixel_shuffle};
use super::{SampleKey, SamplePattern, mix64};
use crate::scene::Shutter;

/// The sample index whose key's prefix gives a pixel's time shuffle (no AA sample has it, nor
/// the lens's shuffle sample u32::MAX).
const TIME_SHUFFLE_SAMPLE: u32 = u32::MAX - 1;

/// The pixel's time shuffle: its [`pixel_shuffle`] of [`TIME_SHUFFLE_SAMPLE`], from
/// `seed_hash` = mix64(seed).
#[inline]
pub fn time_shuffle_of(seed_hash: u64, pixel: u32) -> u32 {
    pixel_shuffle(seed_hash, pixel, TIME_SHUFFLE_SAMPLE)
}

/// The point u ∈ [0, 1] of the shutter of camera sample `key` (its AA sample of an N×N grid):
/// (τ(k) + ξ) / N², ξ the jitter (or ½).
#[inline]
pub fn shutter_point(key: SampleKey, n: u32, pattern: SamplePattern) -> f32 {
    let strata = n * n;
    let stratum = paired_stratum(key.sample, n, time_shuffle_of(mix64(key.seed), key.pixel));
    let xi = if pattern.is_random(n) { uniform2_of(mix64(mix64(key.prefix() ^ TIME_PATH))).0 } else { 0.5 };
    (stratum as f32 + xi) / strata as f32
}

/// The time of camera sample `key` (of an N×N grid) in `shutter`: the one definition both
/// engines use (from the key alone, so any ray of the path finds it again).
#[inline]
pub fn sample_time(shutter: &Shutter, key: SampleKey, n: u32, pattern: SamplePattern) -> f32 {
    shutter.time(shutter_point(key, n, pattern))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pixels_samples_fill_every_shutter_stratum_once() {
        for n in [1u32, 2, 3, 7] {
            for pixel in [0u32, 5, 1234] {
                let mut seen = vec![false; (n * n) as usize];
                for k in 0..n * n {
                    let u = shutter_point(SampleKey::camera(9, pixel, k), n, SamplePattern::Jittered);
                    assert!((0.0..=1.0).contains(&u), "u {u}");
                    let cell = ((u * (n * n) as f32) as usize).min((n * n - 1) as usize);
                    assert!(!seen[cell], "n {n}, pixel {pixel}: stratum {cell} twice");
                    seen[cell] = true;
                }
            }
        }
    }

    #[test]
    fn one_sample_is_the_middle_of_the_shutter_and_pairings_differ_from_the_lens() {
        let key = SampleKey::camera(3, 17, 0);
        assert_eq!(sample_time(&Shutter { open: 1.0, close: 3.0 }, key, 1, SamplePattern::Jittered), 2.0);
        assert_eq!(sample_time(&Shutter::INSTANT, key, 4, SamplePattern::Jittered), 0.0);
        let h = mix64(7);
        use super::super::lens::shuffle_of;
        let lens = |p| (0..16).map(move |k| paired_stratum(k, 4, shuffle_of(h, p)));
        let time = |p| (0..16).map(move |k| paired_stratum(k, 4, time_shuffle_of(h, p)));
        assert!((0..50).filter(|&p| lens(p).eq(time(p))).count() < 2);
    }
}
