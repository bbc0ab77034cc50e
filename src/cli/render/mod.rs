//! `octoray render SCENE [-o OUT] [options]`.

mod checks;
mod job;
mod overrides;
mod report;

pub(crate) use job::is_partial;

use crate::engine::{self, AccelLayout, Engine, RenderOptions};
use crate::film::Region;
use crate::formats::image_out::write_image;
use crate::formats::load_scene;
use crate::kernels::TriangleTest;
use crate::sampling::SamplePattern;
use crate::{Error, Result};
use indicatif::{ProgressBar, ProgressStyle};
pub(crate) use overrides::check_threads;
use overrides::{apply_overrides, choose_samples};
use std::io::IsTerminal;
use std::path::PathBuf;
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
    /// Worker threads (default: all cores; 1 to 1024).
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
    /// Packet engine: the layout of its acceleration structure, `fast` (leaves of ready SoA
    /// batches, exact 8-wide nodes) or `compact` (leaves storing shared corners once, child
    /// boxes quantised to bytes: less memory, somewhat slower tracing). Same image either way.
    #[arg(long, value_enum, default_value_t = AccelArg::Fast)]
    accel: AccelArg,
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
    /// Render job K (0-based, as SLURM_ARRAY_TASK_ID) of N into a partial file (-o FILE.partial)
    /// for `octoray merge`: a band of rows of about equal cost, or with --split samples a range
    /// of the AA grid's samples.
    #[arg(long, value_name = "K/N")]
    job: Option<String>,
    /// How --job splits the frame: `rows` (bands of whole tiles, the default) or `samples`
    /// (contiguous ranges of the AA grid's samples, for frames whose cost is one object).
    #[arg(long, value_enum)]
    split: Option<job::SplitArg>,
    /// Render only the AA samples A <= s < B of the aa×aa grid (each weighted 1/aa² as in the
    /// whole render) into a partial file: parts of ranges that together make 0..aa² merge into
    /// the whole render.
    #[arg(long, value_name = "A..B")]
    samples: Option<String>,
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
enum AccelArg {
    Fast,
    Compact,
}

impl AccelArg {
    fn layout(self) -> AccelLayout {
        match self {
            AccelArg::Fast => AccelLayout::Fast,
            AccelArg::Compact => AccelLayout::Compact,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum EngineArg {
    Packet,
    Scalar,
    Scalar64,
}

impl EngineArg {
    fn engine(self) -> Engine {
        match self {
            EngineArg::Packet => Engine::Packet,
            EngineArg::Scalar => Engine::Scalar,
            EngineArg::Scalar64 => Engine::Scalar64,
        }
    }
}

impl TriangleTestArg {
    fn test(self) -> TriangleTest {
        match self {
            TriangleTestArg::Moeller => TriangleTest::Moeller,
            TriangleTestArg::Watertight => TriangleTest::Watertight,
        }
    }
}

pub fn run(a: RenderArgs) -> Result<ExitCode> {
    let t_start = Instant::now();
    let output = a.output.clone().unwrap_or_else(|| {
        PathBuf::from(a.scene.file_stem().map(|s| s.to_os_string()).unwrap_or_else(|| "out".into()))
            .with_extension("png")
    });
    // Fail on a bad output name or job before spending time on the render.
    let (job, partial) = job::check_args(&a, &output)?;
    if let Some(s) = &a.stats
        && s.extension().and_then(|e| e.to_str()) != Some("json")
    {
        return Err(Error::file(s, "--stats expects a .json file name"));
    }
    check_threads(a.threads)?;
    // Loading reads textures and meshes in parallel: within --threads too.
    let mut scene = engine::with_threads(a.threads, || load_scene(&a.scene))??;
    for w in &scene.warnings {
        eprintln!("warning: {}: {w}", a.scene.display());
    }
    apply_overrides(&mut scene, &a)?;
    let choice = match a.target_psnr {
        Some(p) => Some(choose_samples(&mut scene, &a, p)?),
        None => None,
    };
    let (w, h) = (scene.camera.width, scene.camera.height);
    let region = a.region.as_deref().map(|r| parse_region(r, w, h)).transpose()?;
    checks::before_render(&a, &scene, &output, region)?;
    let (share, job_label) = job::share(&a, &scene, job, region)?;
    let load_seconds = t_start.elapsed().as_secs_f64();

    let pixels = match share {
        job::Share::Fixed(Some(r), _) => r.width() as u64 * r.height() as u64,
        job::Share::Fixed(None, _) => w as u64 * h as u64,
        // A band's size is known once its preview has run: the bar shows the frame's rows.
        job::Share::Band(j, _) => (w as u64 * h as u64).div_ceil(j.n as u64),
    };
    let bar = progress_bar(&a, pixels);
    let progress = |n: u64| {
        if let Some(b) = &bar {
            b.inc(n);
        }
    };
    let opts = RenderOptions {
        threads: a.threads,
        engine: a.engine.engine(),
        layout: a.accel.layout(),
        triangle_test: a.triangle_test.test(),
        tile_size: a.tile_size,
        queue_capacity: a.queue_capacity as usize,
        keep_sums: partial,
        ..Default::default()
    };
    let (opts, out) = job::render_share(&scene, share, opts, &progress)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }

    let t_write = Instant::now();
    if partial {
        job::write_part(&output, &scene, &opts, &out, job_label)?;
    } else {
        write_image(&output, &out.image)?;
    }
    let seconds = report::Seconds {
        load: load_seconds,
        write: t_write.elapsed().as_secs_f64(),
        total: t_start.elapsed().as_secs_f64(),
    };
    let report = report::Report { args: &a, scene: &scene, output: &output, opts: &opts, out: &out, seconds };
    if let Some(path) = &a.stats {
        report::write_json(path, &report.json(choice.as_ref()))?;
    }
    if !a.quiet {
        report.print_summary();
    }
    if a.check_reference {
        report.check_reference()?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A progress bar of `pixels` on a terminal (none with --quiet or when stderr is not one).
fn progress_bar(a: &RenderArgs, pixels: u64) -> Option<ProgressBar> {
    if a.quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = ProgressBar::new(pixels);
    b.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% {eta} left")
            .expect("valid template"),
    );
    Some(b)
}

/// Parses `--region x0,y0,x1,y1` and checks it lies inside a `width`×`height` image.
pub(crate) fn parse_region(s: &str, width: u32, height: u32) -> Result<Region> {
    let v: Vec<&str> = s.split(',').map(str::trim).collect();
    let nums: Option<Vec<u32>> = v.iter().map(|x| x.parse().ok()).collect();
    let bad = || {
        Error::msg(format!(
            "--region `{s}`: expected x0,y0,x1,y1 (four whole numbers, x0 < x1 <= {width}, y0 < y1 <= {height})"
        ))
    };
    match nums.as_deref() {
        Some(&[x0, y0, x1, y1]) if x0 < x1 && y0 < y1 && x1 <= width && y1 <= height => Ok(Region { x0, y0, x1, y1 }),
        _ => Err(bad()),
    }
}
