//! octoray: a stochastic (distribution) ray tracer.
//!
//! * [`formats`]: scene files (TOML, NFF, OBJ/MTL) and images in and out;
//! * [`scene`]: the scene model every format loads into;
//! * [`memory`]: memory that input asks for, checked before it is allocated;
//! * [`geometry`]: rays, boxes and the scalar intersection kernels;
//! * [`accel`]: the BVH over all primitives (and the brute-force loop it is tested against);
//! * [`sampling`]: deterministic keyed random numbers and the jittered grids;
//! * [`render`]: the scalar reference engine, tiles, framebuffer and statistics;
//! * [`sweep`]: accuracy against time over sample counts, and its plots.

// `!(x > 0.0)` is how the kernels say "not positive, or NaN": deliberate, not a style slip.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod error;
pub mod formats;
pub mod memory;
pub mod scene;

pub use error::{Error, Result};
pub mod accel;
pub mod geometry;
pub mod packet;
pub mod render;
pub mod sampling;
pub mod sweep;
pub mod testutil;
