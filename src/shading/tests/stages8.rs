//! The packet engine's 8-wide stages against the reference's one-ray code, lane for lane and
//! bit for bit: camera rays, glossy lobes and surface points.

use crate::engine::ScenePrimitiveSet;
use crate::shading::shade::{PathRay, ShadeSink};
use glam::Vec3;
use octoray_intersect::geometry::Ray;

/// The secondary rays a shading call spawns, as (direction bits, key path), in order.
#[derive(Default)]
struct Record(Vec<([u32; 3], u64)>);

impl ShadeSink for Record {
    fn add(&mut self, _: Vec3) {}
    fn shadow(&mut self, _: Ray, _: Vec3) {}
    fn spawn(&mut self, c: PathRay) {
        self.0.push((c.ray.dir.to_array().map(f32::to_bits), c.key.path));
    }
}

/// The packet engine makes a whole 4×2 block's camera rays 8 lanes at once; each lane must be
/// the scalar engine's camera ray, bit for bit (origin and direction), for any camera, lens,
/// pixel, sample and pattern.
#[test]
fn camera_rays_made_8_at_once_are_the_scalar_camera_rays() {
    use crate::sampling::SamplePattern;
    use crate::sampling::pixel::{camera_ray, camera_rays8};
    use crate::scene::{Camera, Lens};
    use glam::Vec3;
    let cameras = [
        Camera {
            eye: Vec3::new(0.0, 2.5, 7.0),
            look_at: Vec3::new(0.0, 0.8, 0.0),
            up: Vec3::Y,
            vfov_deg: 45.0,
            width: 800,
            height: 600,
            lens: Lens::PINHOLE,
        },
        Camera {
            eye: Vec3::new(1e4, -3.0, 0.5),
            look_at: Vec3::new(1e4 + 1.0, -3.0, 0.2),
            up: Vec3::Z,
            vfov_deg: 120.0,
            width: 37,
            height: 1001,
            lens: Lens::PINHOLE,
        },
        Camera {
            eye: Vec3::new(-0.3, 0.1, 1e-3),
            look_at: Vec3::ZERO,
            up: Vec3::new(0.3, 1.0, 0.0),
            vfov_deg: 5.0,
            width: 4096,
            height: 2,
            lens: Lens::PINHOLE,
        },
    ];
    let mut checked = 0;
    let lenses = [Lens::PINHOLE, Lens { radius: 0.3, focus_distance: 4.0 }, Lens { radius: 1e-3, focus_distance: 1e3 }];
    for cam in cameras.iter().flat_map(|c| lenses.map(|lens| Camera { lens, ..c.clone() })) {
        let frame = cam.frame();
        for pattern in SamplePattern::ALL {
            for aa in [1, 3, 8] {
                for (bx, by) in [(0, 0), (cam.width - 4, cam.height - 2), (cam.width / 2, cam.height / 3)] {
                    for s in [0, aa * aa - 1, aa * aa / 2] {
                        let xs = std::array::from_fn(|i| bx + (i as u32 % 4));
                        let ys = std::array::from_fn(|i| by + (i as u32 / 4));
                        let rays = camera_rays8(&frame, 99, cam.width, &xs, &ys, s, aa, pattern);
                        for i in 0..8 {
                            let (ray, key) = camera_ray::<f32>(&frame, 99, cam.width, xs[i], ys[i], s, aa, pattern);
                            assert_eq!(rays.keys[i], key);
                            let d = rays.dir.lane(i);
                            assert_eq!(d.to_array().map(f32::to_bits), ray.dir.to_array().map(f32::to_bits));
                            let o = rays.origin.map_or(frame.eye, |o| o.lane(i));
                            assert_eq!(o.to_array().map(f32::to_bits), ray.origin.to_array().map(f32::to_bits));
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    assert_eq!(checked, 3 * 3 * 3 * 3 * 3 * 3 * 8);
}

/// The packet engine makes a glossy lobe's directions 8 at a time; each must be the reference
/// gloss (or translucency) ray's, bit for bit (keys too), for any lobe direction, lobe size,
/// grid and pattern, including directions folded back to the lobe's side of the surface.
#[test]
fn gloss_rays_made_8_at_once_are_the_reference_rays() {
    use crate::TraceStats;
    use crate::sampling::gloss::gloss_direction_in;
    use crate::sampling::{SampleKey, SamplePattern};
    use crate::shading::glossy_reflection::{LobeKind, Reflection};
    use crate::testutil::{SceneRng, builder};
    use glam::Vec3;
    use octoray_intersect::accel::PrimitiveSet;

    let scene = builder(8, 8).finish();
    let prims = PrimitiveSet::<f32>::from_scene(&scene);
    let mut rng = SceneRng::new(3);
    let (mut rays, mut folded) = (0, 0);
    for case in 0..300 {
        let ng = rng.vec3(-1.0, 1.0).normalize_or(Vec3::Y);
        // Mostly above the surface; grazing lobes fold some of their rays back.
        let r = (rng.vec3(-1.0, 1.0) + ng * rng.range(-0.2, 1.5)).normalize_or(ng) * rng.range(0.5, 2.0);
        let refl = Reflection {
            origin: rng.vec3(-3.0, 3.0),
            p: Vec3::ZERO,
            ng,
            r,
            n: 2 + rng.below(7),
            glossy: true,
            radius: rng.range(0.01, 1.0),
            pattern: SamplePattern::ALL[case % 3],
            key: SampleKey { path: rng.next_u64(), ..SampleKey::camera(case as u64, rng.below(999), rng.below(4)) },
            throughput: Vec3::ONE,
            split: 1.0,
            depth: 2,
            count_self_hits_of: None,
            kind: if case % 2 == 0 { LobeKind::Reflection } else { LobeKind::Translucency },
        };
        let mut reference = Record::default();
        refl.spawn(&prims, &mut reference, &mut TraceStats::default());
        let mut packed = Vec::new();
        refl.directions8(|g| {
            for i in 0..g.n {
                packed.push((g.dir.lane(i).to_array().map(f32::to_bits), g.path[i]));
            }
        });
        assert_eq!(packed, reference.0, "case {case}");
        rays += packed.len();
        // Without a lone last sample (odd N), the same rays but that one.
        let mut head = Vec::new();
        refl.directions8_head(|g| {
            head.extend((0..g.n).map(|i| (g.dir.lane(i).to_array().map(f32::to_bits), g.path[i])))
        });
        let lone = (refl.n * refl.n % 8 == 1) as usize;
        assert_eq!(head, reference.0[..reference.0.len() - lone], "case {case}: head");
        // Lanes whose perturbed direction pointed below the surface before the fold.
        folded += (0..refl.n * refl.n)
            .filter(|&k| {
                let xi = refl.key.child(refl.lobe_branch().sample(k)).uniform2(0);
                gloss_direction_in(refl.pattern, r, refl.radius, k, refl.n, xi).dot(ng) < 0.0
            })
            .count();
    }
    assert!(rays > 3000 && folded > 100, "{rays} rays, {folded} of them folded");
}

/// The packet engine makes the last ray of up to 8 glossy lobes of one odd N at once (the one
/// ray of lobes the gloss budget lowered to N = 1, the lone last one of N = 3, 5, 7); each
/// lane must be the reference's last ray of its own lobe, bit for bit (keys too), for both
/// kinds of lobe, lobe directions of either sign of z (and z = ±0), any size and pattern,
/// including directions folded back to the lobe's side of the surface.
#[test]
fn last_gloss_rays_made_8_lobes_at_once_are_the_reference_rays() {
    use crate::TraceStats;
    use crate::sampling::{SampleKey, SamplePattern};
    use crate::shading::glossy_reflection::{LobeKind, Reflection};
    use crate::testutil::{SceneRng, builder};
    use glam::Vec3;
    use octoray_intersect::accel::PrimitiveSet;

    let scene = builder(8, 8).finish();
    let prims = PrimitiveSet::<f32>::from_scene(&scene);
    let mut rng = SceneRng::new(5);
    let (mut rays, mut folded, mut zero_z) = (0, 0, 0);
    for case in 0..480 {
        let (seed, pattern) = (case as u64 / 3, SamplePattern::ALL[case % 3]);
        let grid = [1, 1, 3, 5, 1, 7][case / 3 % 6];
        let kind = if case / 18 % 2 == 0 { LobeKind::Reflection } else { LobeKind::Translucency };
        let lobes: [Reflection; 8] = std::array::from_fn(|l| {
            let ng = rng.vec3(-1.0, 1.0).normalize_or(Vec3::Y);
            let mut r = (rng.vec3(-1.0, 1.0) + ng * rng.range(-0.2, 1.5)).normalize_or(ng) * rng.range(0.5, 2.0);
            if rng.below(6) == 0 {
                r.z = if l % 2 == 0 { 0.0 } else { -0.0 };
            }
            Reflection {
                origin: rng.vec3(-3.0, 3.0),
                p: Vec3::ZERO,
                ng,
                r,
                n: grid,
                glossy: true,
                radius: rng.range(0.01, 1.0),
                pattern,
                key: SampleKey { path: rng.next_u64(), ..SampleKey::camera(seed, rng.below(999), rng.below(4)) },
                throughput: Vec3::ONE,
                split: 1.0 / 81.0,
                depth: 3,
                count_self_hits_of: None,
                kind,
            }
        });
        let n = 1 + case % 8;
        let got = Reflection::last_rays8(&lobes, n);
        assert_eq!(got.n, n);
        for (l, lobe) in lobes.iter().enumerate().take(n) {
            let mut reference = Record::default();
            lobe.spawn(&prims, &mut reference, &mut TraceStats::default());
            let lane = (got.dir.lane(l).to_array().map(f32::to_bits), got.path[l]);
            assert_eq!(Some(&lane), reference.0.last(), "case {case} (N = {grid}, {kind:?}), lane {l}");
            rays += 1;
            zero_z += (lobe.r.z == 0.0) as usize;
            // Rays on the surface's side after the fold whose lobe centre was not: a fold, or
            // a near miss of one.
            folded += (got.dir.lane(l).dot(lobe.ng) >= 0.0 && lobe.r.dot(lobe.ng) < 0.0) as usize;
        }
    }
    assert!(rays > 1800 && zero_z > 100 && folded > 20, "{rays} rays, {zero_z} with r.z = ±0, {folded} folded");
}

/// The packet engine makes the surface points of 8 hits at once (spheres and triangles mixed
/// in one packet, flat and smooth, textured or not, from either side); each lane must be the
/// reference's surface point, bit for bit, and so must its offset ray origin.
#[test]
fn surface_points_made_8_at_once_are_the_reference_points() {
    use crate::shading::surface::surface_point;
    use crate::shading::surface8::surface_points8;
    use crate::testutil::{SceneRng, random_scene};
    use glam::Vec3;
    use octoray_intersect::accel::PrimitiveSet;
    use octoray_intersect::geometry::Hit;
    use octoray_intersect::geometry::Hit8;
    use octoray_intersect::geometry::offset_ray_origin8;
    use octoray_intersect::geometry::vec3x8::Vec3x8;
    use octoray_intersect::geometry::{Ray, offset_ray_origin};
    use octoray_intersect::simd::f32x8;

    let bits = |v: Vec3| v.to_array().map(f32::to_bits);
    let mut rng = SceneRng::new(11);
    let (mut compared, mut spheres, mut smooth, mut textured, mut inside) = (0, 0, 0, 0, 0);
    for seed in 0..60 {
        let scene = random_scene(seed, 8, 8);
        let prims = PrimitiveSet::<f32>::from_scene(&scene);
        let n_prims = prims.spheres.len() + prims.triangles.len();
        let mut batch: Vec<(Ray, Hit)> = Vec::new();
        let mut tries = 0;
        while compared < (seed as usize + 1) * 80 && tries < 4000 {
            tries += 1;
            // A ray toward a point near a random primitive, from anywhere around (inside
            // spheres too).
            let prim = rng.below(n_prims as u32);
            let target = if (prim as usize) < prims.spheres.len() {
                let (c, r) = prims.spheres[prim as usize];
                c + rng.vec3(-1.0, 1.0) * r
            } else {
                let c = prims.corners[prim as usize - prims.spheres.len()];
                let (u, v) = (rng.range(0.0, 1.0), rng.range(0.0, 1.0));
                let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
                c[0] + (c[1] - c[0]) * u + (c[2] - c[0]) * v
            };
            let o = if rng.chance(0.2) { target + rng.vec3(-0.3, 0.3) } else { rng.vec3(-6.0, 6.0) };
            let ray = Ray::new(o, (target - o).normalize_or(Vec3::Y));
            let Some(hit) = prims.intersect(prim, &ray) else { continue };
            batch.push((ray, hit));
            if batch.len() < 8 {
                continue;
            }
            let lanes = rng.below(256) | 1;
            let col = |f: &dyn Fn(&(Ray, Hit)) -> f32| f32x8::from(std::array::from_fn::<f32, 8, _>(|i| f(&batch[i])));
            let v3 = |f: &dyn Fn(&Ray) -> Vec3| Vec3x8 {
                x: col(&|b| f(&b.0).x),
                y: col(&|b| f(&b.0).y),
                z: col(&|b| f(&b.0).z),
            };
            let hits = Hit8 {
                mask: octoray_intersect::geometry::vec3x8::lane_mask(lanes),
                t: col(&|b| b.1.t),
                u: col(&|b| b.1.u),
                v: col(&|b| b.1.v),
                geometry: [0; 8],
                primitive: std::array::from_fn(|i| batch[i].1.primitive),
            };
            let sp8 = surface_points8(&scene, &prims, &hits, v3(&|r| r.origin), v3(&|r| r.dir));
            let above8 = offset_ray_origin8(sp8.p, sp8.p_error, sp8.ng);
            for (i, (ray, hit)) in batch.iter().enumerate() {
                if lanes & (1 << i) == 0 {
                    continue;
                }
                let sp = surface_point(&scene, &prims, hit, ray);
                let got = sp8.lane(i);
                let what = format!("scene {seed}, prim {}, lane {i}: {sp:?} against {got:?}", hit.primitive);
                assert_eq!(bits(got.p), bits(sp.p), "{what}");
                assert_eq!(bits(got.p_error), bits(sp.p_error), "{what}");
                assert_eq!(bits(got.ng), bits(sp.ng), "{what}");
                assert_eq!(bits(got.ns), bits(sp.ns), "{what}");
                assert_eq!(got.uv.to_array().map(f32::to_bits), sp.uv.to_array().map(f32::to_bits), "{what}");
                assert_eq!((got.material, got.entering), (sp.material, sp.entering), "{what}");
                assert_eq!(bits(above8.lane(i)), bits(offset_ray_origin(sp.p, sp.p_error, sp.ng)), "{what}");
                compared += 1;
                spheres += ((hit.primitive as usize) < prims.spheres.len()) as u32;
                inside += !sp.entering as u32;
                textured += scene.materials[sp.material as usize].texture.is_some() as u32;
                let tri = (hit.primitive as usize).checked_sub(prims.spheres.len());
                smooth += tri.is_some_and(|t| scene.triangles[t].has_normals()) as u32;
            }
            batch.clear();
        }
    }
    println!("{compared} surface points: {spheres} on spheres, {smooth} smooth, {textured} textured, {inside} inside");
    assert!(compared > 3000, "only {compared} surface points were compared");
    for (what, n) in [("sphere", spheres), ("smooth-triangle", smooth), ("textured", textured), ("inside", inside)] {
        assert!(n > 100, "only {n} {what} hits");
    }
}
