//! Rays, boxes and the scalar intersection kernels shared by every engine.

pub mod aabb;
pub mod offset;
pub mod ray;
pub mod real;
pub mod sphere_intersector;
pub mod triangle_intersector_moeller;

pub use aabb::Aabb;
pub use offset::offset_ray_origin;
pub use ray::Ray;
pub use real::{Real, RealVec3};
