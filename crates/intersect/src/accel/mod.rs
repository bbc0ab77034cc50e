//! Acceleration: the primitives in intersection-ready form, the trees over them and their
//! traversals, and the brute-force loop every tree is tested against.
//!
//! * [`primitives`]: [`PrimitiveSet`], primitives in intersection-ready form, and the
//!   [`Primitives`] trait every source of primitives implements;
//! * [`config`]: build presets, traversal settings, the coherence hint;
//! * [`bvh2`]: the binary tree (the scalar reference's [`Bvh`]), its builder and traversals;
//! * [`bvh8`]: the 8-wide tree and its traversals (one ray, 8 rays, coherent packets);
//! * [`leaves`]: the SoA primitive batches both trees' packet traversals test;
//! * [`packet_bvh`]: [`PacketBvh`], the packet engine's structure, which picks a traversal per
//!   query, and `packet_build`, its leaves made from the binary tree's;
//! * [`build_stages`]: where a build's time goes, stage by stage;
//! * [`source`]: primitives read in place from plain buffers;
//! * [`brute_force`]: every primitive for every ray.

pub mod brute_force;
pub mod build_stages;
pub mod bvh2;
pub mod bvh8;
pub mod config;
pub(crate) mod frustum;
pub mod instances;
pub mod leaves;
mod packet_build;
pub mod packet_bvh;
pub mod primitives;
pub mod source;

pub use brute_force::BruteForce;
pub use build_stages::BuildStages;
pub use bvh2::Bvh;
pub use config::{BuildOptions, BuildQuality, Coherence};
pub use packet_bvh::PacketBvh;
pub use primitives::{PrimitiveSet, Primitives};
pub use source::MeshBuffers;

use crate::geometry::{Hit, Ray, Real};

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
