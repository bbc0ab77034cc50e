//! octoray: a stochastic (distribution) ray tracer built as a SIMD packet tracer, and the
//! 8-wide BVH under it as a library for intersection benchmarks.
//!
//! # Tracing rays against your own geometry
//!
//! Build an [`Accel`] from plain buffers (no scene needed), then query one ray, 8 rays or a
//! stream, each with a coherence hint as Embree's queries take flags:
//!
//! ```
//! use octoray::{Accel, BuildQuality, Coherence, Ray, Ray8, glam::Vec3};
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
//! # Ok::<(), octoray::Error>(())
//! ```
//!
//! [`Accel::intersect_stream`] and [`Accel::occluded_stream`] take slices of rays.
//! `examples/trace_mesh.rs` is a complete program (`cargo run --release --example trace_mesh`).
//!
//! # Rendering a scene
//!
//! ```no_run
//! let out = octoray::render_file("scenes/glossy_balls.toml".as_ref(), &octoray::RenderOptions::default())?;
//! octoray::write_image("glossy.png".as_ref(), &out.image)?;
//! # Ok::<(), octoray::Error>(())
//! ```
//!
//! A scene can also be built in code with [`scene::SceneBuilder`] and rendered with [`render`].
//!
//! # Where things are
//!
//! Data flows one way: scene files (`formats`) → the scene model ([`scene`]) → acceleration
//! (`accel`, over the ray–primitive tests of `kernels`) → the engines' stages (`engine`,
//! shading in `shading`, sampling in `sampling`) → the film (`film`) → the image. See
//! docs/architecture.md. Those modules are internal: they are public only with the
//! `internals` feature, which the crate's own tests and benchmarks use, with no stability
//! promise.

// `!(x > 0.0)` is how the kernels say "not positive, or NaN": deliberate, not a style slip.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

/// Declares the internal modules: public with the `internals` feature (for the crate's tests
/// and benchmarks), private otherwise. Without the feature, what only the tests and benchmarks
/// call (the reference forms they check the fast paths against, the traversal settings they
/// measure) is unused, and not a dead-code warning.
macro_rules! internal_modules {
    ($($name:ident),* $(,)?) => {$(
        #[cfg(feature = "internals")]
        #[doc(hidden)]
        pub mod $name;
        #[cfg(not(feature = "internals"))]
        #[allow(dead_code)]
        mod $name;
    )*};
}

internal_modules!(
    accel,
    distributed,
    engine,
    film,
    formats,
    geometry,
    kernels,
    memory,
    metrics,
    sampling,
    shading,
    sweep
);

pub mod error;
mod intersect;
pub mod scene;

#[doc(hidden)]
pub mod cli;
#[cfg(any(test, feature = "internals"))]
#[doc(hidden)]
pub mod testutil;

pub use accel::{BuildQuality, Coherence};
pub use engine::{
    AccelKind, AccelLayout, Engine, RenderOptions, RenderOutput, RenderStats, TileOrder, render, with_threads,
};
pub use error::{Error, Result};
pub use film::{Framebuffer, RayCounts, Region, StageTimes, TraceStats};
pub use formats::image_out::{read_image, write_image};
pub use formats::load_scene;
pub use geometry::{Ray, Real, RealVec3};
pub use intersect::{Accel, AccelBuilder, GeometryKind, Hit, Hit8, Ray8};
pub use kernels::TriangleTest;
pub use sampling::SamplePattern;

/// The vector types of the API ([`Ray`]'s origin and direction are `glam::Vec3`), re-exported
/// so callers use the same version.
pub use glam;

/// Loads the scene file at `path` (`.toml` or `.nff`) and renders it with `opts`.
pub fn render_file(path: &std::path::Path, opts: &RenderOptions) -> Result<RenderOutput> {
    let scene = with_threads(opts.threads, || load_scene(path))??;
    render(&scene, opts, &|_| {})
}
