//! The packet engine makes the mirror and refracted rays of 8 shading points at once; each
//! lane's ray must be the one the reference's `spawn_secondaries` spawns, bit for bit (origin,
//! direction, throughput, split and key), and the lanes cut off must be the ones it cuts off:
//! for random directions, normals from either side, indices past the critical angle (total
//! internal reflection), coefficients around the cutoff, and NaN and infinite coefficients.

use crate::TraceStats;
use crate::engine::ScenePrimitiveSet;
use crate::sampling::SampleKey;
use crate::scene::Material;
use crate::shading::secondary8::{Parents8, SecondaryRays8};
use crate::shading::shade::{PathRay, RayKind, ShadeSink, spawn_secondaries};
use crate::shading::surface::SurfacePoint;
use crate::testutil::{SceneRng, builder};
use glam::Vec3;
use octoray_intersect::accel::PrimitiveSet;
use octoray_intersect::geometry::vec3x8::Vec3x8;
use octoray_intersect::geometry::{Ray, offset_ray_origin};
use octoray_intersect::simd::f32x8;

/// A spawned ray as bits: kind, origin, direction, throughput, split and key path.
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

/// Ray lane `l` of `rays`, if it is a ray.
fn lane_of(rays: &SecondaryRays8, kind: RayKind, l: usize) -> Option<Spawned> {
    let b = |v: &Vec3x8| v.lane(l).to_array().map(f32::to_bits);
    (rays.mask & (1 << l) != 0).then(|| {
        (kind, [b(&rays.origin), b(&rays.dir), b(&rays.throughput)], rays.split.as_array()[l].to_bits(), rays.path[l])
    })
}

/// A coefficient: mostly ordinary, some near the cutoff, a few NaN or infinite components.
fn coef(rng: &mut SceneRng, cutoff: f32) -> Vec3 {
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
}

/// One shading point: the ray that hit it, the point, its Kr' and its material.
type Lane = (PathRay, SurfacePoint, Vec3, Material);

fn random_lane(rng: &mut SceneRng, case: u64, cutoff: f32) -> Lane {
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
    let throughput = coef(rng, cutoff);
    let pr = PathRay { ray: Ray::new(sp.p - dir, dir), key, kind: RayKind::Camera, depth: 1, throughput, split };
    let m = Material {
        reflectivity: if rng.chance(0.7) { coef(rng, cutoff) } else { Vec3::ZERO },
        transmission: if rng.chance(0.6) { coef(rng, cutoff) } else { Vec3::ZERO },
        ior: [1.0, 1.33, 1.5, 2.4, 0.7][rng.below(5) as usize],
        ..Material::default()
    };
    let kr = m.reflectivity;
    (pr, sp, kr, m)
}

/// One vector of each lane.
fn col(f: impl Fn(usize) -> Vec3) -> Vec3x8 {
    let a: [Vec3; 8] = std::array::from_fn(f);
    let c = |k: usize| f32x8::from(a.map(|v| v[k]));
    Vec3x8 { x: c(0), y: c(1), z: c(2) }
}

fn above(lane: &Lane) -> Vec3 {
    offset_ray_origin(lane.1.p, lane.1.p_error, lane.1.ng)
}

fn parents(lanes: &[Lane]) -> Parents8 {
    Parents8 {
        dir: col(|l| lanes[l].0.ray.dir),
        throughput: col(|l| lanes[l].0.throughput),
        split: f32x8::from(std::array::from_fn::<f32, 8, _>(|l| lanes[l].0.split)),
        path: std::array::from_fn(|l| lanes[l].0.key.path),
        p: col(|l| lanes[l].1.p),
        p_error: col(|l| lanes[l].1.p_error),
        ng: col(|l| lanes[l].1.ng),
        ns: col(|l| lanes[l].1.ns),
        above: col(|l| above(&lanes[l])),
    }
}

#[test]
fn mirror_and_refracted_rays_made_8_at_once_are_the_reference_rays() {
    let scene = builder(8, 8).finish();
    let prims = PrimitiveSet::<f32>::from_scene(&scene);
    let cutoff = scene.settings.cutoff;
    let mut rng = SceneRng::new(17);
    let (mut mirrored, mut refracted, mut tir, mut cut) = (0, 0, 0, 0);
    for case in 0..400 {
        let lanes: Vec<Lane> = (0..8).map(|_| random_lane(&mut rng, case, cutoff)).collect();
        let parents = parents(&lanes);
        let mirror = (0..8).filter(|&l| lanes[l].2.max_element() > 0.0).fold(0, |b, l| b | 1 << l);
        let transmit = (0..8).filter(|&l| lanes[l].3.transmits()).fold(0, |b, l| b | 1 << l);
        let eta = f32x8::from(std::array::from_fn::<f32, 8, _>(|l| {
            let m = &lanes[l].3;
            if lanes[l].1.entering { 1.0 / m.ior } else { m.ior }
        }));
        let (reflected8, cut_r) = parents.mirror8(col(|l| lanes[l].2), mirror, cutoff);
        let (refracted8, cut_t) = parents.refraction8(col(|l| lanes[l].3.transmission), eta, transmit, cutoff);
        for (l, lane) in lanes.iter().enumerate() {
            let (pr, sp, kr, m) = lane;
            let mut reference = Record::default();
            let mut stats = TraceStats::default();
            spawn_secondaries(&scene, &prims, pr, sp, m, *kr, above(lane), 0, &mut reference, &mut stats);
            let got: Vec<Spawned> =
                [lane_of(&reflected8, RayKind::Reflection, l), lane_of(&refracted8, RayKind::Refraction, l)]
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
