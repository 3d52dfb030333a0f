//! Sharded and resumable renders, with local processes of the `relight` binary (no cluster):
//! n = 1, 2, 3 and 7 shards merge into exactly the single-process basis; a render killed
//! mid-way (SIGKILL: no handler runs) resumes from its tile checkpoints to exactly the
//! uninterrupted basis; wrong, duplicated and missing parts are refused by name; the shard
//! index is read from Slurm's and Kubernetes' variables as documented.

mod common;

use common::*;
use relight::BasisSet;
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn relight(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_relight"));
    command.args(args).current_dir(dir);
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_COUNT",
        "JOB_COMPLETION_INDEX",
    ] {
        command.env_remove(var);
    }
    command.envs(env.iter().copied());
    command.output().unwrap()
}

fn ok(output: Output) -> String {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

fn error(output: Output) -> String {
    assert!(!output.status.success(), "succeeded");
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// A scene with every kind of pixel float: a light, an area light, ambient, an SH environment
/// (so the background floats exist), a translucent and a glossy sphere; 70×50 pixels (5×4
/// tiles, the last row and column partial), seed `seed`.
fn write_scene(dir: &Path, name: &str, spp: u32, seed: u32) {
    let text = header(70, 50, spp, "sobol", [0.0, 1.0, 4.0], [0.0, 0.4, 0.0])
        .replace("seed = 3", &format!("seed = {seed}\nsh_order = 2"))
        + &lambert("floor", [0.5; 3])
        + &phong("gloss", [0.2, 0.3, 0.5], [0.4; 3], 60.0)
        + &subsurface("wax", "skin2", 20.0, None)
        + &ground(0.0, "floor")
        + &sphere([-0.6, 0.5, 0.0], 0.5, "gloss")
        + &sphere([0.6, 0.5, 0.0], 0.5, "wax")
        + &point("lamp", [1.0, 2.0, 1.5], 8.0, [1.0, 0.9, 0.8], [0.0, 0.0, 1.0])
        + "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-1.0, 2.5, -1.0]\nu = [2.0, 0.0, 0.0]\nv = [0.0, 0.0, 2.0]\nradiance = 2.0\n\n"
        + &ambient([0.05, 0.05, 0.06])
        + "[environment]\nsh = [[0.3, 0.3, 0.35], [0.1, 0.1, 0.1], [0.2, 0.2, 0.25], [0.0, 0.0, 0.0]]\nshadows = true\n";
    std::fs::write(dir.join(name), text).unwrap();
}

/// Asserts two bases hold the same terms, settings and floats, bit for bit (a single render
/// has no fingerprint: only shards and checkpointed renders carry one).
fn assert_identical(a: &BasisSet, b: &BasisSet, what: &str) {
    assert_eq!(a.terms, b.terms, "{what}");
    assert_eq!(a.rig, b.rig, "{what}");
    assert_eq!(
        (a.meta.width, a.meta.height, a.meta.spp, a.meta.seed),
        (b.meta.width, b.meta.height, b.meta.spp, b.meta.seed),
        "{what}"
    );
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert!(
        bits(a.data.as_slice().unwrap()) == bits(b.data.as_slice().unwrap()),
        "{what}: the term images differ"
    );
    let (ba, bb) = (
        a.background.as_ref().unwrap(),
        b.background.as_ref().unwrap(),
    );
    assert!(bits(ba.directions.as_slice().unwrap()) == bits(bb.directions.as_slice().unwrap()));
    assert!(bits(ba.throughput.as_slice().unwrap()) == bits(bb.throughput.as_slice().unwrap()));
}

#[test]
fn shards_merge_into_the_single_render_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d, "s.toml", 4, 1);
    ok(relight(d, &["render", "s.toml", "-o", "whole.exr"], &[]));
    let whole = BasisSet::load(&d.join("whole.exr")).unwrap();
    assert!(whole.data.iter().any(|&v| v > 0.0));
    for n in [1u32, 2, 3, 7] {
        let mut parts = Vec::new();
        for i in (0..n).rev() {
            let part = format!("part_{n}_{i}.exr");
            let out = ok(relight(
                d,
                &[
                    "render",
                    "s.toml",
                    "--shard",
                    &format!("{i}/{n}"),
                    "-o",
                    &part,
                ],
                &[],
            ));
            assert!(out.contains(&format!("shard {i}/{n}")), "{out}");
            parts.push(part);
        }
        // A shard alone is not the basis (with more than one shard).
        if n > 1 {
            let one = BasisSet::load(&d.join(&parts[0])).unwrap();
            assert_eq!(one.meta.shard.map(|s| s.count), Some(n));
            assert!(one.data != whole.data);
        }
        let merged = format!("merged_{n}.exr");
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(String::as_str));
        args.extend(["-o", &merged]);
        ok(relight(d, &args, &[]));
        let merged = BasisSet::load(&d.join(&merged)).unwrap();
        assert_eq!(merged.meta.shard, None);
        assert_identical(&merged, &whole, &format!("{n} shards"));
    }
}

