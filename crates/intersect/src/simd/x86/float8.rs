//! Eight f32 lanes in one AVX register. Each operation is one intrinsic (or the short sequence
//! wide uses on AVX), so a function compiled for AVX2 (see [`super::super::isa`]) gets one
//! vector instruction per operation, and the bits are those of wide's AVX path, the vectors
//! octoray's images were made with.
//!
//! Masks are f32x8 whose lanes are all ones (true) or all zeros (false), as the comparisons
//! return them; [`f32x8::select`] reads only each mask lane's sign bit (`vblendvps`).
//!
//! Every method is `#[inline(always)]` and carries no `#[target_feature]` of its own: inlined
//! into a function compiled for AVX2 it becomes that function's instructions. Called from code
//! compiled for the baseline it would call the intrinsic out of line, which only a CPU with
//! AVX can run: octoray runs its vector code only after [`super::super::isa::require`].

use super::i32x8;
use std::arch::x86_64::*;
use std::ops::{
    Add, AddAssign, BitAnd, BitAndAssign, BitOr, BitOrAssign, BitXor, BitXorAssign, Div, DivAssign, Mul, MulAssign,
    Neg, Not, Sub, SubAssign,
};

/// Eight f32 lanes, 32 bytes, 32-byte aligned.
#[allow(non_camel_case_types)]
#[derive(Clone, Copy)]
#[repr(transparent)]
pub struct f32x8(pub(crate) __m256);

// SAFETY: 32 bytes of plain data, no padding; any bits are a valid value.
unsafe impl bytemuck::Zeroable for f32x8 {}
// SAFETY: as above; Copy, 'static, repr(transparent) over __m256.
unsafe impl bytemuck::Pod for f32x8 {}

impl Default for f32x8 {
    #[inline(always)]
    fn default() -> Self {
        f32x8::ZERO
    }
}

impl PartialEq for f32x8 {
    /// All lanes equal (ordered: a NaN lane is never equal), as wide's.
    #[inline(always)]
    fn eq(&self, o: &Self) -> bool {
        self.to_array() == o.to_array()
    }
}

impl std::fmt::Debug for f32x8 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "f32x8({:?})", self.to_array())
    }
}

