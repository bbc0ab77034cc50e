//! How the N×N samples of a pixel, a sphere light or a gloss lobe are placed in [0, 1)²: a
//! render setting of the scene. Where each pattern puts its points is `sampling::pattern`.

/// Where the points of every N×N sample grid (pixels, sphere lights, gloss lobes) lie: the
/// scene's `pattern` setting, jittered by default.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum SamplePattern {
    /// One uniform point in each of the N×N cells.
    #[default]
    Jittered,
    /// N² independent uniform points on the whole square.
    Uniform,
    /// The centres of the N×N cells (no randomness).
    Regular,
}

impl SamplePattern {
    pub const ALL: [SamplePattern; 3] = [SamplePattern::Jittered, SamplePattern::Uniform, SamplePattern::Regular];

    pub fn name(self) -> &'static str {
        match self {
            SamplePattern::Jittered => "jittered",
            SamplePattern::Uniform => "uniform",
            SamplePattern::Regular => "regular",
        }
    }

    /// Parses a pattern's name (`jittered`, `uniform`, `regular`).
    pub fn parse(s: &str) -> Option<SamplePattern> {
        SamplePattern::ALL.into_iter().find(|p| p.name() == s)
    }
}
