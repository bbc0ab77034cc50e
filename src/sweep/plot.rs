//! Log-log line plots as PNG, drawn pixel by pixel with the `image` crate and the built-in 5×7
//! font: decade grid lines (and 2, 5 between decades when the range is short), one coloured
//! polyline with square markers per series, an optional label at each point, a legend.

use super::font::{ADVANCE, GLYPH_H, GLYPH_W, glyph, text_width};
use crate::{Error, Result};
use image::{Rgb, RgbImage};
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

const WIDTH: u32 = 640;
const HEIGHT: u32 = 420;
const LEFT: u32 = 64;
const RIGHT: u32 = 170;
const TOP: u32 = 30;
const BOTTOM: u32 = 44;

const COLORS: [[u8; 3]; 6] =
    [[31, 119, 180], [214, 39, 40], [44, 160, 44], [255, 127, 14], [148, 103, 189], [23, 190, 207]];

struct Canvas {
    img: RgbImage,
}

impl Canvas {
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.img.width() && (y as u32) < self.img.height() {
            self.img.put_pixel(x as u32, y as u32, Rgb(c));
        }
    }
    fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        for y in y0..=y1 {
            for x in x0..=x1 {
                self.put(x, y, c);
            }
        }
    }
    /// A line `width` pixels thick (Bresenham with a square brush).
    fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), width: i64, c: [u8; 3]) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        let h = width / 2;
        loop {
            self.rect(x - h, y - h, x - h + width - 1, y - h + width - 1, c);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }
    fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: [u8; 3]) {
        for (i, ch) in s.chars().enumerate() {
            let rows = glyph(ch);
            let gx = x + i as i64 * ADVANCE as i64 * scale;
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..GLYPH_W {
                    if bits & (1 << (GLYPH_W - 1 - col)) != 0 {
                        let (px, py) = (gx + col as i64 * scale, y + r as i64 * scale);
                        self.rect(px, py, px + scale - 1, py + scale - 1, c);
                    }
                }
            }
        }
    }
    /// Text turned 90° counter-clockwise, reading bottom to top, its first character at (x, y).
    fn text_up(&mut self, x: i64, y: i64, s: &str, c: [u8; 3]) {
        for (i, ch) in s.chars().enumerate() {
            let rows = glyph(ch);
            let gy = y - i as i64 * ADVANCE as i64;
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..GLYPH_W {
                    if bits & (1 << (GLYPH_W - 1 - col)) != 0 {
                        self.put(x + r as i64, gy - col as i64, c);
                    }
                }
            }
        }
    }
}

/// Tick values of a log axis over [lo, hi] (decades; 1, 2, 5 per decade when it spans less than
/// two decades).
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let mantissas: &[f64] = if hi / lo < 100.0 { &[1.0, 2.0, 5.0] } else { &[1.0] };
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

impl Plot {
    /// Draws the plot; fails when no series has a positive point.
    pub fn render(&self) -> Result<RgbImage> {
        let pts = || self.series.iter().flat_map(|s| s.points.iter()).filter(|(x, y)| *x > 0.0 && *y > 0.0);
        let (mut xlo, mut xhi, mut ylo, mut yhi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in pts() {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            xlo = xlo.min(x);
            xhi = xhi.max(x);
            ylo = ylo.min(y);
            yhi = yhi.max(y);
        }
        if xlo > xhi {
            return Err(Error::msg(format!("plot `{}`: no positive points to draw", self.title)));
        }
        // Pad by 8% of the log range (and at least a factor 1.25) on each side.
        let pad = |lo: f64, hi: f64| {
            let r = (hi / lo).log10().max(0.1) * 0.08;
            let f = 10f64.powf(r).max(1.25);
            (lo / f, hi * f)
        };
        let (xlo, xhi) = pad(xlo, xhi);
        let (ylo, yhi) = pad(ylo, yhi);
        let (pw, ph) = ((WIDTH - LEFT - RIGHT) as f64, (HEIGHT - TOP - BOTTOM) as f64);
        let map = |x: f64, y: f64| -> (i64, i64) {
            let u = (x / xlo).log10() / (xhi / xlo).log10();
            let v = (y / ylo).log10() / (yhi / ylo).log10();
            ((LEFT as f64 + u * pw).round() as i64, (TOP as f64 + (1.0 - v) * ph).round() as i64)
        };
        let mut c = Canvas { img: RgbImage::from_pixel(WIDTH, HEIGHT, Rgb([255, 255, 255])) };
        let (grey, dark, black) = ([225, 225, 225], [90, 90, 90], [0, 0, 0]);
        let (l, r, t, b) = (LEFT as i64, (WIDTH - RIGHT) as i64, TOP as i64, (HEIGHT - BOTTOM) as i64);
        for v in log_ticks(xlo, xhi) {
            let (x, _) = map(v, ylo);
            c.line((x, t), (x, b), 1, grey);
            let s = tick_label(v);
            c.text(x - text_width(&s) as i64 / 2, b + 6, &s, 1, dark);
        }
        for v in log_ticks(ylo, yhi) {
            let (_, y) = map(xlo, v);
            c.line((l, y), (r, y), 1, grey);
            let s = tick_label(v);
            c.text(l - 6 - text_width(&s) as i64, y - GLYPH_H as i64 / 2, &s, 1, dark);
        }
        c.line((l, t), (l, b), 1, black);
        c.line((l, b), (r, b), 1, black);
        c.line((r, t), (r, b), 1, black);
        c.line((l, t), (r, t), 1, black);
        c.text(l, 8, &self.title, 2, black);
        let xl = &self.x_label;
        c.text((l + r) / 2 - text_width(xl) as i64 / 2, b + 22, xl, 1, black);
        c.text_up(8, (t + b) / 2 + text_width(&self.y_label) as i64 / 2, &self.y_label, black);
        for (i, s) in self.series.iter().enumerate() {
            let col = COLORS[i % COLORS.len()];
            let p: Vec<(usize, (i64, i64))> = s
                .points
                .iter()
                .enumerate()
                .filter(|(_, (x, y))| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
                .map(|(k, &(x, y))| (k, map(x, y)))
                .collect();
            for w in p.windows(2) {
                c.line(w[0].1, w[1].1, 2, col);
            }
            for &(k, (x, y)) in &p {
                c.rect(x - 3, y - 3, x + 3, y + 3, col);
                if let Some(lab) = s.labels.get(k) {
                    c.text(x + 5, y - 10, lab, 1, dark);
                }
            }
            // Legend: a swatch and the name, one line per series.
            let ly = t + 6 + i as i64 * 16;
            c.rect(r + 10, ly, r + 22, ly + 6, col);
            c.text(r + 28, ly, &s.name, 1, black);
        }
        Ok(c.img)
    }

    pub fn write_png(&self, path: &Path) -> Result<()> {
        let img = self.render()?;
        crate::formats::write_atomically(path, |w| {
            img.write_to(w, image::ImageFormat::Png).map_err(std::io::Error::other)
        })
    }
}
