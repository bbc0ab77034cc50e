//! Splitting a frame into N jobs: by bands of rows (the default) or by ranges of AA samples.
//!
//! Every job computes the whole split from the scene and settings alone and takes its own
//! share, so the jobs agree without talking to each other.

use crate::engine::{PacketScene, RenderOptions};
use crate::film::{Region, SampleRange};
use crate::scene::CameraFrame;
use crate::{Error, Result};

/// Job K (0-based) of N.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    pub k: u32,
    pub n: u32,
}

impl Job {
    /// Parses `K/N` (0 <= K < N).
    pub fn parse(s: &str) -> Result<Job> {
        let bad = |why: &str| Error::msg(format!("--job `{s}`: {why}"));
        let (k, n) = s.split_once('/').ok_or_else(|| bad("expected K/N (job K of N, K from 0 to N-1)"))?;
        let k: u32 = k.trim().parse().map_err(|_| bad("expected K/N with whole numbers K and N"))?;
        let n: u32 = n.trim().parse().map_err(|_| bad("expected K/N with whole numbers K and N"))?;
        if n == 0 {
            return Err(bad("N must be at least 1"));
        }
        if k >= n {
            return Err(bad(&format!("K must be less than N (jobs are numbered 0 to {})", n - 1)));
        }
        Ok(Job { k, n })
    }
}

impl std::fmt::Display for Job {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// How a frame is split into jobs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Split {
    /// Bands of rows of the image, each job every sample of its band.
    #[default]
    Rows,
    /// Ranges of the AA grid's samples, each job the whole image.
    Samples,
}

impl Split {
    pub fn name(self) -> &'static str {
        match self {
            Split::Rows => "rows",
            Split::Samples => "samples",
        }
    }
}

/// Job `job`'s samples of an `aa`×`aa` grid: the contiguous range
/// floor(K·S/N) <= s < floor((K+1)·S/N), S = aa², so the N ranges differ in size by one sample
/// at most. Each job needs one sample at least: N <= S.
pub fn job_samples(job: Job, aa: u32) -> Result<SampleRange> {
    let s = (aa * aa) as u64;
    if job.n as u64 > s {
        return Err(Error::msg(format!(
            "--job {job} --split samples: {} jobs, but the {aa}x{aa} AA grid has only {s} samples (use at most {s} jobs, a larger --aa, or the default split by rows)",
            job.n
        )));
    }
    let at = |k: u32| (k as u64 * s / job.n as u64) as u32;
    Ok(SampleRange { start: at(job.k), end: at(job.k + 1) })
}

/// Parses `--samples A..B` for an `aa`×`aa` grid (0 <= A < B <= aa²).
pub fn parse_samples(s: &str, aa: u32) -> Result<SampleRange> {
    let n = aa * aa;
    let bad = || {
        Error::msg(format!(
            "--samples `{s}`: expected A..B, the AA samples A <= s < B of the {aa}x{aa} grid (0 <= A < B <= {n})"
        ))
    };
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let (a, b): (u32, u32) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
    if a >= b || b > n {
        return Err(bad());
    }
    Ok(SampleRange { start: a, end: b })
}

/// Bands are whole tiles when there are at least this many rows of tiles per job.
pub const TILE_ROWS_PER_JOB: u32 = 8;

/// The N bands of an image `height` rows high, each `cost`-balanced: band k ends at the row
/// boundary where the running sum of `row_cost` (one value a row) comes nearest to (k+1)/N
/// of the total. Boundaries fall on multiples of `tile` rows (whole tiles) when the image has
/// at least [`TILE_ROWS_PER_JOB`]·N rows of tiles, else on any row (a band edge placed to the
/// tile could miss its share by half a tile: too much when a band is only a few tiles high);
/// every band has one row at least. Needs 1 <= N <= height.
pub fn bands(row_cost: &[f64], tile: u32, n: u32) -> Vec<(u32, u32)> {
    let height = row_cost.len() as u32;
    assert!(n >= 1 && n <= height, "1 <= N <= height");
    let tile_rows = height.div_ceil(tile.max(1));
    let step = if tile_rows >= TILE_ROWS_PER_JOB * n { tile.max(1) } else { 1 };
    // Candidate boundaries and the cost above each.
    let cuts: Vec<u32> = (0..height).step_by(step as usize).chain([height]).collect();
    let mut above = Vec::with_capacity(cuts.len());
    let mut acc = 0.0;
    let mut row = 0;
    for &c in &cuts {
        while row < c {
            acc += row_cost[row as usize].max(0.0);
            row += 1;
        }
        above.push(acc);
    }
    let total = acc;
    let mut out = Vec::with_capacity(n as usize);
    let mut start_i = 0usize;
    for k in 0..n {
        let left = (n - k) as usize; // bands still to make, this one included
        let end_i = if k + 1 == n {
            cuts.len() - 1
        } else {
            let goal = total * (k + 1) as f64 / n as f64;
            // Leave one candidate per later band; take the first boundary, among those
            // allowed, nearest the goal (ties: the lower).
            let lo = start_i + 1;
            let hi = cuts.len() - left;
            (lo..=hi)
                .min_by(|&a, &b| (above[a] - goal).abs().total_cmp(&(above[b] - goal).abs()).then(a.cmp(&b)))
                .unwrap_or(lo)
        };
        out.push((cuts[start_i], cuts[end_i]));
        start_i = end_i;
    }
    out
}

