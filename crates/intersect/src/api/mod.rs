//! The intersection API: an acceleration structure built from plain buffers, and closest-hit
//! and occlusion queries for one ray, 8 rays, or a stream of rays, as a benchmark author uses
//! Embree's `rtcIntersect1`/`rtcIntersect8`/`rtcOccluded8`.
//!
//! Geometries are added in order and numbered from 0; a [`Hit`] names its geometry and the
//! primitive's index in that geometry's buffers. A geometry may also be an instance: a built
//! `Accel`, shared through an `Arc`, placed under a transform ([`AccelBuilder::instance`];
//! one level deep, as Embree's instance geometries), whose hits name the instance and the
//! primitive's number in the structure placed ([`Accel::locate`]). The 8-wide types are the kernels' own
//! ([`Ray8`], [`Hit8`]: structure of arrays, as `RTCRay8`), built from and read as plain
//! arrays and [`Ray`]s.
//!
//! **Ties.** Of primitives hit at exactly the same t (a ray through a shared edge, coincident
//! geometries), every query form reports the one numbered first in the structure: spheres
//! before triangles, each kind in the order added; through instances, the lower placement
//! first. So a ray's answer does not depend on the query form, the coherence hint or the rays
//! beside it, except for a hit within rounding of a finite tmax: the box tests' entry distances
//! round, and a box holding a hit a few units in the last place below tmax may be entered by one
//! traversal and not by another.

mod all_hits;
mod builder;
mod placed;

pub use all_hits::AllHitsScratch;
pub use builder::AccelBuilder;

use crate::accel::{Coherence, PacketBvh};
use crate::geometry::{Hit, Hit8, Ray, Ray8};
use crate::simd::set_lanes;

/// Which kind of primitive a geometry holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeometryKind {
    Triangles,
    Spheres,
    /// A built structure placed under a transform ([`AccelBuilder::instance`]).
    Instance,
}

/// One geometry's range of the structure's primitive numbering (spheres first, then
/// triangles, each in the order added).
#[derive(Debug, Clone, Copy)]
struct GeometryRange {
    kind: GeometryKind,
    first: u32,
    count: u32,
}

/// An acceleration structure over triangle meshes and spheres (the packet engine's 8-wide BVH
/// with SoA leaves), built by [`AccelBuilder`].
pub struct Accel {
    bvh: PacketBvh,
    /// The box of every primitive (own geometries and placements).
    bounds: crate::geometry::Aabb,
    /// The top level when the builder placed instances (then `bvh` is empty).
    placed: Option<Box<placed::Placed>>,
    /// Geometries in the order added.
    geometries: Vec<GeometryRange>,
    /// (first primitive, geometry) of every non-empty geometry, by first primitive.
    starts: Vec<(u32, u32)>,
    primitives: u32,
}

impl Accel {
    /// A builder with no geometry, [`crate::BuildQuality::Medium`] and the watertight
    /// triangle test.
    pub fn builder() -> AccelBuilder {
        AccelBuilder::default()
    }

    fn new(primitives: u32, bvh: PacketBvh, geometries: Vec<GeometryRange>, bounds: crate::geometry::Aabb) -> Self {
        let mut starts: Vec<(u32, u32)> = geometries
            .iter()
            .enumerate()
            .filter(|(_, g)| g.count > 0 && g.kind != GeometryKind::Instance)
            .map(|(i, g)| (g.first, i as u32))
            .collect();
        starts.sort_unstable();
        Accel { bvh, bounds, placed: None, geometries, starts, primitives }
    }

    /// The geometry and the index in it of primitive number `primitive` of this structure
    /// (spheres first, then triangles, each in the order added): what a hit through an
    /// instance of it names as its primitive (`primitive` below [`Self::primitive_count`] of a
    /// structure without instances).
    pub fn locate(&self, primitive: u32) -> (u32, u32) {
        self.name(primitive)
    }

    /// Whether the structure places instances.
    pub fn has_instances(&self) -> bool {
        self.placed.is_some()
    }

    /// Geometries added, in order.
    pub fn geometry_count(&self) -> usize {
        self.geometries.len()
    }

    /// Triangles and spheres over all geometries.
    pub fn primitive_count(&self) -> usize {
        self.primitives as usize
    }

    /// Bytes of the tree's nodes and leaves (not the caller's buffers); with instances, of the
    /// top level and the own geometries' tree (not the instanced structures, which are shared).
    pub fn memory_bytes(&self) -> usize {
        self.bvh.memory_bytes() + self.placed.as_ref().map_or(0, |p| p.memory_bytes())
    }

    /// The geometry and the index in it of the structure's primitive `prim`.
    fn name(&self, prim: u32) -> (u32, u32) {
        let k = self.starts.partition_point(|&(first, _)| first <= prim) - 1;
        let (first, geometry) = self.starts[k];
        (geometry, prim - first)
    }

    /// The kind of geometry `geometry` (None past the last one).
    pub fn geometry_kind(&self, geometry: u32) -> Option<GeometryKind> {
        self.geometries.get(geometry as usize).map(|g| g.kind)
    }

    /// `h` (a hit of the tree's one primitive numbering) named by geometry and primitive.
    fn hit(&self, h: Hit) -> Hit {
        let (geometry, primitive) = self.name(h.primitive);
        Hit { geometry, primitive, ..h }
    }

    /// The closest hit of `ray` within (tmin, tmax).
    pub fn intersect1(&self, ray: &Ray) -> Option<Hit> {
        if let Some(p) = &self.placed {
            return p.intersect1(ray);
        }
        self.bvh.intersect1(ray).map(|h| self.hit(h))
    }

