//! Linear RGB pixels of a rendered image (or region), row-major, top row first.

use glam::Vec3;
use octoray_intersect::geometry::{Real, RealVec3};
use octoray_intersect::simd::f32x8;

/// A rendered image (or region): `width`×`height` linear RGB pixels, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct Framebuffer {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

impl Framebuffer {
    /// A black image. Allocated zeroed (no pass writing zeros), so its pages are first touched
    /// by whoever writes the pixels.
    pub fn new(width: u32, height: u32) -> Self {
        Framebuffer { width, height, pixels: bytemuck::zeroed_vec(width as usize * height as usize) }
    }
    /// [`Self::new`], or an error saying how much memory the image needs.
    pub fn try_new(width: u32, height: u32) -> crate::Result<Self> {
        let n = width as usize * height as usize;
        Ok(Framebuffer {
            width,
            height,
            pixels: crate::memory::try_zeroed_vec(n, &format!("a {width}x{height} image"))?,
        })
    }
    #[inline]
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[y as usize * self.width as usize + x as usize]
    }
    #[inline]
    pub fn set(&mut self, x: u32, y: u32, c: Vec3) {
        self.pixels[y as usize * self.width as usize + x as usize] = c;
    }
    /// The sub-image [x0, x1) × [y0, y1).
    pub fn crop(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> Framebuffer {
        let mut out = Framebuffer::new(x1 - x0, y1 - y0);
        for y in y0..y1 {
            for x in x0..x1 {
                out.set(x - x0, y - y0, self.get(x, y));
            }
        }
        out
    }
    /// The pixels as 8-bit RGB, row by row: [`Self::to_u8`] of each channel, 8 channels at a
    /// time (the scalar loop does not vectorise, and an iterator chain with no size hint makes
    /// the PNG write reallocate).
    pub fn to_rgb8(&self) -> Vec<u8> {
        octoray_intersect::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
        unsafe { self.rgb8_bytes() }
    }

    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    fn rgb8_bytes(&self) -> Vec<u8> {
        let channels: &[f32] = bytemuck::cast_slice(&self.pixels);
        let mut bytes = vec![0u8; channels.len()];
        let mut out = bytes.chunks_exact_mut(8);
        let mut vals = channels.chunks_exact(8);
        let (zero, one) = (f32x8::ZERO, f32x8::splat(1.0));
        for (b, v) in (&mut out).zip(&mut vals) {
            let x = f32x8::from(<[f32; 8]>::try_from(v).expect("8 channels"));
            // Clamp (max_ps returns its second operand, 0, for a NaN lane: NaN gives 0, as the
            // scalar conversion does), scale and round.
            let x = x.fast_max(zero).fast_min(one);
            let q = (x * f32x8::splat(255.0) + f32x8::splat(0.5)).fast_trunc_int().to_array();
            for (b, q) in b.iter_mut().zip(q) {
                *b = q as u8;
            }
        }
        for (b, &v) in out.into_remainder().iter_mut().zip(vals.remainder()) {
            *b = Self::to_u8(v);
        }
        bytes
    }
    /// 8-bit value of a linear channel: clamped to [0, 1], scaled by 255 and rounded.
    #[inline(always)]
    pub fn to_u8(v: f32) -> u8 {
        (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
    }
}

/// A pixel's running sum in fixed point (2⁻⁴⁰ units, i64 per channel). Integer addition is
/// associative, so the sum does not depend on the order contributions arrive in: the scalar
/// engine (depth first) and the packet engine (stage by stage) produce the same bits. Each
/// contribution is rounded to 2⁻⁴⁰ ≈ 9·10⁻¹³, far below f32's resolution near 1; values up to
/// 2²³ per pixel are exact, larger ones saturate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[repr(transparent)]
pub struct PixelSum([i64; 3]);

// SAFETY: a PixelSum is three i64s, and all-zero bits are the empty sum.
unsafe impl bytemuck::Zeroable for PixelSum {}

const FIXED_ONE: f64 = (1u64 << 40) as f64;

/// The largest f64 below 2⁶³: what still converts to an i64.
const FIXED_MAX: f64 = 9_223_372_036_854_774_784.0;

/// x (finite: shading drops non-finite contributions) rounded to the nearest integer, ties to
/// even, clamped to i64's range. On x86-64 one `cvtsd2si` (which rounds to nearest even under
/// the default MXCSR) after the clamp: Rust's saturating `as` with `round()` is several
/// instructions and a branch on every shadow ray's add.
#[inline]
fn to_fixed(x: f64) -> i64 {
    debug_assert!(x.is_finite());
    let x = x.clamp(-FIXED_MAX, FIXED_MAX);
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_cvtsd_si64, _mm_set_sd};
        // SAFETY: SSE2 is part of x86-64; x is in range, so the result is the rounded value.
        #[allow(unused_unsafe)]
        unsafe {
            _mm_cvtsd_si64(_mm_set_sd(x))
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        x.round_ties_even() as i64
    }
}

