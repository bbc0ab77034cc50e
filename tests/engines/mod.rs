//! The engines: the packet engine equals the scalar reference, images are pure functions of
//! the scene and seed, shading and optics against closed forms, only the effects a scene asks
//! for are traced, sampling, numerical stability, and the example scenes.

mod big_scene;
mod depth_of_field;
mod effects;
mod engine_equality;
mod estimate;
mod instances;
mod jobs;
mod motion;
mod no_nan;
mod render_invariants;
mod scenes;
mod shading;
mod translucency;
