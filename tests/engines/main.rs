//! The engines: the packet engine equals the scalar reference, images are pure functions of
//! the scene and seed, shading and optics against closed forms, only the effects a scene asks
//! for are traced, sampling, numerical stability, and the example scenes.

mod big_scene;
mod effects;
mod engine_equality;
mod estimate;
mod jobs;
mod lights8;
mod no_nan;
mod optics;
mod render_invariants;
mod sampling;
mod scenes;
mod secondaries8;
mod shading;
mod stability;
mod stages8;
