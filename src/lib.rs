//! octoray: a stochastic (distribution) ray tracer built as a SIMD packet tracer. This crate is
//! the renderer: scenes and their file formats, sampling, shading, the packet engine and its
//! scalar reference, the film, jobs of a frame split across machines, image metrics and
//! accuracy sweeps. Rays meet the geometry in the intersection crate, [`octoray_intersect`],
//! whose API this crate re-exports (`Accel`, `Ray`, ...); the `octoray` command line is the
//! `octoray-cli` crate.
//!
//! # Rendering a scene
//!
//! ```no_run
//! let out = octoray::render_file("scenes/glossy_balls.toml".as_ref(), &octoray::RenderOptions::default())?;
//! octoray::write_image("glossy.png".as_ref(), &out.image)?;
//! # Ok::<(), octoray::Error>(())
//! ```
//!
//! A scene can also be built in code with [`scene::SceneBuilder`] and rendered with [`render`]:
//!
//! ```
//! use octoray::glam::Vec3;
//! use octoray::scene::{Camera, Lens, Light, Material, SceneBuilder};
//!
//! let camera = Camera { eye: Vec3::new(0.0, 0.0, 5.0), look_at: Vec3::ZERO, up: Vec3::Y, vfov_deg: 45.0, width: 32, height: 24, lens: Lens::PINHOLE };
//! let mut b = SceneBuilder::new("<code>", camera);
//! let red = b.add_material(Material { diffuse: Vec3::new(0.8, 0.1, 0.1), ..Material::default() });
//! b.add_sphere(Vec3::ZERO, 1.0, red);
//! b.add_light(Light::Point { position: Vec3::new(3.0, 3.0, 3.0), color: Vec3::ONE });
//! let out = octoray::render(&b.finish(), &octoray::RenderOptions::default(), &|_| {})?;
//! assert_eq!((out.image.width, out.image.height), (32, 24));
//! # Ok::<(), octoray::Error>(())
//! ```
//!
//! # Tracing rays against your own geometry
//!
//! [`Accel`] builds the 8-wide BVH from plain buffers and traces one ray, 8 rays or a stream
//! (see [`octoray_intersect`]; that crate alone is enough for it, without the renderer).
//!
//! # Where things are
//!
//! Data flows one way: scene files ([`formats`]) → the scene model ([`scene`]) → acceleration
//! (the intersection crate) → the engines' stages ([`engine`], over the private `shading` and
//! `sampling`) → the film ([`film`]) → the image ([`formats`] writes it; [`distributed`] writes
//! and merges the parts of a frame). [`metrics`] compares images, [`sweep`] measures accuracy
//! against time. The layers, from the ground up, and the check that no module imports one
//! above it: docs/architecture.md.

// Off x86-64 no function carries #[target_feature]: the `unsafe` around calls into them is
// needed only on x86-64.
#![cfg_attr(not(target_arch = "x86_64"), allow(unused_unsafe))]
// `!(x > 0.0)` is how the shading code says "not positive, or NaN": deliberate.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

// The test scenes (src/testutil.rs) name the crate `octoray`, as the integration tests and
// benchmarks that include the same file do.
extern crate self as octoray;

pub mod distributed;
pub mod engine;
pub mod error;
pub mod film;
pub mod formats;
pub mod memory;
pub mod metrics;
mod sampling;
pub mod scene;
mod shading;
pub mod sweep;
// The test scenes, shared by path with the integration tests and benchmarks.
#[cfg(test)]
#[allow(dead_code)]
mod testutil;

pub use engine::{AccelKind, Engine, RenderOptions, RenderOutput, RenderStats, TileOrder, render, with_threads};
pub use error::{Error, Result};
pub use film::{Framebuffer, RayCounts, Region, SampleRange, StageTimes, TraceStats};
pub use formats::image_out::{read_image, write_image};
pub use formats::load_scene;
pub use octoray_intersect::{
    Accel, AccelBuilder, AccelLayout, BuildError, BuildQuality, Coherence, GeometryKind, Hit, Hit8, Ray, Ray8, Real,
    RealVec3, TriangleTest, glam,
};
pub use scene::SamplePattern;

/// Loads the scene file at `path` (`.toml` or `.nff`) and renders it with `opts`.
pub fn render_file(path: &std::path::Path, opts: &RenderOptions) -> Result<RenderOutput> {
    let scene = with_threads(opts.threads, || load_scene(path))??;
    render(&scene, opts, &|_| {})
}
