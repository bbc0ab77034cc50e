//! Acceleration: every tree and traversal answers as the brute-force loop does, the library's
//! intersection API, and the Embree anchor's ray specification.

// The test scenes, shared with the unit tests and benchmarks (each binary uses some).
#[allow(dead_code)]
#[path = "../../src/testutil.rs"]
mod testutil;

mod api;
mod api_instances;
mod build_stages;
mod bvh;
mod embree_spec;
mod memory;
mod stream;
