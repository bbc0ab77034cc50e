//! The BVH answers every query exactly as the brute-force loop does.

use glam::Vec3;
use octoray::engine::ScenePrimitiveSet;
use octoray_intersect::accel::BuildOptions;

/// The packet BVH with its binary tree kept, which [`PacketTree::Binary`] traverses.
const KEEP_BINARY: PacketLayout =
    PacketLayout { leaves: LeafLayout::Batches, nodes: NodeLayout::Exact, keep_binary: true };
use octoray_intersect::accel::config::{LeafLayout, NodeLayout, PacketCull, PacketLayout, PacketTree, TraversalConfig};
use octoray_intersect::accel::{Aggregate, BruteForce, Bvh, Coherence, PacketBvh, PrimitiveSet};
use octoray_intersect::geometry::Hit;
use octoray_intersect::geometry::Hit8;
use octoray_intersect::geometry::Ray;
use octoray_intersect::geometry::Ray8;
use octoray_intersect::kernels::TriangleTest;
use octoray_intersect::kernels::triangle_moeller::TriangleEdges;
use proptest::prelude::*;

const PRESETS: [BuildOptions; 3] = [BuildOptions::FAST, BuildOptions::MEDIUM, BuildOptions::HIGH];

/// Same hit: same primitive, t, u and v bit for bit. Of primitives hit at exactly the same t,
/// every tree and traversal reports the lowest number (the tie rule, `Hit::precedes`), as brute
/// force's loop does; `prims` names the primitives hit at the reported t when they differ.
pub(super) fn same_hit(prims: &PrimitiveSet, ray: &Ray, a: Option<Hit>, b: Option<Hit>) -> Result<(), String> {
    let bits = |h: Option<Hit>| h.map(|h| (h.t.to_bits(), h.primitive, h.u.to_bits(), h.v.to_bits()));
    if bits(a) == bits(b) {
        return Ok(());
    }
    let at = |t: f32| -> Vec<u32> {
        (0..prims.len() as u32).filter(|&p| prims.intersect(p, ray).is_some_and(|x| x.t == t)).collect()
    };
    let tie = match (a, b) {
        (Some(a), Some(b)) if a.t == b.t => format!(" (a tie: primitives {:?} are hit at t = {})", at(a.t), a.t),
        _ => String::new(),
    };
    Err(format!("{ray:?}: {a:?} vs brute force {b:?}{tie}"))
}

pub(super) fn check(prims: &PrimitiveSet, rays: &[Ray]) -> Result<(), String> {
    // Brute force's answers, computed once: every tree and traversal below is held to them.
    let brute = BruteForce { prims };
    let truth: Vec<Truth> =
        rays.iter().map(|r| Truth { hit: brute.intersect(r), occluded: brute.occluded(r) }).collect();
    for opt in PRESETS {
        let bvh = Bvh::build_with(prims, opt);
        for (ray, want) in rays.iter().zip(&truth) {
            same_hit(prims, ray, bvh.intersect(ray), want.hit).map_err(|e| format!("{opt:?}: {e}"))?;
            if bvh.occluded(ray) != want.occluded {
                return Err(format!("{opt:?}: occluded differs for {ray:?}"));
            }
            if bvh.occluded(ray) != want.hit.is_some() {
                return Err(format!("{opt:?}: occluded disagrees with intersect for {ray:?}"));
            }
        }
    }
    check_packets(prims, rays, &truth)
}

/// Brute force's closest hit and occlusion for one ray.
struct Truth {
    hit: Option<Hit>,
    occluded: bool,
}

