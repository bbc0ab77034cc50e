//! `octoray render SCENE [-o OUT] [options]`.

mod args;
mod checks;
mod job;
mod overrides;
mod report;

pub use args::RenderArgs;
pub(crate) use checks::write_bytes_per_pixel;
pub(crate) use job::is_partial;

use indicatif::{ProgressBar, ProgressStyle};
use octoray::engine::{self, PacketScene, RayEstimate, RenderOptions, estimate_rays};
use octoray::film::Region;
use octoray::formats::image_out::write_image;
use octoray::formats::load_scene;
use octoray::{Error, Result};
use overrides::{apply_overrides, choose_samples};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;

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
    let threads = a.overrides.threads;
    // Loading reads textures and meshes in parallel: within --threads too.
    let mut scene = engine::with_threads(threads, || load_scene(&a.scene))??;
    for w in scene.warnings.iter().chain(&scene.what_is_missing()) {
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

    let banded = matches!(share, job::Share::Band(..));
    let pixels = match share {
        job::Share::Fixed(Some(r), _) => r.width() as u64 * r.height() as u64,
        job::Share::Fixed(None, _) => w as u64 * h as u64,
        // A band's size is known once its preview has run: the bar shows the frame's rows.
        job::Share::Band(j, ..) => (w as u64 * h as u64).div_ceil(j.n as u64),
    };
    let bar = progress_bar(&a, pixels);
    let progress = |n: u64| {
        if let Some(b) = &bar {
            b.inc(n);
        }
    };
    let opts = RenderOptions {
        threads,
        engine: a.engine.engine(),
        layout: a.accel.layout(),
        triangle_test: a.triangle_test.test(),
        tile_size: a.tile_size,
        queue_capacity: a.queue_capacity as usize,
        keep_sums: partial,
        ..Default::default()
    };
    // The rays are estimated on the render's own build, for the share it renders, before it
    // starts; past --max-rays the render is refused.
    let estimate: Mutex<Option<(RayEstimate, f64)>> = Mutex::new(None);
    let check = |built: &PacketScene, o: &RenderOptions| -> Result<()> {
        let t0 = Instant::now();
        let e = estimate_rays(built, built.scene(), o);
        a.overrides.check_rays("this render", &e)?;
        if !a.quiet {
            let line = format!("estimate: {} from {}", e.describe(), e.probes_text());
            match &bar {
                Some(b) => b.println(line),
                None => eprintln!("{line}"),
            }
        }
        *estimate.lock().unwrap_or_else(|p| p.into_inner()) = Some((e, t0.elapsed().as_secs_f64()));
        Ok(())
    };
    let (opts, out) = job::render_share(&scene, share, opts, &progress, &check)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let estimate = estimate.into_inner().unwrap_or_else(|p| p.into_inner());

    let t_write = Instant::now();
    if partial {
        job::write_part(&output, &scene, &opts, &out, job_label)?;
    } else {
        write_image(&output, &out.image)?;
    }
    let seconds = report::Seconds {
        load: load_seconds,
        estimate: estimate.as_ref().map_or(0.0, |e| e.1),
        preview: banded,
        write: t_write.elapsed().as_secs_f64(),
        total: t_start.elapsed().as_secs_f64(),
    };
    let estimate = estimate.map(|e| e.0);
    let report = report::Report {
        args: &a,
        scene: &scene,
        output: &output,
        opts: &opts,
        out: &out,
        seconds,
        estimate: estimate.as_ref(),
    };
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