/// `$name(self, o)` is one AVX intrinsic on the two registers.
macro_rules! binary {
    ($($(#[$m:meta])* $name:ident => $intr:ident;)*) => {
        $(
            $(#[$m])*
            #[inline(always)]
            pub fn $name(self, o: Self) -> Self {
                // SAFETY: see the module documentation (AVX is present wherever this runs).
                f32x8(unsafe { $intr(self.0, o.0) })
            }
        )*
    };
}

/// A comparison with the predicate `$p` as one `vcmpps`.
macro_rules! compare {
    ($($(#[$m:meta])* $name:ident => $p:ident;)*) => {
        $(
            $(#[$m])*
            #[inline(always)]
            pub fn $name(self, o: Self) -> Self {
                // SAFETY: see the module documentation.
                f32x8(unsafe { _mm256_cmp_ps::<$p>(self.0, o.0) })
            }
        )*
    };
}

impl f32x8 {
    pub const ZERO: f32x8 = f32x8::splat(0.0);
    pub const ONE: f32x8 = f32x8::splat(1.0);
    pub const HALF: f32x8 = f32x8::splat(0.5);
    pub const INFINITY: f32x8 = f32x8::splat(f32::INFINITY);
    pub const NEG_INFINITY: f32x8 = f32x8::splat(f32::NEG_INFINITY);

    #[inline(always)]
    pub const fn new(lanes: [f32; 8]) -> Self {
        // SAFETY: same size, any bits valid; a plain copy, no AVX instruction.
        f32x8(unsafe { std::mem::transmute::<[f32; 8], __m256>(lanes) })
    }

    #[inline(always)]
    pub const fn splat(x: f32) -> Self {
        f32x8::new([x; 8])
    }

    #[inline(always)]
    pub const fn to_array(self) -> [f32; 8] {
        // SAFETY: same size, any bits valid.
        unsafe { std::mem::transmute::<__m256, [f32; 8]>(self.0) }
    }

    #[inline(always)]
    pub const fn as_array(&self) -> &[f32; 8] {
        // SAFETY: repr(transparent) over 32 bytes; [f32; 8] needs less alignment.
        unsafe { &*(self as *const f32x8 as *const [f32; 8]) }
    }

    #[inline(always)]
    pub fn as_mut_array(&mut self) -> &mut [f32; 8] {
        // SAFETY: as `as_array`; any bits written are a valid value.
        unsafe { &mut *(self as *mut f32x8 as *mut [f32; 8]) }
    }

    compare! {
        /// Lanes where `self < o` (ordered: false if either is NaN).
        simd_lt => _CMP_LT_OQ;
        simd_le => _CMP_LE_OQ;
        simd_gt => _CMP_GT_OQ;
        simd_ge => _CMP_GE_OQ;
        simd_eq => _CMP_EQ_OQ;
        /// Lanes where `self != o` (unordered: true if either is NaN).
        simd_ne => _CMP_NEQ_UQ;
    }

    binary! {
        /// `vmaxps`: `o` where either lane is NaN (or both are zeros).
        fast_max => _mm256_max_ps;
        /// `vminps`: `o` where either lane is NaN (or both are zeros).
        fast_min => _mm256_min_ps;
    }

    #[inline(always)]
    pub fn is_nan(self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_cmp_ps::<_CMP_UNORD_Q>(self.0, self.0) })
    }

    /// Lanes neither infinite nor NaN (the exponent bits not all ones).
    #[inline(always)]
    pub fn is_finite(self) -> Self {
        let exp = f32x8::splat(f32::from_bits(0x7f80_0000));
        // SAFETY: see the module documentation.
        let e = unsafe { _mm256_castps_si256((self & exp).0) };
        let all = unsafe { _mm256_castps_si256(exp.0) };
        !f32x8(unsafe { _mm256_castsi256_ps(_mm256_cmpeq_epi32(e, all)) })
    }

    /// Lanes that are +inf or -inf.
    #[inline(always)]
    pub fn is_inf(self) -> Self {
        self.abs().simd_eq(f32x8::INFINITY)
    }

    /// Per lane `t` where this mask lane's sign bit is set, else `f` (`vblendvps`).
    #[inline(always)]
    pub fn select(self, t: Self, f: Self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_blendv_ps(f.0, t.0, self.0) })
    }

    /// Per lane `t` where this mask lane's sign bit is set, else `f`: [`f32x8::select`].
    #[inline(always)]
    pub fn blend(self, t: Self, f: Self) -> Self {
        self.select(t, f)
    }

    /// Bit i: the sign bit of lane i (`vmovmskps`).
    #[inline(always)]
    pub fn to_bitmask(self) -> u32 {
        // SAFETY: see the module documentation.
        unsafe { _mm256_movemask_ps(self.0) as u32 }
    }

    #[inline(always)]
    pub fn any(self) -> bool {
        self.to_bitmask() != 0
    }

    #[inline(always)]
    pub fn all(self) -> bool {
        self.to_bitmask() == 0xff
    }

    #[inline(always)]
    pub fn none(self) -> bool {
        self.to_bitmask() == 0
    }

    /// The larger lane; `self` where `o` is NaN (wide's `max`).
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        o.is_nan().select(self, self.fast_max(o))
    }

    /// The smaller lane; `self` where `o` is NaN (wide's `min`).
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        o.is_nan().select(self, self.fast_min(o))
    }

    #[inline(always)]
    pub fn abs(self) -> Self {
        self & f32x8::splat(f32::from_bits(i32::MAX as u32))
    }

    /// `self`'s magnitude with `sign`'s sign bit.
    #[inline(always)]
    pub fn copysign(self, sign: Self) -> Self {
        let s = f32x8::splat(-0.0);
        (sign & s) | (self & !s)
    }

    #[inline(always)]
    pub fn floor(self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_round_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0) })
    }

    #[inline(always)]
    pub fn ceil(self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_round_ps::<{ _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC }>(self.0) })
    }

    #[inline(always)]
    pub fn trunc(self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_round_ps::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(self.0) })
    }

    /// To nearest, ties to even (`vroundps` nearest).
    #[inline(always)]
    pub fn round_ties_even(self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_round_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(self.0) })
    }

    /// To nearest, ties away from zero (`f32::round`), wide's sequence: |x| + 0.5 truncated,
    /// 0.5's predecessor kept at 0, and |x| ≥ 2^23, infinities and NaN returned as they are.
    #[inline(always)]
    pub fn round(self) -> Self {
        let a = self.abs();
        let r = (a + f32x8::HALF).trunc() & a.simd_ne(f32x8::splat(0.5f32.next_down()));
        // SAFETY: see the module documentation.
        let small = unsafe {
            f32x8(_mm256_castsi256_ps(_mm256_cmpgt_epi32(
                _mm256_castps_si256(f32x8::splat(8_388_608.0).0),
                _mm256_castps_si256(a.0),
            )))
        };
        // The result's sign from `self` (wide: `bounds.abs().bitselect(result_abs, self)`).
        let keep = small.abs();
        (r & keep) | (self & !keep)
    }

    /// To nearest, ties to even, as i32; NaN gives 0 and lanes ≥ 2^31 give i32::MAX (wide's
    /// `round_int`), lanes below −2^31 give i32::MIN.
    #[inline(always)]
    pub fn round_int(self) -> i32x8 {
        let non_nan = self & self.simd_eq(self);
        let flip = self.simd_ge(f32x8::splat(2_147_483_648.0));
        // SAFETY: see the module documentation.
        unsafe { i32x8(_mm256_xor_si256(_mm256_castps_si256(flip.0), _mm256_cvtps_epi32(non_nan.0))) }
    }

    /// `vcvtps2dq`: to nearest, ties to even; NaN and out of range give i32::MIN.
    #[inline(always)]
    pub fn fast_round_int(self) -> i32x8 {
        // SAFETY: see the module documentation.
        i32x8(unsafe { _mm256_cvtps_epi32(self.0) })
    }

    /// Toward zero as i32; NaN gives 0 and lanes ≥ 2^31 give i32::MAX (wide's `trunc_int`).
    #[inline(always)]
    pub fn trunc_int(self) -> i32x8 {
        let non_nan = self & self.simd_eq(self);
        let flip = self.simd_ge(f32x8::splat(2_147_483_648.0));
        // SAFETY: see the module documentation.
        unsafe { i32x8(_mm256_xor_si256(_mm256_castps_si256(flip.0), _mm256_cvttps_epi32(non_nan.0))) }
    }

    /// `vcvttps2dq`: toward zero; NaN and out of range give i32::MIN.
    #[inline(always)]
    pub fn fast_trunc_int(self) -> i32x8 {
        // SAFETY: see the module documentation.
        i32x8(unsafe { _mm256_cvttps_epi32(self.0) })
    }

    /// `self · a + b` with one rounding (`vfmadd`; FMA comes with AVX2 in every x86-64-v3 CPU).
    #[inline(always)]
    pub fn mul_add(self, a: Self, b: Self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_fmadd_ps(self.0, a.0, b.0) })
    }

    /// `self · a − b` with one rounding.
    #[inline(always)]
    pub fn mul_sub(self, a: Self, b: Self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_fmsub_ps(self.0, a.0, b.0) })
    }

    /// `b − self · a` with one rounding.
    #[inline(always)]
    pub fn mul_neg_add(self, a: Self, b: Self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_fnmadd_ps(self.0, a.0, b.0) })
    }

    #[inline(always)]
    pub fn sqrt(self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_sqrt_ps(self.0) })
    }

    /// `vrcpps`: an approximate reciprocal (12 bits).
    #[inline(always)]
    pub fn recip(self) -> Self {
        // SAFETY: see the module documentation.
        f32x8(unsafe { _mm256_rcp_ps(self.0) })
    }

    /// Sum of the lanes, in wide's order: halves added, then pairs.
    #[inline(always)]
    pub fn reduce_add(self) -> f32 {
        let a = self.to_array();
        let q = [a[0] + a[4], a[1] + a[5], a[2] + a[6], a[3] + a[7]];
        (q[0] + q[2]) + (q[1] + q[3])
    }

    /// Lanes converted from i32 (`vcvtdq2ps`).
    #[inline(always)]
    pub fn from_i32x8(v: i32x8) -> Self {
        v.round_float()
    }

    /// The columns of the 8×8 matrix whose rows are `rows`: lane j of result i is lane i of
    /// row j (three rounds of unpacks and shuffles, 24 instructions).
    #[inline(always)]
    pub fn transpose8(rows: [f32x8; 8]) -> [f32x8; 8] {
        let [r0, r1, r2, r3, r4, r5, r6, r7] = rows.map(|r| r.0);
        // SAFETY: see the module documentation (AVX is present wherever this runs).
        unsafe {
            // Pairs of rows interleaved, then pairs of pairs: each 128-bit half holds four
            // rows' lanes of one column quarter.
            let (a0, a1) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpackhi_ps(r0, r1));
            let (a2, a3) = (_mm256_unpacklo_ps(r2, r3), _mm256_unpackhi_ps(r2, r3));
            let (a4, a5) = (_mm256_unpacklo_ps(r4, r5), _mm256_unpackhi_ps(r4, r5));
            let (a6, a7) = (_mm256_unpacklo_ps(r6, r7), _mm256_unpackhi_ps(r6, r7));
            let b0 = _mm256_shuffle_ps::<0x44>(a0, a2);
            let b1 = _mm256_shuffle_ps::<0xee>(a0, a2);
            let b2 = _mm256_shuffle_ps::<0x44>(a1, a3);
            let b3 = _mm256_shuffle_ps::<0xee>(a1, a3);
            let b4 = _mm256_shuffle_ps::<0x44>(a4, a6);
            let b5 = _mm256_shuffle_ps::<0xee>(a4, a6);
            let b6 = _mm256_shuffle_ps::<0x44>(a5, a7);
            let b7 = _mm256_shuffle_ps::<0xee>(a5, a7);
            // Low halves of rows 0-3 with those of rows 4-7, then the high halves.
            [
                _mm256_permute2f128_ps::<0x20>(b0, b4),
                _mm256_permute2f128_ps::<0x20>(b1, b5),
                _mm256_permute2f128_ps::<0x20>(b2, b6),
                _mm256_permute2f128_ps::<0x20>(b3, b7),
                _mm256_permute2f128_ps::<0x31>(b0, b4),
                _mm256_permute2f128_ps::<0x31>(b1, b5),
                _mm256_permute2f128_ps::<0x31>(b2, b6),
                _mm256_permute2f128_ps::<0x31>(b3, b7),
            ]
            .map(f32x8)
        }
    }
}

