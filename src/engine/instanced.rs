//! An instanced scene as the engines trace and shade it: the top-level tree over its
//! placements ([`InstanceTree`]), one inner structure per mesh (the scene's own primitives
//! are mesh 0, placed once untransformed; prototype p is mesh p + 1), and the numbering that
//! gives every placed primitive one 32-bit number: placement e's primitives are
//! `base[e] .. base[e] + len`, so a hit names its placement and its primitive in one `prim`,
//! as a hit of a plain scene does, and shading finds the placement from the number.

use crate::scene::{MAX_INSTANCED_PRIMITIVES, MeshView, Scene};
use crate::shading::geometry::HitGeometry;
use crate::shading::surface::{SurfacePoint, instance_surface_point};
use crate::{Error, Result};
use octoray_intersect::accel::instances::{Instance, InstanceTree, Transform};
use octoray_intersect::accel::{Aggregate, Primitives};
use octoray_intersect::geometry::{Aabb, Hit, Ray, Real};

/// The placements of an instanced scene: the meshes, the top-level tree and the numbering.
pub struct Placements<'s> {
    /// Mesh 0 is the scene's own primitives, mesh p + 1 prototype p.
    pub meshes: Vec<MeshView<'s>>,
    pub tree: InstanceTree,
    /// First primitive number of each placement (in the tree's placement order).
    bases: Vec<u32>,
}

/// Refuses a scene whose placed primitives would not fit 32-bit numbers, and an instanced
/// scene with moving primitives (motion is not traced through placements).
pub fn check_instanced(scene: &Scene) -> Result<()> {
    if scene.is_instanced() && scene.motion.has_moving() {
        return Err(Error::msg(format!(
            "{}: moving primitives in a scene that places shared meshes: motion blur is not traced through instances",
            scene.source.display()
        )));
    }
    let n = scene.instanced_primitive_count();
    if n > MAX_INSTANCED_PRIMITIVES {
        return Err(Error::msg(format!(
            "{}: {n} primitives once every placement is counted: at most {MAX_INSTANCED_PRIMITIVES} fit (fewer placements or smaller meshes)",
            scene.source.display()
        )));
    }
    Ok(())
}

impl<'s> Placements<'s> {
    /// The placements of `scene` (whose count [`check_instanced`] accepted), the scene's own
    /// primitives first when it has any. The top-level tree's boxes come from `bounds[m]`,
    /// mesh m's object box.
    pub fn of(scene: &'s Scene, bounds: &[Aabb]) -> Self {
        let mut meshes = vec![scene.own_mesh()];
        meshes.extend(scene.prototypes.iter().map(MeshView::of_prototype));
        let own = (!scene.own_mesh().is_empty()).then_some(Instance { geometry: 0, transform: Transform::IDENTITY });
        let placed = scene.instances.iter().map(|i| Instance { geometry: i.prototype + 1, transform: i.transform });
        let all: Vec<Instance> = own.into_iter().chain(placed).collect();
        let mut bases = Vec::with_capacity(all.len());
        let mut next = 0u64;
        for i in &all {
            bases.push(next as u32);
            next += meshes[i.geometry as usize].len() as u64;
        }
        assert!(next <= MAX_INSTANCED_PRIMITIVES, "check_instanced refuses such scenes");
        Placements { meshes, tree: InstanceTree::build(all, bounds), bases }
    }

    /// The object-space box of each mesh of `scene` (mesh 0 its own primitives).
    pub fn mesh_bounds<P: Primitives<R>, R: Real>(prims: &[P]) -> Vec<Aabb> {
        prims.iter().map(|p| (0..p.len() as u32).fold(Aabb::EMPTY, |b, k| b.union(p.bounds(k)))).collect()
    }

    /// The placement and the primitive in its mesh of primitive number `prim`.
    #[inline]
    pub fn locate(&self, prim: u32) -> (&Instance, u32) {
        let e = self.bases.partition_point(|&b| b <= prim) - 1;
        (&self.tree.instances()[e], prim - self.bases[e])
    }

    /// The number of primitive `prim` of placement `e`.
    #[inline]
    pub fn number(&self, e: u32, prim: u32) -> u32 {
        self.bases[e as usize] + prim
    }
}

/// An instanced scene's placements with each mesh's primitives and inner structure: what the
/// engines trace ([`Aggregate`]) and shade (`shading::geometry::HitGeometry`).
pub struct Instanced<'a, 's, P, A> {
    pub placements: &'a Placements<'s>,
    pub prims: &'a [P],
    pub inner: &'a [A],
}

impl<R: Real, P: Primitives<R>, A: Aggregate<R>> Aggregate<R> for Instanced<'_, '_, P, A> {
    #[inline]
    fn intersect(&self, ray: &Ray<R>) -> Option<Hit<R>> {
        let h = self.placements.tree.intersect(self.inner, ray)?;
        Some(Hit { primitive: self.placements.number(h.instance, h.hit.primitive), ..h.hit })
    }
    #[inline]
    fn occluded(&self, ray: &Ray<R>) -> bool {
        self.placements.tree.occluded(self.inner, ray)
    }
}

impl<R: Real, P: Primitives<R>, A: Sync> HitGeometry<R> for Instanced<'_, '_, P, A> {
    fn surface_point(&self, scene: &Scene, hit: &Hit<R>, ray: &Ray<R>) -> SurfacePoint<R> {
        surface_point_placed(self.placements, self.prims, scene, hit, ray)
    }
    fn meets(&self, prim: u32, ray: &Ray<R>) -> bool {
        meets_placed(self.placements, self.prims, prim, ray)
    }
}

/// The surface point of a hit on primitive number `hit.prim` of `placements`.
pub fn surface_point_placed<R: Real, P: Primitives<R>>(
    placements: &Placements,
    prims: &[P],
    scene: &Scene,
    hit: &Hit<R>,
    ray: &Ray<R>,
) -> SurfacePoint<R> {
    let (inst, local) = placements.locate(hit.primitive);
    let g = inst.geometry as usize;
    let h = Hit { primitive: local, ..*hit };
    instance_surface_point(scene, placements.meshes[g], &prims[g], &inst.transform, &h, ray)
}

/// Whether `ray` meets primitive number `prim` of `placements` (in its placement's space).
pub fn meets_placed<R: Real, P: Primitives<R>>(placements: &Placements, prims: &[P], prim: u32, ray: &Ray<R>) -> bool {
    let (inst, local) = placements.locate(prim);
    let p = &prims[inst.geometry as usize];
    if inst.transform.is_identity() {
        p.intersect(local, ray).is_some()
    } else {
        p.intersect(local, &inst.transform.ray_to_object(ray)).is_some()
    }
}
