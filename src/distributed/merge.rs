//! Merging partial files: the rules that make a merge the same bytes as one render or refuse
//! it, naming the file at fault.
//!
//! Every part must come from the same frame (image size, AA grid and fingerprint); no two
//! parts may cover the same pixel at the same sample; and together they must cover a box of
//! pixels × samples with no gap: the whole frame (every pixel, samples 0..aa²) for an image,
//! or any box for a bigger part (`merge --partial`). Then the sums are added, part after part
//! in a fixed order (by sample range, then row, then column; integer addition, so any order
//! gives the same bits), and nothing needs the scene.

use super::partial::{PartHeader, read_header, read_rows};
use crate::film::{PixelSum, Region, SampleRange};
use crate::{Error, Result};
use std::path::PathBuf;

/// A part on disk and its header.
pub struct Part {
    pub path: PathBuf,
    pub header: PartHeader,
}

/// A box of pixels × samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Cover {
    region: Region,
    samples: SampleRange,
}

fn span(a: u32, b: u32) -> String {
    format!("{a}..{b}")
}

impl Cover {
    fn of(h: &PartHeader) -> Cover {
        Cover { region: h.region, samples: h.samples }
    }
    fn intersect(&self, o: &Cover) -> Option<Cover> {
        let (r, q) = (self.region, o.region);
        let region = Region { x0: r.x0.max(q.x0), y0: r.y0.max(q.y0), x1: r.x1.min(q.x1), y1: r.y1.min(q.y1) };
        let samples =
            SampleRange { start: self.samples.start.max(o.samples.start), end: self.samples.end.min(o.samples.end) };
        (region.x0 < region.x1 && region.y0 < region.y1 && !samples.is_empty()).then_some(Cover { region, samples })
    }
    fn volume(&self) -> u128 {
        self.region.width() as u128 * self.region.height() as u128 * self.samples.len() as u128
    }
    /// "rows 16..32" plus the columns and samples where they are not all of `within`'s.
    fn describe(&self, within: &Cover) -> String {
        let (r, w) = (self.region, within.region);
        let mut parts = Vec::new();
        let whole_rows = r.y0 == w.y0 && r.y1 == w.y1;
        let whole_cols = r.x0 == w.x0 && r.x1 == w.x1;
        if !whole_rows || !whole_cols {
            parts.push(format!("rows {}", span(r.y0, r.y1)));
        }
        if !whole_cols {
            parts.push(format!("columns {}", span(r.x0, r.x1)));
        }
        if self.samples != within.samples || parts.is_empty() {
            parts.push(format!("samples {}", self.samples));
        }
        parts.join(", ")
    }
}

/// Reads the headers of `paths` and checks that they merge (into the whole frame with
/// `whole`, else into one box). Returns the parts and the header of what they make.
pub fn plan(paths: &[PathBuf], whole: bool) -> Result<(Vec<Part>, PartHeader)> {
    if paths.is_empty() {
        return Err(Error::msg("merge: no parts given: expected one or more .partial files"));
    }
    let parts: Vec<Part> =
        paths.iter().map(|p| read_header(p).map(|header| Part { path: p.clone(), header })).collect::<Result<_>>()?;
    let first = &parts[0];
    let f = &first.header;
    for p in &parts[1..] {
        let h = &p.header;
        if (h.width, h.height) != (f.width, f.height) {
            return Err(Error::file(
                &p.path,
                format!(
                    "a part of a {}x{} image, but {} is of a {}x{} image: parts of different renders do not merge",
                    h.width,
                    h.height,
                    first.path.display(),
                    f.width,
                    f.height
                ),
            ));
        }
        if let Some(d) = h.fingerprint.difference(&f.fingerprint) {
            return Err(Error::file(
                &p.path,
                format!(
                    "rendered from other settings or files than {}: {d}; parts of different renders do not merge",
                    first.path.display()
                ),
            ));
        }
    }
    let covers: Vec<Cover> = parts.iter().map(|p| Cover::of(&p.header)).collect();
    let frame = Cover { region: Region::full(f.width, f.height), samples: SampleRange::all(f.aa) };
    for (j, b) in covers.iter().enumerate() {
        for (i, a) in covers[..j].iter().enumerate() {
            if let Some(both) = a.intersect(b) {
                let (pa, pb) = (&parts[i].path, &parts[j].path);
                let msg = if a == b {
                    format!(
                        "covers the same pixels and samples as {} ({}): a part given twice?",
                        pa.display(),
                        a.describe(&frame)
                    )
                } else {
                    format!("overlaps {}: both cover {}", pa.display(), both.describe(&frame))
                };
                return Err(Error::file(pb, msg));
            }
        }
    }
    let target = if whole { frame } else { hull(&covers) };
    if let Some(gap) = find_gap(&covers, &target) {
        let within = if whole {
            String::new()
        } else {
            let r = target.region;
            let (x, y) = (span(r.x0, r.x1), span(r.y0, r.y1));
            format!(" of the box they span (rows {y}, columns {x}, samples {})", target.samples)
        };
        return Err(Error::msg(format!(
            "merge: the parts leave a gap{within}: no part covers {}",
            gap.describe(&target)
        )));
    }
    let header = PartHeader { region: target.region, samples: target.samples, job: None, ..f.clone() };
    Ok((parts, header))
}

