//! The files a scene was read from (the scene file, its meshes, MTL libraries and textures),
//! each with the digest of its bytes: what decides a render besides its settings, so that the
//! parts of a frame rendered on many machines can be checked to come from the same files
//! (docs/distributed.md).

use std::path::{Path, PathBuf};

/// A 256-bit digest of some bytes: four 64-bit lanes, each folding in every fourth 8-byte word
/// with SplitMix64's finaliser, then mixed together with the length (docs/distributed.md gives
/// the exact definition). Not cryptographic: it tells files and renders apart, it does not
/// resist forgery. Four independent lanes of one multiply-xorshift chain each, so hashing a
/// mesh costs little beside parsing it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Digest(pub [u64; 4]);

/// The lanes' starting values and tweaks: the first four 64-bit words of the fractional part
/// of π (as in Blowfish's P-array).
const LANE_KEYS: [u64; 4] =
    [0x243F_6A88_85A3_08D3, 0x1319_8A2E_0370_7344, 0xA409_3822_299F_31D0, 0x082E_FA98_EC4E_6C89];

#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Digest {
    /// The digest of `bytes`.
    pub fn of(bytes: &[u8]) -> Digest {
        let mut d = Digester::new();
        d.update(bytes);
        d.finish()
    }

    /// The first 64 bits (a checksum).
    pub fn word(&self) -> u64 {
        self.0[0]
    }

    /// 64 lowercase hex digits, lane 0 first.
    pub fn hex(&self) -> String {
        self.0.iter().map(|w| format!("{w:016x}")).collect()
    }

    /// Reads [`Self::hex`] back.
    pub fn from_hex(s: &str) -> Option<Digest> {
        if s.len() != 64 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
            return None;
        }
        let mut out = [0u64; 4];
        for (i, w) in out.iter_mut().enumerate() {
            *w = u64::from_str_radix(&s[i * 16..i * 16 + 16], 16).ok()?;
        }
        Some(Digest(out))
    }
}

/// [`Digest::of`] over bytes that arrive in pieces (the same result for any split).
#[derive(Debug, Clone)]
pub struct Digester {
    lanes: [u64; 4],
    /// Bytes not yet folded in (fewer than 32).
    pending: [u8; 32],
    pending_len: usize,
    len: u64,
}

impl Default for Digester {
    fn default() -> Self {
        Self::new()
    }
}

impl Digester {
    pub fn new() -> Self {
        Digester { lanes: LANE_KEYS, pending: [0; 32], pending_len: 0, len: 0 }
    }

    #[inline]
    fn block(&mut self, b: &[u8]) {
        for (i, lane) in self.lanes.iter_mut().enumerate() {
            let w = u64::from_le_bytes(b[i * 8..i * 8 + 8].try_into().expect("8 bytes"));
            *lane = mix64(*lane ^ w ^ LANE_KEYS[i]);
        }
    }

    pub fn update(&mut self, mut bytes: &[u8]) {
        self.len += bytes.len() as u64;
        if self.pending_len > 0 {
            let take = (32 - self.pending_len).min(bytes.len());
            self.pending[self.pending_len..self.pending_len + take].copy_from_slice(&bytes[..take]);
            self.pending_len += take;
            bytes = &bytes[take..];
            if self.pending_len < 32 {
                return;
            }
            let block = self.pending;
            self.block(&block);
            self.pending_len = 0;
        }
        let mut blocks = bytes.chunks_exact(32);
        for b in &mut blocks {
            self.block(b);
        }
        let rest = blocks.remainder();
        self.pending[..rest.len()].copy_from_slice(rest);
        self.pending_len = rest.len();
    }

    pub fn finish(mut self) -> Digest {
        if self.pending_len > 0 {
            // The last, short block, padded with zeros (the length below tells it apart).
            self.pending[self.pending_len..].fill(0);
            let block = self.pending;
            self.block(&block);
        }
        let mut h = mix64(self.len ^ LANE_KEYS[0]);
        for lane in self.lanes {
            h = mix64(h ^ lane);
        }
        Digest(std::array::from_fn(|i| mix64(self.lanes[i] ^ h ^ LANE_KEYS[i])))
    }
}

/// One file a scene was read from: its path as the loader opened it, its size and digest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputFile {
    pub path: PathBuf,
    pub bytes: u64,
    pub digest: Digest,
}

impl InputFile {
    /// The file at `path`, whose whole content the loader read as `content`.
    pub fn of(path: &Path, content: &[u8]) -> Self {
        InputFile { path: path.to_path_buf(), bytes: content.len() as u64, digest: Digest::of(content) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digest_is_the_same_for_any_split_and_tells_lengths_apart() {
        let data: Vec<u8> = (0..1000u32).map(|i| (i * 7 + 3) as u8).collect();
        let whole = Digest::of(&data);
        for split in [0, 1, 31, 32, 33, 64, 999, 1000] {
            let mut d = Digester::new();
            d.update(&data[..split]);
            d.update(&data[split..]);
            assert_eq!(d.finish(), whole, "split at {split}");
        }
        // Trailing zeros change the digest (the length is folded in).
        assert_ne!(Digest::of(&[]), Digest::of(&[0]));
        assert_ne!(Digest::of(&[1, 0]), Digest::of(&[1]));
        assert_ne!(Digest::of(&[0; 32]), Digest::of(&[0; 64]));
        let mut flipped = data.clone();
        flipped[500] ^= 1;
        assert_ne!(Digest::of(&flipped), whole);
        assert_eq!(Digest::from_hex(&whole.hex()), Some(whole));
        assert_eq!(Digest::from_hex("xyz"), None);
    }
}
