//! The packet engine's light samples against the reference's: the disk lights' samples of 8
//! shading points as one stream, 8 samples at a time, and a point light's for 8 shading points
//! at a time, together make the reference's shadow rays and contributions, bit for bit,
//! whatever the lights (point, disk, one-sample, black, mixed), patterns, normals and colours,
//! including samples that are dropped (behind the normal, under the surface) and non-finite
//! contributions.

use crate::TraceStats;
use crate::engine::ScenePrimitiveSet;
use crate::sampling::light::has_disk;
use crate::sampling::{SampleKey, SamplePattern};
use crate::scene::{Light, Scene};
use crate::shading::direct_lighting::DirectLighting;
use crate::shading::direct_lighting8::{Receivers8, ShadowRays8, disk_lights8, point_lights8};
use crate::shading::shade::{PathRay, ShadeSink};
use crate::testutil::{SceneRng, builder};
use glam::Vec3;
use octoray_intersect::accel::PrimitiveSet;
use octoray_intersect::geometry::Ray;
use octoray_intersect::geometry::vec3x8::{Vec3x8, lane_mask};
use octoray_intersect::simd::f32x8;

/// Shadow rays as bits: origin, direction, tmax, contribution.
#[derive(Default)]
struct Record(Vec<[u32; 10]>);

impl ShadeSink for Record {
    fn add(&mut self, _: Vec3) {}
    fn shadow(&mut self, r: Ray, c: Vec3) {
        assert_eq!(r.tmin, 0.0);
        let [o, d, c] = [r.origin, r.dir, c].map(|v| v.to_array().map(f32::to_bits));
        self.0.push([o[0], o[1], o[2], d[0], d[1], d[2], r.tmax.to_bits(), c[0], c[1], c[2]]);
    }
    fn spawn(&mut self, _: PathRay) {}
}

impl Record {
    /// Ray lane `i` of `rays`, if it is a ray.
    fn lane(&mut self, rays: &ShadowRays8, i: usize) {
        if rays.mask & (1 << i) != 0 {
            let r = Ray::segment(rays.origin.lane(i), rays.dir.lane(i), rays.dist.as_array()[i]);
            self.shadow(r, rays.contribution.lane(i));
        }
    }
}

/// One to four random lights (some point, some black, some of radius 0), with pattern `case`.
fn random_lights(rng: &mut SceneRng, case: usize) -> Scene {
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
    b.finish()
}

/// 8 random shading points, one per lane (some with a huge path weight).
fn random_points(rng: &mut SceneRng, case: usize) -> [DirectLighting; 8] {
    std::array::from_fn(|_| {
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
    })
}

/// One vector of each point, lane by lane.
fn v8(points: &[DirectLighting; 8], f: impl Fn(&DirectLighting) -> Vec3) -> Vec3x8 {
    let a: [Vec3; 8] = std::array::from_fn(|i| f(&points[i]));
    let c = |k: usize| f32x8::from(a.map(|v| v[k]));
    Vec3x8 { x: c(0), y: c(1), z: c(2) }
}

fn receivers(points: &[DirectLighting; 8]) -> Receivers8 {
    Receivers8 {
        origin: v8(points, |p| p.origin),
        ns: v8(points, |p| p.ns),
        ng: v8(points, |p| p.ng),
        view: v8(points, |p| p.view),
        diffuse: v8(points, |p| p.diffuse),
        specular: v8(points, |p| p.specular),
        has_specular: lane_mask((0..8).filter(|&i| points[i].has_specular).map(|i| 1 << i).sum()),
        shininess: points.map(|p| p.shininess),
    }
}

#[test]
fn light_samples_made_8_at_once_are_the_reference_samples() {
    let mut rng = SceneRng::new(7);
    let (mut samples, mut point_samples) = (0, 0);
    for case in 0..200 {
        let scene = random_lights(&mut rng, case);
        let prims = PrimitiveSet::<f32>::from_scene(&scene);
        let points = random_points(&mut rng, case);
        let lanes = rng.below(256);
        let rx = receivers(&points);
        let (mut st_ref, mut st8) = (TraceStats::default(), TraceStats::default());
        let mut packed: [Record; 8] = Default::default();
        point_lights8(&scene, &rx, v8(&points, |p| p.w), lanes, &mut st8, |li, rays| {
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
        let (p, w) = (v8(&points, |p| p.p), v8(&points, |p| p.w));
        octoray_intersect::simd::isa::require();
        // SAFETY: `isa::require` returned: the CPU has what the kernels are compiled for.
        unsafe {
            disk_lights8(&scene, &rx, p, w, key, lanes, &mut st8, |li, rays, of| {
                assert!(li < scene.lights.len() && has_disk(&scene.lights[li]), "disk light {li}");
                for (l, &i) in of.iter().enumerate() {
                    if rays.mask & (1 << l) != 0 {
                        assert!(lanes & (1 << i) != 0, "a ray of a point not asked for");
                        packed[i as usize].lane(rays, l);
                    }
                }
            })
        };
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
