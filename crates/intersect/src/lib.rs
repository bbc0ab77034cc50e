//! octoray's intersection core: rays against triangle meshes and spheres through an 8-wide BVH,
//! one ray, 8 rays or a stream at a time, as a benchmark author uses Embree's
//! `rtcIntersect1`/`rtcIntersect8`/`rtcOccluded8`. It knows nothing of scenes, materials or
//! images: the renderer (the `octoray` crate) and the Python package are built on it.
//!
//! # How to use
//!
//! Build an [`Accel`] from plain buffers, then query one ray, 8 rays or a stream, each with a
//! coherence hint as Embree's queries take flags:
//!
//! ```
//! use octoray_intersect::{Accel, BuildQuality, Coherence, Ray, Ray8, glam::Vec3};
//!
//! // A unit square in the z = 0 plane (two triangles) and a sphere behind it.
//! let mut builder = Accel::builder().quality(BuildQuality::Medium);
//! let square = builder.triangles(
//!     &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
//!     &[[0, 1, 2], [0, 2, 3]],
//! )?;
//! let ball = builder.spheres(&[[0.5, 1.5, -3.0]], &[1.0])?;
//! let accel = builder.build();
//!
//! // One ray: down the z axis through the square's first triangle.
//! let ray = Ray::new(Vec3::new(0.75, 0.25, 5.0), Vec3::new(0.0, 0.0, -1.0));
//! let hit = accel.intersect1(&ray).expect("the square is in the way");
//! assert_eq!((hit.geometry, hit.primitive, hit.t), (square, 0, 5.0));
//!
//! // 8 rays at once; lanes 0 and 1 are valid, and lane 1 passes beside the square.
//! let beside = Ray::new(Vec3::new(0.5, 1.5, 5.0), Vec3::new(0.0, 0.0, -1.0));
//! let rays = Ray8::from_rays(&[ray, beside]);
//! let hits = accel.intersect8(&rays, 0b11, Coherence::Auto);
//! assert_eq!(hits.lane(0).map(|h| h.geometry), Some(square));
//! assert_eq!(hits.lane(1).map(|h| h.geometry), Some(ball));
//! assert_eq!(accel.occluded8(&rays, 0b11, Coherence::Coherent), 0b11);
//! # Ok::<(), octoray_intersect::BuildError>(())
//! ```
//!
//! [`Accel::intersect_stream`] and [`Accel::occluded_stream`] take slices of rays;
//! [`Accel::intersect_all1`] lists every hit along one ray, one per surface crossing.
//! `examples/trace_mesh.rs` in the repository is a complete program
//! (`cargo run --release --example trace_mesh`).
//!
//! # Instruction set
//!
//! Nothing about the CPU is fixed when octoray is compiled, so a crate that depends on it needs
//! no flags: on x86-64 the kernels are compiled for AVX2 and FMA (x86-64-v3) by
//! `#[target_feature]` on the functions that do the work, and every entry point checks once
//! that the CPU has them ([`simd::isa`]); a CPU without them gets a panic naming what it lacks
//! (the renderer returns it as an error). Other architectures use wide's vectors for the
//! target. The images are the same bits either way.
//!
//! # Where things are
//!
//! The layers, from the ground up (no module imports one above it; `scripts/check_layers.py`
//! checks it):
//!
//! * [`geometry`]: rays, hits, boxes, 8-lane vectors, the f32/f64 abstraction, where secondary
//!   rays start;
//! * [`kernels`]: the ray–primitive tests, each one-ray form beside its 8-ray form;
//! * [`accel`]: the trees (binary and 8-wide), their builders and traversals, the leaves, and
//!   the packet BVH that picks a traversal per query;
//! * the API at the crate root: [`Accel`], [`AccelBuilder`], [`Hit`], [`Hit8`], [`Ray8`].
//!
//! [`geometry`], [`kernels`] and [`accel`] are the layers the renderer is built on; their items
//! are documented for that use and for measurements, the root's API is the one to start from.

// `!(x > 0.0)` is how the kernels say "not positive, or NaN": deliberate, not a style slip.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Off x86-64 no function carries #[target_feature]: the `unsafe` around calls into them is
// needed only on x86-64.
#![cfg_attr(not(target_arch = "x86_64"), allow(unused_unsafe))]

pub mod accel;
mod api;
pub mod geometry;
pub mod kernels;
pub mod simd;
#[cfg(test)]
mod test_rng;

pub use accel::config::AccelLayout;
pub use accel::{BuildQuality, Coherence};
pub use api::{Accel, AccelBuilder, AllHitsScratch, BuildError, GeometryKind};
pub use geometry::{Hit, Hit8, Ray8};
pub use geometry::{Ray, Real, RealVec3};
pub use kernels::TriangleTest;

/// The vector types of the API ([`Ray`]'s origin and direction are `glam::Vec3`), re-exported
/// so callers use the same version.
pub use glam;
