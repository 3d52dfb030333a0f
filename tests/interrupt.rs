//! Interruption: SIGTERM at points spread over a run of `render` (through rendering and the
//! EXR write) and of `sweep` leaves no temporary file and no partial output: the basis is either
//! absent or complete (it loads and equals an uninterrupted run), a frame folder holds only
//! complete frames, and an interrupted process exits with 130.

mod common;
use common::*;
use relight::BasisSet;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn relight() -> Command {
    Command::new(env!("CARGO_BIN_EXE_relight"))
}

/// Names in `dir` that look like an unfinished write (`.NAME.tmp-PID`).
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect()
}

/// Runs `args` in `dir`, sends SIGTERM after `delay`, returns the exit code (None: killed by a
/// signal the handler did not catch, which would be a failure).
fn run_and_terminate(dir: &Path, args: &[&str], delay: Duration) -> Option<i32> {
    let mut child = relight().args(args).current_dir(dir).spawn().unwrap();
    std::thread::sleep(delay);
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    child.wait().unwrap().code()
}

/// Runs `args` in `dir` to completion (it must succeed) and returns how long it took.
fn timed_run(dir: &Path, args: &[&str]) -> Duration {
    let start = Instant::now();
    assert!(relight()
        .args(args)
        .current_dir(dir)
        .status()
        .unwrap()
        .success());
    start.elapsed()
}

/// `n` delays spread over `(0, total)`, at the golden-ratio sequence's points (so they fall at
/// uneven places in every phase of the run).
fn delays(total: Duration, n: usize) -> Vec<Duration> {
    (1..=n)
        .map(|i| total.mul_f64((i as f64 * 0.618_033_988_75).fract()))
        .collect()
}

#[test]
fn sigterm_during_render_leaves_no_partial_basis() {
    let dir = tempfile::tempdir().unwrap();
    // Large enough that writing the EXR takes a visible share of the run.
    let text = two_spheres(720, 540, 1) + &ambient([0.05, 0.05, 0.05]);
    std::fs::write(dir.path().join("scene.toml"), text).unwrap();
    let args = ["render", "scene.toml", "-o", "basis.exr"];
    let total = timed_run(dir.path(), &args);
    let reference = BasisSet::load(&dir.path().join("basis.exr")).unwrap();
    let bits = |b: &BasisSet| b.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let mut interrupted = 0;
    for delay in delays(total, 12) {
        std::fs::remove_file(dir.path().join("basis.exr")).ok();
        let code = run_and_terminate(dir.path(), &args, delay);
        assert!(
            matches!(code, Some(0) | Some(130)),
            "{delay:?}: exit {code:?}"
        );
        interrupted += (code == Some(130)) as usize;
        assert_eq!(temporaries(dir.path()), Vec::<String>::new(), "{delay:?}");
        let path = dir.path().join("basis.exr");
        if path.exists() {
            let basis = BasisSet::load(&path).unwrap();
            assert_eq!(bits(&basis), bits(&reference), "{delay:?}");
        } else {
            assert_eq!(code, Some(130), "{delay:?}: no basis but success");
        }
    }
    assert!(
        interrupted > 0,
        "no run was interrupted: the delays miss the run"
    );
}

#[test]
fn sigterm_during_sweep_leaves_only_complete_frames() {
    let dir = tempfile::tempdir().unwrap();
    let text = two_spheres(320, 240, 1);
    std::fs::write(dir.path().join("scene.toml"), text).unwrap();
    std::fs::write(
        dir.path().join("fade.toml"),
        "frames = 40\nparameter = \"light.key.intensity\"\nfrom = 0.0\nto = 30.0\nformat = \"exr\"\n",
    )
    .unwrap();
    timed_run(dir.path(), &["render", "scene.toml", "-o", "basis.exr"]);
    let args = ["sweep", "basis.exr", "fade.toml", "-o", "frames"];
    let total = timed_run(dir.path(), &args);
    let frames = dir.path().join("frames");
    let complete: Vec<_> = (0..40)
        .map(|i| relight::io::read_exr_rgb(&frames.join(format!("frame_{i:04}.exr"))).unwrap())
        .collect();
    for delay in delays(total, 8) {
        std::fs::remove_dir_all(&frames).ok();
        let code = run_and_terminate(dir.path(), &args, delay);
        assert!(
            matches!(code, Some(0) | Some(130)),
            "{delay:?}: exit {code:?}"
        );
        if !frames.exists() {
            continue;
        }
        assert_eq!(temporaries(&frames), Vec::<String>::new(), "{delay:?}");
        for entry in std::fs::read_dir(&frames).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let i: usize = name["frame_".len()..name.len() - 4].parse().unwrap();
            let image = relight::io::read_exr_rgb(&path).unwrap();
            assert_eq!(image, complete[i], "{delay:?}: {name} differs");
        }
    }
}
