//! Building an [`Accel`] from plain vertex, index, centre and radius buffers.

use super::BuildError;
use super::{Accel, GeometryKind, GeometryRange};
use crate::accel::config::AccelLayout;
use crate::accel::instances::Transform;
use crate::accel::{BuildOptions, BuildQuality, MeshBuffers, PacketBvh, Primitives};
use crate::geometry::Aabb;
use crate::kernels::TriangleTest;
use glam::Vec3;
use std::sync::Arc;

/// Collects geometries, then builds the tree over all of them ([`build`](Self::build)). It
/// keeps the meshes as one vertex pool and the triangles' indices into it (12 bytes a vertex
/// and 12 a triangle) until the build, which frees them: the structure holds its own leaves.
#[derive(Clone, Default)]
pub struct AccelBuilder {
    buffers: MeshBuffers,
    /// (kind, index of its first primitive within its kind, count), in the order added.
    geometries: Vec<(GeometryKind, u32, u32)>,
    /// (geometry number, the structure placed, its transform), in the order added.
    instances: Vec<(u32, Arc<Accel>, Transform)>,
    /// Primitives of every placement so far (kept, so adding a placement costs no pass over
    /// the others).
    placed_primitives: usize,
    quality: BuildQuality,
    triangle_test: TriangleTest,
    layout: AccelLayout,
}

impl AccelBuilder {
    /// Adds a triangle mesh: `indices[i]` names triangle i's three vertices in `vertices`.
    /// Returns the geometry's number. An index past the vertices, a non-finite vertex, or more
    /// than 2³¹ primitives in all is an error naming it.
    pub fn triangles(&mut self, vertices: &[[f32; 3]], indices: &[[u32; 3]]) -> Result<u32, BuildError> {
        let geometry = self.geometries.len() as u32;
        if let Some((i, v)) = vertices.iter().enumerate().find(|(_, v)| !v.iter().all(|c| c.is_finite())) {
            return Err(BuildError::new(format!("geometry {geometry}: vertex {i} is not finite: {v:?}")));
        }
        self.check_room(indices.len())?;
        if let Some((t, idx)) =
            indices.iter().enumerate().find(|(_, idx)| idx.iter().any(|&i| i as usize >= vertices.len()))
        {
            let bad = idx.iter().find(|&&i| i as usize >= vertices.len()).expect("found above");
            return Err(BuildError::new(format!(
                "geometry {geometry}: triangle {t} names vertex {bad} of {} (indices start at 0)",
                vertices.len()
            )));
        }
        let b = &mut self.buffers;
        if b.positions.len() + vertices.len() > u32::MAX as usize {
            return Err(BuildError::new(format!("geometry {geometry}: more than 2^32 vertices in all")));
        }
        let first = b.indices.len() as u32;
        let base = b.positions.len() as u32;
        b.positions.extend(vertices.iter().map(|&v| Vec3::from_array(v)));
        b.indices.extend(indices.iter().map(|idx| idx.map(|i| base + i)));
        self.geometries.push((GeometryKind::Triangles, first, indices.len() as u32));
        Ok(geometry)
    }

    /// Adds spheres: sphere i has centre `centers[i]` and radius `radii[i]`. Returns the
    /// geometry's number. Buffers of different lengths, a non-finite centre, or a radius that
    /// is not a positive finite number is an error naming it.
    pub fn spheres(&mut self, centers: &[[f32; 3]], radii: &[f32]) -> Result<u32, BuildError> {
        let geometry = self.geometries.len() as u32;
        if centers.len() != radii.len() {
            return Err(BuildError::new(format!(
                "geometry {geometry}: {} centres but {} radii (one radius per sphere)",
                centers.len(),
                radii.len()
            )));
        }
        for (i, (c, &r)) in centers.iter().zip(radii).enumerate() {
            if !(c.iter().all(|x| x.is_finite()) && r > 0.0 && r.is_finite()) {
                return Err(BuildError::new(format!(
                    "geometry {geometry}: sphere {i} needs a finite centre and a positive finite radius, found {c:?}, {r}"
                )));
            }
        }
        self.check_room(centers.len())?;
        let first = self.buffers.spheres.len() as u32;
        self.buffers.spheres.extend(centers.iter().zip(radii).map(|(&c, &r)| (Vec3::from_array(c), r)));
        self.geometries.push((GeometryKind::Spheres, first, centers.len() as u32));
        Ok(geometry)
    }