#[test]
fn wrong_duplicated_and_missing_parts_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d, "s.toml", 2, 1);
    write_scene(d, "other_seed.toml", 2, 2);
    for i in 0..3 {
        ok(relight(
            d,
            &[
                "render",
                "s.toml",
                "--shard",
                &format!("{i}/3"),
                "-o",
                &format!("p{i}.exr"),
            ],
            &[],
        ));
    }
    ok(relight(
        d,
        &[
            "render",
            "other_seed.toml",
            "--shard",
            "1/3",
            "-o",
            "seed2.exr",
        ],
        &[],
    ));
    ok(relight(
        d,
        &["render", "s.toml", "--shard", "1/2", "-o", "half.exr"],
        &[],
    ));
    ok(relight(d, &["render", "s.toml", "-o", "whole.exr"], &[]));
    // The same scene text with another light colour: same size, spp, seed and terms.
    let text = std::fs::read_to_string(d.join("s.toml")).unwrap();
    std::fs::write(
        d.join("recoloured.toml"),
        text.replace("[1.0, 0.9, 0.8]", "[1.0, 0.5, 0.2]"),
    )
    .unwrap();
    ok(relight(
        d,
        &[
            "render",
            "recoloured.toml",
            "--shard",
            "2/3",
            "-o",
            "recoloured.exr",
        ],
        &[],
    ));
    for (parts, needle) in [
        (vec!["p0.exr", "p1.exr"], "missing shard(s) 2/3 (2 of 3 given)"),
        (vec!["p0.exr", "p1.exr", "p1.exr", "p2.exr"], "shard 1/3 is given twice: p1.exr and p1.exr"),
        (vec!["p0.exr", "seed2.exr", "p2.exr"], "seed2.exr: a shard of another render than p0.exr (size, spp, view rays or seed differ)"),
        (vec!["p0.exr", "p1.exr", "recoloured.exr"], "recoloured.exr: a shard of another render than p0.exr (the scene, its settings or the relight version differ)"),
        (vec!["p0.exr", "half.exr"], "half.exr: shard 1/2 of 2 shards, but p0.exr is one of 3"),
        (vec!["whole.exr", "p0.exr"], "whole.exr: not a shard of a sharded render"),
    ] {
        let mut args = vec!["merge"];
        args.extend(parts.iter().copied());
        args.extend(["-o", "out.exr"]);
        let e = error(relight(d, &args, &[]));
        assert!(e.contains(needle), "{parts:?}: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(!d.join("out.exr").exists());
    }
    for (shard, needle) in [
        ("3/3", "not below the count 3"),
        ("1/0", "count must be 1"),
        ("x", "is not i/n"),
    ] {
        let e = error(relight(
            d,
            &["render", "s.toml", "--shard", shard, "-o", "bad.exr"],
            &[],
        ));
        assert!(e.contains(needle), "{shard}: {e}");
    }
    let e = error(relight(
        d,
        &[
            "render", "s.toml", "--shard", "0/2", "--f16", "-o", "bad.exr",
        ],
        &[],
    ));
    assert!(e.contains("give --f16 to `relight merge`"), "{e}");
}

