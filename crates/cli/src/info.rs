//! `octoray info SCENE`.

use octoray::AccelLayout;
use octoray::TriangleTest;
use octoray::engine::PacketGeometry;
use octoray::formats::load_scene;
use octoray::scene::{Light, Scene, TextureMode};
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// A scene value as a person wrote it: 6 significant digits, trailing zeros dropped. The
/// loader's products of f32 values (a material's `ambient × color`) carry a rounding error in
/// the last of f32's ~7 digits (0.1 × 0.9 is 0.089999996 in f32): it is not shown.
pub(crate) fn num(v: f32) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let v = v as f64;
    let exp = v.abs().log10().floor() as i32;
    if !(-4..6).contains(&exp) {
        let s = format!("{v:.5e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
        return format!("{m}e{e}");
    }
    let s = format!("{:.*}", (5 - exp).max(0) as usize, v);
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// `n` and the noun, plural unless n is 1: "1 sphere", "0 uvs", "2 triangles".
fn count(n: usize, noun: &str) -> String {
    if n == 1 { format!("1 {noun}") } else { format!("{n} {noun}s") }
}

fn v3(v: octoray::glam::Vec3) -> String {
    format!("({}, {}, {})", num(v.x), num(v.y), num(v.z))
}

/// The geometry's sizes, and (with `accel`) the packet engine's acceleration structure in each
/// layout, built here to measure it (its leaves depend on the tree).
fn print_memory(scene: &Scene, accel: bool) {
    let g = scene.geometry_sizes();
    let mb = |b: usize| b as f64 * 1e-6;
    println!(
        "geometry    {}, {}, {}, {}, {}: {:.1} MB",
        count(g.triangles, "triangle"),
        count(g.positions, "position"),
        count(g.normals, "normal"),
        count(g.uvs, "uv"),
        count(g.spheres, "sphere"),
        mb(g.bytes)
    );
    if !accel {
        return;
    }
    if let Err(e) = octoray::engine::instanced::check_instanced(scene) {
        println!("accel       not built: {e}");
        return;
    }
    for layout in [AccelLayout::Fast, AccelLayout::Compact] {
        let t0 = Instant::now();
        let geo = PacketGeometry::build(scene, TriangleTest::default(), layout.packet_layout());
        let bytes = geo.memory_bytes();
        println!(
            "accel       {:<8} {:.1} MB, {:.1} bytes a primitive (packet BVH, built in {:.2} s)",
            layout.name(),
            mb(bytes),
            bytes as f64 / scene.primitive_count() as f64,
            t0.elapsed().as_secs_f64()
        );
        if scene.is_instanced() {
            let top = geo.top_level_bytes();
            println!(
                "  levels    top {:.3} MB over {} placements, meshes {:.1} MB",
                mb(top),
                geo.placements(),
                mb(bytes - top)
            );
        }
    }
}

/// The `motion` line: the shutter and the moving primitives, when something moves.
fn print_motion(scene: &octoray::scene::Scene) {
    if scene.motion.has_moving() {
        let (m, n) = (&scene.motion, scene.settings.aa);
        println!(
            "motion      shutter [{}, {}]: {} moving primitives in {} (one per velocity); {} shutter strata a pixel, one per AA sample ({n}x{n}){}",
            num(m.shutter.open),
            num(m.shutter.close),
            m.primitive_count(),
            count(m.groups.iter().filter(|g| !g.is_empty()).count(), "group"),
            n * n,
            if !m.shutter.is_open() {
                "; the shutter has no length: no blur"
            } else if n == 1 {
                "; aa 1 sees the middle of the shutter: no blur"
            } else {
                ""
            }
        );
    }
}

/// Describes the scene at `path`; with `accel`, also builds its acceleration structure in each
/// layout and reports their memory.
pub fn run(path: &Path, accel: bool) -> octoray::Result<ExitCode> {
    let scene = load_scene(path)?;
    for w in scene.warnings.iter().chain(&scene.what_is_missing()) {
        eprintln!("warning: {}: {w}", path.display());
    }
    let c = &scene.camera;
    println!("scene       {}", path.display());
    println!("kernels     {}", kernels_line());
    println!(
        "camera      eye {} look_at {} up {} fov {}° {}x{}",
        v3(c.eye),
        v3(c.look_at),
        v3(c.up),
        num(c.vfov_deg),
        c.width,
        c.height
    );
    if c.lens.is_thin_lens() {
        let (n, n2) = (scene.settings.aa, scene.settings.aa * scene.settings.aa);
        println!(
            "lens        aperture (radius) {} focus_distance {}: {n2} lens strata a pixel, one per AA sample ({n}x{n}){}",
            num(c.lens.radius),
            num(c.lens.focus_distance),
            if n == 1 { "; aa 1 samples the lens's centre, a pinhole" } else { "" }
        );
    }
    print_motion(&scene);
    let s = &scene.settings;
    println!(
        "settings    aa {} max_depth {} cutoff {} seed {} gloss_budget {}",
        s.aa,
        s.max_depth,
        num(s.cutoff),
        s.seed,
        s.gloss_budget
    );
    let moving = scene.motion.primitive_count();
    println!(
        "primitives  {} ({}, {}{})",
        scene.primitive_count(),
        count(scene.spheres.len(), "sphere"),
        count(scene.triangles.len(), "triangle"),
        if moving > 0 { format!("; {moving} moving") } else { String::new() }
    );
    if scene.is_instanced() {
        let unique: usize = scene.prototypes.iter().map(|p| p.triangles.len()).sum();
        println!(
            "instances   {} placements of {} shared meshes: {} unique triangles ({} own, {} shared), {} once placed",
            scene.instances.len(),
            scene.prototypes.len(),
            scene.triangles.len() + unique,
            scene.triangles.len(),
            unique,
            scene.instanced_triangle_count()
        );
    }
    let (lo, hi) = scene.bounds();
    if scene.primitive_count() > 0 {
        println!("bounds      {} .. {}", v3(lo), v3(hi));
        print_memory(&scene, accel);
    }
    println!("lights      {}", scene.lights.len());
    for l in &scene.lights {
        match l {
            Light::Point { position, color } => println!("  point   at {} colour {}", v3(*position), v3(*color)),
            Light::Sphere { center, radius, color, samples } => println!(
                "  sphere  at {} radius {} colour {} samples {samples}x{samples} ({} shadow rays)",
                v3(*center),
                num(*radius),
                v3(*color),
                l.grid_n() * l.grid_n()
            ),
        }
    }
    let used = scene.used_materials();
    println!("materials   {}", scene.materials.len());
    for (m, used) in scene.materials.iter().zip(used) {
        let mut parts = vec![format!("ka {} kd {}", v3(m.ambient), v3(m.diffuse))];
        if m.specular.max_element() > 0.0 {
            parts.push(format!("ks {} n {}", v3(m.specular), num(m.shininess)));
        }
        if m.reflects() {
            parts.push(format!("kr {}", v3(m.reflectivity)));
        }
        if m.is_glossy() {
            parts.push(format!("gloss {}x{} radius {}", m.gloss.samples, m.gloss.samples, num(m.gloss.radius)));
        }
        if m.transmits() {
            parts.push(format!("kt {} ior {}", v3(m.transmission), num(m.ior)));
        }
        if m.is_translucent() {
            let t = &m.translucency;
            parts.push(format!("translucency {}x{} radius {}", t.samples, t.samples, num(t.radius)));
        }
        if let Some(t) = m.texture {
            let t = &scene.textures[t as usize];
            let mode = match t.mode {
                TextureMode::Modulate => "modulate".to_string(),
                TextureMode::Blend(c) => format!("blend {}", v3(c)),
            };
            parts.push(format!("texture {} {}x{} {mode}", t.name, t.width, t.height));
        }
        let unused = if used { "" } else { " (unused)" };
        println!("  {:<10} {}{unused}", m.name, parts.join(", "));
    }
    let fx = scene.effects().names();
    println!("effects     {}", if fx.is_empty() { "none".into() } else { fx.join(" ") });
    Ok(ExitCode::SUCCESS)
}

/// The instruction set the kernels run with on this machine, and what the CPU offers beyond it.
fn kernels_line() -> String {
    use octoray_intersect::simd::isa::{self, Isa};
    match (isa::in_use(), isa::detected()) {
        (None, _) => isa::unsupported().unwrap_or_default(),
        (Some(Isa::Avx512), _) => "avx512 (one-ray traversal; the other kernels avx2)".to_string(),
        (Some(k), Isa::Avx512) => format!("{} (this CPU also has avx512; {} lowers it)", k.name(), isa::ISA_VAR),
        (Some(k), _) => k.name().to_string(),
    }
}
