//! A million-triangle mesh: the image is the same bit for bit whatever the build's thread
//! count (the tree does not depend on it) and the packet BVH's layout, and the packet engine's
//! equals the scalar reference's. Rendered small, so the test stays quick.

use crate::testutil::{add_floor, add_uv_sphere, builder, material};
use glam::Vec3;
use octoray::scene::{Light, Material};
use octoray::{AccelLayout, Engine, RenderOptions, render};

/// A UV sphere of 1000 slices × 501 stacks (10^6 triangles, smooth-shaded) over a reflective
/// floor, with a mirror-like ball beside it, one point light; 48×36 pixels, aa 2.
fn million_triangles() -> octoray::scene::Scene {
    let mut b = builder(48, 36);
    let floor = b.add_material(Material { reflectivity: Vec3::splat(0.4), ..material(Vec3::new(0.8, 0.8, 0.7)) });
    let mesh = b.add_material(Material {
        specular: Vec3::splat(0.4),
        shininess: 20.0,
        reflectivity: Vec3::splat(0.3),
        ..material(Vec3::new(0.2, 0.6, 0.9))
    });
    add_floor(&mut b, 5.0, 0.0, floor);
    add_uv_sphere(&mut b, Vec3::new(0.2, 1.0, 0.0), 1.0, 501, 1000, mesh);
    b.add_sphere(Vec3::new(-1.6, 0.5, 0.8), 0.5, mesh);
    b.add_light(Light::Point { position: Vec3::new(4.0, 6.0, 4.0), color: Vec3::splat(0.9) });
    b.scene_mut().settings.aa = 2;
    b.finish()
}

#[test]
fn million_triangles_render_identically_for_1_and_2_build_threads_and_both_layouts() {
    let scene = million_triangles();
    assert_eq!(scene.triangles.len(), 1_000_002);
    let run = |threads, engine, layout| {
        let opts = RenderOptions { threads: Some(threads), engine, layout, ..Default::default() };
        render(&scene, &opts, &|_| {}).unwrap()
    };
    let one = run(1, Engine::Packet, AccelLayout::Fast);
    let two = run(2, Engine::Packet, AccelLayout::Fast);
    assert!(one.image == two.image, "the image built and rendered on 2 threads differs from 1 thread's");
    assert_eq!(one.stats.trace, two.stats.trace);
    assert_eq!((one.stats.bvh_nodes, one.stats.bvh_bytes), (two.stats.bvh_nodes, two.stats.bvh_bytes));
    assert!(one.stats.trace.rays.reflection > 1000, "the mesh and floor reflect: {:?}", one.stats.trace.rays);
    let scalar = run(2, Engine::Scalar, AccelLayout::Fast);
    assert!(one.image == scalar.image, "the packet engine's image differs from the scalar reference's");
    let compact = run(2, Engine::Packet, AccelLayout::Compact);
    assert!(one.image == compact.image, "the compact layout's image differs");
    assert!(compact.stats.bvh_bytes * 10 < one.stats.bvh_bytes * 7, "compact is not smaller");
}
