//! The instruction set octoray's vector code runs with, chosen at run time. Nothing about the
//! CPU is fixed when octoray is compiled: a binary, a crate that depends on octoray and the
//! Python package all carry the same kernels and pick among them when they start.
//!
//! * **AVX2** (x86-64-v3: AVX2, FMA, BMI1/2, LZCNT; every x86-64 CPU since Haswell and Zen):
//!   every kernel, traversal and shading stage is compiled for it by `#[target_feature]` on
//!   the functions that do the work ([`AVX2_FEATURES`]); the vector types' methods inline
//!   into them.
//! * **AVX-512** (x86-64-v4's F, BW, CD, DQ and VL besides): the one-ray traversal (the path of
//!   every incoherent ray, from `Accel::intersect1` and from the packet engine's scattered
//!   lanes) has a second copy compiled with [`AVX512_FEATURES`]: the same source, so the same
//!   arithmetic and the same hits, with the node test's comparisons in mask registers and 32
//!   vector registers for the ray's broadcast planes. Everything else runs its AVX2 form there.
//!
//! The widest set the CPU has is used unless the variable [`ISA_VAR`] (`OCTORAY_ISA=avx2`)
//! names a lower one. Public entry points check [`require`] first, so a CPU without AVX2 gets
//! a message naming what it lacks instead of an illegal instruction.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU8, Ordering};

/// The instruction sets a CPU can offer octoray, from the lowest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// Below x86-64-v3 (no AVX2 or no FMA): octoray's kernels cannot run.
    Baseline,
    /// x86-64-v3: AVX2, FMA, BMI1/2, LZCNT (Haswell and Zen on): what every kernel is built for.
    Avx2,
    /// x86-64-v4: AVX-512 F, BW, CD, DQ and VL besides: the one-ray traversal's own copy runs.
    Avx512,
    /// Not x86-64: the vectors are wide's portable form for the architecture (NEON on
    /// aarch64), chosen when octoray is compiled.
    Portable,
}

impl Isa {
    /// The name `octoray info`, `--stats` and [`ISA_VAR`] use.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "x86-64 without AVX2",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
            Isa::Portable => "portable",
        }
    }

    const fn code(self) -> u8 {
        self as u8 + 1
    }

    fn from_code(c: u8) -> Option<Isa> {
        [Isa::Baseline, Isa::Avx2, Isa::Avx512, Isa::Portable].get(usize::from(c).checked_sub(1)?).copied()
    }
}

/// What the AVX2 kernels' `#[target_feature]` enables (x86-64-v3 without MOVBE and F16C,
/// which they do not use).
pub const AVX2_FEATURES: &str = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt";

/// What the AVX-512 copy's `#[target_feature]` enables: AVX2's set and x86-64-v4's AVX-512.
pub const AVX512_FEATURES: &str = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,avx512f,avx512bw,avx512cd,avx512dq,avx512vl";

/// The environment variable that caps the instruction set: `avx2` runs the AVX2 kernels on a
/// CPU with AVX-512 (how the tests check both paths on one machine); `avx512` is the default
/// where the CPU has it. Read once, when the kernels are first used.
pub const ISA_VAR: &str = "OCTORAY_ISA";

/// The widest instruction set this CPU has (and the operating system saves the registers of).
pub fn detected() -> Isa {
    static DETECTED: OnceLock<Isa> = OnceLock::new();
    *DETECTED.get_or_init(detect)
}

fn detect() -> Isa {
    if cfg!(not(target_arch = "x86_64")) {
        Isa::Portable
    } else if !missing(AVX2_FEATURES).is_empty() {
        Isa::Baseline
    } else if !missing(AVX512_FEATURES).is_empty() {
        Isa::Avx2
    } else {
        Isa::Avx512
    }
}

/// The instruction set `name` (as [`ISA_VAR`] or a flag spells it) asks for, if this CPU can
/// run it; otherwise what is wrong, in words.
pub fn parse(name: &str) -> Result<Isa, String> {
    let want = match name.trim().to_ascii_lowercase().as_str() {
        "avx2" => Isa::Avx2,
        "avx512" => Isa::Avx512,
        _ => return Err(format!("unknown instruction set '{name}': expected avx2 or avx512")),
    };
    match detected() {
        Isa::Portable => Err(format!("instruction set '{name}' is x86-64's; this CPU is not x86-64")),
        Isa::Baseline => Err(unsupported().unwrap_or_default()),
        have if want > have => Err(format!(
            "instruction set '{name}' asked for, but this CPU has only {} (it lacks {})",
            have.name(),
            missing(AVX512_FEATURES).join(", ")
        )),
        _ => Ok(want),
    }
}

/// What [`ISA_VAR`] asks for: `Ok(None)` when it is unset or empty.
pub fn from_env() -> Result<Option<Isa>, String> {
    match std::env::var(ISA_VAR) {
        Err(std::env::VarError::NotPresent) => Ok(None),
        Err(std::env::VarError::NotUnicode(v)) => Err(format!("{ISA_VAR}={v:?}: expected avx2 or avx512")),
        Ok(v) if v.trim().is_empty() => Ok(None),
        Ok(v) => parse(&v).map(Some).map_err(|e| format!("{ISA_VAR}: {e}")),
    }
}

