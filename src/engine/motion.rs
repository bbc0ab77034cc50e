//! Moving primitives as the engines trace and shade them (motion blur). They are kept out of
//! the static tree: each moving group (the primitives of one velocity, `scene::motion`) has
//! its own tree over its primitives where they are at time 0, and a ray at time t meets the
//! group as the ray moved by −velocity·t meets that tree (a translation moves the ray, not
//! the tree: nothing is rebuilt per sample, and the test is exact, no box over the motion is
//! needed). The closest hit is the nearest of the static tree's and the groups'; a shadow
//! ray is blocked by either. Moving primitives are numbered after the static ones
//! (`base + first[g] + k`), so a hit names its group as a static hit names its primitive.
//! A scene without moving primitives has no groups, and the engines trace it as before.

use crate::scene::{MeshView, Scene};
use crate::shading::geometry::HitGeometry;
use crate::shading::surface::{SurfacePoint, surface_point_of};
use octoray_intersect::accel::{Aggregate, Primitives};
use octoray_intersect::geometry::{Hit, Ray, Real, RealVec3};

/// The layout of a scene's moving groups: their meshes, velocities and numbers.
pub struct MovingGroups<'s> {
    /// The first moving primitive's number: the static primitives' count.
    pub base: u32,
    pub meshes: Vec<MeshView<'s>>,
    pub velocities: Vec<glam::Vec3>,
    /// Number of each group's first primitive, counted from `base`.
    first: Vec<u32>,
}

impl<'s> MovingGroups<'s> {
    /// The moving groups of `scene`, or None when nothing moves.
    pub fn of(scene: &'s Scene) -> Option<Self> {
        if !scene.motion.has_moving() {
            return None;
        }
        let groups: Vec<_> = scene.motion.groups.iter().filter(|g| !g.is_empty()).collect();
        let mut first = Vec::with_capacity(groups.len());
        let mut next = 0u32;
        for g in &groups {
            first.push(next);
            next += g.len() as u32;
        }
        Some(MovingGroups {
            base: (scene.spheres.len() + scene.triangles.len()) as u32,
            meshes: groups.iter().map(|g| g.mesh()).collect(),
            velocities: groups.iter().map(|g| g.velocity).collect(),
            first,
        })
    }

    /// The number of primitive `prim` of group g.
    #[inline]
    pub fn number(&self, g: usize, prim: u32) -> u32 {
        self.base + self.first[g] + prim
    }

    /// The group and its primitive of moving primitive number `prim` (≥ base).
    #[inline]
    fn locate(&self, prim: u32) -> (usize, u32) {
        let k = prim - self.base;
        let g = self.first.partition_point(|&f| f <= k) - 1;
        (g, k - self.first[g])
    }

    /// Group g's displacement at `time`: velocity·t, in precision R.
    #[inline]
    fn displacement<R: Real>(&self, g: usize, time: f32) -> R::V3 {
        R::V3::from_vec3(self.velocities[g]) * R::from_f32(time)
    }
}

/// `ray` in group g's frame at time t: its origin moved by −displacement.
#[inline]
fn moved<R: Real>(ray: &Ray<R>, d: R::V3) -> Ray<R> {
    Ray { origin: ray.origin - d, ..*ray }
}

/// The moving groups with each group's primitives and tree (`prims[g]`, `accels[g]`).
pub struct Moving<'a, 's, P, A> {
    pub groups: &'a MovingGroups<'s>,
    pub prims: &'a [P],
    pub accels: &'a [A],
}

impl<P, A> Moving<'_, '_, P, A> {
    /// The nearer of `best` (the static hit of `ray`, or None) and the moving groups' closest
    /// hit at `time`.
    #[inline]
    pub fn closest<R: Real>(&self, ray: &Ray<R>, time: f32, mut best: Option<Hit<R>>) -> Option<Hit<R>>
    where
        A: Aggregate<R>,
    {
        let mut r = *ray;
        if let Some(h) = &best {
            r.tmax = h.t;
        }
        for (g, accel) in self.accels.iter().enumerate() {
            if let Some(h) = accel.intersect(&moved(&r, self.groups.displacement::<R>(g, time))) {
                r.tmax = h.t;
                best = Some(Hit { primitive: self.groups.number(g, h.primitive), ..h });
            }
        }
        best
    }

