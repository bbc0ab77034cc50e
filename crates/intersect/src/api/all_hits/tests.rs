//! The all-hits query against brute force over every primitive, merged by the same rule, and
//! the counts a closed mesh must give for rays through its vertices and edges.

use super::merge_crossings;
use crate::accel::bvh8::all_hits::{Feature, sphere_roots, watertight_feature};
use crate::kernels::triangle_watertight::{ShearedRay, intersect_sheared};
use crate::{Accel, AccelLayout, AllHitsScratch, BuildQuality, Hit, Ray};
use glam::Vec3;
use proptest::prelude::*;

/// A mesh, spheres and the structure over them (geometry 0: the spheres, 1: the mesh).
#[derive(Debug)]
struct Scene {
    vertices: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
    spheres: Vec<([f32; 3], f32)>,
}

impl Scene {
    fn accel(&self, quality: BuildQuality, layout: AccelLayout) -> Accel {
        let mut b = Accel::builder().quality(quality).layout(layout);
        let centres: Vec<[f32; 3]> = self.spheres.iter().map(|s| s.0).collect();
        let radii: Vec<f32> = self.spheres.iter().map(|s| s.1).collect();
        assert_eq!(b.spheres(&centres, &radii), Ok(0));
        assert_eq!(b.triangles(&self.vertices, &self.triangles), Ok(1));
        b.build()
    }

    /// Every primitive's hits by the scalar kernels, merged by the module's rule.
    fn brute_force(&self, ray: &Ray) -> Vec<Hit> {
        let mut raw = Vec::new();
        for (i, (c, r)) in self.spheres.iter().enumerate() {
            for t in sphere_roots(ray, Vec3::from(*c), *r).into_iter().flatten() {
                raw.push((Hit { t, u: 0.0, v: 0.0, geometry: 0, primitive: i as u32 }, Feature::Interior));
            }
        }
        let sheared = ShearedRay::new(ray);
        for (i, tri) in self.triangles.iter().enumerate() {
            let corners = tri.map(|k| Vec3::from(self.vertices[k as usize]));
            if let Some(h) = intersect_sheared(&sheared, 0, corners[0], corners[1], corners[2]) {
                let hit = Hit { t: h.t, u: h.u, v: h.v, geometry: 1, primitive: i as u32 };
                raw.push((hit, watertight_feature(&sheared, corners)));
            }
        }
        let mut out = Vec::new();
        merge_crossings(&mut raw, &mut out);
        out
    }
}

fn bits(hits: &[Hit]) -> Vec<(u32, u32, u32, u32, u32)> {
    hits.iter().map(|h| (h.t.to_bits(), h.u.to_bits(), h.v.to_bits(), h.geometry, h.primitive)).collect()
}

/// A height field over an n × n grid of unit cells, heights on a coarse grid, so that rays
/// with small integer origins and directions pass exactly through many edges and vertices.
fn grid_mesh(n: usize, heights: &[i8], diagonal: &[bool]) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut vertices = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            let h = heights[(y * (n + 1) + x) % heights.len()] as f32 * 0.5;
            vertices.push([x as f32 - 2.0, y as f32 - 2.0, h]);
        }
    }
    let mut triangles = Vec::new();
    let id = |x: usize, y: usize| (y * (n + 1) + x) as u32;
    for y in 0..n {
        for x in 0..n {
            let (a, b, c, d) = (id(x, y), id(x + 1, y), id(x + 1, y + 1), id(x, y + 1));
            if diagonal[(y * n + x) % diagonal.len()] {
                triangles.extend([[a, b, c], [a, c, d]]);
            } else {
                triangles.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    (vertices, triangles)
}

fn small() -> impl Strategy<Value = f32> {
    prop_oneof![(-3i32..=3).prop_map(|i| i as f32), (-6i32..=6).prop_map(|i| i as f32 * 0.5), -3.0f32..3.0]
}

fn direction() -> impl Strategy<Value = [f32; 3]> {
    prop::array::uniform3(prop_oneof![(-2i32..=2).prop_map(|i| i as f32), -1.0f32..1.0])
        .prop_filter("a non-zero direction", |d| d.iter().any(|&c| c != 0.0))
}

fn scene() -> impl Strategy<Value = Scene> {
    (
        1usize..5,
        prop::collection::vec(-3i8..=3, 1..30),
        prop::collection::vec(any::<bool>(), 1..20),
        prop::collection::vec((prop::array::uniform3(small()), 0.25f32..2.0), 0..4),
    )
        .prop_map(|(n, heights, diagonal, spheres)| {
            let (vertices, triangles) = grid_mesh(n, &heights, &diagonal);
            Scene { vertices, triangles, spheres }
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 192, ..ProptestConfig::default() })]

    /// The traversal finds exactly the primitives' own hits (t, u, v bit for bit), merged by
    /// the same rule, for every build quality and layout; its first hit is the closest hit's
    /// distance.
    #[test]
    fn all_hits_equal_brute_force(
        scene in scene(),
        rays in prop::collection::vec((prop::array::uniform3(small()), direction(), prop_oneof![Just(0.0f32), 0.0f32..2.0]), 1..24),
        quality in prop_oneof![Just(BuildQuality::Fast), Just(BuildQuality::Medium), Just(BuildQuality::High)],
        compact in any::<bool>(),
    ) {
        let layout = if compact { AccelLayout::Compact } else { AccelLayout::Fast };
        let accel = scene.accel(quality, layout);
        let mut scratch = AllHitsScratch::default();
        let mut hits = Vec::new();
        for (o, d, tmin) in rays {
            // Origins lifted above the grid's heights half the time, so most rays cross it.
            let ray = Ray { origin: Vec3::from(o), dir: Vec3::from(d), tmin, tmax: f32::INFINITY };
            accel.intersect_all1(&ray, &mut hits, &mut scratch);
            let want = scene.brute_force(&ray);
            prop_assert_eq!(bits(&hits), bits(&want), "ray {:?}", ray);
            prop_assert_eq!(accel.count_all1(&ray, &mut scratch), want.len());
            prop_assert_eq!(hits.first().map(|h| h.t.to_bits()), accel.intersect1(&ray).map(|h| h.t.to_bits()));
        }
    }
}

/// A closed box of 12 triangles (each face split along a diagonal) around the origin.
fn cube() -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let vertices: Vec<[f32; 3]> = (0..8)
        .map(|i| [(i & 1) as f32 * 2.0 - 1.0, (i >> 1 & 1) as f32 * 2.0 - 1.0, (i >> 2) as f32 * 2.0 - 1.0])
        .collect();
    let faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
    let triangles = faces.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
    (vertices, triangles)
}