#[test]
fn the_shard_index_comes_from_slurm_and_kubernetes_variables() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d, "s.toml", 2, 1);
    ok(relight(d, &["render", "s.toml", "-o", "whole.exr"], &[]));
    // A Slurm array --array=1-3: task ids 1, 2, 3 are shards 0, 1, 2.
    for id in ["1", "2", "3"] {
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", id),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        let out = ok(relight(
            d,
            &[
                "render",
                "s.toml",
                "--shard",
                "auto",
                "-o",
                &format!("slurm_{id}.exr"),
            ],
            &slurm,
        ));
        let index = id.parse::<u32>().unwrap() - 1;
        assert!(out.contains(&format!("shard {index}/3")), "{out}");
    }
    ok(relight(
        d,
        &[
            "merge",
            "slurm_3.exr",
            "slurm_1.exr",
            "slurm_2.exr",
            "-o",
            "slurm.exr",
        ],
        &[],
    ));
    let whole = BasisSet::load(&d.join("whole.exr")).unwrap();
    assert_identical(
        &BasisSet::load(&d.join("slurm.exr")).unwrap(),
        &whole,
        "Slurm shards",
    );
    // A Kubernetes Indexed Job of 2 completions.
    for index in ["0", "1"] {
        let out = ok(relight(
            d,
            &[
                "render",
                "s.toml",
                "--shard",
                "auto/2",
                "-o",
                &format!("k8s_{index}.exr"),
            ],
            &[("JOB_COMPLETION_INDEX", index)],
        ));
        assert!(out.contains(&format!("shard {index}/2")), "{out}");
    }
    ok(relight(
        d,
        &["merge", "k8s_0.exr", "k8s_1.exr", "-o", "k8s.exr"],
        &[],
    ));
    assert_identical(
        &BasisSet::load(&d.join("k8s.exr")).unwrap(),
        &whole,
        "Kubernetes shards",
    );
    let e = error(relight(
        d,
        &["render", "s.toml", "--shard", "auto", "-o", "x.exr"],
        &[("JOB_COMPLETION_INDEX", "0")],
    ));
    assert!(e.contains("give the count as auto/N"), "{e}");
    let e = error(relight(
        d,
        &["render", "s.toml", "--shard", "auto", "-o", "x.exr"],
        &[],
    ));
    assert!(
        e.contains("neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX"),
        "{e}"
    );
}

#[test]
fn a_killed_render_resumes_to_the_uninterrupted_basis() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Slow enough on one thread that the kill lands with most tiles unrendered.
    write_scene(d, "s.toml", 256, 1);
    ok(relight(d, &["render", "s.toml", "-o", "whole.exr"], &[]));
    let tiles = d.join("resumed.exr.tiles");
    let mut child = Command::new(env!("CARGO_BIN_EXE_relight"))
        .args([
            "--threads",
            "1",
            "render",
            "s.toml",
            "--resume",
            "-o",
            "resumed.exr",
        ])
        .current_dir(d)
        .spawn()
        .unwrap();
    let count = |dir: &Path| {
        std::fs::read_dir(dir).map_or(0, |r| {
            r.filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".bin")
            })
            .count()
        })
    };
    let start = Instant::now();
    while count(&tiles) < 2 && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL: nothing in the process can tidy up
    child.wait().unwrap();
    let done = count(&tiles);
    assert!(
        (2..20).contains(&done),
        "{done} of 20 tiles checkpointed when killed"
    );
    assert!(!d.join("resumed.exr").exists());
    // The checkpoints belong to this scene at these settings: another spp is refused.
    let e = error(relight(
        d,
        &[
            "render",
            "s.toml",
            "--spp",
            "8",
            "--resume",
            "-o",
            "resumed.exr",
        ],
        &[],
    ));
    assert!(e.contains("another scene or other settings"), "{e}");
    assert_eq!(count(&tiles), done, "a refused run adds no tile of its own");
    let out = ok(relight(
        d,
        &["render", "s.toml", "--resume", "-o", "resumed.exr"],
        &[],
    ));
    assert!(out.contains("tiles resumed from checkpoints"), "{out}");
    assert!(
        !tiles.exists(),
        "the checkpoint folder is removed once the basis is written"
    );
    let whole = BasisSet::load(&d.join("whole.exr")).unwrap();
    assert_identical(
        &BasisSet::load(&d.join("resumed.exr")).unwrap(),
        &whole,
        "resumed",
    );
}

