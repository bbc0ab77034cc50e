//! Rays from inside closed meshes never escape (the watertight triangle test and conservative
//! box tests, through every aggregate path of both engines).
//!
//! Two closed, indexed meshes (shared vertices are the same floats in every triangle): a UV
//! sphere of 101,888 triangles and a bunny-sized (81,920 triangles) radially displaced
//! icosphere, each at the origin and moved to (148376, 1234, −223423), the position of
//! Embree's verify watertight test, where rounding the vertices to f32 (a 1/64 grid) makes
//! many triangles degenerate without opening the surface. Rays start at random points inside
//! and aim exactly at every vertex, every edge midpoint, and in random directions: about
//! 5·10^5 rays per frame, 10^6 per mesh, each traced by the scalar BVH, the packet BVH's
//! single-ray path (8-wide tree) and its packet traversal (8 rays of one origin). A ray with
//! no hit escaped. The Möller–Trumbore test, run on the same rays at the origin for
//! comparison, leaks (about 4% of them).

use glam::{DVec3, Vec3};
use octoray_intersect::accel::Coherence;
use octoray_intersect::accel::{Aggregate, Bvh, PacketBvh, PrimitiveSet};
use octoray_intersect::geometry::Hit8;
use octoray_intersect::geometry::Ray;
use octoray_intersect::geometry::Ray8;
use octoray_intersect::kernels::TriangleTest;
use rayon::prelude::*;
use std::collections::HashMap;

const FAR: DVec3 = DVec3::new(148376.0, 1234.0, -223423.0);

/// An indexed closed mesh in f64 (moved and rounded to f32 per frame).
struct Mesh {
    verts: Vec<DVec3>,
    tris: Vec<[u32; 3]>,
}