/// The fixed-point value of 8 f32 contributions' channel, `to_fixed(x · 2⁴⁰)` per lane, by
/// 4-lane f64 arithmetic: AVX2 has no f64→i64 conversion, but for |y| < 2⁵¹, y + 1.5·2⁵² lies
/// in [2⁵², 2⁵³), whose unit is 1, so the addition rounds y to the nearest integer, ties to
/// even (1.5·2⁵² is even), and the sum's bits minus those of 1.5·2⁵² are that integer: the
/// same value as `cvtsd2si`. Lanes beyond 2⁵¹ (contributions above 2¹¹) take `to_fixed`.
#[inline(always)]
pub fn to_fixed8(c: &[f32; 8]) -> [i64; 8] {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: runs only in code compiled for AVX2, after `isa::require` (`simd::isa`); the loads read the 8 floats of
    // `c`, the stores write the 8 integers of `out`.
    unsafe {
        use std::arch::x86_64::*;
        let one = _mm256_set1_pd(FIXED_ONE);
        let lo = _mm256_mul_pd(_mm256_cvtps_pd(_mm_loadu_ps(c.as_ptr())), one);
        let hi = _mm256_mul_pd(_mm256_cvtps_pd(_mm_loadu_ps(c.as_ptr().add(4))), one);
        let sign = _mm256_set1_pd(-0.0);
        let limit = _mm256_set1_pd((1u64 << 51) as f64);
        let small = _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_andnot_pd(sign, lo), limit),
            _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_andnot_pd(sign, hi), limit),
        );
        if _mm256_movemask_pd(small) == 0xF {
            let magic = _mm256_set1_pd(6_755_399_441_055_744.0); // 1.5·2⁵²
            let m = _mm256_castpd_si256(magic);
            let mut out = [0i64; 8];
            let p = out.as_mut_ptr() as *mut __m256i;
            _mm256_storeu_si256(p, _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(lo, magic)), m));
            _mm256_storeu_si256(p.add(1), _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(hi, magic)), m));
            return out;
        }
    }
    c.map(|v| to_fixed(v as f64 * FIXED_ONE))
}

/// Adds lane l of `f` (fixed point, [`to_fixed8`] of each channel) to pixel `slot(l)` of `fb`,
/// for the lanes of `lanes`, in lane order, as [`PixelSum::add_fixed`] of each lane would. The
/// lanes of one pixel tend to follow each other (a light's samples of one point, a glossy lobe's
/// rays): a run of them is summed in registers, and the pixel read and written once per run
/// instead of once per lane, where each lane would wait for the last one's write.
#[inline(always)]
pub fn add_fixed_lanes(fb: &mut [PixelSum], f: &[[i64; 8]; 3], lanes: u32, slot: impl Fn(usize) -> usize) {
    let mut rest = octoray_intersect::simd::set_lanes(lanes);
    let Some(first) = rest.next() else { return };
    let lane = |l: usize| [f[0][l], f[1][l], f[2][l]];
    let mut at = slot(first);
    let mut sum = fb[at];
    sum.add_fixed(lane(first));
    for l in rest {
        let s = slot(l);
        if s != at {
            fb[at] = sum;
            at = s;
            sum = fb[at];
        }
        sum.add_fixed(lane(l));
    }
    fb[at] = sum;
}