/// The packet BVH, as 8-ray packets (all-packet, hybrid, and all-single-ray traversal) and as
/// single rays, gives brute force's answers (`truth`, one per ray).
fn check_packets(prims: &PrimitiveSet, rays: &[Ray], truth: &[Truth]) -> Result<(), String> {
    let mut pbvh = PacketBvh::build_layout(prims, BuildOptions::PACKET, KEEP_BINARY);
    for (ray, want) in rays.iter().zip(truth) {
        same_hit(prims, ray, pbvh.intersect1(ray), want.hit).map_err(|e| format!("intersect1: {e}"))?;
        same_hit(prims, ray, pbvh.intersect1_binary(ray), want.hit).map_err(|e| format!("intersect1_binary: {e}"))?;
        if pbvh.occluded1(ray) != want.occluded {
            return Err(format!("occluded1 differs for {ray:?}"));
        }
    }
    let configs = [PacketTree::Binary, PacketTree::Wide].into_iter().flat_map(|t| [(t, 0), (t, 2), (t, 8)]);
    // The wide tree with each way of culling a node's children.
    let configs = configs
        .map(|(t, n)| (t, n, PacketCull::Frustum))
        .chain([PacketCull::Lanes, PacketCull::FrustumThenLanes].map(|c| (PacketTree::Wide, 2, c)));
    for (tree, threshold, frustum) in configs {
        pbvh.set_config(TraversalConfig {
            packet_tree: tree,
            single_ray_threshold: threshold,
            cull: frustum,
            ..TraversalConfig::default()
        });
        // As given (mostly mixed octants), and grouped by octant so packets are coherent and
        // take the octant-ordered slab test.
        let as_given: Vec<usize> = (0..rays.len()).collect();
        let mut by_octant = as_given.clone();
        by_octant.sort_by_key(|&i| {
            let d = rays[i].dir;
            (d.x < 0.0) as u8 | ((d.y < 0.0) as u8) << 1 | ((d.z < 0.0) as u8) << 2
        });
        for indices in as_given.chunks(8).chain(by_octant.chunks(8)) {
            let chunk: Vec<Ray> = indices.iter().map(|&i| rays[i]).collect();
            let chunk = &chunk[..];
            let mut forced = Ray8::from_rays(chunk);
            let mut forced_hits = Hit8::default();
            pbvh.intersect8(&mut forced, &mut forced_hits, Coherence::Coherent);
            let mut packet = Ray8::from_rays(chunk);
            let mut hits = Hit8::default();
            pbvh.intersect8(&mut packet, &mut hits, Coherence::Auto);
            let occluded = pbvh.occluded8(&mut Ray8::from_rays(chunk), Coherence::Auto);
            for coherence in [Coherence::Coherent, Coherence::Incoherent, Coherence::Scattered] {
                let other = pbvh.occluded8(&mut Ray8::from_rays(chunk), coherence);
                if other != occluded {
                    return Err(format!("occluded8 {coherence:?} {other:#010b}, Auto {occluded:#010b} for {chunk:?}"));
                }
            }
            for (lane, (ray, want)) in chunk.iter().zip(indices.iter().map(|&i| &truth[i])).enumerate() {
                let forced_hit = (forced_hits.mask.to_bitmask() & (1 << lane) != 0).then(|| {
                    Hit::new(
                        forced.tmax.as_array()[lane],
                        forced_hits.u.as_array()[lane],
                        forced_hits.v.as_array()[lane],
                        forced_hits.primitive[lane],
                    )
                });
                same_hit(prims, ray, forced_hit, want.hit).map_err(|e| {
                    format!("packet traversal ({tree:?}, threshold {threshold}, frustum {frustum:?}) lane {lane}: {e}")
                })?;
                let got = (hits.mask.to_bitmask() & (1 << lane) != 0).then(|| {
                    Hit::new(
                        packet.tmax.as_array()[lane],
                        hits.u.as_array()[lane],
                        hits.v.as_array()[lane],
                        hits.primitive[lane],
                    )
                });
                same_hit(prims, ray, got, want.hit).map_err(|e| {
                    format!("intersect8 ({tree:?}, threshold {threshold}, frustum {frustum:?}) lane {lane}: {e}")
                })?;
                if (occluded & (1 << lane) != 0) != want.occluded {
                    return Err(format!(
                        "occluded8 ({tree:?}, threshold {threshold}, frustum {frustum:?}) lane {lane} differs for {ray:?}"
                    ));
                }
            }
        }
    }
    check_packed(prims, rays, &pbvh)
}

/// The packed leaves (`LeafLayout::Packed`) and the quantised nodes (`NodeLayout::Quantised`)
/// give the batches' and exact nodes' hits bit for bit: one ray, and packets traced together
/// and lane by lane, closest hits and occlusion.
fn check_packed(prims: &PrimitiveSet, rays: &[Ray], batches: &PacketBvh) -> Result<(), String> {
    for (leaves, nodes) in [
        (LeafLayout::Packed, NodeLayout::Exact),
        (LeafLayout::Batches, NodeLayout::Quantised),
        (LeafLayout::Packed, NodeLayout::Quantised),
    ] {
        let layout = PacketLayout { leaves, nodes, keep_binary: false };
        check_layout(prims, rays, batches, &PacketBvh::build_layout(prims, BuildOptions::PACKET, layout))
            .map_err(|e| format!("{layout:?}: {e}"))?;
    }
    Ok(())
}

