//! Shading of a hit, shared by both engines, each scalar form beside its 8-lane twin: the
//! surface point (`surface`, `surface8`), the material's colours after its texture (`colors`,
//! `texture`, `texture8`), the light samples and their shadow rays (`direct_lighting`,
//! `direct_lighting8`), mirror and refracted rays (`secondary`, `secondary8`), glossy lobes
//! (`glossy_reflection`), and what one hit adds and spawns (`shade`).

pub mod colors;
pub mod direct_lighting;
pub mod direct_lighting8;
pub mod geometry;
pub mod glossy_reflection;
pub mod secondary;
pub mod secondary8;
pub mod shade;
pub mod surface;
pub mod surface8;
pub mod texture;
pub mod texture8;

#[cfg(test)]
mod tests;
