//! Mirror reflection and Snell refraction of the reference tracer.

use crate::shading::secondary::{reflect, refract};
use glam::Vec3;

/// Incoming unit direction at angle `theta` from the normal +z (travelling towards −z), in a
/// plane rotated by `phi` about z.
fn incoming(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), -theta.cos())
}

fn normals() -> Vec<Vec3> {
    vec![Vec3::Z, Vec3::new(0.3, -0.5, 0.8).normalize(), Vec3::new(-0.9, 0.1, 0.2).normalize()]
}

/// Rotation taking +z to n (any one).
fn frame(n: Vec3) -> impl Fn(Vec3) -> Vec3 {
    let (u, v) = n.any_orthonormal_pair();
    move |d: Vec3| u * d.x + v * d.y + n * d.z
}

#[test]
fn reflect_gives_the_mirror_angle() {
    for n in normals() {
        let to_world = frame(n);
        for i in 0..90 {
            let theta = (i as f32).to_radians();
            for phi in [0.0f32, 1.0, 2.5, 4.0] {
                let d = to_world(incoming(theta, phi));
                let r = reflect(d, n);
                // Angle of reflection equals angle of incidence, on the other side.
                assert!((r.dot(n) - (-d.dot(n))).abs() < 1e-6, "theta {theta}");
                // Tangential part kept: r − d is along n.
                let t = (r - d).cross(n).length();
                assert!(t < 1e-6, "theta {theta}: r − d not along n ({t})");
                assert!((r.length() - 1.0).abs() < 1e-6);
                // An involution.
                assert!((reflect(r, n) - d).length() < 1e-6);
            }
        }
    }
    // The exact textbook cases.
    assert_eq!(reflect(Vec3::new(1.0, -1.0, 0.0), Vec3::Y), Vec3::new(1.0, 1.0, 0.0));
    assert_eq!(reflect(-Vec3::Z, Vec3::Z), Vec3::Z);
}

fn sin_between(a: Vec3, n: Vec3) -> f32 {
    a.cross(n).length()
}

#[test]
fn refract_obeys_snells_law_both_ways() {
    for ior in [1.33f32, 1.5] {
        for eta in [1.0 / ior, ior] {
            let critical = if eta > 1.0 { (1.0 / eta).asin() } else { std::f32::consts::FRAC_PI_2 };
            for n in normals() {
                let to_world = frame(n);
                for i in 0..=1000 {
                    let theta = (i as f32 / 1000.0) * std::f32::consts::FRAC_PI_2 * 0.999;
                    if eta > 1.0 && (theta - critical).abs() < 1e-3 {
                        continue;
                    }
                    let d = to_world(incoming(theta, 0.7));
                    match refract(d, n, eta) {
                        Some(t) => {
                            assert!(theta < critical, "eta {eta}: refraction above the critical angle at {theta}");
                            assert!((t.length() - 1.0).abs() < 1e-5);
                            // Transmitted: on the far side of the surface.
                            assert!(t.dot(n) < 0.0, "eta {eta} theta {theta}: {t} not transmitted");
                            // Snell: sin θt = eta sin θi.
                            let (si, st) = (sin_between(d, n), sin_between(t, n));
                            assert!(
                                (st - eta * si).abs() < 2e-5,
                                "eta {eta} theta {theta}: sin t {st} vs {}",
                                eta * si
                            );
                            // In the plane of incidence, bent towards the normal's side of d.
                            assert!(t.dot(d.cross(n)).abs() < 1e-5, "out of the plane of incidence");
                            let (dt, tt) = (d - n * d.dot(n), t - n * t.dot(n));
                            assert!(theta < 1e-3 || dt.dot(tt) > 0.0, "tangential part reversed");
                        }
                        None => {
                            assert!(eta > 1.0 && theta > critical, "eta {eta}: TIR at {theta} below the critical angle")
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn total_internal_reflection_starts_exactly_at_the_critical_angle() {
    for ior in [1.33f32, 1.5, 2.4] {
        let critical = (1.0 / ior).asin();
        for n in normals() {
            let to_world = frame(n);
            for delta in [1e-4f32, 1e-3, 1e-2] {
                let below = to_world(incoming(critical - delta, 0.3));
                let above = to_world(incoming(critical + delta, 0.3));
                let t = refract(below, n, ior).unwrap_or_else(|| panic!("ior {ior}: TIR {delta} below critical"));
                // Close to grazing just below the critical angle.
                assert!(t.dot(n).abs() < (2.0 * delta * ior).sqrt() * 2.0 + 1e-3, "ior {ior}: {t}");
                assert_eq!(refract(above, n, ior), None, "ior {ior}: refraction {delta} above critical");
            }
            // Entering the denser medium never reflects totally, even at grazing incidence.
            let grazing = to_world(incoming(std::f32::consts::FRAC_PI_2 - 1e-4, 0.3));
            assert!(refract(grazing, n, 1.0 / ior).is_some());
        }
    }
}

#[test]
fn refract_with_eta_one_keeps_the_direction() {
    for n in normals() {
        let to_world = frame(n);
        for i in 0..90 {
            let d = to_world(incoming((i as f32).to_radians(), 1.3));
            let t = refract(d, n, 1.0).expect("eta 1 never reflects totally");
            assert!((t - d).length() < 1e-6, "{d} became {t}");
        }
    }
    // Head-on, through any eta, goes straight on.
    for eta in [0.5f32, 1.0, 1.0 / 1.5, 1.5] {
        let t = refract(-Vec3::Z, Vec3::Z, eta).unwrap();
        assert!((t + Vec3::Z).length() < 1e-7, "eta {eta}: {t}");
    }
}