/// `other`'s hits against `batches`' (exact nodes, batches), bit for bit: the looser quantised
/// boxes may change the order leaves are met in, which the tie rule makes irrelevant.
fn check_layout(prims: &PrimitiveSet, rays: &[Ray], batches: &PacketBvh, other: &PacketBvh) -> Result<(), String> {
    let compare = |ray: &Ray, a: Option<Hit>, b: Option<Hit>| same_hit(prims, ray, a, b);
    for ray in rays {
        compare(ray, other.intersect1(ray), batches.intersect1(ray)).map_err(|e| format!("one ray {ray:?}: {e}"))?;
        if other.occluded1(ray) != batches.occluded1(ray) {
            return Err(format!("one ray's occlusion differs for {ray:?}"));
        }
    }
    for chunk in rays.chunks(8) {
        for coherence in [Coherence::Auto, Coherence::Coherent, Coherence::Incoherent] {
            let trace = |bvh: &PacketBvh| {
                let (mut r, mut h) = (Ray8::from_rays(chunk), Hit8::default());
                bvh.intersect8(&mut r, &mut h, coherence);
                let occluded = bvh.occluded8(&mut Ray8::from_rays(chunk), coherence);
                let hits: Vec<Option<Hit>> = (0..chunk.len())
                    .map(|l| {
                        (h.mask.to_bitmask() & (1 << l) != 0).then(|| {
                            Hit::new(r.tmax.as_array()[l], h.u.as_array()[l], h.v.as_array()[l], h.primitive[l])
                        })
                    })
                    .collect();
                (hits, occluded)
            };
            let ((a, occ_a), (b, occ_b)) = (trace(other), trace(batches));
            if occ_a != occ_b {
                return Err(format!("packet ({coherence:?}) occlusion {occ_a:#b} vs {occ_b:#b} for {chunk:?}"));
            }
            for (l, ray) in chunk.iter().enumerate() {
                compare(ray, a[l], b[l]).map_err(|e| format!("packet ({coherence:?}) lane {l}: {e}"))?;
            }
        }
    }
    Ok(())
}

fn vec3(range: f32) -> impl Strategy<Value = Vec3> {
    prop::array::uniform3(-range..range).prop_map(Vec3::from)
}

fn radius() -> impl Strategy<Value = f32> {
    prop_oneof![4 => 0.05f32..2.0, 1 => 1e-4f32..1e-3, 1 => 20.0f32..200.0]
}

fn edge_scale() -> impl Strategy<Value = f32> {
    prop_oneof![4 => Just(1.0f32), 1 => Just(1e-3f32), 1 => Just(50.0f32)]
}

pub(super) fn sphere() -> impl Strategy<Value = (Vec3, f32)> {
    (vec3(30.0), radius())
}

pub(super) fn triangle() -> impl Strategy<Value = TriangleEdges> {
    (vec3(30.0), vec3(3.0), vec3(3.0), edge_scale())
        .prop_filter("non-degenerate", |(_, a, b, s)| (*a * *s).cross(*b * *s).length_squared() > 0.0)
        .prop_map(|(v0, e1, e2, s)| TriangleEdges { v0, e1: e1 * s, e2: e2 * s })
}

pub(super) fn ray() -> impl Strategy<Value = Ray> {
    let dir = prop_oneof![
        3 => vec3(1.0).prop_filter("non-zero", |d| d.length() > 1e-3).prop_map(|d| d.normalize()),
        1 => (0usize..3, any::<bool>()).prop_map(|(a, s)| {
            let mut d = Vec3::ZERO;
            d[a] = if s { 1.0 } else { -1.0 };
            d
        }),
    ];
    let tmax = prop_oneof![2 => Just(f32::INFINITY), 1 => 0.1f32..80.0];
    (vec3(50.0), dir, tmax, prop_oneof![3 => Just(0.0f32), 1 => 0.0f32..5.0]).prop_map(|(o, d, tmax, tmin)| Ray {
        origin: o,
        dir: d,
        tmin,
        tmax: tmax.max(tmin),
    })
}

