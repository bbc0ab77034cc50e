//! `octoray sweep SCENE --vary aa|light|gloss|lens|transmission|time --values 1,2,3,4,6,8
//! [--reference N] [-o DIR]`: accuracy against time for one effect's sample count (see
//! `octoray::sweep`).

use super::args::whole_u32;
use super::overrides::Overrides;
use octoray::SamplePattern;
use octoray::formats::image_out::write_image;
use octoray::formats::load_scene;
use octoray::sweep::{self, SweepConfig, Vary, slope_text};
use octoray::{Error, Result};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// Scene file: .toml (octoray's format) or .nff (Eric Haines' NFF).
    scene: PathBuf,
    /// The effect whose N×N sample count varies: `aa` (pixels), `light` (every sphere light),
    /// `gloss` (every glossy material), `lens` (the lens: the pixels' samples, each its own lens
    /// stratum, measured over the defocused pixels), `transmission` (every translucent
    /// material) or `time` (the shutter: the pixels' samples, each its own shutter stratum,
    /// measured over the pixels motion changes) [required].
    // The help text's "[required]" is clap's convention, not a link.
    #[allow(rustdoc::broken_intra_doc_links)]
    #[arg(long)]
    vary: String,
    /// The values of N, comma-separated, each 1 to 64 (sorted, repeats dropped).
    #[arg(long, value_name = "N,N,...", default_value = "1,2,3,4,6,8")]
    values: String,
    /// N of the reference render (jittered grid), 1 to 64.
    #[arg(long, value_name = "N", default_value_t = 16, value_parser = whole_u32(1, 64))]
    reference: u32,
    /// Output folder for the CSV and the plots (made if missing).
    #[arg(short, long, value_name = "DIR", default_value = "sweep")]
    output: PathBuf,
    /// Sampling patterns to sweep, comma-separated: `jittered`, `uniform`, `regular`, or `all`.
    #[arg(long, default_value = "jittered")]
    pattern: String,
    /// Image size WxH: the same as --width W --height H [default: the scene file's].
    #[arg(long, value_name = "WxH", conflicts_with_all = ["width", "height"])]
    size: Option<String>,
    /// Renders per setting, 1 to 1000; the shortest time is kept.
    #[arg(long, value_name = "R", default_value_t = 1, value_parser = whole_u32(1, 1000))]
    repeat: u32,
    #[command(flatten)]
    overrides: Overrides,
    /// Also write every render (and the reference) as PNG into the output folder [default: off].
    #[arg(long)]
    save_images: bool,
    /// No progress and no summary table (the files are written all the same) [default: off].
    #[arg(long, short)]
    quiet: bool,
}

/// Parses `WxH` (each 1 to 32768).
pub(crate) fn parse_size(s: &str) -> Result<(u32, u32)> {
    let bad = || Error::msg(format!("--size `{s}`: expected WxH, e.g. 320x240 (each 1 to 32768)"));
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(1..=32768).contains(&w) || !(1..=32768).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

fn parse_patterns(s: &str) -> Result<Vec<SamplePattern>> {
    if s.trim() == "all" {
        return Ok(SamplePattern::ALL.to_vec());
    }
    let mut v = Vec::new();
    for p in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let p = SamplePattern::parse(p).ok_or_else(|| {
            Error::msg(format!("--pattern `{p}`: expected `jittered`, `uniform`, `regular` or `all`"))
        })?;
        if !v.contains(&p) {
            v.push(p);
        }
    }
    if v.is_empty() {
        return Err(Error::msg("--pattern: no pattern given"));
    }
    Ok(v)
}

/// Before a sweep renders: its output files replace no input of the scene and can be created,
/// and the images it keeps (every setting's and the reference, 12 bytes a pixel) fit in memory.
fn check_before_sweep(scene: &octoray::scene::Scene, cfg: &SweepConfig, outputs: &[PathBuf], save: bool) -> Result<()> {
    // Each output against the inputs and the outputs before it (a symlink among them may
    // point at another).
    let mut taken = scene.input_paths();
    for out in outputs {
        let what = "the scene's input files and the sweep's other outputs";
        taken.push(octoray::formats::output::check_output(out, "-o", &taken, what)?);
    }
    let (w, h) = (scene.camera.width as u64, scene.camera.height as u64);
    let images = (cfg.values.len() * cfg.patterns.len()) as u64 + 1;
    // The kept images, and the 8-bit copy of one while it is written.
    let bytes = (w * h).saturating_mul(images * 12 + if save { 3 } else { 0 });
    octoray::memory::check_available(&format!("a sweep of {images} {w}x{h} images"), bytes)
}

