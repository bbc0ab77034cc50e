//! `render --job K/N [--split rows|samples]`, `--samples A..B` and `-o FILE.partial`: a share of
//! a frame written as a partial file, for `octoray merge` (docs/distributed.md).

use super::RenderArgs;
use octoray::distributed::fingerprint::Fingerprint;
use octoray::distributed::jobs::{self, Job, Split};
use octoray::distributed::partial::{PartHeader, write_partial};
use octoray::engine::{self, PacketScene, RenderOptions, RenderOutput};
use octoray::film::{Region, SampleRange};
use octoray::formats::image_out::ImageFormat;
use octoray::scene::Scene;
use octoray::{Error, Result};
use std::path::Path;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum SplitArg {
    Rows,
    Samples,
}

/// `--bands`: how a job's band of rows is chosen.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum BandsArg {
    Balanced,
    Equal,
}

impl SplitArg {
    fn split(self) -> Split {
        match self {
            SplitArg::Rows => Split::Rows,
            SplitArg::Samples => Split::Samples,
        }
    }
}

/// Whether `path` names a partial file (`.partial`).
pub(crate) fn is_partial(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("partial"))
}

/// Checks the job options and the output's name before anything is loaded; returns the job
/// (if any) and whether the output is a partial file.
pub(super) fn check_args(a: &RenderArgs, output: &Path) -> Result<(Option<Job>, bool)> {
    let job = a.job.as_deref().map(Job::parse).transpose()?;
    if job.is_some() && a.region.is_some() {
        return Err(Error::msg("--job cannot be combined with --region: a job renders its own band of the frame"));
    }
    if a.split.is_some() && job.is_none() {
        return Err(Error::msg("--split needs --job K/N: it says how the frame is split into the N jobs"));
    }
    if a.bands.is_some() && (job.is_none() || a.split == Some(SplitArg::Samples)) {
        return Err(Error::msg(
            "--bands chooses the bands of --job with --split rows: give it with --job, or leave it out",
        ));
    }
    if a.split == Some(SplitArg::Samples) && a.samples.is_some() {
        return Err(Error::msg(
            "--samples cannot be combined with --split samples: the job's samples are its share of the grid",
        ));
    }
    let partial = is_partial(output);
    if (job.is_some() || a.samples.is_some()) && !partial {
        let what = if job.is_some() { "--job" } else { "--samples" };
        return Err(Error::file(
            output,
            format!("{what} renders part of a frame: expected -o FILE.partial, for octoray merge to put together"),
        ));
    }
    if !partial {
        ImageFormat::from_path(output).map_err(|_| {
            Error::file(
                output,
                "unknown output format: expected .png (8-bit), .pfm or .exr (linear float), or .partial (a share of \
                 the frame, with --job or --samples, for octoray merge)",
            )
        })?;
    }
    if partial && a.check_reference {
        return Err(Error::msg("--check-reference compares images: it cannot be combined with a .partial output"));
    }
    Ok((job, partial))
}

/// What a render covers: its region and samples, or how a job finds its band.
pub(super) enum Share {
    /// Exactly this region (None: the whole frame) and samples (None: all).
    Fixed(Option<Region>, Option<SampleRange>),
    /// Job `job`'s band of rows of about equal cost (or, with `equal`, of equal height), at
    /// these samples.
    Band(Job, Option<SampleRange>, bool),
}

/// The share `a` asks for, and the job's label for the partial file's header.
pub(super) fn share(
    a: &RenderArgs,
    scene: &Scene,
    job: Option<Job>,
    region: Option<Region>,
) -> Result<(Share, Option<String>)> {
    let aa = scene.settings.aa;
    let samples = a.samples.as_deref().map(|s| jobs::parse_samples(s, aa)).transpose()?;
    let Some(job) = job else {
        return Ok((Share::Fixed(region, samples), None));
    };
    let split = a.split.map_or(Split::Rows, SplitArg::split);
    let label = Some(format!("{job} {}", split.name()));
    match split {
        Split::Samples => Ok((Share::Fixed(None, Some(jobs::job_samples(job, aa)?)), label)),
        Split::Rows => {
            let h = scene.camera.height;
            if job.n > h {
                // Checked here too, before the scene is built.
                jobs::job_band(job, scene.camera.width, &vec![1.0; h as usize])?;
            }
            Ok((Share::Band(job, samples, a.bands == Some(BandsArg::Equal)), label))
        }
    }
}

/// Renders `share` with `opts` (whose region and samples it sets), after `check` has seen
/// the build and the options chosen (the estimate, which may refuse); a band is chosen on the
/// job's own build, from the costs of a low-resolution preview.
pub(super) fn render_share(
    scene: &Scene,
    share: Share,
    opts: RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
    check: &(dyn Fn(&PacketScene, &RenderOptions) -> Result<()> + Sync),
) -> Result<(RenderOptions, RenderOutput)> {
    engine::render_planned(scene, &opts, progress, &|built| {
        let chosen = match share {
            Share::Fixed(region, samples) => RenderOptions { region, samples, ..opts },
            Share::Band(job, samples, equal) => {
                let costs = if equal {
                    vec![1.0; scene.camera.height as usize]
                } else {
                    jobs::row_costs(built, &RenderOptions { samples, ..opts }, job.n)
                };
                let band = jobs::job_band(job, scene.camera.width, &costs)?;
                RenderOptions { region: Some(band), samples, ..opts }
            }
        };
        check(built, &chosen)?;
        Ok(chosen)
    })
}

/// Writes the render's sums as a partial file.
pub(super) fn write_part(
    output: &Path,
    scene: &Scene,
    opts: &RenderOptions,
    out: &RenderOutput,
    job: Option<String>,
) -> Result<()> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let header = PartHeader {
        width: w,
        height: h,
        aa: scene.settings.aa,
        region: opts.region.unwrap_or(Region::full(w, h)),
        samples: opts.sample_range(scene.settings.aa),
        fingerprint: Fingerprint::of(scene, opts),
        job,
    };
    let sums = out.sums.as_deref().expect("a render for a partial file keeps its sums");
    write_partial(output, &header, sums)
}