/// Rays aimed at the primitives' centres (so that most of them hit), plus the random ones.
pub(super) fn aimed(prims: &PrimitiveSet, rays: &[Ray]) -> Vec<Ray> {
    let mut out = rays.to_vec();
    for (i, r) in rays.iter().enumerate() {
        let p = (i % prims.len().max(1)) as u32;
        if prims.is_empty() {
            break;
        }
        let c = prims.bounds(p).centroid();
        let d = c - r.origin;
        if d.length() > 1e-3 {
            out.push(Ray::new(r.origin, d.normalize()));
            out.push(Ray::segment(r.origin, d.normalize(), d.length()));
        }
    }
    out
}

/// With `twins`, every element again after the others, in reverse order: exact ties.
pub(super) fn twice<T: Clone>(mut v: Vec<T>, twins: bool) -> Vec<T> {
    if twins {
        let rev: Vec<T> = v.iter().rev().cloned().collect();
        v.extend(rev);
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn bvh_equals_brute_force(
        spheres in prop::collection::vec(sphere(), 0..40),
        triangles in prop::collection::vec(triangle(), 0..60),
        rays in prop::collection::vec(ray(), 1..60),
        watertight in any::<bool>(),
        twins in any::<bool>(),
    ) {
        let test = if watertight { TriangleTest::Watertight } else { TriangleTest::Moeller };
        let prims = PrimitiveSet::from_edges(twice(spheres, twins), twice(triangles, twins), test);
        let rays = aimed(&prims, &rays);
        if let Err(e) = check(&prims, &rays) {
            return Err(TestCaseError::fail(e));
        }
    }
}

fn random_rays(n: usize, spread: f32) -> Vec<Ray> {
    (0..n)
        .map(|i| {
            let f = i as f32;
            let o = Vec3::new((f * 0.77).sin(), (f * 1.31).cos(), (f * 0.53).sin()) * spread;
            let target = Vec3::new((f * 2.3).cos(), (f * 0.19).sin(), (f * 1.7).cos()) * 2.0;
            Ray::new(o, (target - o).normalize())
        })
        .collect()
}

#[test]
fn empty_scene() {
    let prims = PrimitiveSet::default();
    for opt in PRESETS {
        let bvh = Bvh::build_with(&prims, opt);
        for r in random_rays(50, 10.0) {
            assert_eq!(bvh.intersect(&r), None);
            assert!(!bvh.occluded(&r));
        }
    }
}

#[test]
fn one_primitive() {
    let rays = random_rays(300, 8.0);
    check(&PrimitiveSet::from_edges(vec![(Vec3::new(0.1, 0.2, 0.3), 1.5)], vec![], TriangleTest::default()), &rays)
        .unwrap();
    let tri =
        TriangleEdges { v0: Vec3::new(-2.0, -1.0, 0.5), e1: Vec3::new(4.0, 0.0, 0.1), e2: Vec3::new(1.0, 3.0, -0.2) };
    let prims = PrimitiveSet::from_edges(vec![], vec![tri], TriangleTest::default());
    check(&prims, &rays).unwrap();
    let brute = BruteForce { prims: &prims };
    assert!(rays.iter().any(|r| brute.intersect(r).is_some()), "no ray hit the triangle: the test is void");
    // A flat triangle in the plane z = 0 and axis-parallel rays in and across that plane.
    let flat = TriangleEdges { v0: Vec3::ZERO, e1: Vec3::X, e2: Vec3::Y };
    let prims = PrimitiveSet::from_edges(vec![(Vec3::new(5.0, 0.0, 0.0), 0.5)], vec![flat], TriangleTest::default());
    let mut rays = vec![];
    for x in [0.0f32, 0.25, 1.0] {
        rays.push(Ray::new(Vec3::new(x, 0.25, -3.0), Vec3::Z));
        rays.push(Ray::segment(Vec3::new(x, 0.25, -3.0), Vec3::Z, 10.0));
        rays.push(Ray::new(Vec3::new(-3.0, x, 0.0), Vec3::X));
        rays.push(Ray::segment(Vec3::new(-3.0, x, 0.0), Vec3::new(1.0, 0.0, -0.0), 20.0));
    }
    check(&prims, &rays).unwrap();
}

#[test]
fn tangent_rays_at_the_sphere_box() {
    // Rays grazing a sphere where it touches its bounding box, a few ulps either side.
    let (c, r) = (Vec3::new(0.1, 0.3, -0.7), 0.3f32);
    let mut rays = vec![];
    for k in -3i32..=3 {
        let x = f32::from_bits(((c.x + r).to_bits() as i32 + k) as u32);
        rays.push(Ray::new(Vec3::new(x, c.y, 5.0), -Vec3::Z));
        let x = f32::from_bits(((c.x - r).to_bits() as i32 + k) as u32);
        rays.push(Ray::new(Vec3::new(x, c.y, 5.0), -Vec3::Z));
        let y = f32::from_bits(((c.y + r).to_bits() as i32 + k) as u32);
        rays.push(Ray::segment(Vec3::new(-5.0, y, c.z), Vec3::X, 10.0));
    }
    let prims =
        PrimitiveSet::from_edges(vec![(c, r), (Vec3::new(3.0, 0.0, 0.0), 0.2)], vec![], TriangleTest::default());
    check(&prims, &rays).unwrap();
}

#[test]
fn identical_centroids() {
    // 300 spheres and 200 triangles all centred at one point: no split can separate them.
    let c = Vec3::new(1.0, -2.0, 0.5);
    let spheres: Vec<(Vec3, f32)> = (0..300).map(|i| (c, 0.1 + i as f32 * 0.01)).collect();
    let triangles: Vec<TriangleEdges> = (0..200)
        .map(|i| {
            let f = i as f32;
            let (e1, e2) = (Vec3::new(f.sin(), f.cos(), 0.3), Vec3::new(-f.cos(), 0.2, f.sin()));
            TriangleEdges { v0: c - (e1 + e2) / 3.0, e1, e2 }
        })
        .collect();
    let prims = PrimitiveSet::from_edges(spheres, triangles, TriangleTest::default());
    for opt in PRESETS {
        let bvh = Bvh::build_with(&prims, opt);
        assert!(bvh.nodes.len() < 2 * prims.len());
        assert!(bvh.depth() < 40, "depth {}", bvh.depth());
    }
    check(&prims, &random_rays(200, 10.0)).unwrap();
    // The same with one outlier (the SAH splits it off, then falls back to halving).
    let mut prims = prims;
    prims.spheres.push((Vec3::new(20.0, 0.0, 0.0), 1.0));
    check(&prims, &random_rays(200, 10.0)).unwrap();
}

#[test]
fn deep_chain_of_geometric_spheres() {
    // Geometrically spaced spheres over most of the f32 range make a deep, chain-like tree
    // (the SAH can only peel a few spheres off per level). Not deep enough to overflow the
    // 64-entry traversal stack: f32's range bounds such chains at about 40 levels.
    let n = 120;
    let spheres: Vec<(Vec3, f32)> = (0..n).map(|i| (Vec3::new(2f32.powi(i), 0.0, 0.0), 2f32.powi(i) * 0.1)).collect();
    let prims = PrimitiveSet::from_edges(spheres, vec![], TriangleTest::default());
    for opt in PRESETS {
        let depth = Bvh::build_with(&prims, opt).depth();
        assert!(depth > 20, "{opt:?}: depth {depth}");
    }
    let mut rays =
        vec![Ray::new(Vec3::new(-1.0, 0.0, 0.0), Vec3::X), Ray::new(Vec3::new(2f32.powi(n + 1), 1e-3, 0.0), -Vec3::X)];
    for i in 0..n {
        let x = 2f32.powi(i);
        rays.push(Ray::new(Vec3::new(x, 5.0 * x, 0.05 * x), -Vec3::Y));
        rays.push(Ray::segment(Vec3::new(x * 1.05, -5.0 * x, 0.0), Vec3::Y, 4.0 * x));
        rays.push(Ray::new(Vec3::new(x * 0.5, x, 0.0), Vec3::new(0.5, -1.0, 0.0).normalize()));
    }
    check(&prims, &rays).unwrap();
}

#[test]
fn presets_give_identical_hits_on_a_mesh() {
    let scene = crate::testutil::showcase(8, 8);
    let prims = PrimitiveSet::<f32>::from_scene(&scene);
    let rays = aimed(&prims, &random_rays(500, 8.0));
    check(&prims, &rays).unwrap();
    let hits: Vec<Vec<Option<Hit>>> = PRESETS
        .iter()
        .map(|&o| {
            let bvh = Bvh::build_with(&prims, o);
            rays.iter().map(|r| bvh.intersect(r)).collect()
        })
        .collect();
    let mut hit_count = 0;
    for (i, r) in rays.iter().enumerate() {
        for p in 1..PRESETS.len() {
            same_hit(&prims, r, hits[p][i], hits[0][i]).unwrap();
        }
        hit_count += hits[0][i].is_some() as usize;
    }
    assert!(hit_count > rays.len() / 4, "only {hit_count} of {} rays hit", rays.len());
}

/// Every bit the packet BVH keeps: its 8-wide nodes and root, its batches, the mixed-leaf table.
fn packet_tree_bits(bvh: &PacketBvh) -> Vec<u32> {
    let mut v = vec![bvh.bvh8().root, bvh.binary_nodes() as u32];
    let bits = |a: &[[f32; 8]; 3]| a.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    for n in &bvh.bvh8().nodes {
        v.extend(bits(&n.lo));
        v.extend(bits(&n.hi));
        v.extend(n.child);
    }
    let leaves = bvh.leaves();
    for b in &leaves.triangles {
        for p in [&b.p0, &b.p1, &b.p2] {
            v.extend(bits(p));
        }
        v.extend(b.primitive);
        v.push(b.len);
    }
    for b in &leaves.spheres {
        v.extend(bits(&b.center));
        v.extend(b.radius.map(f32::to_bits));
        v.extend(b.primitive);
        v.push(b.len);
    }
    v.extend(leaves.mixed.iter().flat_map(|m| [m.triangles, m.spheres]));
    v
}

#[test]
fn parallel_build_is_independent_of_the_thread_count() {
    // A mesh far above the sizes at which the build splits into parallel tasks (4096
    // primitives) and bins and partitions ranges in parallel chunks (65536), plus spheres, some
    // sharing leaves with triangles.
    let mut b = crate::testutil::builder(8, 8);
    let m = b.add_material(crate::testutil::material(Vec3::ONE));
    crate::testutil::add_uv_sphere(&mut b, Vec3::ZERO, 1.0, 200, 220, m);
    crate::testutil::add_uv_sphere(&mut b, Vec3::new(3.0, 0.5, -1.0), 0.5, 40, 60, m);
    let mut rng = crate::testutil::SceneRng::new(5);
    for _ in 0..3000 {
        b.add_sphere(rng.vec3(-5.0, 5.0), 0.05, m);
    }
    for _ in 0..300 {
        b.add_sphere(rng.vec3(-1.0, 1.0).normalize_or_zero() * 1.001, 0.002, m);
    }
    let scene = b.scene();
    let prims = PrimitiveSet::<f32>::from_scene(scene);
    assert!(prims.len() > 90_000);
    let in_pool = |threads: usize, f: &(dyn Fn() -> Vec<u32> + Sync)| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
    };
    for opt in PRESETS.into_iter().chain([octoray_intersect::accel::BuildOptions::PACKET]) {
        let binary = || {
            let bvh = Bvh::build_with(&prims, opt);
            let nodes = bvh
                .nodes
                .iter()
                .flat_map(|n| n.min.iter().chain(&n.max).map(|x| x.to_bits()).chain([n.first, n.count]));
            nodes.chain(bvh.order.iter().copied()).collect()
        };
        let one = in_pool(1, &binary);
        for threads in [2, 5] {
            assert!(
                one == in_pool(threads, &binary),
                "{opt:?}: the tree built on {threads} threads differs from the 1-thread tree"
            );
        }
    }
    let packet = || packet_tree_bits(&PacketBvh::build(&prims));
    let one = in_pool(1, &packet);
    assert!(one.len() > 1_000_000);
    for threads in [2, 5] {
        assert!(
            one == in_pool(threads, &packet),
            "the packet BVH built on {threads} threads differs from the 1-thread one"
        );
    }
    // Built from the scene in place, the packet BVH is the one built from the copy.
    let in_place = octoray::engine::ScenePrimitives::new(scene, prims.triangle_test);
    assert!(one == packet_tree_bits(&PacketBvh::build(&in_place)), "built from the scene in place");
    let mixed = PacketBvh::build(&prims).leaves().mixed.len();
    assert!(mixed > 0, "no leaf holds both kinds: the mixed table is not tested");
    // A few rays (every one is checked against brute force over all primitives).
    check(&prims, &aimed(&prims, &random_rays(48, 4.0))).unwrap();
}

