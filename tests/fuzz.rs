//! A bounded fuzz run over every loader (scene, lighting, sweep, OBJ, MERL, HDR and EXR maps,
//! basis files): mutations of the repository's own files and arbitrary bytes, plus the corpus
//! the long campaign keeps (`cargo bench --bench fuzz`, see `tests/fuzz/targets.rs`). Each input
//! must be accepted or refused in one line; a panic fails the test, and an allocation over 1 GiB
//! aborts it (the capped allocator below): sizes declared in files must be checked first.

#[path = "fuzz/targets.rs"]
mod targets;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use targets::{check, corpus_dir, input, targets, CappedAllocator, Target};

#[global_allocator]
static ALLOCATOR: CappedAllocator = CappedAllocator;

/// Runs `cases` inputs of `target`; the failure names the target and shows the input.
fn fuzz(target: &Target, cases: u32) {
    targets::limit_budget();
    let dir = tempfile::tempdir().unwrap();
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let result = runner.run(&input(target, 6, 512), |bytes| {
        check(target, &bytes, dir.path()).map_err(TestCaseError::fail)
    });
    if let Err(e) = result {
        panic!("{}: {e}", target.name);
    }
}

fn target(name: &str) -> Target {
    targets().into_iter().find(|t| t.name == name).unwrap()
}

// Text loaders are fast: more cases. Binary ones decode up to a few hundred KiB per case.
#[test]
fn scene_files() {
    fuzz(&target("scene"), 512);
}

#[test]
fn lighting_files() {
    fuzz(&target("lighting"), 512);
}

#[test]
fn sweep_files() {
    fuzz(&target("sweep"), 512);
}

#[test]
fn obj_meshes() {
    fuzz(&target("obj"), 256);
}

#[test]
fn merl_tables() {
    fuzz(&target("merl"), 128);
}

#[test]
fn hdr_maps() {
    fuzz(&target("hdr"), 256);
}

#[test]
fn exr_maps() {
    fuzz(&target("exr_map"), 96);
}

#[test]
fn gltf_files() {
    fuzz(&target("gltf"), 256);
}

#[test]
fn basis_files() {
    fuzz(&target("basis"), 96);
}

#[test]
fn the_kept_corpus_is_accepted_or_refused_in_one_line() {
    targets::limit_budget();
    let dir = tempfile::tempdir().unwrap();
    let mut replayed = 0;
    for target in targets() {
        let Ok(entries) = std::fs::read_dir(corpus_dir(&target)) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            let bytes = std::fs::read(&path).unwrap();
            if let Err(e) = check(&target, &bytes, dir.path()) {
                panic!("{}: {e}", path.display());
            }
            replayed += 1;
        }
    }
    eprintln!("replayed {replayed} corpus inputs");
}
