//! Deterministic sampling: every random number is a pure function of (seed, pixel, AA sample,
//! the ray's path), so images do not depend on threads, tiles or engine. See docs/sampling.md.
//! The keys and their hash (`key`, `hash8`), the N×N grids (`jitter`, `pattern`), and the
//! generators that turn them into camera rays (`pixel`), lens points (`lens`), light points
//! (`light`) and glossy directions (`gloss`, for reflection and translucency alike).

pub mod gloss;
pub mod hash8;
pub mod jitter;
pub mod key;
pub mod lens;
pub mod light;
pub mod pattern;
pub mod pixel;
pub mod time;

pub use hash8::{mix64x8, uniform2x8};
pub use jitter::{concentric_disk, concentric_disk8};
pub use key::{Branch, LobeBranch, SampleKey, light_dim, mix64};
pub use pattern::{SamplePattern, grid_cells8};

/// The version of everything that decides a pixel's bits besides the scene and settings:
/// sampling keys and patterns, the shading model, intersection and the fixed-point sum. Part
/// of every render's fingerprint (docs/distributed.md), so that parts of a frame rendered by
/// octoray builds that would not agree are never merged. Raise it with any change that alters
/// any image.
pub const SAMPLING_VERSION: u32 = 1;

#[cfg(test)]
mod tests;