pub fn run(a: SweepArgs) -> Result<ExitCode> {
    let vary = Vary::parse(a.vary.trim())?;
    let values = sweep::parse_values(&a.values)?;
    let patterns = parse_patterns(&a.pattern)?;
    let size = a.size.as_deref().map(parse_size).transpose()?;
    if matches!(vary, Vary::Aa | Vary::Lens | Vary::Time) && a.overrides.aa.is_some() {
        return Err(Error::msg(format!(
            "--aa: not with --vary {} (the sweep sets the AA samples itself)",
            vary.name()
        )));
    }
    let o = &a.overrides;
    let mut scene = octoray::engine::with_threads(o.threads, || load_scene(&a.scene))??;
    for w in scene.warnings.iter().chain(&scene.what_is_missing()) {
        eprintln!("warning: {}: {w}", a.scene.display());
    }
    o.apply(&mut scene)?;
    if let Some((w, h)) = size {
        (scene.camera.width, scene.camera.height) = (w, h);
    }
    if std::fs::metadata(&a.output).is_ok_and(|m| !m.is_dir()) {
        return Err(Error::file(
            &a.output,
            "-o names a file: sweep writes its CSV and plots into a folder (made if missing)",
        ));
    }
    std::fs::create_dir_all(&a.output).map_err(|e| Error::io(&a.output, &e))?;
    let name = a.scene.file_stem().and_then(|s| s.to_str()).unwrap_or("scene").to_string();
    let cfg = SweepConfig {
        vary,
        values,
        reference: a.reference,
        patterns,
        repeat: a.repeat,
        threads: o.threads,
        engine: octoray::engine::Engine::Packet,
        max_rays: o.max_rays,
    };
    let base = a.output.join(format!("{name}_{}", vary.name()));
    let csv_path = base.with_extension("csv");
    let time_png = PathBuf::from(format!("{}_time.png", base.display()));
    let samples_png = PathBuf::from(format!("{}_samples.png", base.display()));
    let (time_svg, samples_svg) = (time_png.with_extension("svg"), samples_png.with_extension("svg"));
    let mut outputs =
        vec![csv_path.clone(), time_png.clone(), samples_png.clone(), time_svg.clone(), samples_svg.clone()];
    if a.save_images {
        outputs.push(PathBuf::from(format!("{}_reference.png", base.display())));
        for p in &cfg.patterns {
            outputs
                .extend(cfg.values.iter().map(|v| PathBuf::from(format!("{}_{}_{v}.png", base.display(), p.name()))));
        }
    }
    check_before_sweep(&scene, &cfg, &outputs, a.save_images)?;
    let quiet = a.quiet;
    let s = sweep::run(&scene, &cfg, &mut |line| {
        if !quiet {
            eprintln!("{line}");
        }
    })?;

    let csv = s.csv(&name, vary);
    octoray::formats::write_atomically(&csv_path, |w| std::io::Write::write_all(w, csv.as_bytes()))?;
    let (time_plot, samples_plot) = (s.time_plot(&name, vary), s.samples_plot(&name, vary));
    time_plot.write_png(&time_png)?;
    time_plot.write_svg(&time_svg)?;
    samples_plot.write_png(&samples_png)?;
    samples_plot.write_svg(&samples_svg)?;
    if a.save_images {
        write_image(&PathBuf::from(format!("{}_reference.png", base.display())), &s.reference)?;
        for (r, img) in s.rows.iter().zip(&s.images) {
            write_image(&PathBuf::from(format!("{}_{}_{}.png", base.display(), r.pattern.name(), r.value)), img)?;
        }
    }

    if !a.quiet {
        print_summary(&s, (&name, vary), &a, &scene, [&csv_path, &time_png, &samples_png]);
    }
    Ok(ExitCode::SUCCESS)
}

/// The sweep's table and slopes, and the files written, on stdout.
fn print_summary(
    s: &sweep::Sweep,
    (name, vary): (&str, Vary),
    a: &SweepArgs,
    scene: &octoray::scene::Scene,
    files: [&PathBuf; 3],
) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    println!(
        "{name} {w}x{h}: vary {} against a {}x{} jittered reference ({:.3} s); effect region {} of {} pixels ({:.1}%)",
        vary.name(),
        a.reference,
        a.reference,
        s.reference_seconds,
        s.region_pixels,
        s.pixels,
        100.0 * s.region_pixels as f64 / s.pixels.max(1) as f64
    );
    println!(
        "| pattern | N | samples | seconds | rays | region RMSE | region PSNR (dB) | image RMSE | image PSNR (dB) | low-pass / RMSE |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &s.rows {
        println!(
            "| {} | {} | {} | {:.3} | {} | {:.5} | {:.2} | {:.5} | {:.2} | {:.2} |",
            r.pattern.name(),
            r.value,
            r.samples,
            r.seconds,
            r.rays.total(),
            r.region.rmse,
            r.region.psnr,
            r.image.rmse,
            r.image.psnr,
            r.region_lowpass_rmse / r.region.rmse
        );
    }
    for (p, slope) in s.slopes() {
        println!("slope of log(region RMSE) vs log(samples), N > 1, {}: {}", p.name(), slope_text(slope));
    }
    println!("wrote {}, {} and {} (and .svg)", files[0].display(), files[1].display(), files[2].display());
}