/// Rays from inside a closed convex mesh cross it once, rays through it from outside twice,
/// also where they pass exactly through a vertex, an edge or a face's diagonal.
#[test]
fn closed_mesh_counts_each_crossing_once() {
    let (vertices, triangles) = cube();
    let mut b = Accel::builder();
    b.triangles(&vertices, &triangles).unwrap();
    let accel = b.build();
    let mut targets: Vec<Vec3> = vertices.iter().map(|&v| Vec3::from(v)).collect();
    for (i, a) in vertices.iter().enumerate() {
        for c in &vertices[i + 1..] {
            // Edge midpoints, face diagonals' midpoints (the face centres) and the centre.
            targets.push((Vec3::from(*a) + Vec3::from(*c)) * 0.5);
        }
    }
    let mut scratch = AllHitsScratch::default();
    let mut hits = Vec::new();
    for target in targets.iter().filter(|t| t.length() > 0.0) {
        let inside = Ray::new(Vec3::ZERO, *target);
        accel.intersect_all1(&inside, &mut hits, &mut scratch);
        assert_eq!(hits.len(), 1, "from the centre towards {target}: {hits:?}");
        let through = Ray::new(-*target * 3.0, *target);
        accel.intersect_all1(&through, &mut hits, &mut scratch);
        assert_eq!(hits.len(), 2, "from outside through the centre and {target}: {hits:?}");
        assert!(hits[0].t < hits[1].t, "nearest first");
    }
}

/// An unindexed copy of the cube (every triangle with its own three vertices) counts the same:
/// edges and corners are named by position.
#[test]
fn unindexed_mesh_counts_like_indexed() {
    let (vertices, triangles) = cube();
    let soup: Vec<[f32; 3]> = triangles.iter().flat_map(|t| t.map(|i| vertices[i as usize])).collect();
    let soup_tris: Vec<[u32; 3]> = (0..triangles.len() as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    let mut b = Accel::builder();
    b.triangles(&soup, &soup_tris).unwrap();
    let accel = b.build();
    let mut scratch = AllHitsScratch::default();
    for v in &vertices {
        let target = Vec3::from(*v);
        assert_eq!(accel.count_all1(&Ray::new(-target * 3.0, target), &mut scratch), 2, "through corner {target}");
        assert_eq!(accel.count_all1(&Ray::new(Vec3::ZERO, target), &mut scratch), 1, "to corner {target}");
    }
}

/// A sphere is met twice by a ray through it, once by a ray from inside or a tangent ray.
#[test]
fn sphere_roots_in_range() {
    let mut b = Accel::builder();
    b.spheres(&[[0.0, 0.0, 0.0]], &[1.0]).unwrap();
    let accel = b.build();
    let mut scratch = AllHitsScratch::default();
    let mut hits = Vec::new();
    accel.intersect_all1(&Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z), &mut hits, &mut scratch);
    assert_eq!(hits.iter().map(|h| h.t).collect::<Vec<_>>(), vec![4.0, 6.0]);
    assert_eq!(accel.count_all1(&Ray::new(Vec3::ZERO, Vec3::Z), &mut scratch), 1);
    assert_eq!(accel.count_all1(&Ray::new(Vec3::new(1.0, 0.0, -5.0), Vec3::Z), &mut scratch), 1);
    assert_eq!(accel.count_all1(&Ray::segment(Vec3::new(0.0, 0.0, -5.0), Vec3::Z, 5.0), &mut scratch), 1);
}