    /// Adds an instance: `accel` (built before, and shared: placing it again costs only the
    /// placement) seen through `transform` (object to world). Returns the geometry's number.
    /// A hit in it names this geometry and, as its primitive, the primitive's number in
    /// `accel` ([`Accel::locate`] names that one's geometry and index). Instances nest one
    /// level deep: placing a structure that has instances is an error, and so is passing
    /// 2³¹ primitives once every placement is counted.
    pub fn instance(&mut self, accel: &Arc<Accel>, transform: Transform) -> Result<u32, BuildError> {
        let geometry = self.geometries.len() as u32;
        if accel.has_instances() {
            return Err(BuildError::new(format!(
                "geometry {geometry}: the structure placed has instances itself (instances nest one level deep)"
            )));
        }
        let placed = self.placed_primitives + accel.primitive_count();
        self.check_room(placed)?;
        self.placed_primitives = placed;
        self.geometries.push((GeometryKind::Instance, 0, accel.primitive_count() as u32));
        self.instances.push((geometry, Arc::clone(accel), transform));
        Ok(geometry)
    }

    /// The build quality (default [`BuildQuality::Medium`], the renderer's).
    pub fn quality(mut self, quality: BuildQuality) -> Self {
        self.quality = quality;
        self
    }

    /// The layout (default [`AccelLayout::Fast`]; [`AccelLayout::Compact`] stores fewer bytes
    /// and traces slower, with the same hits).
    pub fn layout(mut self, layout: AccelLayout) -> Self {
        self.layout = layout;
        self
    }

    /// The ray–triangle test (default [`TriangleTest::Watertight`]).
    pub fn triangle_test(mut self, test: TriangleTest) -> Self {
        self.triangle_test = test;
        self
    }

    fn check_room(&self, more: usize) -> Result<(), BuildError> {
        let total = self.buffers.spheres.len() + self.buffers.indices.len() + more;
        if total > (1 << 31) {
            return Err(BuildError::new(format!("{total} primitives: at most 2^31 fit one structure")));
        }
        Ok(())
    }

    /// Builds the tree over every geometry added (with instances: the own geometries' tree,
    /// and the top level over it and the placements).
    pub fn build(mut self) -> Accel {
        if self.instances.is_empty() {
            return self.build_plain();
        }
        let instances = std::mem::take(&mut self.instances);
        let all_kinds: Vec<(GeometryKind, u32)> = self.geometries.iter().map(|g| (g.0, g.2)).collect();
        // The own geometries, numbered among themselves, built as one structure.
        let own_numbers: Vec<u32> =
            (0..all_kinds.len() as u32).filter(|&g| all_kinds[g as usize].0 != GeometryKind::Instance).collect();
        self.geometries.retain(|g| g.0 != GeometryKind::Instance);
        let has_own = self.buffers.spheres.len() + self.buffers.indices.len() > 0;
        let (quality, test, layout) = (self.quality, self.triangle_test, self.layout);
        let own = Arc::new(self.build_plain());
        let mut inner: Vec<Arc<Accel>> = Vec::new();
        let mut placements = Vec::new();
        if has_own {
            inner.push(Arc::clone(&own));
            placements.push((u32::MAX, 0, Transform::IDENTITY));
        }
        for (geometry, accel, transform) in instances {
            let k = match inner.iter().position(|a| Arc::ptr_eq(a, &accel)) {
                Some(k) => k,
                None => {
                    inner.push(accel);
                    inner.len() - 1
                }
            };
            placements.push((geometry, k as u32, transform));
        }
        let geometries = all_kinds.iter().map(|&(kind, count)| GeometryRange { kind, first: 0, count }).collect();
        let placed_primitives = placements.iter().map(|&(_, k, _)| inner[k as usize].primitive_count() as u32).sum();
        let empty = MeshBuffers { test, ..MeshBuffers::default() };
        let bvh = PacketBvh::build_layout(&empty, BuildOptions::packet(quality), layout.packet_layout());
        let placed = super::placed::Placed::new(inner, placements, own_numbers);
        let bounds = placed.bounds();
        let mut accel = Accel::new(placed_primitives, bvh, geometries, bounds);
        accel.placed = Some(Box::new(placed));
        accel
    }

    fn build_plain(self) -> Accel {
        let n_spheres = self.buffers.spheres.len() as u32;
        let prims = MeshBuffers { test: self.triangle_test, ..self.buffers };
        let bvh = PacketBvh::build_layout(&prims, BuildOptions::packet(self.quality), self.layout.packet_layout());
        // The structure numbers spheres first, then triangles.
        let geometries = self
            .geometries
            .iter()
            .map(|&(kind, first, count)| GeometryRange {
                kind,
                first: if kind == GeometryKind::Spheres { first } else { n_spheres + first },
                count,
            })
            .collect();
        let bounds = (0..prims.len() as u32).fold(Aabb::EMPTY, |b, p| b.union(prims.bounds(p)));
        Accel::new(prims.len() as u32, bvh, geometries, bounds)
    }
}
