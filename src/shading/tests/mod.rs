//! The shading code against its references: each 8-lane stage equals its scalar twin bit for
//! bit (light samples, secondary rays, the stages of one bounce), the optics against closed
//! forms, and numerical stability on hard scenes.

mod lights8;
mod optics;
mod secondaries8;
mod stability;
mod stages8;
