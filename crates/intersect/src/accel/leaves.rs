//! The packet BVH's leaves: SoA batches of up to 8 triangles and 8 spheres, and the leaf tests
//! every traversal of both trees (binary and 8-wide, one ray or 8) runs.
//!
//! Guarantee: the batch kernels are bit-equal to the scalar kernels, so whichever traversal
//! reaches a leaf, a lane's closest hit has the scalar t, u, v, and of primitives at exactly
//! the same t the lowest numbered (`Hit::precedes`), whatever order the leaves are met in.

use super::frustum::Frustum8;
use crate::geometry::Hit;
use crate::geometry::{Hit8, Ray, Ray8};
use crate::kernels::triangle_packed::unpack;
use crate::kernels::triangle_watertight::{ShearedRay, ShearedRays8};
use crate::kernels::{Spheres8, TriangleTest, Triangles8};

/// No batch of that kind.
pub(crate) const NONE: u32 = u32::MAX;

/// The largest triangle index (batch, or packed word offset) a leaf reference of the 8-wide
/// tree holds (`bvh8::node`'s index bits).
pub(crate) const LEAF_INDEX_LIMIT: usize = (1 << 29) - 1;

/// The batches of one leaf (NONE where it has no primitive of that kind). In the binary tree a
/// leaf node encodes them in its own fields (`BvhNode::packet_leaf`): `first` is the triangle batch,
/// `count` the sphere batch + 1 (u32::MAX for none), so a leaf costs no more than its node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leaf {
    pub triangles: u32,
    pub spheres: u32,
}

/// Every leaf's primitives. A leaf's triangles are a batch of `triangles` (the SoA layout,
/// [`LeafLayout::Batches`](super::config::LeafLayout)), or packed in `packed` at a word offset
/// ([`LeafLayout::Packed`](super::config::LeafLayout), `kernels::triangle_packed`): the
/// triangle index of a [`Leaf`] is one or the other, and one of the two vectors is empty.
#[derive(Debug, Clone, Default)]
pub struct Leaves {
    pub triangles: Vec<Triangles8>,
    /// The packed leaves, followed by `triangle_packed::PAD` spare words.
    pub packed: Vec<u32>,
    pub spheres: Vec<Spheres8>,
    /// The leaves that hold both kinds, which the 8-wide tree names by their index here.
    pub mixed: Vec<Leaf>,
    /// The triangle batches hold corners for the watertight test (which needs each ray's shear;
    /// Möller–Trumbore batches do not, so their traversals skip computing it).
    pub watertight: bool,
}

impl Leaves {
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty() && self.packed.is_empty() && self.spheres.is_empty()
    }

    /// Bytes allocated for the batches, the packed leaves and the mixed-leaf table.
    pub fn memory_bytes(&self) -> usize {
        self.triangles.capacity() * std::mem::size_of::<Triangles8>()
            + self.packed.capacity() * 4
            + self.spheres.capacity() * std::mem::size_of::<Spheres8>()
            + self.mixed.capacity() * std::mem::size_of::<Leaf>()
    }

    /// Calls `f` with triangle leaf `i`'s batch: the stored one, or the packed leaf unpacked.
    #[inline(always)]
    pub fn with_triangles<T>(&self, i: u32, f: impl FnOnce(&Triangles8) -> T) -> T {
        let mut slot = None;
        f(self.batch(i, &mut slot))
    }

    /// Triangle leaf `i`'s batch: the stored one, or the packed leaf unpacked into `slot`.
    #[inline(always)]
    fn batch<'a>(&'a self, i: u32, slot: &'a mut Option<Triangles8>) -> &'a Triangles8 {
        if self.packed.is_empty() {
            &self.triangles[i as usize]
        } else {
            let test = if self.watertight { TriangleTest::Watertight } else { TriangleTest::Moeller };
            slot.insert(unpack(&self.packed, i as usize, test))
        }
    }

    /// The watertight test's per-ray shear of a packet, once per traversal (origins and
    /// directions stay); None for Möller–Trumbore batches.
    #[inline(always)]
    pub fn sheared8(&self, rays: &Ray8) -> Option<ShearedRays8> {
        if self.watertight { Some(ShearedRays8::new(rays)) } else { None }
    }

    /// One ray's shear broadcast to 8 lanes, for the one-ray leaf test.
    #[inline]
    pub fn sheared1(&self, ray: &Ray) -> Option<ShearedRays8> {
        if self.watertight { Some(ShearedRays8::splat(&ShearedRay::new(ray))) } else { None }
    }

    /// The 8 lanes against a leaf: closest hits shorten the lanes' tmax and go into `hits`;
    /// with `any_hit`, the lanes that hit anything are set in `hits.mask`. With a frustum, the
    /// primitives whose boxes it misses are skipped.
    #[inline]
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    pub(crate) fn leaf_packet(
        &self,
        leaf: &Leaf,
        rays: &mut Ray8,
        hits: &mut Hit8,
        sheared: Option<&ShearedRays8>,
        any_hit: bool,
        frustum: Option<&Frustum8>,
    ) {
        let triangles = |b: &Triangles8| frustum.map_or(u32::MAX, |f| f.triangles(b));
        let spheres = |b: &Spheres8| frustum.map_or(u32::MAX, |f| f.spheres(b));
        if any_hit {
            let mut occ = hits.mask;
            if leaf.triangles != NONE {
                self.with_triangles(leaf.triangles, |b| b.occluded_packet_with(rays, &mut occ, sheared, triangles(b)));
            }
            if leaf.spheres != NONE {
                let b = &self.spheres[leaf.spheres as usize];
                b.occluded_packet_with(rays, &mut occ, spheres(b));
            }
            hits.mask = occ;
        } else {
            if leaf.triangles != NONE {
                self.with_triangles(leaf.triangles, |b| b.intersect_packet_with(rays, hits, sheared, triangles(b)));
            }
            if leaf.spheres != NONE {
                let b = &self.spheres[leaf.spheres as usize];
                b.intersect_packet_with(rays, hits, spheres(b));
            }
        }
    }

    /// One ray (broadcast in `packet`, and its watertight shear in `sheared`, see
    /// [`ShearedRays8::splat`]; needed for watertight batches) against a leaf's batches; hits
    /// closer than `tmax`: the first ([`Hit::precedes`]), which the caller keeps if it
    /// precedes its own best.
    #[inline(always)]
    pub fn leaf1(&self, leaf: &Leaf, packet: &Ray8, sheared: Option<&ShearedRays8>, mut tmax: f32) -> Option<Hit> {
        let mut best = None;
        let mut slot = None;
        if leaf.triangles != NONE
            && let Some(h) = self.batch(leaf.triangles, &mut slot).intersect1(packet, sheared, tmax)
        {
            tmax = h.search_limit();
            best = Some(h);
        }
        if leaf.spheres != NONE
            && let Some(h) = self.spheres[leaf.spheres as usize].intersect1(packet, tmax)
            && h.improves(&best)
        {
            best = Some(h);
        }
        best
    }

    /// Starts loading triangle leaf `i`: `lines` cache lines of its batch, or the 3 lines a
    /// packed leaf mostly fits (a hint: any index is safe).
    #[inline(always)]
    pub fn prefetch_triangles(&self, i: u32, lines: usize) {
        if self.packed.is_empty() {
            super::prefetch_lines(self.triangles.as_ptr().wrapping_add(i as usize), lines);
        } else {
            super::prefetch_lines(self.packed.as_ptr().wrapping_add(i as usize), 3);
        }
    }
}
