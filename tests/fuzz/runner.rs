//! Running cases: each input is written into a case folder and loaded on a thread of its own,
//! under a time limit, with the memory it allocates counted (a counting global allocator), and
//! the invariants checked: no panic, no more time or memory than the per-case limits, and an
//! error names a file. Failures are shrunk by proptest and the smallest input saved.

use super::mutate::{self, Context, Mutation};
use super::targets::Target;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestError, TestRng, TestRunner};
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The system allocator, counting the bytes allocated now and the most since [`reset_peak`].
pub struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(by: usize) {
    let now = CURRENT.fetch_add(by, Ordering::Relaxed) + by;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is forwarded to the system allocator unchanged; only counters are kept.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        // SAFETY: as the caller promised for `l`.
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            grew(l.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        // SAFETY: as the caller promised for `l`.
        let p = unsafe { System.alloc_zeroed(l) };
        if !p.is_null() {
            grew(l.size());
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: `p` was allocated by `alloc` with `l`.
        unsafe { System.dealloc(p, l) };
        CURRENT.fetch_sub(l.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        // SAFETY: as the caller promised for `p`, `l` and `new`.
        let q = unsafe { System.realloc(p, l, new) };
        if !q.is_null() {
            if new >= l.size() {
                grew(new - l.size());
            } else {
                CURRENT.fetch_sub(l.size() - new, Ordering::Relaxed);
            }
        }
        q
    }
}

/// Cases run one at a time in the whole binary, so each one's memory is its own.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Longest a case may take.
pub const CASE_TIME: Duration = Duration::from_secs(10);

/// How one case went wrong.
pub type Failure = String;

/// Cases that loaded and cases that were refused with an error (both fine), counted.
static LOADED: AtomicUsize = AtomicUsize::new(0);
static REFUSED: AtomicUsize = AtomicUsize::new(0);

/// (loaded, refused) so far, and resets the counts.
pub fn take_outcomes() -> (usize, usize) {
    (LOADED.swap(0, Ordering::Relaxed), REFUSED.swap(0, Ordering::Relaxed))
}

/// Loads `data` as `target`'s input in `dir` and checks the invariants.
pub fn run_case(target: &Target, dir: &Path, data: &[u8]) -> Result<(), Failure> {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let path = dir.join(format!("case.{}", target.ext));
    std::fs::write(&path, data).map_err(|e| format!("cannot write the case: {e}"))?;
    let base = CURRENT.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let (tx, rx) = std::sync::mpsc::channel();
    let load = target.load;
    let p = path.clone();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| load(&p));
        let _ = tx.send(r);
    });
    let result = match rx.recv_timeout(CASE_TIME) {
        Ok(r) => r,
        Err(_) => return Err(format!("took more than {} s", CASE_TIME.as_secs())),
    };
    let peak = PEAK.load(Ordering::Relaxed).saturating_sub(base);
    let limit = (target.memory_limit)(data.len());
    if peak > limit {
        return Err(format!(
            "allocated {} MB at the peak, more than the case's limit of {} MB",
            peak >> 20,
            limit >> 20
        ));
    }
    match result {
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Err(format!("panicked: {msg}"))
        }
        Ok(Err(e)) if e.file.is_none() => Err(format!("the error names no file: {e}")),
        Ok(Err(_)) => {
            REFUSED.fetch_add(1, Ordering::Relaxed);
            Ok(())
        }
        Ok(Ok(())) => {
            LOADED.fetch_add(1, Ordering::Relaxed);
            Ok(())
        }
    }
}

/// A case folder: the files a case may name beside it (the scenes' meshes and textures, the
/// companions the target needs).
pub fn case_dir(target: &Target) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    #[cfg(unix)]
    for sub in ["meshes", "textures"] {
        std::os::unix::fs::symlink(scenes.join(sub), dir.path().join(sub)).expect("a symlink");
    }
    for (name, bytes) in target.companions {
        std::fs::write(dir.path().join(name), bytes).expect("a companion file");
    }
    std::fs::copy(scenes.join("textures/checker.png"), dir.path().join("checker.png")).expect("a texture");
    dir
}

