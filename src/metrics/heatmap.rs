//! `octoray diff --heatmap`: each pixel's largest channel difference on a black → red →
//! yellow → white scale from 0 to the largest difference, non-finite pixels in magenta, and
//! under the image a strip with the colour scale and its values (drawn with `plotters` in the
//! plots' embedded font).

use crate::film::Framebuffer;
use crate::{Error, Result};
use glam::Vec3;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The colour of pixels with a NaN or infinite channel in either image: off the scale.
pub const NONFINITE: Vec3 = Vec3::new(1.0, 0.0, 1.0);

/// The strip under the image: its height in pixels, and the least width it is drawn at (a
/// narrower image is widened on the right, in [`PADDING`], so the values stay readable).
pub const STRIP_HEIGHT: u32 = 40;
pub const STRIP_MIN_WIDTH: u32 = 360;

/// Beside a narrow image, where there are no pixels: a slate blue, off the scale (whose blue
/// never exceeds its red), so that it cannot read as black's "no difference".
pub const PADDING: Vec3 = Vec3::new(0.2, 0.25, 0.4);

/// The scale's colour at t in [0, 1]: black → red → yellow → white.
pub fn heat(t: f32) -> Vec3 {
    let t = t.clamp(0.0, 1.0);
    Vec3::new((3.0 * t).min(1.0), (3.0 * t - 1.0).clamp(0.0, 1.0), (3.0 * t - 2.0).clamp(0.0, 1.0))
}

/// A difference for the scale's labels: 0, 0.0039, 1.2e-5.
pub fn value_label(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&v.abs()) {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.2e}")
    }
}

/// The heat map of `a` against `b` (equal sizes), scaled to `max_abs` (the largest finite
/// difference), with the scale's strip below the image.
pub fn heat_map(a: &Framebuffer, b: &Framebuffer, max_abs: f32) -> Result<Framebuffer> {
    let (w, h) = (a.width, a.height);
    let cw = w.max(STRIP_MIN_WIDTH);
    let mut out = Framebuffer::try_new(cw, h + STRIP_HEIGHT)?;
    let scale = if max_abs > 0.0 { 1.0 / max_abs } else { 0.0 };
    let mut nonfinite = false;
    for y in 0..h as usize {
        for x in 0..w as usize {
            let (p, q) = (a.pixels[y * w as usize + x], b.pixels[y * w as usize + x]);
            let c = if p.is_finite() && q.is_finite() {
                heat((p - q).abs().max_element() * scale)
            } else {
                nonfinite = true;
                NONFINITE
            };
            out.pixels[y * cw as usize + x] = c;
        }
        out.pixels[y * cw as usize + w as usize..(y + 1) * cw as usize].fill(PADDING);
    }
    let strip = scale_strip(cw, max_abs, nonfinite)?;
    for (i, px) in strip.chunks_exact(3).enumerate() {
        out.pixels[h as usize * cw as usize + i] = Vec3::new(px[0] as f32, px[1] as f32, px[2] as f32) / 255.0;
    }
    Ok(out)
}

/// The strip: the colour ramp with its values at 0, ⅓, ⅔ and 1 of `max_abs`, and the
/// magenta swatch of non-finite pixels where there are some; RGB bytes, `width`×STRIP_HEIGHT.
fn scale_strip(width: u32, max_abs: f32, nonfinite: bool) -> Result<Vec<u8>> {
    crate::metrics::font::register_font()?;
    let mut buf = vec![0u8; width as usize * STRIP_HEIGHT as usize * 3];
    let failed = |e: &dyn std::fmt::Display| Error::msg(format!("heat map scale: {e}"));
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, STRIP_HEIGHT)).into_drawing_area();
        root.fill(&BLACK).map_err(|e| failed(&e))?;
        let (x0, x1) = (8i32, width as i32 - if nonfinite { 110 } else { 8 });
        for x in x0..x1 {
            let c = heat((x - x0) as f32 / (x1 - x0 - 1).max(1) as f32);
            let rgb = RGBColor((c.x * 255.0) as u8, (c.y * 255.0) as u8, (c.z * 255.0) as u8);
            root.draw(&PathElement::new(vec![(x, 4), (x, 16)], rgb)).map_err(|e| failed(&e))?;
        }
        let style = ("sans-serif", 12).into_font().color(&WHITE);
        for k in 0..4 {
            let v = max_abs as f64 * k as f64 / 3.0;
            let x = x0 + (x1 - x0 - 1) * k / 3;
            let h = match k {
                0 => HPos::Left,
                3 => HPos::Right,
                _ => HPos::Center,
            };
            let pos = Pos::new(h, VPos::Top);
            root.draw(&Text::new(value_label(v), (x, 20), style.clone().pos(pos))).map_err(|e| failed(&e))?;
        }
        if nonfinite {
            let m = RGBColor(255, 0, 255);
            root.draw(&Rectangle::new([(x1 + 10, 4), (x1 + 22, 16)], m.filled())).map_err(|e| failed(&e))?;
            root.draw(&Text::new("non-finite", (x1 + 26, 4), style.clone())).map_err(|e| failed(&e))?;
        }
        root.present().map_err(|e| failed(&e))?;
    }
    Ok(buf)
}
