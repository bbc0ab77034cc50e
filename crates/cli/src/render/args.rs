//! `octoray render`'s flags.

use super::job;
use crate::args::{positive_finite, whole_u32};
use crate::overrides::Overrides;
use octoray::SamplePattern;
use octoray::TriangleTest;
use octoray::engine::{AccelLayout, Engine, RenderOptions};
use std::path::PathBuf;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct RenderArgs {
    /// Scene file: .toml (octoray's format) or .nff (Eric Haines' NFF).
    pub scene: PathBuf,
    /// Output image: .png (8-bit), .pfm or .exr (linear float), or .partial (a share of the
    /// frame for `merge`) [default: the scene file's name with .png, in the current folder].
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Render only the pixels x0 <= x < x1, y0 <= y < y1: exactly that crop of the full image
    /// [default: the whole image].
    #[arg(long, value_name = "x0,y0,x1,y1")]
    pub region: Option<String>,
    /// Tile edge in pixels, 1 to 4096: the unit of work per thread (the image does not
    /// depend on it).
    #[arg(long, value_name = "N", default_value_t = RenderOptions::default().tile_size, value_parser = whole_u32(1, 4096))]
    pub tile_size: u32,
    /// Packet engine: rays per stage queue before it is traced, 8 to 1048576 (the image does
    /// not depend on it; the arena per worker grows with it).
    #[arg(long, value_name = "N", default_value_t = RenderOptions::default().queue_capacity as u32, value_parser = whole_u32(8, 1_048_576))]
    pub queue_capacity: u32,
    /// Write a JSON summary: rays per kind (and as estimated), time per phase, Mrays/s, the
    /// settings, non-finite samples, effects [default: none].
    #[arg(long, value_name = "FILE.json")]
    pub stats: Option<PathBuf>,
    /// Engine: `packet` (SIMD packets and wavefront stages), `scalar` (the reference, one ray
    /// at a time) or `scalar64` (the reference in double precision).
    #[arg(long, value_enum, default_value_t = EngineArg::Packet)]
    pub engine: EngineArg,
    /// Packet engine: the layout of its acceleration structure, `fast` (leaves of ready SoA
    /// batches, exact 8-wide nodes) or `compact` (leaves storing shared corners once, child
    /// boxes quantised to bytes: less memory, somewhat slower tracing). Same image either way.
    #[arg(long, value_enum, default_value_t = AccelArg::Fast)]
    pub accel: AccelArg,
    /// Sampling pattern of pixels, sphere lights and gloss: `jittered` (one random point per
    /// cell), `uniform` (independent random points) or `regular` (cell centres), for
    /// experiments. Not a scene-file setting.
    #[arg(long, value_enum, default_value_t = PatternArg::Jittered)]
    pub pattern: PatternArg,
    /// Pick the smallest sample counts (AA, light, gloss) whose low-resolution preview reaches
    /// this PSNR in dB against a preview reference, over the image and over each effect's
    /// region; report them and render with them. They replace the scene file's [default: off].
    #[arg(long, value_name = "DB", value_parser = positive_finite("a positive number of dB, e.g. 40"),
          conflicts_with_all = ["aa", "light_samples", "gloss_samples"])]
    pub target_psnr: Option<f64>,
    /// Width of the --target-psnr preview in pixels, 1 to 32768 (same framing).
    #[arg(long, value_name = "W", default_value_t = 160, value_parser = whole_u32(1, 32768), requires = "target_psnr")]
    pub preview_width: u32,
    /// N of every effect in the --target-psnr preview reference, 1 to 64 (lowered where the
    /// reference would cost more than its stated multiple of the 1-sample preview).
    #[arg(long, value_name = "N", default_value_t = 8, value_parser = whole_u32(1, 64), requires = "target_psnr")]
    pub preview_reference: u32,
    /// Count secondary rays that hit their own surface (self-intersection; reported in the
    /// summary and `--stats`, 0 included; costs one primitive test per secondary ray) [default: off].
    #[arg(long)]
    pub self_hits: bool,
    /// Ray–triangle test of both engines: `watertight` (Woop–Benthin–Wald: no ray slips
    /// between triangles that share an edge or vertex) or `moeller` (Möller–Trumbore,
    /// slightly faster, can leak at shared edges and vertices).
    #[arg(long, value_enum, default_value_t = TriangleTestArg::Watertight)]
    pub triangle_test: TriangleTestArg,
    /// Also render with the scalar reference and report how the two images differ (for
    /// `scalar` the other is `packet`; for `scalar64` it is the f32 `scalar`) [default: off].
    #[arg(long)]
    pub check_reference: bool,
    /// No progress bar, no estimate line and no summary [default: off].
    #[arg(long, short)]
    pub quiet: bool,
    /// Render job K (0-based, as SLURM_ARRAY_TASK_ID) of N into a partial file (-o FILE.partial)
    /// for `octoray merge`: a band of rows of about equal cost, or with --split samples a range
    /// of the AA grid's samples [default: the whole frame].
    #[arg(long, value_name = "K/N")]
    pub job: Option<String>,
    /// How --job splits the frame: `rows` (bands of whole tiles) or `samples` (contiguous
    /// ranges of the AA grid's samples, for frames whose cost is one object) [default: rows].
    #[arg(long, value_enum)]
    pub split: Option<job::SplitArg>,
    /// How --job --split rows chooses its bands: `balanced` (of about equal cost, from a
    /// low-resolution preview) or `equal` (of equal height, as a baseline to compare the
    /// balance against); every job of a frame must use the same [default: balanced].
    #[arg(long, value_enum)]
    pub bands: Option<job::BandsArg>,
    /// Render only the AA samples A <= s < B of the aa×aa grid (each weighted 1/aa² as in the
    /// whole render) into a partial file: parts of ranges that together make 0..aa² merge into
    /// the whole render [default: all samples].
    #[arg(long, value_name = "A..B")]
    pub samples: Option<String>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum PatternArg {
    Jittered,
    Uniform,
    Regular,
}

impl PatternArg {
    pub(crate) fn pattern(self) -> SamplePattern {
        match self {
            PatternArg::Jittered => SamplePattern::Jittered,
            PatternArg::Uniform => SamplePattern::Uniform,
            PatternArg::Regular => SamplePattern::Regular,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum TriangleTestArg {
    Moeller,
    Watertight,
}

impl TriangleTestArg {
    pub(crate) fn test(self) -> TriangleTest {
        match self {
            TriangleTestArg::Moeller => TriangleTest::Moeller,
            TriangleTestArg::Watertight => TriangleTest::Watertight,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum AccelArg {
    Fast,
    Compact,
}

impl AccelArg {
    pub(crate) fn layout(self) -> AccelLayout {
        match self {
            AccelArg::Fast => AccelLayout::Fast,
            AccelArg::Compact => AccelLayout::Compact,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum EngineArg {
    Packet,
    Scalar,
    Scalar64,
}

impl EngineArg {
    pub(crate) fn engine(self) -> Engine {
        match self {
            EngineArg::Packet => Engine::Packet,
            EngineArg::Scalar => Engine::Scalar,
            EngineArg::Scalar64 => Engine::Scalar64,
        }
    }
}