impl From<[f32; 8]> for f32x8 {
    #[inline(always)]
    fn from(a: [f32; 8]) -> Self {
        f32x8::new(a)
    }
}

impl From<f32> for f32x8 {
    #[inline(always)]
    fn from(x: f32) -> Self {
        f32x8::splat(x)
    }
}

impl From<f32x8> for [f32; 8] {
    #[inline(always)]
    fn from(v: f32x8) -> Self {
        v.to_array()
    }
}

/// `impl $Op for f32x8` as one intrinsic, with the assigning form and the scalar right side.
macro_rules! op {
    ($Op:ident $op:ident $OpA:ident $opa:ident => $intr:ident) => {
        impl $Op for f32x8 {
            type Output = f32x8;
            #[inline(always)]
            fn $op(self, o: f32x8) -> f32x8 {
                // SAFETY: see the module documentation.
                f32x8(unsafe { $intr(self.0, o.0) })
            }
        }
        impl $Op<f32> for f32x8 {
            type Output = f32x8;
            #[inline(always)]
            fn $op(self, o: f32) -> f32x8 {
                self.$op(f32x8::splat(o))
            }
        }
        impl $Op<f32x8> for f32 {
            type Output = f32x8;
            #[inline(always)]
            fn $op(self, o: f32x8) -> f32x8 {
                f32x8::splat(self).$op(o)
            }
        }
        impl $OpA for f32x8 {
            #[inline(always)]
            fn $opa(&mut self, o: f32x8) {
                *self = $Op::$op(*self, o);
            }
        }
    };
}

op!(Add add AddAssign add_assign => _mm256_add_ps);
op!(Sub sub SubAssign sub_assign => _mm256_sub_ps);
op!(Mul mul MulAssign mul_assign => _mm256_mul_ps);
op!(Div div DivAssign div_assign => _mm256_div_ps);
op!(BitAnd bitand BitAndAssign bitand_assign => _mm256_and_ps);
op!(BitOr bitor BitOrAssign bitor_assign => _mm256_or_ps);
op!(BitXor bitxor BitXorAssign bitxor_assign => _mm256_xor_ps);

impl Neg for f32x8 {
    type Output = f32x8;
    /// The sign bit flipped (`-0.0` xor), as wide's.
    #[inline(always)]
    fn neg(self) -> f32x8 {
        self ^ f32x8::splat(-0.0)
    }
}

impl Not for f32x8 {
    type Output = f32x8;
    #[inline(always)]
    fn not(self) -> f32x8 {
        self ^ f32x8::splat(f32::from_bits(u32::MAX))
    }
}