impl PixelSum {
    #[inline]
    pub fn add<R: Real<V3 = V>, V: RealVec3<R>>(&mut self, c: V) {
        let c = c.to_array();
        self.add_fixed(std::array::from_fn(|i| to_fixed(c[i].to_f64() * FIXED_ONE)));
    }
    /// Adds a contribution already in fixed point ([`to_fixed8`]).
    #[inline]
    pub fn add_fixed(&mut self, f: [i64; 3]) {
        for (s, v) in self.0.iter_mut().zip(f) {
            *s = s.saturating_add(v);
        }
    }
    /// A sum from its fixed-point channels (2⁻⁴⁰ units), as a partial file stores them.
    #[inline]
    pub fn from_fixed(f: [i64; 3]) -> Self {
        PixelSum(f)
    }
    /// The fixed-point channels (2⁻⁴⁰ units).
    #[inline]
    pub fn fixed(&self) -> [i64; 3] {
        self.0
    }
    /// Adds another pixel's sum (the merge of partial renders): the same saturating integer
    /// addition as [`Self::add_fixed`], so a pixel summed in parts equals the pixel summed whole.
    #[inline]
    pub fn add_sum(&mut self, o: PixelSum) {
        self.add_fixed(o.0);
    }
    #[inline]
    pub fn value(&self) -> Vec3 {
        Vec3::new(
            (self.0[0] as f64 / FIXED_ONE) as f32,
            (self.0[1] as f64 / FIXED_ONE) as f32,
            (self.0[2] as f64 / FIXED_ONE) as f32,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn to_fixed8_is_to_fixed_in_every_lane() {
        let unit = (1.0 / FIXED_ONE) as f32;
        let special = [
            0.0,
            -0.0,
            unit,
            2.5 * unit,
            3.5 * unit,
            -2.5 * unit,
            0.5 * unit,
            -0.5 * unit,
            1.0,
            -1.0,
            2047.9,
            2048.0,
            -2048.0,
            1e6,
            f32::MAX,
            -f32::MAX,
            f32::MIN_POSITIVE,
            1e-30,
        ];
        let mut values: Vec<f32> = special.to_vec();
        let hashes: Vec<u64> = (0..4000u64).map(crate::sampling::mix64).collect();
        // Whole packets of everyday contributions in [−2, 2.3] (the 4-lane path) ...
        values.extend(hashes.iter().map(|h| (h >> 32) as f32 * 1e-9 - 2.0));
        // ... and of any finite f32 (mostly the scalar path: some lane beyond 2¹¹).
        values.extend(hashes.iter().map(|&h| f32::from_bits(h as u32)).map(|v| if v.is_finite() { v } else { 0.25 }));
        while !values.len().is_multiple_of(8) {
            values.push(0.0);
        }
        for chunk in values.chunks(8) {
            let c: [f32; 8] = chunk.try_into().unwrap();
            let want = c.map(|v| to_fixed(v as f64 * FIXED_ONE));
            assert_eq!(to_fixed8(&c), want, "{c:?}");
        }
    }

    #[test]
    fn to_rgb8_is_to_u8_of_every_channel() {
        // Special values, the rounding edges of 255·v + 0.5, and a sweep over all f32 bit
        // patterns (every 65 537th); padded to 8·k + 3 pixels, so one channel is left past the
        // last full 8 and the scalar remainder runs too.
        let mut values =
            vec![f32::NAN, -f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0, 1.0, 1.0 + f32::EPSILON];
        values.extend((0..=255).flat_map(|k| [k as f32 / 255.0, (k as f32 + 0.5) / 255.0, (k as f32 - 0.5) / 255.0]));
        values.extend((0..=u32::MAX).step_by(65_537).map(f32::from_bits));
        while values.len() % 3 != 0 || (values.len() / 3) % 8 != 3 {
            values.push(0.5);
        }
        let pixels: Vec<Vec3> = values.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
        let fb = Framebuffer { width: pixels.len() as u32, height: 1, pixels };
        let want: Vec<u8> = values.iter().map(|&v| Framebuffer::to_u8(v)).collect();
        assert_eq!(fb.to_rgb8(), want);
    }

    #[test]
    fn fixed_point_rounds_to_nearest_ties_to_even_and_clamps() {
        for (x, want) in
            [(0.0, 0), (2.4, 2), (2.5, 2), (3.5, 4), (-2.5, -2), (-2.6, -3), (1e15 + 0.5, 1_000_000_000_000_000)]
        {
            assert_eq!(to_fixed(x), want, "{x}");
        }
        assert_eq!(to_fixed(1e300), FIXED_MAX as i64);
        assert_eq!(to_fixed(-1e300), -(FIXED_MAX as i64));
        // One unit of 2^-40 survives the round trip, and a sum saturates instead of wrapping.
        let mut s = PixelSum::default();
        s.add(Vec3::splat((1.0 / FIXED_ONE) as f32));
        assert_eq!(s.0, [1; 3]);
        for _ in 0..3 {
            s.add(Vec3::splat(f32::MAX));
        }
        assert_eq!(s.0, [i64::MAX; 3]);
    }

    #[test]
    fn add_fixed_lanes_adds_as_each_lane_would() {
        // Runs of one pixel, alternating pixels, lanes left out, and sums near the saturation
        // limits (where the order of the additions matters).
        let mut h = 7u64;
        let mut next = || {
            h = crate::sampling::mix64(h);
            h
        };
        for round in 0..3000 {
            let mut f = [[0i64; 8]; 3];
            for c in f.iter_mut() {
                for v in c.iter_mut() {
                    *v = match next() % 4 {
                        0 => i64::MAX / 3,
                        1 => -(i64::MAX / 3),
                        _ => (next() >> 20) as i64 - (1 << 43),
                    };
                }
            }
            let slots: [usize; 8] = std::array::from_fn(|_| (next() % if round % 2 == 0 { 2 } else { 5 }) as usize);
            let lanes = (next() & 0xff) as u32;
            let start: Vec<PixelSum> =
                (0..5).map(|_| PixelSum([next() as i64 >> 2, 0, -(next() as i64 >> 2)])).collect();
            let mut want = start.clone();
            for l in (0..8).filter(|l| lanes & (1 << l) != 0) {
                want[slots[l]].add_fixed([f[0][l], f[1][l], f[2][l]]);
            }
            let mut got = start;
            add_fixed_lanes(&mut got, &f, lanes, |l| slots[l]);
            assert_eq!(got, want, "round {round}: lanes {lanes:#b}, slots {slots:?}");
        }
    }
}