/// The smallest box holding every cover.
fn hull(covers: &[Cover]) -> Cover {
    let mut h = covers[0];
    for c in &covers[1..] {
        let (r, q) = (&mut h.region, c.region);
        (r.x0, r.y0, r.x1, r.y1) = (r.x0.min(q.x0), r.y0.min(q.y0), r.x1.max(q.x1), r.y1.max(q.y1));
        h.samples = SampleRange { start: h.samples.start.min(c.samples.start), end: h.samples.end.max(c.samples.end) };
    }
    h
}

/// The first box of `target` no cover holds (the covers are disjoint), or None. Row bands
/// between the covers' edges, then column bands within, then the samples missing there.
fn find_gap(covers: &[Cover], target: &Cover) -> Option<Cover> {
    let total: u128 = covers.iter().map(|c| c.intersect(target).map_or(0, |i| i.volume())).sum();
    if total == target.volume() {
        return None;
    }
    let t = target.region;
    let mut ys: Vec<u32> = covers.iter().flat_map(|c| [c.region.y0, c.region.y1]).chain([t.y0, t.y1]).collect();
    ys.retain(|&y| (t.y0..=t.y1).contains(&y));
    ys.sort_unstable();
    ys.dedup();
    for w in ys.windows(2) {
        let row = |c: &&Cover| c.region.y0 <= w[0] && c.region.y1 >= w[1];
        let in_rows: Vec<&Cover> = covers.iter().filter(row).collect();
        let mut xs: Vec<u32> = in_rows.iter().flat_map(|c| [c.region.x0, c.region.x1]).chain([t.x0, t.x1]).collect();
        xs.retain(|&x| (t.x0..=t.x1).contains(&x));
        xs.sort_unstable();
        xs.dedup();
        for v in xs.windows(2) {
            let mut ranges: Vec<SampleRange> =
                in_rows.iter().filter(|c| c.region.x0 <= v[0] && c.region.x1 >= v[1]).map(|c| c.samples).collect();
            ranges.sort_by_key(|s| s.start);
            let mut next = target.samples.start;
            let mut missing = None;
            for s in ranges.iter().chain([&SampleRange { start: target.samples.end, end: target.samples.end }]) {
                if s.start > next {
                    missing = Some(SampleRange { start: next, end: s.start.min(target.samples.end) });
                    break;
                }
                next = next.max(s.end);
            }
            if let Some(samples) = missing {
                // Widen to the whole run of rows missing the same (for "rows 16..48").
                let mut region = Region { x0: v[0], y0: w[0], x1: v[1], y1: w[1] };
                let holds = |c: &Cover, y0: u32, y1: u32| {
                    c.region.y0 < y1
                        && c.region.y1 > y0
                        && c.region.x0 < region.x1
                        && c.region.x1 > region.x0
                        && c.samples.start < samples.end
                        && c.samples.end > samples.start
                };
                while let Some(&y1) = ys.iter().find(|&&y| y > region.y1) {
                    if covers.iter().any(|c| holds(c, region.y1, y1)) {
                        break;
                    }
                    region.y1 = y1;
                }
                return Some(Cover { region, samples });
            }
        }
    }
    None
}

/// Merges the parts [`plan`] accepted into the sums of `target`'s region, row-major. Its
/// memory is those sums and one row of a part at a time.
pub fn add_parts(parts: &mut [Part], target: &PartHeader) -> Result<Vec<PixelSum>> {
    parts.sort_by_key(|p| (p.header.samples.start, p.header.region.y0, p.header.region.x0));
    let t = target.region;
    let pixels = t.width() as u64 * t.height() as u64;
    let what = format!("merging into a {}x{} region", t.width(), t.height());
    crate::memory::check_available(&what, pixels.saturating_mul(std::mem::size_of::<PixelSum>() as u64))?;
    let mut out: Vec<PixelSum> = crate::memory::try_zeroed_vec(pixels as usize, &what)?;
    for p in parts.iter() {
        let r = p.header.region;
        let w = r.width() as usize;
        let h = read_rows(&p.path, |y, row| {
            // Rows outside the header `plan` read are not added (the file changed: refused below).
            if (r.y0..r.y1).contains(&y) && row.len() == w {
                let start = (y - t.y0) as usize * t.width() as usize + (r.x0 - t.x0) as usize;
                for (o, s) in out[start..start + w].iter_mut().zip(row) {
                    o.add_sum(*s);
                }
            }
        })?;
        if h != p.header {
            return Err(Error::file(&p.path, "changed while it was being merged"));
        }
    }
    Ok(out)
}

/// [`plan`] then [`add_parts`]: the merged header and sums.
pub fn merge(paths: &[PathBuf], whole: bool) -> Result<(PartHeader, Vec<PixelSum>)> {
    let (mut parts, header) = plan(paths, whole)?;
    let sums = add_parts(&mut parts, &header)?;
    Ok((header, sums))
}
