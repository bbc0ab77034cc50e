//! The instruction set octoray's vector code runs with, found at run time. Nothing about the
//! CPU is fixed when octoray is compiled: a binary, a crate that depends on octoray and the
//! Python package all run their kernels compiled for AVX2 and FMA (x86-64-v3), which every
//! x86-64 CPU since Haswell (2013) and Zen (2017) has, and check once that the CPU has them.
//!
//! The kernels are compiled for AVX2 by `#[target_feature]` on the functions that do the
//! work ([`AVX2_FEATURES`] lists what they enable); the vector types' methods inline into them.
//! Public entry points check [`require`] first, so a CPU without AVX2 gets a message
//! naming what it lacks instead of an illegal instruction.

use std::sync::OnceLock;

/// The instruction sets a CPU can offer octoray, from the lowest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// Below x86-64-v3 (no AVX2 or no FMA): octoray's kernels cannot run.
    Baseline,
    /// x86-64-v3: AVX2, FMA, BMI1/2, LZCNT (Haswell and Zen on): what the kernels are built for.
    Avx2,
    /// x86-64-v4: AVX-512 F, BW, CD, DQ and VL besides. The kernels still run their AVX2 form
    /// there (octoray has no AVX-512 kernels).
    Avx512,
    /// Not x86-64: the vectors are wide's portable form for the architecture (NEON on
    /// aarch64), chosen when octoray is compiled.
    Portable,
}

impl Isa {
    /// The name `octoray info` and `--stats` print.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "x86-64 without AVX2",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
            Isa::Portable => "portable",
        }
    }
}

/// What the kernels' `#[target_feature]` enables (x86-64-v3 without MOVBE and F16C, which
/// they do not use).
pub const AVX2_FEATURES: &str = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt";

/// The widest instruction set this CPU has (and the operating system saves the registers of).
pub fn detected() -> Isa {
    static DETECTED: OnceLock<Isa> = OnceLock::new();
    *DETECTED.get_or_init(detect)
}

fn detect() -> Isa {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        let v3 = has!("avx")
            && has!("avx2")
            && has!("fma")
            && has!("bmi1")
            && has!("bmi2")
            && has!("lzcnt")
            && has!("popcnt");
        let v4 = has!("avx512f") && has!("avx512bw") && has!("avx512cd") && has!("avx512dq") && has!("avx512vl");
        match (v3, v4) {
            (false, _) => Isa::Baseline,
            (true, false) => Isa::Avx2,
            (true, true) => Isa::Avx512,
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        Isa::Portable
    }
}

/// The instruction set the kernels run with: AVX2 on x86-64 (also where the CPU has AVX-512),
/// the portable vectors elsewhere; `None` on an x86-64 CPU without AVX2.
pub fn in_use() -> Option<Isa> {
    match detected() {
        Isa::Baseline => None,
        Isa::Avx2 | Isa::Avx512 => Some(Isa::Avx2),
        Isa::Portable => Some(Isa::Portable),
    }
}

/// Why this CPU cannot run octoray's kernels, if it cannot.
pub fn unsupported() -> Option<String> {
    in_use().is_none().then(|| {
        let mut lacks = Vec::new();
        #[cfg(target_arch = "x86_64")]
        for (name, has) in [
            ("avx", std::arch::is_x86_feature_detected!("avx")),
            ("avx2", std::arch::is_x86_feature_detected!("avx2")),
            ("fma", std::arch::is_x86_feature_detected!("fma")),
            ("bmi1", std::arch::is_x86_feature_detected!("bmi1")),
            ("bmi2", std::arch::is_x86_feature_detected!("bmi2")),
            ("lzcnt", std::arch::is_x86_feature_detected!("lzcnt")),
            ("popcnt", std::arch::is_x86_feature_detected!("popcnt")),
        ] {
            if !has {
                lacks.push(name);
            }
        }
        format!(
            "octoray's kernels need an x86-64 CPU with AVX2 and FMA (x86-64-v3: Intel Haswell, AMD Zen or later); \
             this one lacks {}",
            lacks.join(", ")
        )
    })
}

/// Panics with [`unsupported`]'s message on a CPU that cannot run the kernels; a load and a
/// branch otherwise. Every public entry into vector code calls it before entering.
#[inline(always)]
pub fn require() {
    if detected() == Isa::Baseline {
        refuse()
    }
}

#[cold]
#[inline(never)]
fn refuse() -> ! {
    panic!("{}", unsupported().unwrap_or_default())
}
