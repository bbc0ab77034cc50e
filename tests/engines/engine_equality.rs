//! The packet engine renders the scalar reference's image bit for bit: every scene in scenes/
//! (and its subfolders) and 200 random scenes using every effect, every pixel's three floats
//! identical, and both engines tracing the same rays. Then the 8-wide stages against the
//! reference's one-ray code, lane for lane.

use octoray::formats::load_scene;
use octoray::scene::Scene;
use octoray::testutil::random_scene;
use octoray::{Engine, RenderOptions, render};
use std::path::{Path, PathBuf};

/// Renders `scene` with both engines and asserts the images are identical to the bit.
fn assert_engines_agree(name: &str, scene: &Scene) {
    let run = |engine| render(scene, &RenderOptions { engine, ..Default::default() }, &|_| {}).unwrap();
    let p = run(Engine::Packet);
    let s = run(Engine::Scalar);
    assert_eq!(p.stats.trace, s.stats.trace, "{name}: both engines trace the same rays");
    assert_eq!(p.stats.trace.nonfinite_samples, 0, "{name}");
    let bits = |v: glam::Vec3| v.to_array().map(f32::to_bits);
    let differing = p.image.pixels.iter().zip(&s.image.pixels).filter(|(a, b)| bits(**a) != bits(**b)).count();
    assert_eq!(differing, 0, "{name}: {differing} of {} pixels differ between the engines", p.image.pixels.len());
}

/// Every scene file under `dir`, subfolders included, in name order.
fn scene_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(scene_files(&path));
        } else if matches!(path.extension().and_then(|e| e.to_str()), Some("toml" | "nff")) {
            out.push(path);
        }
    }
    out.sort();
    out
}

#[test]
fn every_scene_in_scenes_renders_the_same_bits_with_both_engines() {
    let files = scene_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"));
    for path in &files {
        let mut scene = load_scene(path).unwrap();
        // A quarter of the size in each direction keeps CI quick; same framing.
        scene.camera.width = (scene.camera.width / 4).max(1);
        scene.camera.height = (scene.camera.height / 4).max(1);
        assert_engines_agree(&path.display().to_string(), &scene);
    }
    assert!(files.len() >= 20, "expected the scenes of scenes/, scenes/bench and scenes/hard, found {}", files.len());
}

#[test]
fn two_hundred_random_scenes_render_the_same_bits_with_both_engines() {
    for seed in 0..200 {
        assert_engines_agree(&format!("random scene {seed}"), &random_scene(seed, 24, 18));
    }
}

#[test]
fn queues_stay_bounded_whatever_the_sample_counts() {
    use octoray::engine::wavefront::{QUEUE_CAPACITY, arena_bound, shadow_queues};
    // 8×8 AA, 8×8 sphere-light samples and 8×8 gloss: 64 camera rays per pixel, 64 shadow rays
    // per light per hit, 64 gloss rays per glossy hit.
    let mut scene = octoray::testutil::showcase(32, 32);
    scene.settings.aa = 8;
    for l in &mut scene.lights {
        if let octoray::scene::Light::Sphere { samples, .. } = l {
            *samples = 8;
        }
    }
    for m in &mut scene.materials {
        m.gloss.samples = 8;
    }
    let out = render(&scene, &RenderOptions { tile_size: 16, ..Default::default() }, &|_| {}).unwrap();
    let q = out.stats.queues;
    let bound = arena_bound(scene.settings.max_depth, QUEUE_CAPACITY, 16 * 16, shadow_queues(&scene));
    println!(
        "{} rays traced; peak queue {} rays (capacity {QUEUE_CAPACITY}); arena {} bytes (bound {bound})",
        out.stats.trace.rays.total(),
        q.peak_queue_rays,
        q.arena_bytes
    );
    assert!(out.stats.trace.rays.gloss > 0 && out.stats.trace.rays.shadow > 0);
    assert!(q.peak_queue_rays <= QUEUE_CAPACITY, "a queue grew to {}", q.peak_queue_rays);
    // The arena starts as one chunk of `bound` bytes (rounded up by bumpalo): it never grew.
    let first_chunk = bumpalo::Bump::with_capacity(bound).allocated_bytes();
    assert!(q.arena_bytes <= first_chunk, "arena grew to {} bytes past its {first_chunk}-byte chunk", q.arena_bytes);
    // The tile's rays far outnumber what the queues hold at once.
    assert!(out.stats.trace.rays.total() as usize > 16 * QUEUE_CAPACITY);
}