    /// Whether a moving primitive lies on `ray` at `time`.
    #[inline]
    pub fn occluded<R: Real>(&self, ray: &Ray<R>, time: f32) -> bool
    where
        A: Aggregate<R>,
    {
        self.accels.iter().enumerate().any(|(g, a)| a.occluded(&moved(ray, self.groups.displacement::<R>(g, time))))
    }

    /// The surface point of `hit` (on a moving primitive) of `ray` at `time`: the point of the
    /// moved ray's hit on the group at time 0, moved back by the displacement; its error
    /// bound grows by the rounding of both moves (γ(2) of |p| + |d| in every coordinate).
    /// Normals are a translation's: unchanged.
    #[inline]
    pub fn surface_point<R: Real>(&self, scene: &Scene, hit: &Hit<R>, ray: &Ray<R>, time: f32) -> SurfacePoint<R>
    where
        P: Primitives<R>,
    {
        let (g, local) = self.groups.locate(hit.primitive);
        let d = self.groups.displacement::<R>(g, time);
        let h = Hit { primitive: local, ..*hit };
        let sp = surface_point_of(scene, self.groups.meshes[g], &self.prims[g], &h, &moved(ray, d));
        let p = sp.p + d;
        let grown = ((p.abs() + d.abs()) * R::gamma(2)).max_element();
        SurfacePoint { p, p_error: sp.p_error + R::V3::ONE * grown, ..sp }
    }

    /// Whether `ray` at `time` meets moving primitive number `prim`.
    #[inline]
    pub fn meets<R: Real>(&self, prim: u32, ray: &Ray<R>, time: f32) -> bool
    where
        P: Primitives<R>,
    {
        let (g, local) = self.groups.locate(prim);
        self.prims[g].intersect(local, &moved(ray, self.groups.displacement::<R>(g, time))).is_some()
    }
}

/// The static geometry (`agg` traced, `geo` shaded) and the moving groups, seen at one time:
/// what one path of the scalar engine traces and shades (its time is its camera sample's).
pub struct AtTime<'a, 'm, 's, S, G, P, A> {
    pub agg: &'a S,
    pub geo: &'a G,
    pub moving: &'a Moving<'m, 's, P, A>,
    pub time: f32,
}

impl<R: Real, S: Aggregate<R>, G: Sync, P: Primitives<R>, A: Aggregate<R>> Aggregate<R>
    for AtTime<'_, '_, '_, S, G, P, A>
{
    #[inline]
    fn intersect(&self, ray: &Ray<R>) -> Option<Hit<R>> {
        self.moving.closest(ray, self.time, self.agg.intersect(ray))
    }
    #[inline]
    fn occluded(&self, ray: &Ray<R>) -> bool {
        self.agg.occluded(ray) || self.moving.occluded(ray, self.time)
    }
}

impl<R: Real, S: Sync, G: HitGeometry<R>, P: Primitives<R>, A: Aggregate<R>> HitGeometry<R>
    for AtTime<'_, '_, '_, S, G, P, A>
{
    #[inline]
    fn surface_point(&self, scene: &Scene, hit: &Hit<R>, ray: &Ray<R>) -> SurfacePoint<R> {
        if hit.primitive >= self.moving.groups.base {
            self.moving.surface_point(scene, hit, ray, self.time)
        } else {
            self.geo.surface_point(scene, hit, ray)
        }
    }
    #[inline]
    fn meets(&self, prim: u32, ray: &Ray<R>) -> bool {
        if prim >= self.moving.groups.base {
            self.moving.meets(prim, ray, self.time)
        } else {
            self.geo.meets(prim, ray)
        }
    }
}