/// Both frustum traversals (the cull before the lanes' box tests, and the frustum alone at
/// inner nodes) give every lane the hit, t, u, v and occlusion of the per-lane traversal.
fn frustum_changes_no_hit(prims: &PrimitiveSet, packets: impl Fn(&mut crate::testutil::SceneRng) -> Vec<Ray>) -> u32 {
    let mut off = PacketBvh::build(prims);
    let mut rng = crate::testutil::SceneRng::new(11);
    let (mut hit_lanes, mut packets_seen) = (0, 0);
    for cull in [PacketCull::FrustumThenLanes, PacketCull::Frustum] {
        let mut on = PacketBvh::build(prims);
        for single_ray_threshold in [0, 2] {
            on.set_config(TraversalConfig { cull, single_ray_threshold, ..TraversalConfig::default() });
            off.set_config(TraversalConfig {
                cull: PacketCull::Lanes,
                single_ray_threshold,
                ..TraversalConfig::default()
            });
            for _ in 0..400 {
                let rays = packets(&mut rng);
                let (mut a, mut b) = (Ray8::from_rays(&rays), Ray8::from_rays(&rays));
                let (mut ha, mut hb) = (Hit8::default(), Hit8::default());
                on.intersect8(&mut a, &mut ha, Coherence::Auto);
                off.intersect8(&mut b, &mut hb, Coherence::Auto);
                let bits = ha.mask.to_bitmask();
                assert_eq!(bits, hb.mask.to_bitmask(), "{cull:?}: hit lanes differ for {rays:?}");
                for lane in (0..8).filter(|l| bits & (1 << l) != 0) {
                    let get = |r: &Ray8, h: &Hit8| {
                        (
                            r.tmax.as_array()[lane].to_bits(),
                            h.u.as_array()[lane].to_bits(),
                            h.v.as_array()[lane].to_bits(),
                        )
                    };
                    assert_eq!(get(&a, &ha), get(&b, &hb), "{cull:?}: lane {lane} of {rays:?}");
                    let hit = Hit::new(
                        a.tmax.as_array()[lane],
                        ha.u.as_array()[lane],
                        ha.v.as_array()[lane],
                        ha.primitive[lane],
                    );
                    same_hit(prims, &rays[lane], Some(hit), BruteForce { prims }.intersect(&rays[lane])).unwrap();
                }
                let packet = Ray8::from_rays(&rays);
                assert_eq!(
                    on.occluded8(&mut packet.clone(), Coherence::Auto),
                    off.occluded8(&mut packet.clone(), Coherence::Auto),
                    "{cull:?}: occlusion differs for {rays:?}"
                );
                hit_lanes += bits.count_ones();
                packets_seen += 1;
            }
        }
    }
    assert!(hit_lanes > packets_seen * 2, "only {hit_lanes} hit lanes in {packets_seen} packets: the test is void");
    hit_lanes
}

