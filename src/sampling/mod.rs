//! Deterministic sampling: every random number is a pure function of (seed, pixel, AA sample,
//! the ray's path), so images do not depend on threads, tiles or engine. See docs/sampling.md.

pub mod hash8;
pub mod jitter;
pub mod key;
pub mod pattern;

pub use hash8::{mix64x8, uniform2x8};
pub use jitter::{JitterCell, concentric_disk, concentric_disk8, jittered_cell};
pub use key::{Branch, SampleKey, light_dim, mix64};
pub use pattern::{PatternCell, SamplePattern, grid_cells8};