impl Mesh {
    /// UV sphere: a pole vertex at each end, `rings` − 1 rings of `segments` vertices, the seam
    /// shared: 2·segments·(rings − 1) triangles.
    fn uv_sphere(segments: u32, rings: u32) -> Mesh {
        let mut verts = vec![DVec3::Z, -DVec3::Z];
        for j in 1..rings {
            let theta = std::f64::consts::PI * j as f64 / rings as f64;
            for i in 0..segments {
                let phi = std::f64::consts::TAU * i as f64 / segments as f64;
                verts.push(DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()));
            }
        }
        let ring = |j: u32, i: u32| 2 + (j - 1) * segments + i % segments;
        let mut tris = Vec::new();
        for i in 0..segments {
            tris.push([0, ring(1, i), ring(1, i + 1)]);
            tris.push([1, ring(rings - 1, i + 1), ring(rings - 1, i)]);
            for j in 1..rings - 1 {
                let (a, b, c, d) = (ring(j, i), ring(j, i + 1), ring(j + 1, i), ring(j + 1, i + 1));
                tris.push([a, c, b]);
                tris.push([b, c, d]);
            }
        }
        Mesh { verts, tris }
    }

    /// Icosahedron subdivided `levels` times (20·4^levels triangles), its vertices pushed out
    /// radially by a smooth bumpy function (a closed, star-shaped, bunny-sized blob).
    fn bumpy_icosphere(levels: u32) -> Mesh {
        let t = (1.0 + 5f64.sqrt()) / 2.0;
        let mut verts: Vec<DVec3> = [
            (-1.0, t, 0.0),
            (1.0, t, 0.0),
            (-1.0, -t, 0.0),
            (1.0, -t, 0.0),
            (0.0, -1.0, t),
            (0.0, 1.0, t),
            (0.0, -1.0, -t),
            (0.0, 1.0, -t),
            (t, 0.0, -1.0),
            (t, 0.0, 1.0),
            (-t, 0.0, -1.0),
            (-t, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
        .collect();
        let mut tris: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..levels {
            let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
            let mut next = Vec::with_capacity(tris.len() * 4);
            let mut m = |a: u32, b: u32, verts: &mut Vec<DVec3>| {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    verts.push(((verts[a as usize] + verts[b as usize]) * 0.5).normalize());
                    verts.len() as u32 - 1
                })
            };
            for [a, b, c] in tris {
                let (ab, bc, ca) = (m(a, b, &mut verts), m(b, c, &mut verts), m(c, a, &mut verts));
                next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            tris = next;
        }
        for v in &mut verts {
            let bump = 1.0 + 0.12 * (3.0 * v.x).sin() * (4.0 * v.y + 1.0).sin() * (5.0 * v.z).cos();
            *v *= bump;
        }
        Mesh { verts, tris }
    }

    /// Every undirected edge once; also checks the mesh is closed (each edge in two triangles).
    fn edges(&self) -> Vec<(u32, u32)> {
        let mut count: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &self.tris {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *count.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        assert!(count.values().all(|&c| c == 2), "mesh not closed");
        let mut e: Vec<_> = count.into_keys().collect();
        e.sort_unstable();
        e
    }
}

/// A keyed hash in [0, 1).
fn unit(seed: u64, i: u64) -> f64 {
    let mut z = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ i.wrapping_add(0x632b_e59b_d9b4_e019);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// The rays of one frame: groups of 8 share an origin (inside the cube of half-size 0.3 around
/// the centre); targets are the vertices, the edge midpoints, then `random` random directions.
fn rays(edges: &[(u32, u32)], verts: &[Vec3], offset: DVec3, random: usize) -> Vec<Ray> {
    let mut targets: Vec<DVec3> = verts.iter().map(|v| v.as_dvec3()).collect();
    targets.extend(edges.iter().map(|&(a, b)| (verts[a as usize].as_dvec3() + verts[b as usize].as_dvec3()) * 0.5));
    let n = targets.len() + random;
    (0..n)
        .map(|i| {
            let g = (i / 8) as u64;
            let o = DVec3::new(unit(1, 3 * g), unit(1, 3 * g + 1), unit(1, 3 * g + 2)) * 0.6 - 0.3;
            let origin = (o + offset).as_vec3();
            let d = if i < targets.len() {
                targets[i] - origin.as_dvec3()
            } else {
                let k = i as u64;
                let (z, phi) = (2.0 * unit(2, 2 * k) - 1.0, std::f64::consts::TAU * unit(2, 2 * k + 1));
                let s = (1.0 - z * z).sqrt();
                DVec3::new(s * phi.cos(), s * phi.sin(), z)
            };
            Ray::new(origin, d.normalize().as_vec3())
        })
        .collect()
}

/// Escapes of each path: (scalar BVH, packet BVH). The packet BVH gets packets of 8 rays of
/// one origin: coherent ones (aimed at neighbouring vertices or edges) run its packet
/// traversal, which hands subtrees with few lanes left to the single-ray binary traversal;
/// incoherent ones (random directions) go lane by lane through its 8-wide tree.
fn escapes(prims: &PrimitiveSet, rays: &[Ray]) -> [usize; 2] {
    let bvh = Bvh::build(prims);
    let pbvh = PacketBvh::build(prims);
    let scalar = rays.par_iter().filter(|r| bvh.intersect(r).is_none()).count();
    let packets = rays
        .par_chunks(8)
        .map(|c| {
            let mut p = Ray8::from_rays(c);
            let mut h = Hit8::default();
            pbvh.intersect8(&mut p, &mut h, Coherence::Auto);
            c.len() - h.mask.to_bitmask().count_ones() as usize
        })
        .sum();
    [scalar, packets]
}

fn check_mesh(name: &str, mesh: &Mesh, random: usize) {
    let mut moeller_leaks = 0;
    let mut total = 0;
    let edges = mesh.edges();
    for offset in [DVec3::ZERO, FAR] {
        let verts: Vec<Vec3> = mesh.verts.iter().map(|&v| (v + offset).as_vec3()).collect();
        let corners: Vec<[Vec3; 3]> = mesh.tris.iter().map(|t| t.map(|i| verts[i as usize])).collect();
        let rays = rays(&edges, &verts, offset, random);
        total += rays.len();
        let watertight = PrimitiveSet::from_corners(vec![], corners.clone(), TriangleTest::Watertight);
        let e = escapes(&watertight, &rays);
        assert_eq!(e, [0; 2], "{name} at {offset}: escapes (scalar BVH, packet BVH) of {}", rays.len());
        if offset != DVec3::ZERO {
            continue;
        }
        // The same rays through the scalar BVH with Möller–Trumbore (its 8-wide kernel is
        // bit-equal, so the other paths leak alike).
        let moeller = PrimitiveSet::from_corners(vec![], corners, TriangleTest::Moeller);
        let bvh = Bvh::build(&moeller);
        let m = rays.par_iter().filter(|r| bvh.intersect(r).is_none()).count();
        eprintln!("{name} at {offset}: {} rays, Möller–Trumbore escapes {m}", rays.len());
        moeller_leaks += m;
    }
    assert!(total >= 1_000_000, "{name}: {total} rays");
    // The rays do find cracks: the fast test leaks through them.
    assert!(moeller_leaks > 0, "{name}: Möller–Trumbore did not leak; the rays miss the hard cases");
}

#[test]
fn uv_sphere_of_100k_triangles_has_no_cracks() {
    let mesh = Mesh::uv_sphere(256, 200);
    assert!(mesh.tris.len() >= 100_000);
    check_mesh("UV sphere", &mesh, 300_000);
}

#[test]
fn bumpy_icosphere_of_82k_triangles_has_no_cracks() {
    let mesh = Mesh::bumpy_icosphere(6);
    assert_eq!(mesh.tris.len(), 81_920);
    check_mesh("bumpy icosphere", &mesh, 340_000);
}
