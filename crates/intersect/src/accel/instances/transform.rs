//! An instance's affine transform, object to world and back, applied with the same IEEE
//! operations in every precision and lane: a point p becomes
//! `((m[i][0]·x + m[i][1]·y) + m[i][2]·z) + m[i][3]` per row i, left to right, with no fused
//! multiply-add, so the one-ray, 8-ray and f64 forms agree lane for lane with the scalar f32 form.

use crate::geometry::{Aabb, Ray, Ray8, Real, RealVec3, Vec3x8};
use crate::simd::f32x8;
use glam::Vec3;

/// Rows of a 3×4 affine matrix: `[[a, b, c, tx], [d, e, f, ty], [g, h, i, tz]]`.
pub type Rows = [[f32; 4]; 3];

/// An affine transform from an instance's object space to world space, and its inverse
/// (computed in f64 from the f32 matrix, then rounded to f32: the same inverse on every
/// machine).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    to_world: Rows,
    to_object: Rows,
}

const IDENTITY_ROWS: Rows = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]];

/// Applies the 3×3 part of `m` (and its translation when `affine`) to (x, y, z), row by row.
#[inline(always)]
fn apply<R: Real>(m: &Rows, v: [R; 3], affine: bool) -> [R; 3] {
    let f = R::from_f32;
    let row = |r: &[f32; 4]| {
        let s = f(r[0]) * v[0] + f(r[1]) * v[1] + f(r[2]) * v[2];
        if affine { s + f(r[3]) } else { s }
    };
    [row(&m[0]), row(&m[1]), row(&m[2])]
}

#[inline(always)]
fn apply8(m: &Rows, v: &Vec3x8, affine: bool) -> Vec3x8 {
    let s = f32x8::splat;
    let row = |r: &[f32; 4]| {
        let sum = s(r[0]) * v.x + s(r[1]) * v.y + s(r[2]) * v.z;
        if affine { sum + s(r[3]) } else { sum }
    };
    Vec3x8 { x: row(&m[0]), y: row(&m[1]), z: row(&m[2]) }
}

impl Transform {
    /// The identity (rays and hits pass through untouched: no operation at all).
    pub const IDENTITY: Transform = Transform { to_world: IDENTITY_ROWS, to_object: IDENTITY_ROWS };

