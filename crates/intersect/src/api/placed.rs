//! An [`Accel`] with instances: built structures placed under transforms
//! ([`AccelBuilder::instance`](super::AccelBuilder::instance)), traced through the top-level
//! tree of [`crate::accel::instances`] (Embree's instance geometries, one level deep).

use super::Accel;
use crate::accel::instances::{Instance, InstanceHit, InstanceTree, Packet8, PacketInstances, Transform};
use crate::accel::{Aggregate, Coherence};
use crate::geometry::{Aabb, Hit, Hit8, Ray, Ray8};
use crate::simd::set_lanes;
use std::sync::Arc;

/// The top level of an [`Accel`] with instances.
pub(super) struct Placed {
    tree: InstanceTree,
    /// The structures placed: each instanced [`Accel`] once, and the builder's own geometries
    /// (when it had any) as one more, placed under the identity.
    inner: Vec<Arc<Accel>>,
    /// Per placement: its geometry number, or `u32::MAX` for the own geometries' placement.
    outer: Vec<u32>,
    /// The own structure's geometry g is the builder's geometry `own_numbers[g]`.
    own_numbers: Vec<u32>,
}

/// A plain structure answers one-ray queries in its own numbering (one primitive set).
impl Aggregate for Arc<Accel> {
    #[inline]
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.bvh.intersect1(ray)
    }
    #[inline]
    fn occluded(&self, ray: &Ray) -> bool {
        self.bvh.occluded1(ray)
    }
}

impl Packet8 for Arc<Accel> {
    #[inline]
    fn intersect8(&self, rays: &mut Ray8, hits: &mut Hit8, coherence: Coherence) {
        self.bvh.intersect8(rays, hits, coherence)
    }
    #[inline]
    fn occluded8(&self, rays: &mut Ray8, coherence: Coherence) -> u32 {
        self.bvh.occluded8(rays, coherence)
    }
}

impl Placed {
    /// The top level over `placements` ((geometry number or `u32::MAX` for the own
    /// structure, index into `inner`, transform)).
    pub(super) fn new(inner: Vec<Arc<Accel>>, placements: Vec<(u32, u32, Transform)>, own_numbers: Vec<u32>) -> Self {
        let bounds: Vec<Aabb> = inner.iter().map(|a| a.bounds).collect();
        let outer = placements.iter().map(|p| p.0).collect();
        let instances = placements.iter().map(|&(_, g, transform)| Instance { geometry: g, transform }).collect();
        Placed { tree: InstanceTree::build(instances, &bounds), inner, outer, own_numbers }
    }

    /// The world box of every placement.
    pub(super) fn bounds(&self) -> Aabb {
        self.tree
            .instances()
            .iter()
            .fold(Aabb::EMPTY, |b, i| b.union(i.transform.world_bounds(self.inner[i.geometry as usize].bounds)))
    }

    pub(super) fn memory_bytes(&self) -> usize {
        self.tree.memory_bytes()
    }

    /// (geometry, primitive) of primitive `primitive` met in placement `k`: an own geometry's
    /// number and index, or the instance's geometry number and the primitive's number in the
    /// instanced structure (its [`Accel::locate`]).
    #[inline]
    fn name(&self, k: u32, primitive: u32) -> (u32, u32) {
        match self.outer[k as usize] {
            u32::MAX => {
                let inst = &self.tree.instances()[k as usize];
                let (g, p) = self.inner[inst.geometry as usize].locate(primitive);
                (self.own_numbers[g as usize], p)
            }
            g => (g, primitive),
        }
    }

    fn hit(&self, h: InstanceHit) -> Hit {
        let (geometry, primitive) = self.name(h.instance, h.hit.primitive);
        Hit { geometry, primitive, ..h.hit }
    }

    pub(super) fn intersect1(&self, ray: &Ray) -> Option<Hit> {
        self.tree.intersect(&self.inner, ray).map(|h| self.hit(h))
    }

    pub(super) fn occluded1(&self, ray: &Ray) -> bool {
        self.tree.occluded(&self.inner, ray)
    }

    /// Closest hits of the packet's lanes, named (each lane's tmax becomes its distance).
    pub(super) fn intersect8(&self, rays: &mut Ray8, coherence: Coherence) -> Hit8 {
        let (mut hits, mut inst) = (Hit8::NONE, [u32::MAX; 8]);
        PacketInstances { tree: &self.tree, geometries: &self.inner }.intersect8(rays, &mut hits, &mut inst, coherence);
        let (mut t, tmax) = (hits.t.to_array(), rays.tmax.to_array());
        for l in set_lanes(hits.lanes()) {
            t[l] = tmax[l];
            (hits.geometry[l], hits.primitive[l]) = self.name(inst[l], hits.primitive[l]);
        }
        hits.t = crate::simd::f32x8::from(t);
        hits
    }

    pub(super) fn occluded8(&self, rays: &mut Ray8, coherence: Coherence) -> u32 {
        PacketInstances { tree: &self.tree, geometries: &self.inner }.occluded8(rays, coherence)
    }
}