/// The set the kernels run with, as a code of [`Isa`]; 0 until first chosen.
static CHOSEN: AtomicU8 = AtomicU8::new(0);

/// Chooses the instruction set from the CPU and [`ISA_VAR`] now (it is otherwise chosen when
/// the kernels are first used) and returns it, or why `ISA_VAR` cannot be honoured (the CLI
/// and the Python package report that as an error; the kernels alone warn once on stderr
/// and use the widest set the CPU has).
pub fn choose() -> Result<Isa, String> {
    let widest = detected();
    let picked = from_env()?.unwrap_or(widest);
    CHOSEN.store(picked.code(), Ordering::Relaxed);
    Ok(picked)
}

#[cold]
fn chosen_slow() -> Isa {
    static WARNED: OnceLock<()> = OnceLock::new();
    match choose() {
        Ok(isa) => isa,
        Err(why) => {
            WARNED.get_or_init(|| eprintln!("octoray: {why}; using {}", detected().name()));
            CHOSEN.store(detected().code(), Ordering::Relaxed);
            detected()
        }
    }
}

#[inline(always)]
fn chosen() -> Isa {
    Isa::from_code(CHOSEN.load(Ordering::Relaxed)).unwrap_or_else(chosen_slow)
}

/// The instruction set the kernels run with: the widest this CPU has, or what [`ISA_VAR`]
/// lowers it to; `None` on an x86-64 CPU without AVX2.
pub fn in_use() -> Option<Isa> {
    match chosen() {
        Isa::Baseline => None,
        isa => Some(isa),
    }
}

/// True when the one-ray traversal runs its AVX-512 copy: one load and a compare, read once
/// per traversal call.
#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(crate) fn avx512() -> bool {
    CHOSEN.load(Ordering::Relaxed) == Isa::Avx512.code()
}

/// The features of `set` (a `#[target_feature]` list) this CPU lacks (none off x86-64, where
/// no set is asked for).
#[cfg_attr(not(target_arch = "x86_64"), allow(unused_mut))]
fn missing(set: &str) -> Vec<&'static str> {
    let mut lacks = Vec::new();
    // Each name once: `is_x86_feature_detected!` takes only a literal.
    #[cfg(target_arch = "x86_64")]
    macro_rules! detected {
        ($($f:tt),*) => { [$(($f, std::arch::is_x86_feature_detected!($f))),*] };
    }
    #[cfg(target_arch = "x86_64")]
    for (name, has) in detected!(
        "avx", "avx2", "fma", "bmi1", "bmi2", "lzcnt", "popcnt", "avx512f", "avx512bw", "avx512cd", "avx512dq",
        "avx512vl"
    ) {
        if !has && set.split(',').any(|f| f == name) {
            lacks.push(name);
        }
    }
    let _ = set;
    lacks
}

/// Why this CPU cannot run octoray's kernels, if it cannot.
pub fn unsupported() -> Option<String> {
    (detected() == Isa::Baseline).then(|| {
        format!(
            "octoray's kernels need an x86-64 CPU with AVX2 and FMA (x86-64-v3: Intel Haswell, AMD Zen or later); \
             this one lacks {}",
            missing(AVX2_FEATURES).join(", ")
        )
    })
}

/// Panics with [`unsupported`]'s message on a CPU that cannot run the kernels; a load and a
/// branch otherwise (the codes of the sets that can run are above Baseline's). Every public
/// entry into vector code calls it before entering.
#[inline(always)]
pub fn require() {
    if CHOSEN.load(Ordering::Relaxed) <= Isa::Baseline.code() {
        choose_or_refuse()
    }
}

#[cold]
#[inline(never)]
fn choose_or_refuse() {
    if chosen_slow() == Isa::Baseline {
        panic!("{}", unsupported().unwrap_or_default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_unknown_ones_are_refused() {
        for isa in [Isa::Avx2, Isa::Avx512] {
            match parse(isa.name()) {
                Ok(got) => assert_eq!(got, isa),
                Err(e) => {
                    // Only a set above what this CPU has may be refused, and the message says so.
                    assert!(isa > detected(), "{e}");
                    assert!(e.contains("asked for, but this CPU has only") || e.contains("not x86-64"), "{e}");
                }
            }
        }
        assert_eq!(parse(" AVX2 ").ok(), (detected() != Isa::Portable).then_some(Isa::Avx2));
        let e = parse("sse4").unwrap_err();
        assert_eq!(e, "unknown instruction set 'sse4': expected avx2 or avx512");
    }

    #[test]
    fn codes_round_trip() {
        for isa in [Isa::Baseline, Isa::Avx2, Isa::Avx512, Isa::Portable] {
            assert_eq!(Isa::from_code(isa.code()), Some(isa));
        }
        assert_eq!(Isa::from_code(0), None);
        assert_eq!(Isa::from_code(9), None);
    }

    #[test]
    fn the_set_in_use_is_one_the_cpu_has() {
        let used = in_use();
        assert_eq!(used.is_none(), detected() == Isa::Baseline);
        if let Some(u) = used {
            assert!(u <= detected() || u == Isa::Portable);
        }
    }
}
