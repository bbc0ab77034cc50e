//! The order a node's hit children are visited in: the one-ray traversal's stack of
//! (child, entry distance) and how three or more hit children go onto it, farthest first, so
//! that the nearest is on top.
//!
//! On x86-64 the children are ordered by a bitonic sorting network on one register of 8 integer
//! keys: each slot's entry distance made an order-preserving integer, its low 3 bits replaced by
//! the slot (so keys are distinct and a slot can be read back), slots the ray misses set below
//! every key. Six compare-exchange steps sort the register; the slots in the keys' low bits
//! pick the children and their exact distances, which go onto the stack with one store each.
//! No branch depends on the distances. Children whose entry distances agree to within the
//! 3 bits dropped may come out in either order: the tie rule (`Hit::precedes`) makes the hit
//! independent of the order children are visited in. Elsewhere, an insertion sort.

use crate::simd::f32x8;
use std::mem::MaybeUninit;

/// Stack entries of the one-ray traversals: far more than a tree's depth times 7.
const STACK: usize = 8 * 32;

/// The one-ray traversal's stack: children and their entry distances, as two arrays so that
/// 8 sorted children go on with one vector store each. Its length is the caller's `sp`, a local
/// of its own (a field beside arrays written through pointers would live in memory).
pub(super) struct Stack {
    child: [MaybeUninit<u32>; STACK],
    entry: [MaybeUninit<f32>; STACK],
}

impl Stack {
    /// An empty stack, uninitialised: every entry is written before it is read, and clearing it
    /// for every ray buys nothing.
    #[inline(always)]
    pub fn new() -> Self {
        Stack { child: [MaybeUninit::uninit(); STACK], entry: [MaybeUninit::uninit(); STACK] }
    }

    /// Whether `n` more entries fit above `sp`.
    #[inline(always)]
    pub fn has_room(sp: usize, n: usize) -> bool {
        sp + n <= STACK
    }

    /// Pushes one entry. The caller has checked [`Self::has_room`].
    #[inline(always)]
    pub fn push(&mut self, sp: &mut usize, child: u32, entry: f32) {
        debug_assert!(*sp < STACK);
        // SAFETY: sp < STACK (the caller's check).
        unsafe {
            self.child.get_unchecked_mut(*sp).write(child);
            self.entry.get_unchecked_mut(*sp).write(entry);
        }
        *sp += 1;
    }

    /// Pops entries until one whose entry distance is within `tmax`: its child reference.
    #[inline(always)]
    pub fn pop_within(&self, sp: &mut usize, tmax: f32) -> Option<u32> {
        while *sp > 0 {
            *sp -= 1;
            // SAFETY: every entry below `sp` was written before `sp` passed it.
            let t = unsafe { self.entry.get_unchecked(*sp).assume_init_read() };
            if t <= tmax {
                // SAFETY: as above.
                return Some(unsafe { self.child.get_unchecked(*sp).assume_init_read() });
            }
        }
        None
    }

    /// The children of `bits` (three or more set) with entry distances `enter`: all but the
    /// nearest pushed farthest first, the nearest returned, to visit next. The caller has
    /// checked `has_room(8)`.
    ///
    /// # Safety
    /// Inlined only into functions compiled for the kernels' set (AVX2 on x86-64).
    #[inline(always)]
    pub unsafe fn push_sorted(&mut self, sp: &mut usize, enter: f32x8, bits: u32, child: &[u32; 8]) -> u32 {
        debug_assert!(bits.count_ones() >= 3 && bits < 256 && Self::has_room(*sp, 8));
        let n = bits.count_ones() as usize;
        #[cfg(target_arch = "x86_64")]
        // SAFETY: room for 8 entries (the caller's check); the caller's promise for the rest.
        unsafe {
            sort8::store_farthest_first(
                enter,
                bits,
                child,
                self.child.as_mut_ptr().add(*sp).cast(),
                self.entry.as_mut_ptr().add(*sp).cast(),
            );
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let tn = enter.to_array();
            let mut order = [(0u32, 0.0f32); 8];
            for (k, i) in crate::simd::set_lanes(bits).enumerate() {
                order[k] = (child[i], tn[i]);
            }
            sort_farthest_first(&mut order[..n], |o| o.1);
            for (k, &(c, t)) in order[..n].iter().enumerate() {
                self.child[*sp + k].write(c);
                self.entry[*sp + k].write(t);
            }
        }
        *sp += n - 1;
        // SAFETY: entries up to sp + n - 1 were just written.
        unsafe { self.child.get_unchecked(*sp).assume_init_read() }
    }
}