    /// Whether anything lies on `ray` within (tmin, tmax).
    pub fn occluded1(&self, ray: &Ray) -> bool {
        match &self.placed {
            Some(p) => p.occluded1(ray),
            None => self.bvh.occluded1(ray),
        }
    }

    /// Named closest hits of a packet's lanes.
    fn trace8(&self, packet: &mut Ray8, coherence: Coherence) -> Hit8 {
        if let Some(p) = &self.placed {
            return p.intersect8(packet, coherence);
        }
        let mut hits = Hit8::NONE;
        self.bvh.intersect8(packet, &mut hits, coherence);
        self.hit8(hits)
    }

    fn occluded_lanes(&self, packet: &mut Ray8, coherence: Coherence) -> u32 {
        match &self.placed {
            Some(p) => p.occluded8(packet, coherence),
            None => self.bvh.occluded8(packet, coherence),
        }
    }

    /// The closest hits of the lanes of `rays` whose bit is set in `valid` (bit i: lane i);
    /// `coherence` says how the rays relate ([`Coherence::Auto`] decides from the rays).
    pub fn intersect8(&self, rays: &Ray8, valid: u8, coherence: Coherence) -> Hit8 {
        let mut packet = rays.with_valid(valid);
        self.trace8(&mut packet, coherence)
    }

    /// The lanes of `rays` (of those set in `valid`) that hit anything within (tmin, tmax),
    /// as a bit mask.
    pub fn occluded8(&self, rays: &Ray8, valid: u8, coherence: Coherence) -> u8 {
        let mut packet = rays.with_valid(valid);
        (self.occluded_lanes(&mut packet, coherence) as u8) & valid
    }

    /// The closest hit of every ray of `rays` into `hits` (which must be as long). Incoherent
    /// streams are traced one ray at a time; others 8 consecutive rays to a packet.
    pub fn intersect_stream(&self, rays: &[Ray], hits: &mut [Option<Hit>], coherence: Coherence) {
        assert_eq!(rays.len(), hits.len(), "intersect_stream: one hit slot per ray");
        if coherence == Coherence::Incoherent {
            for (ray, hit) in rays.iter().zip(hits) {
                *hit = self.intersect1(ray);
            }
            return;
        }
        crate::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
        unsafe { self.intersect_packets(rays, hits, coherence) }
    }

    /// [`Self::intersect_stream`]'s packets of 8 consecutive rays. Compiled for the kernels' set,
    /// so packing the rays and unpacking the hits are vector instructions: in a caller compiled
    /// for the baseline each `f32x8` operation is a call.
    ///
    /// # Safety
    /// The CPU has what the kernels are compiled for (`isa::require` returned).
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    unsafe fn intersect_packets(&self, rays: &[Ray], hits: &mut [Option<Hit>], coherence: Coherence) {
        for (rays, hits) in rays.chunks(8).zip(hits.chunks_mut(8)) {
            let mut packet = packet_of(rays);
            let h8 = self.trace8(&mut packet, coherence);
            for (lane, slot) in hits.iter_mut().enumerate() {
                *slot = h8.lane(lane);
            }
        }
    }

    /// Whether each ray of `rays` hits anything, into `occluded` (which must be as long), one ray
    /// at a time or 8 to a packet as [`Accel::intersect_stream`].
    pub fn occluded_stream(&self, rays: &[Ray], occluded: &mut [bool], coherence: Coherence) {
        assert_eq!(rays.len(), occluded.len(), "occluded_stream: one slot per ray");
        if coherence == Coherence::Incoherent {
            for (ray, o) in rays.iter().zip(occluded) {
                *o = self.occluded1(ray);
            }
            return;
        }
        crate::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
        unsafe { self.occluded_packets(rays, occluded, coherence) }
    }

    /// [`Self::occluded_stream`]'s packets, compiled as [`Self::intersect_packets`].
    ///
    /// # Safety
    /// The CPU has what the kernels are compiled for (`isa::require` returned).
    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt"))]
    unsafe fn occluded_packets(&self, rays: &[Ray], occluded: &mut [bool], coherence: Coherence) {
        for (rays, out) in rays.chunks(8).zip(occluded.chunks_mut(8)) {
            let bits = self.occluded_lanes(&mut packet_of(rays), coherence);
            for (lane, o) in out.iter_mut().enumerate() {
                *o = bits & (1 << lane) != 0;
            }
        }
    }

    /// `hits` with every hit lane named by geometry and primitive.
    fn hit8(&self, mut hits: Hit8) -> Hit8 {
        for lane in set_lanes(hits.lanes()) {
            (hits.geometry[lane], hits.primitive[lane]) = self.name(hits.primitive[lane]);
        }
        hits
    }
}

/// Up to 8 rays as a packet: 8 by one transpose ([`Ray8::from_lanes`]), fewer lane by lane.
#[inline(always)]
fn packet_of(rays: &[Ray]) -> Ray8 {
    match <&[Ray; 8]>::try_from(rays) {
        Ok(eight) => Ray8::from_lanes(eight),
        Err(_) => Ray8::from_rays(rays),
    }
}

/// Buffers an [`AccelBuilder`] cannot build from: the message names the geometry and the first
/// bad element (a non-finite vertex, an index past the vertices, a bad radius, too many
/// primitives).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BuildError {
    msg: String,
}

impl BuildError {
    fn new(msg: impl Into<String>) -> Self {
        BuildError { msg: msg.into() }
    }

    /// The message, as `Display` prints it.
    pub fn message(&self) -> &str {
        &self.msg
    }
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.msg)
    }
}

impl std::error::Error for BuildError {}
