//! Sampling keys: a ray's identity, hashed into its random numbers.
//!
//! A camera ray's key is (seed, pixel, AA sample) with an empty path. Each branch a ray's
//! descendants take (reflection, gloss sample k, refraction, translucency sample k) extends the
//! path by hashing the branch into it, so a key names one node of the ray tree and nothing
//! else: no shared generator, no dependence on the order of evaluation. A shadow ray is a leaf (it has no
//! children), so light sample k of light l takes its numbers from a dimension of the shading
//! point's own key ([`light_dim`]): one hash per sample, not a child key's four.

/// The branches of the ray tree, each with its index (light sample, gloss sample).
use super::hash8::{mix64x8, uniform2x8};
use octoray_intersect::simd::f32x8;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Branch {
    /// Mirror reflection (one ray).
    Reflect,
    /// Gloss sample k of the N×N grid, k = j·N + i.
    Gloss(u32),
    /// Refraction (or total internal reflection of the transmitted part).
    Refract,
    /// Translucency (glossy transmission) sample k of the N×N grid, k = j·N + i.
    Translucent(u32),
    /// The point on the lens of a camera sample (a decision of the camera ray, not a ray).
    Lens,
    /// The time of a camera sample in the shutter interval (a decision, not a ray).
    Time,
}

impl Branch {
    #[inline]
    const fn code(self) -> u64 {
        match self {
            Branch::Reflect => 1 << 60,
            Branch::Gloss(k) => (2 << 60) | k as u64,
            Branch::Refract => 3 << 60,
            Branch::Translucent(k) => (4 << 60) | k as u64,
            Branch::Lens => 5 << 60,
            Branch::Time => 6 << 60,
        }
    }
}

/// Which branch a glossy lobe's samples take: [`Branch::Gloss`] or [`Branch::Translucent`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LobeBranch {
    Gloss,
    Translucent,
}

impl LobeBranch {
    /// The branch of the lobe's sample k.
    #[inline]
    pub const fn sample(self, k: u32) -> Branch {
        match self {
            LobeBranch::Gloss => Branch::Gloss(k),
            LobeBranch::Translucent => Branch::Translucent(k),
        }
    }
}

/// Lobe samples whose hashed branch codes are tabled: every sample of a lobe of N ≤ 16.
const TABLED_SAMPLES: usize = 256;

/// `mix64(code)` of the branches of `lobe`'s samples 0..[`TABLED_SAMPLES`], made at compile
/// time.
const fn lobe_codes(lobe: LobeBranch) -> [u64; TABLED_SAMPLES] {
    let mut t = [0u64; TABLED_SAMPLES];
    let mut k = 0;
    while k < TABLED_SAMPLES {
        t[k] = mix64(lobe.sample(k as u32).code());
        k += 1;
    }
    t
}

static GLOSS_CODES: [u64; TABLED_SAMPLES] = lobe_codes(LobeBranch::Gloss);
static TRANSLUCENT_CODES: [u64; TABLED_SAMPLES] = lobe_codes(LobeBranch::Translucent);

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SampleKey {
    pub seed: u64,
    /// y·width + x in the full image (so a region renders exactly its crop).
    pub pixel: u32,
    /// AA sample index k = j·N + i of the N×N pixel grid.
    pub sample: u32,
    /// Hash of the branches from the camera ray to this ray; 0 for a camera ray.
    pub path: u64,
}

/// The 64-bit finaliser of SplitMix64 (Steele, Lea, Flood 2014): a bijection whose output bits
/// each depend on every input bit.
#[inline]
pub const fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The key path of every camera ray's child along [`Branch::Lens`] (a camera ray's path is 0):
/// `camera(..).child(Branch::Lens).path`, made once.
pub const LENS_PATH: u64 = mix64(mix64(Branch::Lens.code()));

/// The key path of every camera ray's child along [`Branch::Time`], made once.
pub const TIME_PATH: u64 = mix64(mix64(Branch::Time.code()));

