//! Rays, boxes, vectors of 8 lanes and where secondary rays start: the geometry every engine
//! shares, each scalar type beside its 8-wide twin ([`Ray`] and [`Ray8`], [`Hit`] and [`Hit8`], `offset`'s
//! one-point and 8-point forms).

pub mod aabb;
pub mod hit;
pub mod offset;
pub mod ray;
pub mod ray8;
pub mod real;
pub mod vec3x8;

pub use aabb::Aabb;
pub use hit::{Hit, Hit8};
pub use offset::{offset_ray_origin, offset_ray_origin8};
pub use ray::Ray;
pub use ray8::Ray8;
pub use real::{Real, RealVec3};
pub use vec3x8::Vec3x8;
