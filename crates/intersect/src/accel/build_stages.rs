//! Where a packet BVH's build spends its time, stage by stage (a clock read between stages,
//! nothing inside them, so timing costs the build nothing measurable).

use std::time::Instant;

/// Seconds each stage of [`PacketBvh::build_layout`](super::PacketBvh::build_layout) took.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BuildStages {
    /// Every primitive's box as a build reference, and the root's bounds.
    pub references: f64,
    /// The binned SAH tree: binning, split choice and partitioning, node after node.
    pub sah: f64,
    /// The binary nodes written depth first, and the primitive ids in leaf order.
    pub layout: f64,
    /// The leaves' SoA batches (or packed words) made from the leaf ranges.
    pub leaves: f64,
    /// The 8-wide tree collapsed from the binary one.
    pub collapse: f64,
    /// The 8-wide nodes quantised (the compact layout; 0 otherwise).
    pub quantise: f64,
}

impl BuildStages {
    /// Every stage's name and seconds, in build order.
    pub fn stages(&self) -> [(&'static str, f64); 6] {
        [
            ("references", self.references),
            ("sah", self.sah),
            ("layout", self.layout),
            ("leaves", self.leaves),
            ("collapse", self.collapse),
            ("quantise", self.quantise),
        ]
    }

    /// Seconds of all stages.
    pub fn total(&self) -> f64 {
        self.stages().iter().map(|s| s.1).sum()
    }

    /// Both builds' seconds, stage by stage (several trees built one after the other).
    pub fn plus(&self, o: &BuildStages) -> BuildStages {
        BuildStages {
            references: self.references + o.references,
            sah: self.sah + o.sah,
            layout: self.layout + o.layout,
            leaves: self.leaves + o.leaves,
            collapse: self.collapse + o.collapse,
            quantise: self.quantise + o.quantise,
        }
    }
}

/// A clock read between stages: [`lap`](Self::lap) gives the seconds since the last lap.
pub(crate) struct Laps(Instant);

impl Laps {
    pub fn start() -> Self {
        Laps(Instant::now())
    }
    pub fn lap(&mut self) -> f64 {
        let now = Instant::now();
        let s = now.duration_since(self.0).as_secs_f64();
        self.0 = now;
        s
    }
}
