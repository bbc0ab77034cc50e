//! Memory accounting: what `PacketBvh::memory_bytes` reports is what its allocations hold. The
//! test binary's allocator counts, per thread, the bytes allocated and freed; a build on a
//! 1-thread pool allocates on that pool's thread only, and what it still holds when the build
//! returns is the structure.

use glam::Vec3;
use octoray::engine::{ScenePrimitiveSet, ScenePrimitives};
use octoray_intersect::accel::config::{LeafLayout, NodeLayout, PacketLayout};
use octoray_intersect::accel::{BuildOptions, PacketBvh, PrimitiveSet};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Bytes this thread has allocated minus the bytes it has freed.
    static LIVE: Cell<isize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to the system allocator unchanged; the counter is a
// const-initialised thread-local Cell, which neither allocates nor panics.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.with(|c| c.set(c.get() + layout.size() as isize));
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.with(|c| c.set(c.get() - layout.size() as isize));
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LIVE.with(|c| c.set(c.get() + new_size as isize - layout.size() as isize));
        // SAFETY: the caller's contract, passed on.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// The bytes a build leaves allocated, and the structure.
fn built(f: impl FnOnce() -> PacketBvh + Send) -> (isize, PacketBvh) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        let before = LIVE.with(Cell::get);
        let bvh = f();
        (LIVE.with(Cell::get) - before, bvh)
    })
}

#[test]
fn memory_bytes_is_what_the_structure_holds() {
    let mut b = crate::testutil::builder(8, 8);
    let m = b.add_material(crate::testutil::material(Vec3::ONE));
    crate::testutil::add_uv_sphere(&mut b, Vec3::ZERO, 1.0, 90, 120, m);
    let mut rng = crate::testutil::SceneRng::new(9);
    for _ in 0..500 {
        b.add_sphere(rng.vec3(-1.0, 1.0).normalize_or_zero() * 1.01, 0.01, m);
    }
    let scene = b.scene();
    let copy = PrimitiveSet::<f32>::from_scene(scene);
    let in_place = ScenePrimitives::new(scene, copy.triangle_test);
    let mut checked = 0;
    for leaves in [LeafLayout::Batches, LeafLayout::Packed] {
        for (nodes, keep_binary) in [(NodeLayout::Exact, false), (NodeLayout::Quantised, true)] {
            let layout = PacketLayout { leaves, nodes, keep_binary };
            let (held, bvh) = built(|| PacketBvh::build_layout(&in_place, BuildOptions::PACKET, layout));
            assert_eq!(held, bvh.memory_bytes() as isize, "{layout:?}");
            let (held, bvh) = built(|| PacketBvh::build_layout(&copy, BuildOptions::PACKET, layout));
            assert_eq!(held, bvh.memory_bytes() as isize, "{layout:?}, from the copy");
            assert!(!bvh.leaves().mixed.is_empty() && bvh.bvh8().node_count() > 100);
            checked += 1;
        }
    }
    assert_eq!(checked, 4);
}