/// The tile edge band edges are aligned to: the default tile size, whatever `--tile-size` a
/// job is given (which must not change the split: it is not part of the fingerprint).
pub const BAND_TILE: u32 = 16;

/// Job `job`'s band of a `width`×`height` image with the per-row costs `row_cost`, its edges
/// on whole tiles of [`BAND_TILE`] rows where there are enough of them ([`bands`]).
pub fn job_band(job: Job, width: u32, row_cost: &[f64]) -> Result<Region> {
    let height = row_cost.len() as u32;
    if job.n > height {
        return Err(Error::msg(format!(
            "--job {job}: {} jobs, but the image has only {height} rows (use at most {height} jobs, or --split samples)",
            job.n
        )));
    }
    let (y0, y1) = bands(row_cost, BAND_TILE, job.n)[job.k as usize];
    Ok(Region { x0: 0, y0, x1: width, y1 })
}

/// The preview's size for N jobs of a `width`×`height` frame with `samples` samples a pixel:
/// 8 rows per job and an eighth of the frame's at least (at most all of them), and as many
/// columns as keep its pixels, at one sample
/// each, under 1/16 of one job's samples (at least 8 columns, or the frame's where it has
/// fewer; at most the frame's). Every job renders it, so it must cost little beside the job's
/// share.
pub fn preview_size(width: u32, height: u32, samples: u32, n: u32) -> (u32, u32) {
    let rows = height.min((8 * n).max(height / 8)).max(1);
    let budget = width as u64 * height as u64 * samples as u64 / (16 * n as u64);
    let cols = (budget / rows as u64).max(8).min(width as u64) as u32;
    (cols.max(1), rows)
}

/// Estimated cost of each row of the frame for N jobs: the rays traced per row of a
/// low-resolution preview of the same view ([`preview_size`]; sample 0 of each pixel only),
/// on the job's own build. Rays are a
/// pure function of the scene and settings, so every job estimates the same costs and makes
/// the same bands.
pub fn row_costs(built: &PacketScene, opts: &RenderOptions, n: u32) -> Vec<f64> {
    let scene = built.scene();
    let full = scene.camera.frame();
    let samples = opts.sample_range(scene.settings.aa).len();
    let (pw, ph) = preview_size(full.width, full.height, samples, n);
    let view = CameraFrame { width: pw, height: ph, ..full };
    let preview = RenderOptions {
        view: Some(view),
        region: None,
        samples: Some(SampleRange { start: 0, end: 1 }),
        keep_sums: false,
        // Tiles of 2×2: a row's cost is known to 2 preview rows (a quarter of a job's).
        tile_size: 2,
        ..*opts
    };
    let out = built.render(&preview, &|_| {});
    (0..full.height).map(|y| out.row_rays[(y as u64 * ph as u64 / full.height as u64) as usize] as f64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_partition_the_rows_and_balance_the_cost() {
        let flat = vec![1.0; 100];
        let b = bands(&flat, 10, 4);
        assert_eq!(b.len(), 4);
        assert_eq!(b[0].0, 0);
        assert_eq!(b[3].1, 100);
        for w in b.windows(2) {
            assert_eq!(w[0].1, w[1].0);
        }
        // 10 tile rows < 8·4: any row boundary; equal costs give equal bands.
        assert_eq!(b, vec![(0, 25), (25, 50), (50, 75), (75, 100)]);
        // Whole tiles once there are enough of them.
        let b = bands(&vec![1.0; 330], 10, 4);
        assert_eq!(b, vec![(0, 80), (80, 160), (160, 250), (250, 330)]);
        // All the cost in the last rows: the early bands are wide.
        let mut skew = vec![0.0; 100];
        skew[96..].fill(1.0);
        let b = bands(&skew, 1, 4);
        assert_eq!(b, vec![(0, 97), (97, 98), (98, 99), (99, 100)]);
        // As many bands as rows: one row each.
        assert_eq!(bands(&[0.0, 0.0, 5.0], 16, 3), vec![(0, 1), (1, 2), (2, 3)]);
    }

    #[test]
    fn job_samples_partition_the_grid() {
        let ranges: Vec<SampleRange> = (0..5).map(|k| job_samples(Job { k, n: 5 }, 4).unwrap()).collect();
        assert_eq!(
            ranges.iter().map(|r| (r.start, r.end)).collect::<Vec<_>>(),
            [(0, 3), (3, 6), (6, 9), (9, 12), (12, 16)]
        );
        assert!(job_samples(Job { k: 0, n: 17 }, 4).is_err());
    }

    #[test]
    fn previews_of_narrow_images_fit_the_image() {
        // Fewer than 8 columns: the preview is as wide as the image.
        assert_eq!(preview_size(7, 100, 1, 2), (7, 16));
        assert_eq!(preview_size(1, 2, 1, 2), (1, 2));
        assert_eq!(preview_size(64, 48, 16, 4), (24, 32));
    }
}