/// Packets of 8 nearly parallel rays (a camera's 4×2 pixel tiles, from one eye or from 8
/// nearby origins, with some lanes clipped by tmax).
#[test]
fn frustum_traversal_changes_no_hit() {
    let scene = crate::testutil::showcase(8, 8);
    let prims = PrimitiveSet::<f32>::from_scene(&scene);
    frustum_changes_no_hit(&prims, |rng| {
        let eye = rng.vec3(-6.0, 6.0) + Vec3::new(0.0, 0.0, 8.0);
        // Half the packets aim at a mesh vertex, which lies on its leaf's box: a cull that
        // is too tight loses the lanes that graze it.
        let target = if rng.chance(0.5) && !prims.corners.is_empty() {
            prims.corners[rng.below(prims.corners.len() as u32) as usize][rng.below(3) as usize]
        } else {
            rng.vec3(-1.5, 1.5)
        };
        let fwd = (target - eye).normalize();
        let right = fwd.cross(Vec3::Y).normalize();
        let up = right.cross(fwd);
        // Pixel pitch from a fraction of a ulp-scale offset to a coarse one.
        let pitch = [1e-6f32, 1e-4, 3e-3, 2e-2][rng.below(4) as usize];
        let spread_origins = rng.chance(0.5);
        (0..8)
            .map(|i| {
                let (x, y) = ((i % 4) as f32 - 1.5, (i / 4) as f32 - 0.5);
                let d = (fwd + (right * x + up * y) * pitch).normalize();
                let o = if spread_origins { eye + (right * y - up * x) * pitch * 5.0 } else { eye };
                let mut r = Ray::new(o, d);
                if rng.chance(0.25) {
                    r.tmax = rng.range(1.0, 15.0);
                }
                r
            })
            .collect()
    });
}

