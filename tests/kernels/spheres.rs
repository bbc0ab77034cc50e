//! The stable ray–sphere intersection (Haines, Günther, Akenine-Möller, Ray Tracing Gems
//! ch. 7) at hard scales: a sphere of radius 1e-3 seen from 1e4 away renders round and
//! complete, a ground sphere of radius 1e6 is hit at the analytic distance (no banding), and
//! rays from inside and from the surface find the far side. Both engines, scalar and 8-wide.

use crate::testutil::builder;
use glam::Vec3;
use octoray::scene::{Camera, Lens, Material};
use octoray::{Engine, RenderOptions, render};
use octoray_intersect::accel::Coherence;
use octoray_intersect::accel::{Aggregate, Bvh, PacketBvh, PrimitiveSet};
use octoray_intersect::geometry::Hit8;
use octoray_intersect::geometry::Ray8;
use octoray_intersect::geometry::{Ray, offset_ray_origin};
use octoray_intersect::kernels::Spheres8;
use octoray_intersect::kernels::TriangleTest;
use octoray_intersect::kernels::sphere::intersect_sphere;

/// The far root of the ray against the sphere, in f64.
fn roots64(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<(f64, f64)> {
    let (o, d, c, r) = (o.as_dvec3(), d.as_dvec3(), c.as_dvec3(), r as f64);
    let a = d.dot(d);
    let f = o - c;
    let b = f.dot(d);
    let l = f - d * (b / a);
    let disc = r * r - l.dot(l);
    (disc >= 0.0).then(|| ((-b - (a * disc).sqrt()) / a, (-b + (a * disc).sqrt()) / a))
}

/// The sphere kernel, scalar and 8-wide (lane 3 of a packet), bit-equal; returns t.
fn sphere_t(ray: &Ray, c: Vec3, r: f32) -> Option<f32> {
    let scalar = intersect_sphere(ray, 0, c, r).map(|h| h.t);
    let mut rays = vec![Ray::new(Vec3::ZERO, Vec3::X); 8];
    rays[3] = *ray;
    let mut p = Ray8::from_rays(&rays);
    let mut h = Hit8::default();
    Spheres8::new(&[(0, c, r)]).intersect_packet(&mut p, &mut h);
    let packet = (h.mask.to_bitmask() & (1 << 3) != 0).then(|| h.t.as_array()[3]);
    assert_eq!(scalar.map(f32::to_bits), packet.map(f32::to_bits), "packet differs from scalar for {ray:?}");
    scalar
}

#[test]
fn tiny_sphere_from_far_away_is_round_and_complete() {
    // Radius 1e-3 at distance 1e4: the camera's field of view frames it at a radius of 20
    // pixels in a 64×64 image. Every pixel whose centre's ray passes inside the sphere by
    // more than 2% of the radius is covered, every one passing outside by 2% is not, and the
    // count matches the analytic disk area.
    let (w, h) = (64u32, 64u32);
    let center = Vec3::new(3.7, -1.2, 0.4);
    let radius = 1e-3f32;
    let eye = center + Vec3::new(0.0, 0.0, 1e4);
    let dist = (eye.as_dvec3() - center.as_dvec3()).length();
    let px_radius = 20.0;
    let half = (radius as f64 / dist) * (w as f64 / 2.0) / px_radius; // tan(vfov/2)
    let vfov = (2.0 * half.atan()).to_degrees() as f32;
    let mut b = builder(w, h);
    let m = b.add_material(Material { ambient: Vec3::ONE, diffuse: Vec3::ZERO, ..Material::default() });
    b.add_sphere(center, radius, m);
    let mut scene = b.finish();
    scene.camera =
        Camera { eye, look_at: center, up: Vec3::Y, vfov_deg: vfov, width: w, height: h, lens: Lens::PINHOLE };
    scene.background = Vec3::ZERO;
    scene.ambient = Vec3::ONE;
    let frame = scene.camera.frame();
    let angle = (radius as f64 / dist).asin();
    for engine in [Engine::Packet, Engine::Scalar] {
        let out = render(&scene, &RenderOptions { engine, threads: Some(1), ..Default::default() }, &|_| {}).unwrap();
        let mut covered = 0;
        for y in 0..h {
            for x in 0..w {
                let hit = out.image.get(x, y) != Vec3::ZERO;
                covered += hit as u32;
                let d = frame.direction(x as f32 + 0.5, y as f32 + 0.5).as_dvec3().normalize();
                let to_c = (center.as_dvec3() - eye.as_dvec3()).normalize();
                let a = d.dot(to_c).clamp(-1.0, 1.0).acos();
                if a < angle * 0.98 {
                    assert!(hit, "{engine:?}: hole at ({x}, {y})");
                } else if a > angle * 1.02 {
                    assert!(!hit, "{engine:?}: pixel ({x}, {y}) outside the disk covered");
                }
            }
        }
        let area = std::f64::consts::PI * px_radius * px_radius;
        assert!((covered as f64 - area).abs() < 0.03 * area, "{engine:?}: {covered} pixels, disk {area:.0}");
    }
}

#[test]
fn huge_ground_sphere_shows_no_banding() {
    // A ground sphere of radius 1e6 (top at y = 0) under a unit sphere, seen from (0.3, 2, 6)
    // from 3° to 60° below the horizon, through the scalar BVH, the packet BVH's single-ray
    // path and its packets. The hit points' heights against the f64 ones: one smooth offset
    // (c = |f|² − r² rounds at the scale of r² = 1e12, which moves the whole ground by about
    // 1e-3), with per-ray scatter below 5e-5 (measured: 1.8e-5 at most, 1.7e-6 rms): no banding. The unit sphere is hit at its f64 t.
    let ground = (Vec3::new(0.0, -1e6, 0.0), 1e6f32);
    let unit = (Vec3::new(0.0, 1.0, 0.0), 1.0f32);
    let prims = PrimitiveSet::from_corners(vec![ground, unit], vec![], TriangleTest::default());
    let bvh = Bvh::build(&prims);
    let pbvh = PacketBvh::build(&prims);
    let eye = Vec3::new(0.3, 2.0, 6.0);
    let mut rays = Vec::new();
    for i in 0..64 {
        for j in 0..64 {
            let down = (3.0 + 57.0 * i as f32 / 63.0).to_radians();
            let side = (-40.0 + 80.0 * j as f32 / 63.0).to_radians();
            let d = Vec3::new(side.sin() * down.cos(), -down.sin(), -side.cos() * down.cos()).normalize();
            rays.push(Ray::new(eye, d));
        }
    }
    let mut residual = Vec::new();
    for ray in &rays {
        let (g0, _) = roots64(ray.origin, ray.dir, ground.0, ground.1).expect("aimed at the ground");
        let on_unit = roots64(ray.origin, ray.dir, unit.0, unit.1).map(|r| r.0).filter(|&u| u > 0.0 && u < g0);
        let t = bvh.intersect(ray).expect("hit");
        assert_eq!(pbvh.intersect1(ray).map(|h| (h.primitive, h.t.to_bits())), Some((t.primitive, t.t.to_bits())));
        match on_unit {
            Some(u) => {
                assert_eq!(t.primitive, 1);
                assert!(((t.t as f64 - u) / u).abs() < 1e-5, "unit sphere: t {} against {u}", t.t);
            }
            None => {
                assert_eq!(t.primitive, 0);
                assert_eq!(sphere_t(ray, ground.0, ground.1).map(f32::to_bits), Some(t.t.to_bits()));
                let d = ray.dir.as_dvec3();
                residual.push(d.y * (t.t as f64 - g0));
            }
        }
    }
    for chunk in rays.chunks(8) {
        let mut p = Ray8::from_rays(chunk);
        let mut h = Hit8::default();
        pbvh.intersect8(&mut p, &mut h, Coherence::Auto);
        assert_eq!(h.mask.to_bitmask(), 0xff);
        for (lane, ray) in chunk.iter().enumerate() {
            assert_eq!(p.tmax.as_array()[lane].to_bits(), bvh.intersect(ray).unwrap().t.to_bits());
        }
    }
    let n = residual.len() as f64;
    assert!(n > 3000.0, "{n} ground rays");
    let mean = residual.iter().sum::<f64>() / n;
    let spread = residual.iter().map(|r| (r - mean).abs()).fold(0.0, f64::max);
    assert!(mean.abs() < 3e-3, "ground offset {mean}");
    assert!(spread < 5e-5, "ground height scatter {spread} around the offset {mean}: banding");
}

#[test]
fn origins_inside_and_on_the_surface_find_the_far_side() {
    let (c, r) = (Vec3::new(0.5, -0.25, 2.0), 1.5f32);
    for i in 0..400 {
        let f = i as f32;
        let n = Vec3::new((f * 0.37).sin(), (f * 0.71).cos(), (f * 0.13).sin() + 0.05).normalize();
        let d = Vec3::new((f * 1.1).cos(), (f * 0.53).sin(), (f * 0.29).cos() - 0.1).normalize();
        // Inside: the centre, halfway, and a hair below the surface.
        for depth in [0.0f32, 0.5, 1.0 - 1e-6] {
            let o = c + n * (r * depth);
            let (_, far) = roots64(o, d, c, r).unwrap();
            let t = sphere_t(&Ray::new(o, d), c, r).expect("a ray from inside always hits");
            // The hit point within 1e-5·r of the f64 one (a tiny far root, from a hair below
            // the surface, has a larger relative error but the point is still right).
            assert!((t as f64 - far).abs() < 1e-5 * r as f64, "depth {depth}: t {t} against {far}");
        }
        // On the surface, pointing in: from the point pushed just inside (as the engines start
        // refracted rays) the hit is the far side, at the chord 2r·|d·n|; from the point
        // itself the near root is the surface, within a few ulps of 0.
        let p = c + n * r;
        let inward = if d.dot(n) < 0.0 { d } else { -d };
        let chord = 2.0 * r as f64 * inward.dot(n).abs() as f64;
        // The sphere hit point's error bound, as surface.rs computes it.
        let p_error = (c.abs() + (n * r).abs()) * <f32 as octoray_intersect::geometry::Real>::gamma(6);
        let o = offset_ray_origin(p, p_error, -n);
        let (_, far) = roots64(o, inward, c, r).unwrap();
        let t = sphere_t(&Ray::new(o, inward), c, r).expect("far side");
        // Grazing chords are ill-conditioned along the ray (the origin sits a few ULPs inside):
        // t within 2e-5·r, and the point itself on the sphere.
        assert!((t as f64 - far).abs() < 2e-5 * r as f64, "t {t} against {far}");
        let q = (o + inward * t).as_dvec3();
        let off = ((q - c.as_dvec3()).length() - r as f64).abs();
        assert!(off < 1e-6 * r as f64, "far-side point {off} off the sphere");
        // The far side, not the surface the ray starts on (the pushed-in origin shortens or
        // lengthens grazing chords a little).
        assert!(far > 0.5 * chord, "far side {far} against the chord {chord}");
        if let Some(t) = sphere_t(&Ray::new(p, inward), c, r) {
            // Either the surface itself (t ≈ 0) or a point of the sphere (grazing chords are
            // ill-conditioned along the ray, so the point is checked, not t).
            let q = (p + inward * t).as_dvec3();
            let off = ((q - c.as_dvec3()).length() - r as f64).abs();
            assert!(t < 1e-5 || off < 1e-6 * r as f64, "surface origin: t {t} is {off} off the sphere");
        }
        // Pointing out from the pushed-out point: no hit.
        assert_eq!(sphere_t(&Ray::new(offset_ray_origin(p, p_error, n), -inward), c, r), None);
    }
}
