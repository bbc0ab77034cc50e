//! Log-log line plots of a sweep, drawn with `plotters`: as SVG (text left to the viewer's
//! sans-serif font) and as PNG (text rasterised from the embedded DejaVu Sans subset in
//! `metrics/fonts/`, so a PNG is the same on every machine and needs no system fonts). Axis labels,
//! logarithmic axes with their ticks, one coloured line with round markers per series, an
//! optional label at each point, and a legend.

use crate::metrics::font::{FAMILY, register_font};
use crate::{Error, Result};
use image::RgbImage;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

pub struct Series {
    pub name: String,
    /// (x, y) with x, y > 0; other points are left out.
    pub points: Vec<(f64, f64)>,
    /// Drawn next to each point (e.g. the sample count); empty for none.
    pub labels: Vec<String>,
}

pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// The plots' size in pixels (SVG user units).
pub const SIZE: (u32, u32) = (640, 420);

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

/// A short label for a tick: 0.002, 0.05, 1, 20, 1e-4, 3e5.
pub fn tick_label(v: f64) -> String {
    if (1e-3..1e4).contains(&v) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        let e = v.log10().floor() as i32;
        let m = (v / 10f64.powi(e)).round();
        format!("{m}e{e}")
    }
}

/// Tick values of a log axis over [lo, hi]: decades, with 2 and 5 between them when it spans
/// less than two decades and every whole mantissa when it spans less than a factor 5, so a
/// short range still has a few labels.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let mantissas: &[f64] = match hi / lo {
        r if r >= 100.0 => &[1.0],
        r if r >= 5.0 => &[1.0, 2.0, 5.0],
        _ => &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
    };
    let mut t = Vec::new();
    for e in a..=b {
        for m in mantissas {
            let v = m * 10f64.powi(e);
            if v >= lo * 0.999 && v <= hi * 1.001 {
                t.push(v);
            }
        }
    }
    t
}

/// The points of `s` a log axis can show.
fn drawable(s: &Series) -> impl Iterator<Item = (usize, (f64, f64))> + '_ {
    s.points.iter().copied().enumerate().filter(|(_, (x, y))| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
}

/// The range of the plots' points, padded by 8% of the log range (at least a factor 1.25)
/// on each side; None when there is no point to draw.
fn ranges(series: &[Series]) -> Option<((f64, f64), (f64, f64))> {
    let (mut xlo, mut xhi, mut ylo, mut yhi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (_, (x, y)) in series.iter().flat_map(drawable) {
        (xlo, xhi, ylo, yhi) = (xlo.min(x), xhi.max(x), ylo.min(y), yhi.max(y));
    }
    if xlo > xhi {
        return None;
    }
    let pad = |lo: f64, hi: f64| {
        let f = 10f64.powf((hi / lo).log10().max(0.1) * 0.08).max(1.25);
        (lo / f, hi * f)
    };
    Some((pad(xlo, xhi), pad(ylo, yhi)))
}

impl Plot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let failed = |e: &dyn std::fmt::Display| Error::msg(format!("plot `{}`: {e}", self.title));
        let ((xlo, xhi), (ylo, yhi)) = ranges(&self.series)
            .ok_or_else(|| Error::msg(format!("plot `{}`: no positive points to draw", self.title)))?;
        root.fill(&WHITE).map_err(|e| failed(&e))?;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FAMILY, 18))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(
                (xlo..xhi).log_scale().with_key_points(log_ticks(xlo, xhi)),
                (ylo..yhi).log_scale().with_key_points(log_ticks(ylo, yhi)),
            )
            .map_err(|e| failed(&e))?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .label_style((FAMILY, 12))
            .axis_desc_style((FAMILY, 13))
            .draw()
            .map_err(|e| failed(&e))?;
        for (i, s) in self.series.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            let pts: Vec<(usize, (f64, f64))> = drawable(s).collect();
            chart
                .draw_series(LineSeries::new(pts.iter().map(|p| p.1), c.stroke_width(2)))
                .map_err(|e| failed(&e))?
                .label(&s.name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            chart.draw_series(pts.iter().map(|p| Circle::new(p.1, 3, c.filled()))).map_err(|e| failed(&e))?;
            let labelled = pts.iter().filter_map(|(k, p)| s.labels.get(*k).map(|l| (l.clone(), *p)));
            chart
                .draw_series(labelled.map(|(l, p)| EmptyElement::at(p) + Text::new(l, (5, -15), (FAMILY, 12))))
                .map_err(|e| failed(&e))?;
        }
        chart
            .configure_series_labels()
            .label_font((FAMILY, 12))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| failed(&e))?;
        root.present().map_err(|e| failed(&e))
    }

    /// The plot as SVG text.
    pub fn svg(&self) -> Result<String> {
        register_font()?;
        let mut s = String::new();
        self.draw(&SVGBackend::with_string(&mut s, SIZE).into_drawing_area())?;
        Ok(s)
    }

    /// The plot as an RGB image.
    pub fn render(&self) -> Result<RgbImage> {
        register_font()?;
        let mut buf = vec![0u8; SIZE.0 as usize * SIZE.1 as usize * 3];
        self.draw(&BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area())?;
        RgbImage::from_raw(SIZE.0, SIZE.1, buf).ok_or_else(|| Error::msg("plot: the bitmap has the wrong size"))
    }

    pub fn write_png(&self, path: &Path) -> Result<()> {
        let img = self.render()?;
        crate::formats::write_atomically(path, |w| {
            img.write_to(w, image::ImageFormat::Png).map_err(std::io::Error::other)
        })
    }

    pub fn write_svg(&self, path: &Path) -> Result<()> {
        let svg = self.svg()?;
        crate::formats::write_atomically(path, |w| std::io::Write::write_all(w, svg.as_bytes()))
    }
}