/// The directory of the `relight` binary under test, for `PATH`.
fn binary_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_BIN_EXE_relight"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn path_with_binary() -> String {
    format!(
        "{}:{}",
        binary_dir().display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

/// A folder laid out as the deploy scripts expect (`scene/scene.toml`), with a single render
/// of the scene beside it (`whole.exr`), and the repository.
fn shared_storage() -> (tempfile::TempDir, &'static Path) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("scene")).unwrap();
    write_scene(&d.join("scene"), "scene.toml", 2, 1);
    ok(relight(
        d,
        &["render", "scene/scene.toml", "-o", "whole.exr"],
        &[],
    ));
    (dir, Path::new(env!("CARGO_MANIFEST_DIR")))
}

/// `deploy/slurm/render.sbatch` run as the tasks of an array `--array=0-2` would run it (the
/// variables Slurm sets, the binary on PATH), then `merge.sbatch`: the basis equals a single
/// render.
#[test]
fn the_slurm_scripts_render_and_merge_the_basis() {
    let (dir, repo) = shared_storage();
    let d = dir.path();
    let run = |script: &str, env: &[(&str, String)]| {
        let out = Command::new("bash")
            .arg(repo.join("deploy/slurm").join(script))
            .current_dir(d)
            .env("PATH", path_with_binary())
            .env("RELIGHT_DATA", d)
            .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
            .output()
            .unwrap();
        ok(out)
    };
    for id in 0..3 {
        run(
            "render.sbatch",
            &[
                ("SLURM_ARRAY_TASK_ID", id.to_string()),
                ("SLURM_ARRAY_TASK_MIN", "0".into()),
                ("SLURM_ARRAY_TASK_COUNT", "3".into()),
                ("SLURM_CPUS_PER_TASK", "1".into()),
            ],
        );
    }
    run("merge.sbatch", &[]);
    let whole = BasisSet::load(&d.join("whole.exr")).unwrap();
    assert_identical(
        &BasisSet::load(&d.join("basis.exr")).unwrap(),
        &whole,
        "Slurm scripts",
    );
}

/// The shell command of a Job manifest's container (`args: - >-` folded lines, joined by
/// spaces as YAML folds them).
fn job_command(manifest: &str) -> String {
    let mut lines = manifest
        .lines()
        .skip_while(|l| !l.trim_start().starts_with("- >-"));
    let first = lines.next().expect("a folded args block");
    let indent = first.len() - first.trim_start().len();
    lines
        .take_while(|l| l.len() - l.trim_start().len() > indent)
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(" ")
}

/// The Kubernetes manifests' commands, run as the Job's pods would run them (index in
/// `JOB_COMPLETION_INDEX`, the volume at /data replaced by a folder): every index of the
/// render Job, then the merge Job, give the single render's basis; and the count in the
/// command matches the Job's `completions`.
#[test]
fn the_kubernetes_jobs_render_and_merge_the_basis() {
    let (dir, repo) = shared_storage();
    let d = dir.path();
    let render = std::fs::read_to_string(repo.join("deploy/kubernetes/render-job.yaml")).unwrap();
    let merge = std::fs::read_to_string(repo.join("deploy/kubernetes/merge-job.yaml")).unwrap();
    let completions: u32 = render
        .lines()
        .find_map(|l| l.trim().strip_prefix("completions:"))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let command = job_command(&render);
    assert!(
        command.contains(&format!("--shard auto/{completions}")),
        "{command}"
    );
    let at = |c: &str| c.replace("/data", &d.display().to_string());
    for index in 0..completions {
        let out = Command::new("sh")
            .args(["-c", &at(&command)])
            .env("PATH", path_with_binary())
            .env("JOB_COMPLETION_INDEX", index.to_string())
            .output()
            .unwrap();
        ok(out);
    }
    let out = Command::new("sh")
        .args(["-c", &at(&job_command(&merge))])
        .env("PATH", path_with_binary())
        .output()
        .unwrap();
    ok(out);
    let whole = BasisSet::load(&d.join("whole.exr")).unwrap();
    assert_identical(
        &BasisSet::load(&d.join("basis.exr")).unwrap(),
        &whole,
        "Kubernetes Jobs",
    );
}
