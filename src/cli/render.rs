//! `octoray render SCENE [-o OUT] [options]`.

use indicatif::{ProgressBar, ProgressStyle};
use octoray::formats::image_out::{ImageFormat, write_image};
use octoray::formats::load_scene;
use octoray::geometry::TriangleTest;
use octoray::render::{self, Engine, Region, RenderOptions, StageTimes};
use octoray::sampling::SamplePattern;
use octoray::scene::{Light, Scene};
use octoray::{Error, Result};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scene file: .toml (octoray's format) or .nff (Eric Haines' NFF).
    scene: PathBuf,
    /// Output image: .png (8-bit), .pfm or .exr (linear float). Default: the scene's name, .png.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Anti-aliasing: N×N jittered samples per pixel (1 to 64).
    #[arg(long)]
    aa: Option<u32>,
    /// N×N samples for every sphere light (1 to 64).
    #[arg(long)]
    light_samples: Option<u32>,
    /// N×N rays for every glossy material (1 to 64).
    #[arg(long)]
    gloss_samples: Option<u32>,
    /// Longest ray path (1 = camera rays only).
    #[arg(long)]
    max_depth: Option<u32>,
    #[arg(long)]
    width: Option<u32>,
    #[arg(long)]
    height: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Seed of every random number (the image is a pure function of it).
    #[arg(long)]
    seed: Option<u64>,
    /// Render only the pixels x0 <= x < x1, y0 <= y < y1: exactly that crop of the full image.
    #[arg(long, value_name = "x0,y0,x1,y1")]
    region: Option<String>,
    /// Tile edge in pixels: the unit of work per thread (the image does not depend on it).
    #[arg(long, default_value_t = RenderOptions::default().tile_size, value_parser = clap::value_parser!(u32).range(1..=4096))]
    tile_size: u32,
    /// Packet engine: rays per stage queue before it is traced (at least 8; the image does not
    /// depend on it, the arena per worker grows with it).
    #[arg(long, default_value_t = RenderOptions::default().queue_capacity as u32, value_parser = clap::value_parser!(u32).range(8..=1_048_576))]
    queue_capacity: u32,
    /// Write a JSON summary: rays per kind, time per phase, Mrays/s, non-finite samples, effects.
    #[arg(long, value_name = "FILE.json")]
    stats: Option<PathBuf>,
    /// Engine: `packet` (SIMD packets and wavefront stages, the default), `scalar` (the
    /// reference, one ray at a time) or `scalar64` (the reference in double precision).
    #[arg(long, value_enum, default_value_t = EngineArg::Packet)]
    engine: EngineArg,
    /// Sampling pattern of pixels, sphere lights and gloss: `jittered` (the default), `uniform`
    /// (independent random points) or `regular` (cell centres), for experiments.
    #[arg(long, value_enum)]
    pub(crate) pattern: Option<PatternArg>,
    /// Pick the smallest sample counts (AA, light, gloss) whose low-resolution preview reaches
    /// this PSNR in dB against a high-sample preview reference, report them, render with them.
    #[arg(long, value_name = "DB", conflicts_with_all = ["aa", "light_samples", "gloss_samples"])]
    target_psnr: Option<f64>,
    /// Width of the --target-psnr preview (same framing).
    #[arg(long, default_value_t = 160, requires = "target_psnr")]
    preview_width: u32,
    /// N of every effect in the --target-psnr preview reference.
    #[arg(long, default_value_t = 8, requires = "target_psnr")]
    preview_reference: u32,
    /// Count secondary rays that hit their own surface (self-intersection; reported in the
    /// summary and `--stats`; costs one primitive test per secondary ray).
    #[arg(long)]
    self_hits: bool,
    /// Ray–triangle test of both engines: `watertight` (Woop–Benthin–Wald: no ray slips
    /// between triangles that share an edge or vertex; the default) or `moeller`
    /// (Möller–Trumbore, slightly faster, can leak at shared edges and vertices).
    #[arg(long, value_enum, default_value_t = TriangleTestArg::Watertight)]
    triangle_test: TriangleTestArg,
    /// Also render with the scalar reference and report how the two images differ (for
    /// `scalar` the other is `packet`; for `scalar64` it is the f32 `scalar`).
    #[arg(long)]
    check_reference: bool,
    /// No progress bar and no summary.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum PatternArg {
    Jittered,
    Uniform,
    Regular,
}

