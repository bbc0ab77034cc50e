//! A rectangle of the image.

/// A rectangle of the image, [x0, x1) × [y0, y1) in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Region {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Region {
    pub fn full(width: u32, height: u32) -> Self {
        Region { x0: 0, y0: 0, x1: width, y1: height }
    }
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }
}

/// AA sample indices start ≤ s < end of a pixel's N×N grid (s = j·N + i: cell column i, row j).
/// A render of a range sums only those samples, each still weighted 1/N², so renders of ranges
/// that partition 0..N² add up to the whole render exactly (their fixed-point sums add).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleRange {
    pub start: u32,
    pub end: u32,
}

impl SampleRange {
    /// Every sample of an `aa`×`aa` grid.
    pub fn all(aa: u32) -> Self {
        SampleRange { start: 0, end: aa * aa }
    }
    pub fn len(&self) -> u32 {
        self.end - self.start
    }
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

impl std::fmt::Display for SampleRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}..{}", self.start, self.end)
    }
}
