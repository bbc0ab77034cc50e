//! The font every plot and heat map draws its text with: a subset of DejaVu Sans embedded in
//! the binary (`fonts/`, with its licence), so a PNG is the same on every machine and needs no
//! system fonts.

use crate::{Error, Result};
use plotters::style::FontStyle;

/// The font family every text of a plot names.
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers the embedded font for `plotters` (once): the bitmap backend draws with it, and
/// both backends measure text with it (for the legend's box and the axes' label areas).
pub(crate) fn register_font() -> Result<()> {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        let bytes: &'static [u8] = include_bytes!("fonts/DejaVuSans-subset.ttf");
        plotters::style::register_font(FAMILY, FontStyle::Normal, bytes).is_ok()
    });
    if ok { Ok(()) } else { Err(Error::msg("the plots' embedded font does not load")) }
}