/// Packets whose 8 parallel rays start far apart over a finely meshed sphere (as a compacted
/// list of shadow rays does where it wraps from one image row to the next): the frustum spans
/// the whole mesh while each ray meets a few leaves, so the frustum traversal hands the packet
/// over to the lanes' own traversal part-way; the hits stay those of the per-lane traversal.
#[test]
fn frustum_traversal_hands_over_far_apart_lanes() {
    let mut b = crate::testutil::builder(8, 8);
    let m = b.add_material(crate::testutil::material(Vec3::ONE));
    crate::testutil::add_uv_sphere(&mut b, Vec3::ZERO, 1.0, 64, 96, m);
    let prims = PrimitiveSet::<f32>::from_scene(b.scene());
    frustum_changes_no_hit(&prims, |rng| {
        let d = Vec3::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), -1.0).normalize();
        let tmax = if rng.chance(0.5) { f32::INFINITY } else { rng.range(3.0, 6.0) };
        (0..8)
            .map(|_| {
                let o = Vec3::new(rng.range(-1.2, 1.2), rng.range(-1.2, 1.2), 4.0);
                Ray { tmax, ..Ray::new(o, d) }
            })
            .collect()
    });
}

/// Shadow rays from scattered points toward one light, as the hits of secondary rays make
/// them: `occluded8_scattered` traces a packet together when its directions lie within a
/// narrow cone (a far light) and lane by lane otherwise (a near one); either way each lane is
/// brute force's answer and `occluded8`'s. Both kinds of packet occur below.
#[test]
fn scattered_shadow_packets_are_occluded_as_each_ray_alone() {
    use octoray_intersect::accel::config::SCATTERED_SHADOW_COS;
    let mut rng = crate::testutil::SceneRng::new(7);
    let spheres: Vec<(Vec3, f32)> = (0..300).map(|_| (rng.vec3(-4.0, 4.0), rng.range(0.02, 0.4))).collect();
    let triangles: Vec<TriangleEdges> = (0..300)
        .map(|_| {
            let v0 = rng.vec3(-4.0, 4.0);
            TriangleEdges { v0, e1: rng.vec3(-0.5, 0.5), e2: rng.vec3(-0.5, 0.5) }
        })
        .collect();
    let prims = PrimitiveSet::from_edges(spheres, triangles, TriangleTest::Watertight);
    let pbvh = PacketBvh::build(&prims);
    let brute = BruteForce { prims: &prims };
    let (mut narrow, mut wide, mut occluded_lanes) = (0, 0, 0);
    for i in 0..400 {
        // Lights from just outside the scene to far away; origins spread over a box of side
        // 0.02 to 8.
        let light = rng.vec3(-1.0, 1.0).normalize_or(Vec3::Y) * [6.0, 20.0, 100.0, 2000.0][i % 4];
        let spread = [0.01, 0.1, 1.0, 4.0][i / 4 % 4];
        let centre = rng.vec3(-3.0, 3.0);
        let rays: Vec<Ray> = (0..8)
            .map(|_| {
                let o = centre + rng.vec3(-spread, spread);
                let d = light - o;
                Ray::segment(o, d / d.length(), d.length())
            })
            .collect();
        let d0 = rays[0].dir;
        let within = rays.iter().all(|r| r.dir.dot(d0) >= SCATTERED_SHADOW_COS * 1.0001);
        let beyond = rays.iter().any(|r| r.dir.dot(d0) < SCATTERED_SHADOW_COS * 0.9999);
        narrow += within as u32;
        wide += beyond as u32;
        let got = pbvh.occluded8(&mut Ray8::from_rays(&rays), Coherence::Scattered);
        assert_eq!(got, pbvh.occluded8(&mut Ray8::from_rays(&rays), Coherence::Auto), "packet {i}: {rays:?}");
        for (lane, ray) in rays.iter().enumerate() {
            let o = got & (1 << lane) != 0;
            assert_eq!(o, brute.occluded(ray), "packet {i} lane {lane}: {ray:?}");
            occluded_lanes += o as u32;
        }
    }
    println!("{narrow} packets within the cone, {wide} beyond it, {occluded_lanes} of 3200 lanes occluded");
    assert!(narrow > 50 && wide > 50 && occluded_lanes > 200 && occluded_lanes < 3000);
}