impl SampleKey {
    #[inline]
    pub fn camera(seed: u64, pixel: u32, sample: u32) -> Self {
        SampleKey { seed, pixel, sample, path: 0 }
    }

    /// The key of the child ray along `branch`.
    #[inline]
    pub fn child(self, branch: Branch) -> Self {
        SampleKey { path: mix64(self.path ^ mix64(branch.code())), ..self }
    }

    /// 64 random bits for dimension `dim` of this key.
    #[inline]
    pub fn bits(self, dim: u32) -> u64 {
        self.bits_after(self.prefix(), dim)
    }

    /// The part of [`bits`](Self::bits) that (seed, pixel, sample) fix: the same for every ray
    /// of one camera sample, so a shading point hashes it once for all its light and gloss
    /// samples.
    #[inline]
    pub fn prefix(self) -> u64 {
        Self::prefix_of(mix64(self.seed), self.pixel, self.sample)
    }

    /// [`prefix`](Self::prefix) of the keys of (pixel, sample) from `mix64(seed)`, which a whole
    /// render shares.
    #[inline]
    pub fn prefix_of(seed_hash: u64, pixel: u32, sample: u32) -> u64 {
        mix64(prefix_input(seed_hash, pixel, sample))
    }

    /// [`bits`](Self::bits) from this key's [`prefix`](Self::prefix) (or that of any key with
    /// the same seed, pixel and sample).
    #[inline]
    pub fn bits_after(self, prefix: u64, dim: u32) -> u64 {
        mix64(self.stream_after(prefix) ^ dim as u64)
    }

    /// The key's own hash, from its [`prefix`](Self::prefix): bits(dim) = mix64(stream ^ dim).
    /// A shading point makes it once for all its light samples.
    #[inline]
    pub fn stream_after(self, prefix: u64) -> u64 {
        mix64(prefix ^ self.path)
    }

    /// Two uniform numbers of dimension `dim` (any u64, e.g. a [`light_dim`]) of the key
    /// whose [`stream_after`](Self::stream_after) is `stream`.
    #[inline]
    pub fn uniform2_in(stream: u64, dim: u64) -> (f32, f32) {
        uniform2_of(mix64(stream ^ dim))
    }

    /// Two uniform numbers in [0, 1) with 24 bits each (every f32 of the form k/2^24).
    #[inline]
    pub fn uniform2(self, dim: u32) -> (f32, f32) {
        self.uniform2_after(self.prefix(), dim)
    }

    /// [`uniform2`](Self::uniform2) from the key's [`prefix`](Self::prefix).
    #[inline]
    pub fn uniform2_after(self, prefix: u64, dim: u32) -> (f32, f32) {
        uniform2_of(self.bits_after(prefix, dim))
    }
}

impl SampleKey {
    /// The key paths of the children `lobe.sample(k)` for k = k0..k0 + 8 (the `path` of
    /// [`child`](Self::child)`(lobe.sample(k))`), made 8 at once; the hashed branch codes from
    /// a table where it has them.
    #[inline(always)]
    pub fn lobe_children8(self, k0: u32, lobe: LobeBranch) -> [u64; 8] {
        let (k0, table) = (k0 as usize, if lobe == LobeBranch::Gloss { &GLOSS_CODES } else { &TRANSLUCENT_CODES });
        let codes: [u64; 8] = match table.get(k0..k0 + 8) {
            Some(c) => c.try_into().expect("8 codes"),
            None => mix64x8(std::array::from_fn(|l| lobe.sample((k0 + l) as u32).code())),
        };
        mix64x8(codes.map(|c| self.path ^ c))
    }

    /// The key paths of the children along `branch` of 8 keys with the paths `paths` (the
    /// `path` of [`child`](Self::child)`(branch)` of each), made 8 at once.
    #[inline(always)]
    pub fn children8(paths: [u64; 8], branch: Branch) -> [u64; 8] {
        let code = mix64(branch.code());
        mix64x8(paths.map(|p| p ^ code))
    }

