//! The Rust implementation of the Embree anchor's ray specification
//! (`examples/support/embree_spec.rs`, used by `examples/embree_anchor_rays.rs`) against values the
//! anchor publishes (`../shared/anchors/embree/README.md`: camera table, ray_hash column) and
//! prints (embree_bench's `RAYSAMPLE` lines). The scene files live in `../shared`, beside the
//! repository; without them the scene tests print a note and pass.

// The README's %.17g values, kept digit for digit.
#![allow(clippy::excessive_precision)]

#[path = "../../examples/support/embree_spec.rs"]
mod spec;

use spec::{Pcg32, SpecRay};
use std::path::PathBuf;

fn anchor_data(file: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/anchors/embree/data").join(file);
    if p.is_file() {
        Some(p)
    } else {
        eprintln!("note: {} is missing; skipping this check", p.display());
        None
    }
}

/// A RAYSAMPLE field list `ox,oy,oz,tnear,dx,dy,dz,tfar` (`%.9g`, round-trips binary32).
fn sample(s: &str) -> SpecRay {
    let v: Vec<f32> = s.split(',').map(|x| x.parse().unwrap()).collect();
    v.try_into().unwrap()
}

#[test]
fn pcg32_matches_reference_stream() {
    // pcg-c-basic's pcg32-demo, seeded pcg32_srandom_r(42, 54): its first six outputs.
    let mut rng = Pcg32::new(42, 54);
    let got: Vec<u32> = (0..6).map(|_| rng.next_u32()).collect();
    assert_eq!(got, [0xa15c02b7, 0x7b47f409, 0xba1d3330, 0x83d2f293, 0xbfa4784b, 0xcbed606e]);
}

#[test]
fn fnv1a_of_one_ray() {
    // FNV-1a 64 of 32 zero bytes, by the definition (offset basis, then xor/multiply per byte).
    let mut h: u64 = 0xcbf29ce484222325;
    for _ in 0..32 {
        h = h.wrapping_mul(0x100000001b3);
    }
    assert_eq!(spec::ray_hash(&[[0.0; 8]]), h);
    assert_ne!(spec::ray_hash(&[[0.0; 8]]), spec::ray_hash(&[[-0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]));
}

#[test]
fn primary_pixel_order_is_4x2_tiles() {
    use spec::primary_pixel;
    assert_eq!(primary_pixel(0), (0, 0));
    assert_eq!(primary_pixel(3), (3, 0));
    assert_eq!(primary_pixel(4), (0, 1));
    assert_eq!(primary_pixel(8), (4, 0));
    assert_eq!(primary_pixel(8 * 256), (0, 2));
    assert_eq!(primary_pixel(1024 * 1024 - 1), (1023, 1023));
}

#[test]
fn bunny_view_samples_and_hashes() {
    let Some(path) = anchor_data("bunny.obj") else { return };
    let sd = spec::load_scene(&path).unwrap();
    assert_eq!((sd.tris.len(), sd.verts.len()), (3674, 1839));
    let v = spec::make_view(&sd, spec::preset("bunny").unwrap());
    // README "Camera and light" (%.17g: these literals are the exact binary64 values).
    assert_eq!(v.eye, [3.9344830049318471, 8.7650949654286006, 15.797584944265047]);
    assert_eq!(v.c, [-0.0048124790191650391, 4.8257994814775884, 0.040403008460998535]);
    assert_eq!(v.light, [7.8737784888828592, 20.582981417281637, 11.858289460314035]);
    assert_eq!(format!("{:.6}", v.d), "15.757182");

    let primary = spec::gen_primary(&v);
    assert_eq!(primary.len(), 1 << 20);
    // embree_bench's RAYSAMPLE line for bunny primary.
    assert_eq!(primary[0], sample("3.93448305,8.76509476,15.7975845,0,-0.570327878,0.143656388,-0.808757663,inf"));
    assert_eq!(
        primary[primary.len() - 1],
        sample("3.93448305,8.76509476,15.7975845,0,0.163472101,-0.550512195,-0.818665504,inf")
    );
    assert_eq!(spec::ray_hash(&primary), 0x8607b3c4ad7e6f7f);

    let incoherent = spec::gen_incoherent(&sd);
    assert_eq!(incoherent[0], sample("1.2862128,4.64777231,1.75215077,0,0.038569428,0.641906381,0.765812397,inf"));
    assert_eq!(
        incoherent[incoherent.len() - 1],
        sample("4.47951937,4.38229084,-1.44106781,0,0.0906461924,0.968081653,-0.233668983,inf")
    );
    assert_eq!(spec::ray_hash(&incoherent), 0x8fcfbdc55a122a3a);
}

#[test]
fn sphereflake_view_and_hashes() {
    let Some(path) = anchor_data("sphereflake4.txt") else { return };
    let sd = spec::load_scene(&path).unwrap();
    assert!(sd.is_spheres);
    assert_eq!(sd.spheres.len(), 7381);
    let v = spec::make_view(&sd, spec::preset("sphereflake").unwrap());
    assert_eq!(v.eye, [2.0950350981427959, 1.2895805281164681, 1.8656875058817048]);
    assert_eq!(v.light, [3.8849341426457467, 2.9899846203942713, 2.104340711815432]);
    assert_eq!(spec::ray_hash(&spec::gen_primary(&v)), 0xfabff8af72711df9);
    assert_eq!(spec::ray_hash(&spec::gen_incoherent(&sd)), 0x41df7ce250716189);
}

#[test]
fn shadow_rays_follow_the_spec() {
    // One primary ray hitting at t = 2 straight down onto the origin, light on the +z axis.
    let sd = spec::SceneData {
        is_spheres: true,
        spheres: vec![[0.0, 0.0, 0.0, 1.0]],
        lo: [-1.0; 3],
        hi: [1.0; 3],
        ..Default::default()
    };
    let mut v = spec::make_view(&sd, spec::preset("sphereflake").unwrap());
    v.light = [0.0, 0.0, 10.0];
    let prim: Vec<SpecRay> = vec![[0.0, 0.0, 3.0, 0.0, 0.0, 0.0, -1.0, f32::INFINITY]; 2];
    let sh = spec::gen_shadow(&v, &prim, &[2.0, f32::INFINITY], |i| i == 0);
    let eps = 1e-4 * v.d;
    assert_eq!(sh, vec![[0.0, 0.0, 1.0, eps as f32, 0.0, 0.0, 1.0, (9.0 - eps) as f32]]);
}