impl PatternArg {
    pub(crate) fn pattern(self) -> SamplePattern {
        match self {
            PatternArg::Jittered => SamplePattern::Jittered,
            PatternArg::Uniform => SamplePattern::Uniform,
            PatternArg::Regular => SamplePattern::Regular,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TriangleTestArg {
    Moeller,
    Watertight,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum EngineArg {
    Packet,
    Scalar,
    Scalar64,
}

fn check_range(name: &str, v: u32, lo: u32, hi: u32) -> Result<u32> {
    if v < lo || v > hi {
        return Err(Error::msg(format!("--{name} {v}: expected a whole number from {lo} to {hi}")));
    }
    Ok(v)
}

/// Applies the command-line overrides to a loaded scene.
fn apply_overrides(scene: &mut Scene, a: &RenderArgs) -> Result<()> {
    if let Some(n) = a.aa {
        scene.settings.aa = check_range("aa", n, 1, 64)?;
    }
    if let Some(n) = a.light_samples {
        let n = check_range("light-samples", n, 1, 64)?;
        for l in &mut scene.lights {
            if let Light::Sphere { samples, .. } = l {
                *samples = n;
            }
        }
    }
    if let Some(n) = a.gloss_samples {
        let n = check_range("gloss-samples", n, 1, 64)?;
        for m in &mut scene.materials {
            m.gloss.samples = n;
        }
    }
    if let Some(d) = a.max_depth {
        scene.settings.max_depth = check_range("max-depth", d, 1, 64)?;
    }
    if let Some(w) = a.width {
        scene.camera.width = check_range("width", w, 1, 32768)?;
    }
    if let Some(h) = a.height {
        scene.camera.height = check_range("height", h, 1, 32768)?;
    }
    if let Some(s) = a.seed {
        scene.settings.seed = s;
    }
    if let Some(p) = a.pattern {
        scene.settings.pattern = p.pattern();
    }
    scene.settings.count_self_hits = a.self_hits;
    Ok(())
}

pub fn run(a: RenderArgs) -> Result<ExitCode> {
    let t_start = Instant::now();
    let output = a.output.clone().unwrap_or_else(|| {
        PathBuf::from(a.scene.file_stem().map(|s| s.to_os_string()).unwrap_or_else(|| "out".into()))
            .with_extension("png")
    });
    // Fail on a bad output name before spending time on the render.
    ImageFormat::from_path(&output)?;
    if let Some(s) = &a.stats
        && s.extension().and_then(|e| e.to_str()) != Some("json")
    {
        return Err(Error::file(s, "--stats expects a .json file name"));
    }
    if a.threads == Some(0) {
        return Err(Error::msg("--threads 0: expected at least 1"));
    }
    // Loading reads textures and meshes in parallel: within --threads too.
    let mut scene = render::with_threads(a.threads, || load_scene(&a.scene))??;
    for w in &scene.warnings {
        eprintln!("warning: {}: {w}", a.scene.display());
    }
    apply_overrides(&mut scene, &a)?;
    let choice = match a.target_psnr {
        Some(p) => {
            check_range("preview-width", a.preview_width, 1, 32768)?;
            check_range("preview-reference", a.preview_reference, 1, 64)?;
            let c = octoray::sweep::choose_samples(&scene, p, a.preview_width, a.preview_reference, a.threads)?;
            let picked: Vec<String> = c.settings.iter().map(|(n, v)| format!("{n} {v}")).collect();
            let verdict = if c.reached { "reaches" } else { "does not reach (at the reference's counts)" };
            eprintln!(
                "target PSNR {p} dB: {} (a {}x{} preview {verdict} it: {:.2} dB against a {}x{} reference, {} preview renders)",
                picked.join(", "),
                c.preview_width,
                c.preview_height,
                c.psnr,
                a.preview_reference,
                a.preview_reference,
                c.preview_renders
            );
            c.apply(&mut scene);
            Some(c)
        }
        None => None,
    };
    let (w, h) = (scene.camera.width, scene.camera.height);
    let region = a.region.as_deref().map(|r| Region::parse(r, w, h)).transpose()?;
    let load_seconds = t_start.elapsed().as_secs_f64();

    let pixels = region.map_or(w as u64 * h as u64, |r| r.width() as u64 * r.height() as u64);
    let bar = if !a.quiet && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(pixels);
        b.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% {eta} left")
                .expect("valid template"),
        );
        Some(b)
    } else {
        None
    };
    let progress = |n: u64| {
        if let Some(b) = &bar {
            b.inc(n);
        }
    };
    let engine = match a.engine {
        EngineArg::Packet => Engine::Packet,
        EngineArg::Scalar => Engine::Scalar,
        EngineArg::Scalar64 => Engine::Scalar64,
    };
    let triangle_test = match a.triangle_test {
        TriangleTestArg::Moeller => TriangleTest::Moeller,
        TriangleTestArg::Watertight => TriangleTest::Watertight,
    };
    let opts = RenderOptions {
        threads: a.threads,
        region,
        engine,
        triangle_test,
        tile_size: a.tile_size,
        queue_capacity: a.queue_capacity as usize,
        ..Default::default()
    };
    let out = render::render(&scene, &opts, &progress)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }

    let t_write = Instant::now();
    write_image(&output, &out.image)?;
    let write_seconds = t_write.elapsed().as_secs_f64();
    let total_seconds = t_start.elapsed().as_secs_f64();
    let st = &out.stats;
    let r = &st.trace.rays;
    if let Some(path) = &a.stats {
        let json = serde_json::json!({
            "scene": a.scene.display().to_string(),
            "output": output.display().to_string(),
            "engine": engine.name(),
            "triangle_test": triangle_test.name(),
            "width": w,
            "height": h,
            "region": region.map(|r| [r.x0, r.y0, r.x1, r.y1]),
            "threads": a.threads.unwrap_or_else(rayon::current_num_threads),
            "settings": {
                "aa": scene.settings.aa,
                "max_depth": scene.settings.max_depth,
                "cutoff": scene.settings.cutoff,
                "seed": scene.settings.seed,
                "pattern": scene.settings.pattern.name(),
            },
            "rays": {
                "camera": r.camera, "shadow": r.shadow, "reflection": r.reflection,
                "gloss": r.gloss, "refraction": r.refraction, "total": r.total(),
            },
            "camera_hits": st.trace.camera_hits,
            "cutoff_rays": st.trace.cutoff_rays,
            "nonfinite_samples": st.trace.nonfinite_samples,
            "self_hits": scene.settings.count_self_hits.then_some(st.trace.self_hits),
            "seconds": {
                "load": load_seconds, "build": st.build_seconds, "render": st.render_seconds,
                "write": write_seconds, "total": total_seconds,
            },
            "stage_seconds": stage_json(&st.stages),
            "mrays_per_second": st.mrays_per_second(),
            "bvh": { "nodes": st.bvh_nodes, "bytes": st.bvh_bytes },
            "queues": {
                "peak_rays": st.queues.peak_queue_rays,
                "arena_bytes": st.queues.arena_bytes,
                "ray_queues": st.queues.ray_queues,
            },
            "primitives": { "spheres": scene.spheres.len(), "triangles": scene.triangles.len() },
            "effects": scene.effects().names(),
            "target_psnr": choice.as_ref().map(|c| serde_json::json!({
                "target_db": a.target_psnr,
                "settings": c.settings.iter().map(|(n, v)| (n.to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
                "preview_psnr_db": c.psnr,
                "reached": c.reached,
                "preview": [c.preview_width, c.preview_height],
            })),
        });
        write_json(path, &json)?;
    }
    if !a.quiet {
        eprintln!(
            "{}: {}x{} in {:.3} s (load {:.3}, build {:.3}, render {:.3}, write {:.3})",
            output.display(),
            out.image.width,
            out.image.height,
            total_seconds,
            load_seconds,
            st.build_seconds,
            st.render_seconds,
            write_seconds
        );
        eprintln!(
            "rays: {} camera, {} shadow, {} reflection, {} gloss, {} refraction; {:.2} Mrays/s",
            r.camera,
            r.shadow,
            r.reflection,
            r.gloss,
            r.refraction,
            st.mrays_per_second()
        );
        if let Some(line) = stage_summary(&st.stages) {
            eprintln!("{line}");
        }
        if st.trace.nonfinite_samples > 0 {
            eprintln!("warning: {} non-finite samples were dropped", st.trace.nonfinite_samples);
        }
        if st.trace.self_hits > 0 {
            eprintln!("warning: {} secondary rays hit their own surface (self-intersection)", st.trace.self_hits);
        }
    }
    if a.check_reference {
        let reference = if engine == Engine::Scalar { Engine::Packet } else { Engine::Scalar };
        let other = render::render(&scene, &RenderOptions { engine: reference, ..opts }, &|_| {})?;
        let d = render::diff::compare(&out.image, &other.image);
        let q = render::diff::compare_8bit(&out.image, &other.image);
        println!("{} vs {}:", engine.name(), reference.name());
        println!(
            "  identical pixels (8-bit)  {:.4}% ({} of {} differ)",
            100.0 * (1.0 - q.differing_pixels as f64 / q.pixels.max(1) as f64),
            q.differing_pixels,
            q.pixels
        );
        println!("  max channel difference    {:.0}/255 (8-bit), {:.3e} (float)", q.max_abs * 255.0, d.max_abs);
        println!("  float pixels differing    {}", d.differing_pixels);
        println!("  RMSE                      {:.3e}", d.rmse);
        println!(
            "  pixels off by > 1/255     {:.4}% ({})",
            100.0 * d.pixels_over_1_255 as f64 / d.pixels.max(1) as f64,
            d.pixels_over_1_255
        );
        if d.psnr.is_finite() {
            println!("  PSNR                      {:.2} dB", d.psnr);
        } else {
            println!("  PSNR                      inf (identical)");
        }
        println!(
            "  render time               {:.3} s vs {:.3} s ({:.2}x)",
            st.render_seconds,
            other.stats.render_seconds,
            other.stats.render_seconds / st.render_seconds.max(1e-9)
        );
        println!("  rays                      {} vs {}", r.total(), other.stats.trace.rays.total());
    }
    Ok(ExitCode::SUCCESS)
}

/// Writes JSON atomically, like images.
fn write_json(path: &Path, v: &serde_json::Value) -> Result<()> {
    octoray::formats::write_atomically(path, |w| serde_json::to_writer_pretty(w, v).map_err(std::io::Error::other))
}

/// Seconds per stage as JSON, summed over workers (all 0 for the scalar engine).
pub(crate) fn stage_json(t: &StageTimes) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (name, v) in StageTimes::NAMES.iter().zip(t.as_array()) {
        m.insert((*name).to_string(), v.into());
    }
    m.insert("total".into(), t.total().into());
    serde_json::Value::Object(m)
}

/// "stages (worker-seconds): camera 0.01 (1%), ..." or None when the engine has no stages.
pub(crate) fn stage_summary(t: &StageTimes) -> Option<String> {
    let total = t.total();
    if total <= 0.0 {
        return None;
    }
    let parts: Vec<String> = StageTimes::NAMES
        .iter()
        .zip(t.as_array())
        .map(|(n, v)| format!("{} {:.3} ({:.0}%)", n.replace('_', " "), v, 100.0 * v / total))
        .collect();
    Some(format!("stages (worker-seconds): {}", parts.join(", ")))
}
