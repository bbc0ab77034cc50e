//! Acceleration: the primitives in intersection-ready form, the binned-SAH BVH over them, and
//! the brute-force loop the BVH is tested against.

pub mod brute_force;
pub mod bvh;
pub mod bvh8;
pub mod bvh8_intersector_coherent8;
pub mod bvh8_intersector_packet8;
pub mod bvh_intersector_packet8;
mod packet_frustum;
pub mod primitives;

pub use brute_force::BruteForce;
pub use bvh::{Bvh, BvhNode};
pub use bvh_intersector_packet8::{PacketBvh, PacketCull, PacketTree};
pub use primitives::{Hit, PrimitiveSet};

use crate::geometry::{Ray, Real};

/// Anything that answers closest-hit and any-hit queries over a [`PrimitiveSet`], for rays in
/// precision R.
pub trait Aggregate<R: Real = f32>: Sync {
    fn intersect(&self, ray: &Ray<R>) -> Option<Hit<R>>;
    fn occluded(&self, ray: &Ray<R>) -> bool;
}

/// Asks the CPU to start loading `lines` cache lines from `p` (a hint: it never faults).
/// Large trees miss the cache on most node visits; traversals call this for what they will
/// read next.
#[inline(always)]
pub(crate) fn prefetch_lines<T>(p: *const T, lines: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = p as *const i8;
        for i in 0..lines {
            // SAFETY: prefetching is a hint; it never faults, whatever the address.
            unsafe { _mm_prefetch(p.wrapping_add(64 * i), _MM_HINT_T0) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (p, lines);
}