/// The packet engine makes a whole 4×2 block's camera rays 8 lanes at once; each lane must be
/// the scalar engine's camera ray, bit for bit, for any camera, pixel, sample and pattern.
#[test]
fn camera_rays_made_8_at_once_are_the_scalar_camera_rays() {
    use glam::Vec3;
    use octoray::sampling::SamplePattern;
    use octoray::sampling::pixel::{camera_ray, camera_rays8};
    use octoray::scene::Camera;
    let cameras = [
        Camera {
            eye: Vec3::new(0.0, 2.5, 7.0),
            look_at: Vec3::new(0.0, 0.8, 0.0),
            up: Vec3::Y,
            vfov_deg: 45.0,
            width: 800,
            height: 600,
        },
        Camera {
            eye: Vec3::new(1e4, -3.0, 0.5),
            look_at: Vec3::new(1e4 + 1.0, -3.0, 0.2),
            up: Vec3::Z,
            vfov_deg: 120.0,
            width: 37,
            height: 1001,
        },
        Camera {
            eye: Vec3::new(-0.3, 0.1, 1e-3),
            look_at: Vec3::ZERO,
            up: Vec3::new(0.3, 1.0, 0.0),
            vfov_deg: 5.0,
            width: 4096,
            height: 2,
        },
    ];
    let mut checked = 0;
    for cam in &cameras {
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
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    assert_eq!(checked, 3 * 3 * 3 * 3 * 3 * 8);
}

/// The packet engine evaluates the disk lights' samples of 8 shading points as one stream, 8
/// samples at a time, and a point light's for 8 shading points at a time; together they must make the reference's
/// shadow rays and contributions, bit for bit, whatever the lights (point, disk, one-sample,
/// black, mixed), patterns, normals and colours, including samples that are dropped (behind
/// the normal, under the surface) and non-finite contributions.
#[test]
fn light_samples_made_8_at_once_are_the_reference_samples() {
    use glam::Vec3;
    use octoray::TraceStats;
    use octoray::accel::PrimitiveSet;
    use octoray::geometry::Ray;
    use octoray::geometry::vec3x8::{Vec3x8, lane_mask};
    use octoray::sampling::light::has_disk;
    use octoray::sampling::{SampleKey, SamplePattern};
    use octoray::scene::Light;
    use octoray::shading::direct_lighting::DirectLighting;
    use octoray::shading::direct_lighting8::{Receivers8, ShadowRays8, disk_lights8, point_lights8};
    use octoray::shading::shade::{PathRay, ShadeSink};
    use octoray::testutil::{SceneRng, builder};
    use wide::f32x8;

    /// Shadow rays as bits: origin, direction, tmax, contribution.
    #[derive(Default)]
    struct Record(Vec<[u32; 10]>);
    impl ShadeSink for Record {
        fn add(&mut self, _: Vec3) {}
        fn shadow(&mut self, r: Ray, c: Vec3) {
            assert_eq!(r.tmin, 0.0);
            let v = [r.origin, r.dir, c].map(|v| v.to_array().map(f32::to_bits));
            self.0.push([
                v[0][0],
                v[0][1],
                v[0][2],
                v[1][0],
                v[1][1],
                v[1][2],
                r.tmax.to_bits(),
                v[2][0],
                v[2][1],
                v[2][2],
            ]);
        }
        fn spawn(&mut self, _: PathRay) {}
    }
    impl Record {
        fn lane(&mut self, rays: &ShadowRays8, i: usize) {
            if rays.mask & (1 << i) != 0 {
                let r = Ray::segment(rays.origin.lane(i), rays.dir.lane(i), rays.dist.as_array()[i]);
                self.shadow(r, rays.contribution.lane(i));
            }
        }
    }

    let mut rng = SceneRng::new(7);
    let (mut samples, mut point_samples) = (0, 0);
    for case in 0..200 {
        let mut b = builder(8, 8);
        let scene = b.scene_mut();
        scene.settings.pattern = SamplePattern::ALL[case % 3];
        for _ in 0..1 + rng.below(4) {
            let color = if rng.chance(0.1) { Vec3::ZERO } else { rng.vec3(0.0, 2.0) };
            let position = rng.vec3(-5.0, 5.0);
            scene.lights.push(if rng.chance(0.3) {
                Light::Point { position, color }
            } else {
                let radius = if rng.chance(0.1) { 0.0 } else { rng.range(0.01, 3.0) };
                Light::Sphere { center: position, radius, color, samples: 1 + rng.below(6) }
            });
        }
        let scene = b.finish();
        let prims = PrimitiveSet::from_scene(&scene);
        // 8 shading points, one per lane; some lanes not lit.
        let points: [DirectLighting; 8] = std::array::from_fn(|_| {
            let n = rng.vec3(-1.0, 1.0).normalize_or(Vec3::Y);
            let ng = if rng.chance(0.5) { n } else { (n + rng.vec3(-0.3, 0.3)).normalize_or(n) };
            let p = rng.vec3(-2.0, 2.0);
            let huge = rng.chance(0.05);
            let specular = if rng.chance(0.3) { Vec3::ZERO } else { rng.vec3(0.0, 1.0) };
            DirectLighting {
                origin: p + ng * 1e-4,
                p,
                ns: n,
                ng,
                view: rng.vec3(-1.0, 1.0).normalize_or(Vec3::Z),
                diffuse: rng.vec3(0.0, 1.0),
                specular,
                has_specular: specular.max_element() > 0.0,
                shininess: rng.range(1.0, 200.0),
                w: if huge { Vec3::splat(f32::MAX) } else { rng.vec3(0.0, 1.0) },
                key: SampleKey::camera(case as u64, rng.below(1000), rng.below(9)),
                count_self_hits_of: None,
            }
        });
        let lanes = rng.below(256);
        let v8 = |f: &dyn Fn(&DirectLighting) -> Vec3| {
            let a: [Vec3; 8] = std::array::from_fn(|i| f(&points[i]));
            let c = |k: usize| f32x8::from(a.map(|v| v[k]));
            Vec3x8 { x: c(0), y: c(1), z: c(2) }
        };
        let rx = Receivers8 {
            origin: v8(&|p| p.origin),
            ns: v8(&|p| p.ns),
            ng: v8(&|p| p.ng),
            view: v8(&|p| p.view),
            diffuse: v8(&|p| p.diffuse),
            specular: v8(&|p| p.specular),
            has_specular: lane_mask((0..8).filter(|&i| points[i].has_specular).map(|i| 1 << i).sum()),
            shininess: points.map(|p| p.shininess),
        };
        let (mut st_ref, mut st8) = (TraceStats::default(), TraceStats::default());
        let mut packed: [Record; 8] = Default::default();
        point_lights8(&scene, &rx, v8(&|p| p.w), lanes, &mut st8, |li, rays| {
            assert!(li < scene.lights.len() && !has_disk(&scene.lights[li]), "point light {li}");
            assert_eq!(rays.mask & !lanes, 0, "a ray of a lane not asked for");
            for (i, rec) in packed.iter_mut().enumerate() {
                rec.lane(rays, i);
            }
        });
        point_samples += packed.iter().map(|r| r.0.len()).sum::<usize>();
        // The disks' samples of all 8 points as one stream: ray lane l is the point of of[l].
        // A queue has no key past its last ray: the engine asks only for the lanes given.
        let key = |l: usize| {
            assert!(lanes & (1 << l) != 0, "case {case}: the key of lane {l}, not asked for");
            points[l].key
        };
        disk_lights8(&scene, &rx, v8(&|p| p.p), v8(&|p| p.w), key, lanes, &mut st8, |li, rays, of| {
            assert!(li < scene.lights.len() && has_disk(&scene.lights[li]), "disk light {li}");
            for (l, &i) in of.iter().enumerate() {
                if rays.mask & (1 << l) != 0 {
                    assert!(lanes & (1 << i) != 0, "a ray of a point not asked for");
                    packed[i as usize].lane(rays, l);
                }
            }
        });
        for (i, dl) in points.iter().enumerate() {
            if lanes & (1 << i) == 0 {
                assert!(packed[i].0.is_empty(), "case {case}: rays of lane {i}, not asked for");
                continue;
            }
            let mut reference = Record::default();
            dl.sample(&scene, &prims, &mut reference, &mut st_ref);
            // The same rays: point lights' first in light order, then the disks' in light order
            // and row by row, against the reference's all lights in turn.
            reference.0.sort();
            packed[i].0.sort();
            assert_eq!(packed[i].0, reference.0, "case {case}, lane {i}");
            samples += reference.0.len();
        }
        assert_eq!(st8.nonfinite_samples, st_ref.nonfinite_samples, "case {case}");
    }
    assert!(samples > 2000, "only {samples} shadow rays were compared");
    assert!(point_samples > 300, "only {point_samples} point-light shadow rays were compared");
}

/// The packet engine makes a glossy lobe's directions 8 at a time; each must be the reference
/// gloss ray's, bit for bit (keys too), for any mirror direction, lobe size, grid and pattern,
/// including directions folded back above the surface.
#[test]
fn gloss_rays_made_8_at_once_are_the_reference_rays() {
    use glam::Vec3;
    use octoray::TraceStats;
    use octoray::accel::PrimitiveSet;
    use octoray::geometry::Ray;
    use octoray::sampling::gloss::gloss_direction_in;
    use octoray::sampling::{Branch, SampleKey, SamplePattern};
    use octoray::shading::glossy_reflection::Reflection;
    use octoray::shading::shade::{PathRay, ShadeSink};
    use octoray::testutil::{SceneRng, builder};

    #[derive(Default)]
    struct Record(Vec<([u32; 3], u64)>);
    impl ShadeSink for Record {
        fn add(&mut self, _: Vec3) {}
        fn shadow(&mut self, _: Ray, _: Vec3) {}
        fn spawn(&mut self, c: PathRay) {
            self.0.push((c.ray.dir.to_array().map(f32::to_bits), c.key.path));
        }
    }
    let scene = builder(8, 8).finish();
    let prims = PrimitiveSet::from_scene(&scene);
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
            radius: rng.range(0.01, 1.0),
            pattern: SamplePattern::ALL[case % 3],
            key: SampleKey { path: rng.next_u64(), ..SampleKey::camera(case as u64, rng.below(999), rng.below(4)) },
            throughput: Vec3::ONE,
            split: 1.0,
            depth: 2,
            count_self_hits_of: None,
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
        // Lanes whose perturbed direction pointed below the surface before the fold.
        folded += (0..refl.n * refl.n)
            .filter(|&k| {
                let xi = refl.key.child(Branch::Gloss(k)).uniform2(0);
                gloss_direction_in(refl.pattern, r, refl.radius, k, refl.n, xi).dot(ng) < 0.0
            })
            .count();
    }
    assert!(rays > 3000 && folded > 100, "{rays} rays, {folded} of them folded");
}

