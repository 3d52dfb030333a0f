//! The long fuzz campaign over every loader (the targets of `tests/fuzz/targets.rs`):
//! `FUZZ_SECONDS=1800 cargo bench --bench fuzz` runs the targets in turn for that long (60 s by
//! default; `FUZZ_TARGET=NAME` for one target), counts the inputs, and keeps in `tests/fuzz_corpus/<target>/` one input per new
//! kind of refusal (the message with its numbers and quoted parts blanked), at most 16 per
//! target and 64 KiB each, which `cargo test` then replays. A panic or a bad refusal is saved as
//! `failure-<n>.bin` and reported; the exit status is non-zero if there was any.

#[path = "../tests/fuzz/targets.rs"]
mod targets;

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::collections::HashSet;
use std::time::{Duration, Instant};
use targets::{corpus_dir, input, targets, CappedAllocator, Target};

#[global_allocator]
static ALLOCATOR: CappedAllocator = CappedAllocator;

/// Inputs kept per target: enough to cover each kind of refusal once.
const CORPUS_PER_TARGET: usize = 16;

/// The largest input kept (the repository should not grow by whole mutated basis files).
const CORPUS_MAX_BYTES: usize = 64 << 10;

/// A refusal's kind: the message with digits and quoted or backticked parts blanked.
fn kind(message: &str) -> String {
    let mut out = String::new();
    let mut quoted = None;
    for c in message.chars() {
        match quoted {
            Some(q) if c == q => quoted = None,
            Some(_) => {}
            None if c == '\'' || c == '`' || c == '"' => quoted = Some(c),
            None if c.is_ascii_digit() => {
                if !out.ends_with('#') {
                    out.push('#')
                }
            }
            None => out.push(c),
        }
    }
    out.chars().take(120).collect()
}

struct Tally {
    inputs: u64,
    refused: u64,
    kinds: HashSet<String>,
    kept: usize,
    failures: usize,
}

fn main() {
    let seconds: u64 = std::env::var("FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    targets::limit_budget();
    let deadline = Instant::now() + Duration::from_secs(seconds);
    // FUZZ_TARGET=NAME runs that target alone.
    let only = std::env::var("FUZZ_TARGET").ok();
    let targets: Vec<Target> = targets()
        .into_iter()
        .filter(|t| only.as_deref().is_none_or(|o| o == t.name))
        .collect();
    assert!(!targets.is_empty(), "FUZZ_TARGET names no target");
    let dir = tempfile::tempdir().unwrap();
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let strategies: Vec<_> = targets.iter().map(|t| input(t, 12, 4096)).collect();
    let mut tallies: Vec<Tally> = targets
        .iter()
        .map(|t| {
            let kept = std::fs::read_dir(corpus_dir(t)).map_or(0, |d| d.count());
            Tally {
                inputs: 0,
                refused: 0,
                kinds: HashSet::new(),
                kept,
                failures: 0,
            }
        })
        .collect();
    std::panic::set_hook(Box::new(|_| {})); // panics are counted, not printed per input
    'campaign: loop {
        for (k, target) in targets.iter().enumerate() {
            // A slice of time per target per round, so that slow decoders get their share.
            let slice = Instant::now() + Duration::from_millis(500);
            while Instant::now() < slice {
                if Instant::now() >= deadline {
                    break 'campaign;
                }
                let bytes = strategies[k].new_tree(&mut runner).unwrap().current();
                run_one(target, &bytes, dir.path(), &mut tallies[k]);
            }
        }
    }
    let _ = std::panic::take_hook();
    report(&targets, &tallies, seconds);
    if tallies.iter().any(|t| t.failures > 0) {
        std::process::exit(1);
    }
}

fn run_one(target: &Target, bytes: &[u8], dir: &std::path::Path, tally: &mut Tally) {
    tally.inputs += 1;
    let path = dir.join(target.file_name);
    std::fs::write(&path, bytes).unwrap();
    let outcome = std::panic::catch_unwind(|| (target.run)(&path));
    let failure = match &outcome {
        Err(_) => Some("panicked".to_string()),
        Ok(Err(m)) if m.contains('\n') || m.is_empty() => Some(format!("bad refusal {m:?}")),
        _ => None,
    };
    let corpus = corpus_dir(target);
    if let Some(why) = failure {
        std::fs::create_dir_all(&corpus).unwrap();
        let file = corpus.join(format!("failure-{}.bin", tally.failures));
        std::fs::write(&file, bytes).unwrap();
        eprintln!("{}: {why}; input kept as {}", target.name, file.display());
        tally.failures += 1;
        return;
    }
    if let Ok(Err(message)) = outcome {
        tally.refused += 1;
        let small = bytes.len() <= CORPUS_MAX_BYTES;
        if tally.kinds.insert(kind(&message)) && small && tally.kept < CORPUS_PER_TARGET {
            std::fs::create_dir_all(&corpus).unwrap();
            std::fs::write(corpus.join(format!("{:02}.bin", tally.kept)), bytes).unwrap();
            tally.kept += 1;
        }
    }
}

fn report(targets: &[Target], tallies: &[Tally], seconds: u64) {
    println!("fuzz campaign: {seconds} s");
    println!("| target | inputs | refused | kinds of refusal | kept in corpus | failures |");
    println!("|---|---|---|---|---|---|");
    let mut total = 0;
    for (t, tally) in targets.iter().zip(tallies) {
        total += tally.inputs;
        println!(
            "| {} | {} | {} | {} | {} | {} |",
            t.name,
            tally.inputs,
            tally.refused,
            tally.kinds.len(),
            tally.kept,
            tally.failures
        );
    }
    println!("total inputs: {total}");
}
