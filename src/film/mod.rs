//! The film: where traced samples become an image. Pixel sums in fixed point (so the sum is
//! the same in any order), the tiles workers hand in, and the counters of a render.

pub mod framebuffer;
pub mod region;
pub mod stats;
pub mod tile_sink;

pub use framebuffer::{Framebuffer, PixelSum};
pub use region::{Region, SampleRange};
pub use stats::{RayCounts, Stage, StageTimes, TraceStats};
