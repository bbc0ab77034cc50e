//! The renderer's and the intersection core's tests, in one binary so that they share one
//! build and run side by side: `kernels` (the ray–primitive tests), `accel` (trees, traversals,
//! the intersection API), `engines` (the packet engine against the scalar reference, images,
//! optics) and `formats` (scene and mesh files and their errors). Name a module to run only
//! its tests: `cargo test --profile test-opt --test suite engines::`. The fuzz harness is a
//! binary of its own (tests/fuzz): it counts every byte the process allocates.

// The test scenes, shared with the unit tests and benchmarks (each module uses some).
#[allow(dead_code)]
#[path = "../src/testutil.rs"]
mod testutil;

mod accel;
mod engines;
mod formats;
mod kernels;
