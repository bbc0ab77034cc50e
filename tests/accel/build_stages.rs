//! The build's stage timers: they cover the build and nothing outside it, stage by stage in
//! build order, and a stage the layout does not run takes no time.

use glam::Vec3;
use octoray::engine::ScenePrimitiveSet;
use octoray_intersect::accel::config::{LeafLayout, NodeLayout, PacketLayout};
use octoray_intersect::accel::{BuildOptions, PacketBvh, PrimitiveSet};
use std::time::Instant;

#[test]
fn build_stages_cover_the_build_in_order() {
    let mut b = crate::testutil::builder(8, 8);
    let m = b.add_material(crate::testutil::material(Vec3::ONE));
    crate::testutil::add_uv_sphere(&mut b, Vec3::ZERO, 1.0, 60, 80, m);
    let set = PrimitiveSet::<f32>::from_scene(b.scene());
    for (leaves, nodes) in [(LeafLayout::Batches, NodeLayout::Exact), (LeafLayout::Packed, NodeLayout::Quantised)] {
        let layout = PacketLayout { leaves, nodes, keep_binary: false };
        let t0 = Instant::now();
        let bvh = PacketBvh::build_layout(&set, BuildOptions::PACKET, layout);
        let elapsed = t0.elapsed().as_secs_f64();
        let s = *bvh.build_stages();
        let names: Vec<&str> = s.stages().iter().map(|x| x.0).collect();
        assert_eq!(names, ["references", "sah", "layout", "leaves", "collapse", "quantise"]);
        assert!(s.stages().iter().all(|x| x.1.is_finite() && x.1 >= 0.0), "{s:?}");
        assert!(s.total() <= elapsed, "stages {} s within the build's {elapsed} s", s.total());
        assert!(s.sah > 0.0 && s.leaves > 0.0, "{s:?}");
        assert_eq!(s.quantise == 0.0, nodes == NodeLayout::Exact, "{s:?}");
    }
}
