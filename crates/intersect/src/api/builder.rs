//! Building an [`Accel`] from plain vertex, index, centre and radius buffers.

use super::BuildError;
use super::{Accel, GeometryKind, GeometryRange};
use crate::accel::config::AccelLayout;
use crate::accel::{BuildOptions, BuildQuality, MeshBuffers, PacketBvh, Primitives};
use crate::kernels::TriangleTest;
use glam::Vec3;

/// Collects geometries, then builds the tree over all of them ([`build`](Self::build)). It
/// keeps the meshes as one vertex pool and the triangles' indices into it (12 bytes a vertex
/// and 12 a triangle) until the build, which frees them: the structure holds its own leaves.
#[derive(Debug, Clone, Default)]
pub struct AccelBuilder {
    buffers: MeshBuffers,
    /// (kind, index of its first primitive within its kind, count), in the order added.
    geometries: Vec<(GeometryKind, u32, u32)>,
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

    /// Builds the tree over every geometry added.
    pub fn build(self) -> Accel {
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
        Accel::new(prims.len() as u32, bvh, geometries)
    }
}