    /// The transform whose object-to-world matrix has rows `m`; None when an entry is not
    /// finite or the linear part is singular (or so near it that its inverse is not finite
    /// in f32).
    pub fn from_rows(m: Rows) -> Option<Transform> {
        if !m.iter().flatten().all(|x| x.is_finite()) {
            return None;
        }
        let a = |i: usize, j: usize| m[i][j] as f64;
        // The inverse of the linear part by cofactors, in f64.
        let c = [
            [
                a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1),
                a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2),
                a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1),
            ],
            [
                a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2),
                a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0),
                a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2),
            ],
            [
                a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0),
                a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1),
                a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0),
            ],
        ];
        let det = a(0, 0) * c[0][0] + a(0, 1) * c[1][0] + a(0, 2) * c[2][0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let mut inv = [[0.0f32; 4]; 3];
        for i in 0..3 {
            let lin = [c[i][0] / det, c[i][1] / det, c[i][2] / det];
            let t = -(lin[0] * a(0, 3) + lin[1] * a(1, 3) + lin[2] * a(2, 3));
            inv[i] = [lin[0] as f32, lin[1] as f32, lin[2] as f32, t as f32];
        }
        if !inv.iter().flatten().all(|x| x.is_finite()) {
            return None;
        }
        if m == IDENTITY_ROWS {
            return Some(Transform::IDENTITY);
        }
        Some(Transform { to_world: m, to_object: inv })
    }

    /// The object-to-world rows.
    pub fn rows(&self) -> &Rows {
        &self.to_world
    }

    /// The world-to-object rows.
    pub fn inverse_rows(&self) -> &Rows {
        &self.to_object
    }

    /// Whether this is exactly the identity (then no query or hit is transformed).
    #[inline]
    pub fn is_identity(&self) -> bool {
        self.to_world == IDENTITY_ROWS
    }

    /// `ray` in object space: origin and direction transformed (the direction not
    /// renormalised, so t means the same point in both spaces), the interval kept.
    #[inline]
    pub fn ray_to_object<R: Real>(&self, ray: &Ray<R>) -> Ray<R> {
        let o = apply(&self.to_object, ray.origin.to_array(), true);
        let d = apply(&self.to_object, ray.dir.to_array(), false);
        Ray { origin: R::V3::new(o[0], o[1], o[2]), dir: R::V3::new(d[0], d[1], d[2]), ..*ray }
    }

    /// [`ray_to_object`](Self::ray_to_object) of 8 rays, lane for lane the same operations.
    #[inline]
    pub fn packet_to_object(&self, rays: &Ray8) -> Ray8 {
        let origin = apply8(&self.to_object, &rays.origin, true);
        let dir = apply8(&self.to_object, &rays.dir, false);
        Ray8::new(origin, dir, rays.tmin, rays.tmax)
    }

    /// An object-space point in world space.
    #[inline]
    pub fn point_to_world<R: Real>(&self, p: R::V3) -> R::V3 {
        let q = apply(&self.to_world, p.to_array(), true);
        R::V3::new(q[0], q[1], q[2])
    }

    /// An object-space normal in world space by the inverse transpose (not renormalised).
    #[inline]
    pub fn normal_to_world<R: Real>(&self, n: R::V3) -> R::V3 {
        let m = &self.to_object;
        let t: Rows =
            [[m[0][0], m[1][0], m[2][0], 0.0], [m[0][1], m[1][1], m[2][1], 0.0], [m[0][2], m[1][2], m[2][2], 0.0]];
        let q = apply(&t, n.to_array(), false);
        R::V3::new(q[0], q[1], q[2])
    }

    /// Per-coordinate bound on the error of [`point_to_world`](Self::point_to_world) of a point
    /// p known within `p_error`, plus the error with which a world point near the result comes
    /// back into object space (a secondary ray's origin, [`ray_to_object`](Self::ray_to_object)),
    /// carried back to world space: what an offset from the world point must clear.
    pub fn world_error<R: Real>(&self, p: R::V3, p_error: R::V3, world: R::V3) -> R::V3 {
        let (f, g) = (R::from_f32, R::gamma(4));
        let (p, e, w) = (p.to_array(), p_error.to_array(), world.to_array());
        let back = |i: usize| {
            let r = &self.to_object[i];
            g * ((f(r[0]) * w[0]).abs() + (f(r[1]) * w[1]).abs() + (f(r[2]) * w[2]).abs() + f(r[3]).abs())
        };
        let eo = [e[0] + back(0), e[1] + back(1), e[2] + back(2)];
        let row = |i: usize| {
            let r = &self.to_world[i];
            let lin = f(r[0]).abs() * eo[0] + f(r[1]).abs() * eo[1] + f(r[2]).abs() * eo[2];
            let fwd = (f(r[0]) * p[0]).abs() + (f(r[1]) * p[1]).abs() + (f(r[2]) * p[2]).abs() + f(r[3]).abs();
            (lin + g * fwd) * (R::ONE + g)
        };
        R::V3::new(row(0), row(1), row(2))
    }

    /// The world box of an object box: its 8 corners transformed in f64, rounded outward, and
    /// widened by 2⁻¹⁶ of its largest coordinate (the object-space queries see the ray
    /// through a rounded transform: a hit they find near the box's faces must not fall just
    /// outside it, or which hits survive the tree's culling would depend on visiting order).
    pub fn world_bounds(&self, b: Aabb) -> Aabb {
        if b.is_empty() {
            return b;
        }
        let m = &self.to_world;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for k in 0..8 {
            let c = [
                if k & 1 == 0 { b.min.x } else { b.max.x } as f64,
                if k & 2 == 0 { b.min.y } else { b.max.y } as f64,
                if k & 4 == 0 { b.min.z } else { b.max.z } as f64,
            ];
            for i in 0..3 {
                let r = m[i].map(f64::from);
                let q = r[0] * c[0] + r[1] * c[1] + r[2] * c[2] + r[3];
                lo[i] = lo[i].min(q);
                hi[i] = hi[i].max(q);
            }
        }
        let big = lo.iter().chain(&hi).fold(0.0f64, |a, x| a.max(x.abs()));
        let pad = if self.is_identity() { 0.0 } else { big * (1.0 / 65536.0) };
        let v = |x: [f64; 3]| Vec3::new(x[0] as f32, x[1] as f32, x[2] as f32);
        let lo = v(lo.map(|x| x - pad)).to_array().map(|x: f32| x.next_down());
        let hi = v(hi.map(|x| x + pad)).to_array().map(|x: f32| x.next_up());
        if self.is_identity() {
            return b;
        }
        Aabb::new(Vec3::from(lo), Vec3::from(hi))
    }
}