/// The packet engine makes the surface points of 8 hits at once (spheres and triangles mixed
/// in one packet, flat and smooth, textured or not, from either side); each lane must be the
/// reference's surface point, bit for bit, and so must its offset ray origin.
#[test]
fn surface_points_made_8_at_once_are_the_reference_points() {
    use glam::Vec3;
    use octoray::accel::{Hit, PrimitiveSet};
    use octoray::geometry::offset_ray_origin8;
    use octoray::geometry::vec3x8::Vec3x8;
    use octoray::geometry::{Ray, offset_ray_origin};
    use octoray::shading::surface::surface_point;
    use octoray::shading::surface8::{Hits8, surface_points8};
    use octoray::testutil::{SceneRng, random_scene};
    use wide::f32x8;

    let bits = |v: Vec3| v.to_array().map(f32::to_bits);
    let mut rng = SceneRng::new(11);
    let (mut compared, mut spheres, mut smooth, mut textured, mut inside) = (0, 0, 0, 0, 0);
    for seed in 0..60 {
        let scene = random_scene(seed, 8, 8);
        let prims = PrimitiveSet::from_scene(&scene);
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
            let hits = Hits8 {
                lanes,
                t: col(&|b| b.1.t),
                prim: std::array::from_fn(|i| batch[i].1.prim),
                u: col(&|b| b.1.u),
                v: col(&|b| b.1.v),
            };
            let sp8 = surface_points8(&scene, &prims, &hits, v3(&|r| r.origin), v3(&|r| r.dir));
            let above8 = offset_ray_origin8(sp8.p, sp8.p_error, sp8.ng);
            for (i, (ray, hit)) in batch.iter().enumerate() {
                if lanes & (1 << i) == 0 {
                    continue;
                }
                let sp = surface_point(&scene, &prims, hit, ray);
                let got = sp8.lane(i);
                let what = format!("scene {seed}, prim {}, lane {i}: {sp:?} against {got:?}", hit.prim);
                assert_eq!(bits(got.p), bits(sp.p), "{what}");
                assert_eq!(bits(got.p_error), bits(sp.p_error), "{what}");
                assert_eq!(bits(got.ng), bits(sp.ng), "{what}");
                assert_eq!(bits(got.ns), bits(sp.ns), "{what}");
                assert_eq!(got.uv.to_array().map(f32::to_bits), sp.uv.to_array().map(f32::to_bits), "{what}");
                assert_eq!((got.material, got.entering), (sp.material, sp.entering), "{what}");
                assert_eq!(bits(above8.lane(i)), bits(offset_ray_origin(sp.p, sp.p_error, sp.ng)), "{what}");
                compared += 1;
                spheres += ((hit.prim as usize) < prims.spheres.len()) as u32;
                inside += !sp.entering as u32;
                textured += scene.materials[sp.material as usize].texture.is_some() as u32;
                let tri = (hit.prim as usize).checked_sub(prims.spheres.len());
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

/// The packet engine makes the mirror and refracted rays of 8 shading points at once; each
/// lane's ray must be the one the reference's `spawn_secondaries` spawns, bit for bit (origin,
/// direction, throughput, split and key), and the lanes cut off must be the ones it cuts off:
/// for random directions, normals from either side, indices past the critical angle (total
/// internal reflection), coefficients around the cutoff, and NaN and infinite coefficients.
#[test]
fn mirror_and_refracted_rays_made_8_at_once_are_the_reference_rays() {
    use glam::Vec3;
    use octoray::TraceStats;
    use octoray::accel::PrimitiveSet;
    use octoray::geometry::vec3x8::Vec3x8;
    use octoray::geometry::{Ray, offset_ray_origin};
    use octoray::sampling::SampleKey;
    use octoray::scene::Material;
    use octoray::shading::secondary8::{Parents8, SecondaryRays8};
    use octoray::shading::shade::{PathRay, RayKind, ShadeSink, spawn_secondaries};
    use octoray::shading::surface::SurfacePoint;
    use octoray::testutil::{SceneRng, builder};
    use wide::f32x8;

    type Spawned = (RayKind, [[u32; 3]; 3], u32, u64);
    #[derive(Default)]
    struct Record(Vec<Spawned>);
    impl ShadeSink for Record {
        fn add(&mut self, _: Vec3) {}
        fn shadow(&mut self, _: Ray, _: Vec3) {}
        fn spawn(&mut self, c: PathRay) {
            let b = |v: Vec3| v.to_array().map(f32::to_bits);
            self.0.push((c.kind, [b(c.ray.origin), b(c.ray.dir), b(c.throughput)], c.split.to_bits(), c.key.path));
        }
    }
    let lanes_of = |rays: &SecondaryRays8, kind: RayKind, l: usize| -> Option<Spawned> {
        let b = |v: &Vec3x8| v.lane(l).to_array().map(f32::to_bits);
        (rays.mask & (1 << l) != 0).then(|| {
            (
                kind,
                [b(&rays.origin), b(&rays.dir), b(&rays.throughput)],
                rays.split.as_array()[l].to_bits(),
                rays.path[l],
            )
        })
    };
    let scene = builder(8, 8).finish();
    let prims = PrimitiveSet::from_scene(&scene);
    let cutoff = scene.settings.cutoff;
    let mut rng = SceneRng::new(17);
    let (mut mirrored, mut refracted, mut tir, mut cut) = (0, 0, 0, 0);
    // A coefficient: mostly ordinary, some near the cutoff, a few NaN or infinite components.
    let coef = |rng: &mut SceneRng| -> Vec3 {
        let mut v = match rng.below(4) {
            0 => rng.vec3(0.0, 1.0),
            1 => rng.vec3(0.0, 3.0 * cutoff),
            2 => Vec3::ZERO.with_x(rng.range(0.0, 1.0)),
            _ => rng.vec3(0.0, 2.0),
        };
        if rng.chance(0.05) {
            v[rng.below(3) as usize] = if rng.chance(0.5) { f32::NAN } else { f32::INFINITY };
        }
        v
    };
    for case in 0..400 {
        let mut lanes: Vec<(PathRay, SurfacePoint, Vec3, Material)> = Vec::new();
        for _ in 0..8 {
            let dir = rng.vec3(-1.0, 1.0).normalize_or(Vec3::Z);
            // The normals face the ray's side, as a surface point's do; grazing ones too.
            let ng = (rng.vec3(-1.0, 1.0) - dir * rng.range(0.0, 2.0)).normalize_or(-dir);
            let ng = if ng.dot(dir) > 0.0 { -ng } else { ng };
            let ns = (ng + rng.vec3(-0.3, 0.3)).normalize_or(ng);
            let sp = SurfacePoint {
                p: rng.vec3(-50.0, 50.0),
                p_error: rng.vec3(0.0, 1e-4),
                ng,
                ns,
                uv: glam::Vec2::ZERO,
                material: 0,
                entering: rng.chance(0.5),
            };
            let split = [1.0, 0.25, 1.0 / 9.0, 1.0 / 36.0][rng.below(4) as usize];
            let key = SampleKey { path: rng.next_u64(), ..SampleKey::camera(case, rng.below(999), rng.below(4)) };
            let pr = PathRay {
                ray: Ray::new(sp.p - dir, dir),
                key,
                kind: RayKind::Camera,
                depth: 1,
                throughput: coef(&mut rng),
                split,
            };
            let m = Material {
                reflectivity: if rng.chance(0.7) { coef(&mut rng) } else { Vec3::ZERO },
                transmission: if rng.chance(0.6) { coef(&mut rng) } else { Vec3::ZERO },
                ior: [1.0, 1.33, 1.5, 2.4, 0.7][rng.below(5) as usize],
                ..Material::default()
            };
            let kr = m.reflectivity;
            lanes.push((pr, sp, kr, m));
        }
        let col = |f: &dyn Fn(usize) -> Vec3| Vec3x8 {
            x: f32x8::from(std::array::from_fn::<f32, 8, _>(|l| f(l).x)),
            y: f32x8::from(std::array::from_fn::<f32, 8, _>(|l| f(l).y)),
            z: f32x8::from(std::array::from_fn::<f32, 8, _>(|l| f(l).z)),
        };
        let above = |l: usize| offset_ray_origin(lanes[l].1.p, lanes[l].1.p_error, lanes[l].1.ng);
        let parents = Parents8 {
            dir: col(&|l| lanes[l].0.ray.dir),
            throughput: col(&|l| lanes[l].0.throughput),
            split: f32x8::from(std::array::from_fn::<f32, 8, _>(|l| lanes[l].0.split)),
            path: std::array::from_fn(|l| lanes[l].0.key.path),
            p: col(&|l| lanes[l].1.p),
            p_error: col(&|l| lanes[l].1.p_error),
            ng: col(&|l| lanes[l].1.ng),
            ns: col(&|l| lanes[l].1.ns),
            above: col(&|l| above(l)),
        };
        let mirror = (0..8).filter(|&l| lanes[l].2.max_element() > 0.0).fold(0, |b, l| b | 1 << l);
        let transmit = (0..8).filter(|&l| lanes[l].3.transmits()).fold(0, |b, l| b | 1 << l);
        let eta = f32x8::from(std::array::from_fn::<f32, 8, _>(|l| {
            let m = &lanes[l].3;
            if lanes[l].1.entering { 1.0 / m.ior } else { m.ior }
        }));
        let (reflected8, cut_r) = parents.mirror8(col(&|l| lanes[l].2), mirror, cutoff);
        let (refracted8, cut_t) = parents.refraction8(col(&|l| lanes[l].3.transmission), eta, transmit, cutoff);
        for (l, (pr, sp, kr, m)) in lanes.iter().enumerate() {
            let mut reference = Record::default();
            let mut stats = TraceStats::default();
            spawn_secondaries(&scene, &prims, pr, sp, m, *kr, above(l), 0, &mut reference, &mut stats);
            let got: Vec<Spawned> =
                [lanes_of(&reflected8, RayKind::Reflection, l), lanes_of(&refracted8, RayKind::Refraction, l)]
                    .into_iter()
                    .flatten()
                    .collect();
            assert_eq!(got, reference.0, "case {case}, lane {l}: {pr:?} {sp:?} {m:?}");
            let cut_here = ((cut_r >> l) & 1) + ((cut_t >> l) & 1);
            assert_eq!(cut_here as u64, stats.cutoff_rays, "case {case}, lane {l}: cut-off rays");
            cut += cut_here;
            mirrored += (reflected8.mask >> l) & 1;
            refracted += (refracted8.mask >> l) & 1;
            let (cos_i, e) = (-pr.ray.dir.dot(sp.ns), eta.as_array()[l]);
            tir += ((refracted8.mask >> l) & 1 == 1 && 1.0 - e * e * (1.0 - cos_i * cos_i) < 0.0) as u32;
        }
    }
    println!("{mirrored} mirror rays, {refracted} refracted ({tir} totally reflected), {cut} cut off");
    assert!(mirrored > 500 && refracted > 500 && tir > 50 && cut > 200, "{mirrored} {refracted} {tir} {cut}");
}
