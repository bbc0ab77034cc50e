//! The eight-lane vectors on x86-64: AVX registers, AVX2 instructions.

mod float8;
mod int8;

pub use float8::f32x8;
pub use int8::{i32x8, u32x8};
