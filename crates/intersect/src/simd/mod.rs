//! The eight-lane vectors every kernel, traversal and shading stage computes with
//! ([`f32x8`], [`i32x8`], [`u32x8`]): one place that names them, so the rest of octoray does
//! not depend on how they are implemented.

pub use wide::{f32x8, i32x8, u32x8};
