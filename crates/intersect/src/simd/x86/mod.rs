//! The vectors on x86-64: eight lanes in AVX registers with AVX2 instructions, and sixteen in
//! AVX-512 registers for the AVX-512 leaf test.

mod float16;
mod float8;
mod int8;

pub use float8::f32x8;
pub use float16::{Mask16, Pick16, f32x16};
pub use int8::{i32x8, u32x8};