    /// [`uniform2_after`](Self::uniform2_after)`(prefix, dim)` of the 8 keys that are this key
    /// with the paths `paths`, 8 at once.
    #[inline(always)]
    pub fn uniform2x8_after(prefix: u64, paths: [u64; 8], dim: u32) -> (f32x8, f32x8) {
        Self::uniform2x8_of([prefix; 8], paths, dim)
    }

    /// [`uniform2_after`](Self::uniform2_after)`(prefix, dim)` of 8 keys given by their own
    /// prefixes and paths, 8 at once.
    #[inline(always)]
    pub fn uniform2x8_of(prefixes: [u64; 8], paths: [u64; 8], dim: u32) -> (f32x8, f32x8) {
        let streams = mix64x8(std::array::from_fn(|l| prefixes[l] ^ paths[l]));
        uniform2x8(mix64x8(streams.map(|s| s ^ dim as u64)))
    }

    /// [`prefix_of`](Self::prefix_of) of 8 pixels' keys of one sample, 8 at once.
    #[inline(always)]
    pub fn prefix_of8(seed_hash: u64, pixels: [u32; 8], sample: u32) -> [u64; 8] {
        mix64x8(pixels.map(|p| prefix_input(seed_hash, p, sample)))
    }

    /// [`prefix`](Self::prefix) of 8 keys of one seed (pixels and samples of their own), 8 at
    /// once.
    #[inline(always)]
    pub fn prefixes8(keys: &[SampleKey; 8]) -> [u64; 8] {
        let seed_hash = mix64(keys[0].seed);
        debug_assert!(keys.iter().all(|k| k.seed == keys[0].seed));
        mix64x8(keys.map(|k| prefix_input(seed_hash, k.pixel, k.sample)))
    }
}

/// What [`SampleKey::prefix_of`] hashes: the seed's hash and (pixel, sample) in one word.
#[inline(always)]
const fn prefix_input(seed_hash: u64, pixel: u32, sample: u32) -> u64 {
    seed_hash ^ ((pixel as u64) << 32 | sample as u64)
}

/// Two numbers in [0, 1) of 24 bits each from 64 random bits (bits 40–63 and 8–31).
#[inline]
pub(crate) fn uniform2_of(b: u64) -> (f32, f32) {
    const S: f32 = 1.0 / (1u32 << 24) as f32;
    (((b >> 40) as u32) as f32 * S, (((b >> 8) & 0xFF_FFFF) as u32) as f32 * S)
}

/// The dimension of sample k of light l at a shading point: bit 62 set, so it is never a u32
/// dimension a ray's own decisions use (its AA or gloss jitter is dimension 0).
#[inline]
pub fn light_dim(light: u32, sample: u32) -> u64 {
    debug_assert!(sample < 1 << 24, "a light grid has at most 2^24 samples");
    (1 << 62) | ((light as u64) << 24) | sample as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lobe_children8_are_each_samples_child() {
        // Ranges within the table, running past its end (k0 = 252, made by hashing) and
        // beyond it, for both kinds of lobe and keys of any path.
        let mut path = 0x0123_4567_89AB_CDEFu64;
        for lobe in [LobeBranch::Gloss, LobeBranch::Translucent] {
            for k0 in (0..TABLED_SAMPLES as u32 + 24).step_by(4) {
                path = mix64(path);
                let key = SampleKey { seed: 7, pixel: 3, sample: 1, path };
                let got = key.lobe_children8(k0, lobe);
                for (l, &p) in got.iter().enumerate() {
                    let k = k0 + l as u32;
                    assert_eq!(p, key.child(lobe.sample(k)).path, "{lobe:?} sample {k}");
                }
            }
        }
    }
}