/// How long and with what seed the fuzzing runs: `OCTORAY_FUZZ_SECONDS` (a time budget per
/// target) or `OCTORAY_FUZZ_CASES` (cases per target, default the target's CI count), and
/// `OCTORAY_FUZZ_SEED` (default fixed, so CI runs the same cases every time).
pub struct Budget {
    pub seconds: Option<u64>,
    pub cases: Option<u32>,
    pub seed: u64,
}

impl Budget {
    pub fn from_env() -> Budget {
        let var = |k: &str| std::env::var(k).ok().and_then(|v| v.trim().parse::<u64>().ok());
        Budget {
            seconds: var("OCTORAY_FUZZ_SECONDS"),
            cases: var("OCTORAY_FUZZ_CASES").map(|c| c.min(u32::MAX as u64) as u32),
            seed: var("OCTORAY_FUZZ_SEED").unwrap_or(0x0c70_4a71),
        }
    }
}

fn rng(seed: u64, round: u64) -> TestRng {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&round.to_le_bytes());
    TestRng::from_seed(RngAlgorithm::ChaCha, &bytes)
}

/// Fuzzes `target` within `budget`; returns the cases run, or panics with the failure and the
/// path of the saved (shrunk) input.
pub fn fuzz(target: &Target, budget: &Budget) -> u64 {
    let seeds = target.seeds();
    assert!(!seeds.is_empty(), "{}: no seed files", target.name);
    let dir = case_dir(target);
    let cx = Context { words: target.words, seeds: &seeds };
    let strategy = (any::<u32>(), prop::collection::vec(mutate::mutation(target.mutations), 1..8));
    let start = Instant::now();
    let per_round = budget.cases.unwrap_or(target.ci_cases);
    let mut total = 0u64;
    for round in 0.. {
        let config = Config {
            cases: per_round,
            failure_persistence: None,
            max_shrink_iters: 2000,
            max_shrink_time: 120_000,
            ..Config::default()
        };
        let mut runner = TestRunner::new_with_rng(config, rng(budget.seed, round));
        let result = runner.run(&strategy, |(seed, muts): (u32, Vec<Mutation>)| {
            let data = mutate::mutated(seed as usize, &muts, &cx);
            run_case(target, dir.path(), &data).map_err(TestCaseError::fail)
        });
        total += per_round as u64;
        if let Err(e) = result {
            let (why, (seed, muts)) = match e {
                TestError::Fail(why, v) => (why.to_string(), v),
                TestError::Abort(why) => panic!("{}: fuzzing aborted: {why}", target.name),
            };
            let data = mutate::mutated(seed as usize, &muts, &cx);
            let saved = save_crash(target, &data);
            panic!(
                "{}: {why}\n  input saved as {} (seed {}, mutations {muts:?}); keep it as a regression: \
                 move it to tests/fuzz/regressions/{}/",
                target.name,
                saved.display(),
                budget.seed,
                target.name
            );
        }
        let more_time = budget.seconds.is_some_and(|s| start.elapsed() < Duration::from_secs(s));
        if !more_time {
            break;
        }
    }
    total
}

/// Writes a failing input under target/fuzz-crashes/NAME/, named by its hash.
fn save_crash(target: &Target, data: &[u8]) -> PathBuf {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    data.hash(&mut h);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fuzz-crashes").join(target.name);
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("{:016x}.{}", h.finish(), target.ext));
    let _ = std::fs::write(&path, data);
    path
}

/// Every file in tests/fuzz/regressions/NAME/, replayed under the same invariants; returns
/// how many.
pub fn replay_regressions(target: &Target) -> usize {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz/regressions").join(target.name);
    let Ok(entries) = std::fs::read_dir(&folder) else { return 0 };
    let dir = case_dir(target);
    let visible = |p: &PathBuf| p.is_file() && !p.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.'));
    let mut files: Vec<PathBuf> = entries.flatten().map(|e| e.path()).filter(visible).collect();
    files.sort();
    for f in &files {
        let data = std::fs::read(f).expect("a regression file");
        if let Err(why) = run_case(target, dir.path(), &data) {
            panic!("{}: regression {} fails again: {why}", target.name, f.display());
        }
    }
    files.len()
}
