//! The fuzz harness: every parser (TOML and NFF scenes, OBJ, PLY and glTF meshes, MTL
//! materials, PNG and JPEG textures, partial files) and the merge of partial files fed
//! proptest-drawn mutations of the shipped scenes and of tests/fuzz/corpus/. Each case must
//! not panic, must stay within its time and memory limits, and an error must name a file.
//! `cargo test` runs a fixed set of cases (a few minutes on 2 cores); a longer run and how to
//! keep what it finds: docs/fuzzing.md.

mod line_edits;
mod mutate;
mod runner;
mod targets;

#[global_allocator]
static ALLOCATOR: runner::Counting = runner::Counting;

/// Every input that ever failed, replayed: tests/fuzz/regressions/NAME/.
#[test]
fn fuzz_regressions_still_pass() {
    let replayed: usize = targets::TARGETS.iter().map(runner::replay_regressions).sum();
    eprintln!("replayed {replayed} regression inputs");
}

#[test]
fn fuzz_every_parser() {
    let budget = runner::Budget::from_env();
    let start = std::time::Instant::now();
    for t in targets::TARGETS {
        let t0 = std::time::Instant::now();
        runner::take_outcomes();
        let cases = runner::fuzz(t, &budget);
        let (loaded, refused) = runner::take_outcomes();
        eprintln!(
            "fuzz {}: {cases} cases in {:.1} s, no failure ({loaded} loaded, {refused} refused with an error)",
            t.name,
            t0.elapsed().as_secs_f64()
        );
    }
    eprintln!("fuzz: all targets in {:.1} s (seed {:#x})", start.elapsed().as_secs_f64(), budget.seed);
}
