//! The mirror and refracted rays of 8 shading points at once: [`spawn_secondaries`] for the
//! lanes whose material reflects without gloss (one mirror ray) or transmits, 8 lanes wide.
//!
//! Both run in the scalar code's operation order (IEEE +, −, ×, ÷ and √ round the same in
//! every lane; a lane's max_element is glam's `if a > b { a } else { b }`, NaN included), so
//! each lane's ray has the bits of the one the reference spawns, and each lane is cut off
//! exactly where the reference cuts it (tested lane for lane in tests/engine_equality.rs).
//! Total internal reflection is a per-lane select between the refracted and the reflected ray.
//! Glossy lobes stay per lane ([`Reflection`](super::glossy_reflection::Reflection)).
//!
//! [`spawn_secondaries`]: super::shade::spawn_secondaries

use crate::sampling::{Branch, SampleKey};
use octoray_intersect::geometry::offset_ray_origin8;
use octoray_intersect::geometry::vec3x8::{Vec3x8, select3};
use octoray_intersect::simd::f32x8;

/// The rays that hit at 8 shading points, and where they hit: what their secondary rays are
/// made from.
#[derive(Debug, Clone, Copy)]
pub struct Parents8 {
    /// The incoming rays' directions (unit), throughputs, splits and key paths.
    pub dir: Vec3x8,
    pub throughput: Vec3x8,
    pub split: f32x8,
    pub path: [u64; 8],
    /// The surface points, their error bounds, geometric and shading normals (on the side the
    /// ray came from).
    pub p: Vec3x8,
    pub p_error: Vec3x8,
    pub ng: Vec3x8,
    pub ns: Vec3x8,
    /// The surface points offset along ng: where reflected rays start.
    pub above: Vec3x8,
}

/// Up to 8 secondary rays: the lanes of `mask` are rays (the others hold anything).
#[derive(Debug, Clone, Copy)]
pub struct SecondaryRays8 {
    pub mask: u32,
    pub origin: Vec3x8,
    pub dir: Vec3x8,
    pub throughput: Vec3x8,
    pub split: f32x8,
    pub path: [u64; 8],
}

/// Mirror reflection of d about n, per lane: d − n·(2·(d·n)), as
/// [`reflect`](super::secondary::reflect).
#[inline(always)]
pub fn reflect8(d: Vec3x8, n: Vec3x8) -> Vec3x8 {
    d - n.scale(f32x8::splat(2.0) * d.dot(n))
}

/// glam's `Vec3::normalize`: v · (1 / √(v·v)).
#[inline(always)]
fn normalize8(v: Vec3x8) -> Vec3x8 {
    v.scale(f32x8::splat(1.0) / v.dot(v).sqrt())
}

/// The lanes where glam's `max_element() < cutoff` holds: max(max(x, y), z) with
/// max(a, b) = if a > b { a } else { b } (a NaN in a picks b).
#[inline(always)]
fn max_element_below(v: Vec3x8, cutoff: f32) -> u32 {
    let max = |a: f32x8, b: f32x8| a.simd_gt(b).select(a, b);
    max(max(v.x, v.y), v.z).simd_lt(f32x8::splat(cutoff)).to_bitmask()
}

impl Parents8 {
    /// The mirror rays of the lanes of `lanes` (Kr' `reflectivity`, a lobe of one ray):
    /// the rays kept, and the lanes cut off (their coefficients without the sample splits below
    /// `cutoff`), which are not rays.
    #[inline(always)]
    pub fn mirror8(&self, reflectivity: Vec3x8, lanes: u32, cutoff: f32) -> (SecondaryRays8, u32) {
        let one = f32x8::splat(1.0);
        // n = 1: the share 1/N² is 1, kept in the arithmetic as the reference has it.
        let share = f32x8::splat(1.0);
        let lobe = self.throughput * reflectivity;
        let cut = lanes & max_element_below(lobe.scale(one / self.split), cutoff);
        let rays = SecondaryRays8 {
            mask: lanes & !cut,
            origin: self.above,
            dir: reflect8(self.dir, self.ns),
            throughput: lobe.scale(share),
            split: self.split * share,
            path: SampleKey::children8(self.path, Branch::Reflect),
        };
        (rays, cut)
    }

    /// The refracted rays of the lanes of `lanes` (transmission Kt `transmission`, relative
    /// index `eta` = n_from / n_to): through the surface from the point offset along −ng, or,
    /// past the critical angle, reflected from the point offset along ng. Returns the rays
    /// kept and the lanes cut off, as [`mirror8`](Self::mirror8).
    #[inline(always)]
    pub fn refraction8(&self, transmission: Vec3x8, eta: f32x8, lanes: u32, cutoff: f32) -> (SecondaryRays8, u32) {
        let one = f32x8::splat(1.0);
        let t = self.throughput * transmission;
        let cut = lanes & max_element_below(t.scale(one / self.split), cutoff);
        // refract: k = 1 − η²(1 − cos²θi); k < 0 is total internal reflection.
        let (d, n) = (self.dir, self.ns);
        let cos_i = -d.dot(n);
        let k = one - eta * eta * (one - cos_i * cos_i);
        let through = normalize8(d.scale(eta) + n.scale(eta * cos_i - k.sqrt()));
        let tir = k.simd_lt(f32x8::ZERO);
        let below = offset_ray_origin8(self.p, self.p_error, -self.ng);
        let rays = SecondaryRays8 {
            mask: lanes & !cut,
            origin: select3(tir, self.above, below),
            dir: select3(tir, reflect8(d, n), through),
            throughput: t,
            split: self.split,
            path: SampleKey::children8(self.path, Branch::Refract),
        };
        (rays, cut)
    }
}
