//! Image metrics: how two images differ (differing pixels, largest difference, RMSE, PSNR), for
//! `octoray diff`, `--check-reference` and the sweeps; the heat map `diff` draws.

pub mod diff;
pub(crate) mod font;

pub use diff::{compare, compare_8bit};
pub mod heatmap;