/// Sorts a node's hit children by entry distance, farthest first (so the nearest is pushed
/// last and popped next): insertion sort, at most 8 entries, usually 1 to 3.
#[inline]
pub(crate) fn sort_farthest_first<T>(order: &mut [T], entry: impl Fn(&T) -> f32) {
    for i in 1..order.len() {
        let mut j = i;
        while j > 0 && entry(&order[j - 1]) < entry(&order[j]) {
            order.swap(j - 1, j);
            j -= 1;
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod sort8 {
    use crate::simd::f32x8;
    use std::arch::x86_64::*;

    /// One compare-exchange step of the network: each lane against the lane `PARTNER` brings,
    /// keeping the larger where `MAX` has its bit.
    macro_rules! step {
        ($v:expr, $partner:expr, $max:literal) => {{
            let (v, p) = ($v, $partner);
            _mm256_blend_epi32::<$max>(_mm256_min_epi32(v, p), _mm256_max_epi32(v, p))
        }};
    }

    /// The 8 keys in decreasing order: a bitonic network of 6 steps (lane i keeps the larger
    /// of itself and lane i ^ j where (i & j = 0) = (i & k = 0), for (k, j) = (2, 1), (4, 2),
    /// (4, 1), (8, 4), (8, 2), (8, 1)).
    #[inline(always)]
    pub(super) fn sort_decreasing(v: __m256i) -> __m256i {
        // SAFETY: inlined only where AVX2 is enabled (the callers' promise).
        unsafe {
            let v = step!(v, _mm256_shuffle_epi32::<0xB1>(v), 0x99);
            let v = step!(v, _mm256_shuffle_epi32::<0x4E>(v), 0xC3);
            let v = step!(v, _mm256_shuffle_epi32::<0xB1>(v), 0xA5);
            let v = step!(v, _mm256_permute2x128_si256::<0x01>(v, v), 0x0F);
            let v = step!(v, _mm256_shuffle_epi32::<0x4E>(v), 0x33);
            step!(v, _mm256_shuffle_epi32::<0xB1>(v), 0x55)
        }
    }

    /// The sort keys of the slots in `bits`: the entry distance's bits made order-preserving as
    /// a signed integer (negative floats' magnitude bits flipped), the low 3 bits the slot;
    /// slots not in `bits` get `i32::MIN`, below the key of every number, −∞ included (only a
    /// NaN's could reach it, and a NaN entry fails the box test, so its slot is never in `bits`).
    #[inline(always)]
    pub(super) fn keys(enter: f32x8, bits: u32) -> __m256i {
        // SAFETY: inlined only where AVX2 is enabled (the callers' promise).
        unsafe {
            let b = _mm256_castps_si256(enter.0);
            let flip = _mm256_srli_epi32::<1>(_mm256_srai_epi32::<31>(b));
            let ordered = _mm256_xor_si256(b, flip);
            let slot = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            let key = _mm256_or_si256(_mm256_and_si256(ordered, _mm256_set1_epi32(!7)), slot);
            let lane_bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
            let hit = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(bits as i32), lane_bit), lane_bit);
            _mm256_blendv_epi8(_mm256_set1_epi32(i32::MIN), key, hit)
        }
    }

    /// Writes the children of `bits`, farthest first, to `child_out[..8]` and their entry
    /// distances to `entry_out[..8]` (the lanes past the hit children hold the others: the
    /// caller's count ignores them).
    ///
    /// # Safety
    /// AVX2; both pointers valid for 8 writes.
    #[inline(always)]
    pub(super) unsafe fn store_farthest_first(
        enter: f32x8,
        bits: u32,
        child: &[u32; 8],
        child_out: *mut u32,
        entry_out: *mut f32,
    ) {
        // SAFETY: the caller's promise.
        unsafe {
            let slot = _mm256_and_si256(sort_decreasing(keys(enter, bits)), _mm256_set1_epi32(7));
            let children = _mm256_loadu_si256(child.as_ptr().cast());
            _mm256_storeu_si256(child_out.cast(), _mm256_permutevar8x32_epi32(children, slot));
            _mm256_storeu_ps(entry_out, _mm256_permutevar8x32_ps(enter.0, slot));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn entry() -> impl Strategy<Value = f32> {
        prop_oneof![
            0.0f32..100.0,
            Just(0.0),
            Just(-0.0),
            Just(1.0),
            Just(f32::INFINITY),
            -5.0f32..0.0,
            Just(f32::MIN_POSITIVE),
        ]
    }

    /// Runs `push_sorted` on a fresh stack holding one entry: what it pushed (children and
    /// distances, bottom up) and the child it returned.
    fn sorted(enter: [f32; 8], bits: u32) -> (Vec<(u32, f32)>, u32) {
        crate::simd::isa::require();
        let child: [u32; 8] = std::array::from_fn(|i| 100 + i as u32);
        let mut stack = Stack::new();
        let mut sp = 0;
        stack.push(&mut sp, 7, 0.5);
        // SAFETY: `isa::require` returned.
        let next = unsafe { stack.push_sorted(&mut sp, f32x8::from(enter), bits, &child) };
        // SAFETY: entries below `sp` are written.
        let pushed = (1..sp)
            .map(|i| unsafe { (stack.child[i].assume_init_read(), stack.entry[i].assume_init_read()) })
            .collect();
        // SAFETY: as above.
        assert_eq!(unsafe { stack.child[0].assume_init_read() }, 7, "the entry below was overwritten");
        (pushed, next)
    }

    #[test]
    fn every_mask_of_three_or_more_children_comes_out_farthest_first() {
        for bits in (0u32..256).filter(|b| b.count_ones() >= 3) {
            // Distinct distances in a scrambled order of slots.
            let enter: [f32; 8] = std::array::from_fn(|i| ((i * 5 + 3) % 8) as f32 + 0.25);
            let (pushed, next) = sorted(enter, bits);
            let mut want: Vec<usize> = crate::simd::set_lanes(bits).collect();
            want.sort_by(|&a, &b| enter[b].total_cmp(&enter[a]));
            let want_child: Vec<(u32, f32)> = want.iter().map(|&i| (100 + i as u32, enter[i])).collect();
            assert_eq!(pushed, want_child[..want.len() - 1], "bits {bits:08b}");
            assert_eq!(next, want_child[want.len() - 1].0, "bits {bits:08b}");
        }
    }

    proptest! {
        /// Whatever the distances (ties, ±0, infinity, negative), the stack gets exactly the
        /// hit children with their own distances, in an order that never increases by more
        /// than the 3 bits the keys drop, and the child returned is a nearest one.
        #[test]
        fn the_hit_children_go_on_in_nonincreasing_order(
            enter in prop::array::uniform8(entry()),
            bits in (0u32..256).prop_filter("three or more", |b| b.count_ones() >= 3),
        ) {
            let (pushed, next) = sorted(enter, bits);
            let child: [u32; 8] = std::array::from_fn(|i| 100 + i as u32);
            let mut all = pushed.clone();
            let slot_of = |c: u32| (c - 100) as usize;
            all.push((next, enter[slot_of(next)]));
            let mut got: Vec<u32> = all.iter().map(|e| e.0).collect();
            got.sort_unstable();
            let want: Vec<u32> = crate::simd::set_lanes(bits).map(|i| child[i]).collect();
            prop_assert_eq!(got, want);
            for &(c, t) in &all {
                prop_assert_eq!(t.to_bits(), enter[slot_of(c)].to_bits(), "a child's own distance");
            }
            let coarse = |t: f32| {
                let b = t.to_bits() as i32;
                (b ^ (((b >> 31) as u32) >> 1) as i32) & !7
            };
            for w in all.windows(2) {
                prop_assert!(coarse(w[0].1) >= coarse(w[1].1), "{:?}", all);
            }
            let nearest = crate::simd::set_lanes(bits).map(|i| coarse(enter[i])).min().unwrap();
            prop_assert_eq!(coarse(enter[slot_of(next)]), nearest);
        }
    }

    #[test]
    fn insertion_sort_is_farthest_first_and_stable() {
        let mut v = [(1.0, 'a'), (3.0, 'b'), (1.0, 'c'), (2.0, 'd')];
        sort_farthest_first(&mut v, |o| o.0);
        assert_eq!(v.map(|o| o.1), ['b', 'd', 'a', 'c']);
    }
}
