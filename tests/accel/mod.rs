//! Acceleration: every tree and traversal answers as the brute-force loop does, the library's
//! intersection API, and the Embree anchor's ray specification.

mod api;
mod api_instances;
mod build_stages;
mod bvh;
mod embree_spec;
mod memory;
mod stream;
mod ties;
