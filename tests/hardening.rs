//! Hostile and accidental inputs, one test per class of defect found by trying ~1,900 of them:
//! each gives one `error:` line naming the file, line and key (or the option), with numbers in
//! short form — never a panic, a hang, an abort or a silently wrong output.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_relight");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the binary in `dir`; a run that does not end within 60 s (a hang) fails the test.
fn run(dir: &Path, args: &[&str]) -> Output {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("relight {args:?} hangs");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

/// The run failed with one `error:` line on stderr containing every needle; returns the line.
fn fails(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    let out = run(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{args:?} succeeded: {stderr}");
    assert_eq!(
        out.status.code().map(|c| c < 128),
        Some(true),
        "{args:?}: killed? {out:?}"
    );
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("error: "))
        .collect();
    assert_eq!(
        errors.len(),
        1,
        "{args:?}: one error line expected:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    for needle in needles {
        assert!(
            errors[0].contains(needle),
            "{args:?}: `{needle}` not in: {}",
            errors[0]
        );
    }
    errors[0].to_string()
}

fn demo_scene() -> String {
    std::fs::read_to_string(root().join("scenes/demo.toml"))
        .unwrap()
        .replace(
            "width = 640\nheight = 480\nspp = 16",
            "width = 16\nheight = 12\nspp = 1",
        )
}

fn write(dir: &Path, name: &str, text: impl AsRef<[u8]>) {
    std::fs::write(dir.join(name), text).unwrap();
}

fn scene_with(dir: &Path, from: &str, to: &str) {
    let text = demo_scene();
    assert!(text.contains(from), "{from}");
    write(dir, "s.toml", text.replacen(from, to, 1));
}

#[test]
fn a_scene_with_nothing_to_light_it_is_refused_by_render_and_trade() {
    let dir = tempfile::tempdir().unwrap();
    let text = demo_scene();
    let unlit = &text[..text.find("[[light]]").unwrap()];
    write(dir.path(), "s.toml", unlit);
    for args in [
        vec!["render", "s.toml", "-o", "b.exr"],
        vec![
            "trade",
            "s.toml",
            "-o",
            "t",
            "--max-spp",
            "1",
            "--reference-spp",
            "4",
        ],
    ] {
        fails(
            dir.path(),
            &args,
            &["no lights, no [ambient] and no [environment]"],
        );
    }
    assert!(!dir.path().join("b.exr").exists());
}

#[test]
fn image_headers_declaring_huge_sizes_are_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    for (name, w, h) in [
        ("a.hdr", 2147483647u64, 2147483647u64),
        ("b.hdr", 200000, 100000),
    ] {
        let mut bytes =
            format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n").into_bytes();
        bytes.extend([0u8; 200]);
        write(dir.path(), name, bytes);
        fails(
            dir.path(),
            &["sh", "project", name, "--order", "1"],
            &[
                &format!("a {w}×{h} environment map needs"),
                "over the memory budget of 8 GiB",
            ],
        );
    }
    // An EXR map whose data window claims 200000 × 100000: the 16 × 8 file's header, patched.
    let small = dir.path().join("small.exr");
    let map = relight::environment::LatLong::from_fn(16, 8, |_| glam::Vec3::ONE);
    relight::environment::save_map(&map, &small).unwrap();
    write(dir.path(), "big.exr", huge_data_window(&small));
    // The same window in a basis file's first part.
    let basis = huge_data_window(&root().join("tests/data/basis_v3_single.exr"));
    write(dir.path(), "big_basis.exr", basis);
    fails(
        dir.path(),
        &["info", "big_basis.exr"],
        &["big_basis.exr", "needs", "over the memory budget of 8 GiB"],
    );
    fails(
        dir.path(),
        &["sh", "project", "big.exr", "--order", "1"],
        &[
            "big.exr",
            "a 200000×100000 environment map needs 447.0 GiB, over the memory budget",
        ],
    );
}

/// The bytes of the EXR at `path` with its first data window stretched to 200000 × 100000
/// (`dataWindow`, type `box2i`, size 16: xMin, yMin, xMax, yMax as little-endian i32).
fn huge_data_window(path: &Path) -> Vec<u8> {
    let mut bytes = std::fs::read(path).unwrap();
    let key = b"dataWindow\0box2i\0";
    let at = bytes.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 4;
    bytes[at + 8..at + 12].copy_from_slice(&199_999i32.to_le_bytes());
    bytes[at + 12..at + 16].copy_from_slice(&99_999i32.to_le_bytes());
    bytes
}

#[cfg(unix)]
#[test]
fn devices_and_fifos_are_refused_without_being_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for fifo in ["fifo", "fifo.exr"] {
        assert!(Command::new("mkfifo")
            .arg(d.join(fifo))
            .status()
            .unwrap()
            .success());
    }
    // A map is chosen by its extension: a FIFO named like one is refused unopened too.
    fails(
        d,
        &["sh", "project", "fifo.exr", "--order", "1"],
        &["fifo.exr", "not a regular file"],
    );
    write(d, "basis_src.toml", demo_scene());
    assert!(run(d, &["render", "basis_src.toml", "-o", "b.exr"])
        .status
        .success());
    let not_regular = "not a regular file";
    for input in ["/dev/zero", "fifo"] {
        fails(d, &["render", input, "-o", "x.exr"], &[input, not_regular]);
        fails(
            d,
            &["apply", "b.exr", input, "-o", "x.png"],
            &[input, not_regular],
        );
        fails(
            d,
            &["sweep", "b.exr", input, "-o", "frames"],
            &[input, not_regular],
        );
        fails(d, &["info", input], &[input]);
        // As a mesh and a MERL table named by a scene.
        scene_with(
            d,
            "[[shape]]\ntype = \"sphere\"",
            &format!("[[shape]]\ntype = \"mesh\"\nfile = \"{input}\"\nmaterial = \"chalk\"\n\n[[shape]]\ntype = \"sphere\""),
        );
        fails(d, &["info", "s.toml"], &["shape[0].file", not_regular]);
        scene_with(
            d,
            "type = \"lambert\"\nalbedo = [0.8, 0.8, 0.8]",
            &format!("type = \"measured\"\nfile = \"{input}\""),
        );
        fails(d, &["info", "s.toml"], &[not_regular]);
    }
}

#[test]
fn thread_counts_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    for n in ["0", "100000"] {
        fails(
            dir.path(),
            &["--threads", n, "info", "x"],
            &["--threads", "must be between 1 and 1024"],
        );
    }
}

#[test]
fn view_ray_options_are_powers_of_two_up_to_64() {
    let dir = tempfile::tempdir().unwrap();
    for command in ["render", "direct"] {
        for n in ["0", "3", "128"] {
            fails(
                dir.path(),
                &[command, "s.toml", "-o", "x.exr", "--view-rays", n],
                &["--view-rays", "must be a power of two 1 … 64"],
            );
        }
    }
}

#[test]
fn map_texels_near_the_f32_maximum_are_refused_not_turned_into_infinity() {
    let dir = tempfile::tempdir().unwrap();
    let map = relight::environment::LatLong::from_fn(16, 8, |d| {
        glam::Vec3::splat(if d.y > 0.9 { 3e38 } else { 1.0 })
    });
    relight::environment::save_map(&map, &dir.path().join("hot.exr")).unwrap();
    let line = fails(
        dir.path(),
        &["sh", "project", "hot.exr", "--order", "2"],
        &["hot.exr", "above the largest supported (1e30)"],
    );
    assert!(!line.contains("inf"), "{line}");
    write(
        dir.path(),
        "s.toml",
        demo_scene() + "\n[environment]\nfile = \"hot.exr\"\n",
    );
    fails(
        dir.path(),
        &["render", "s.toml", "-o", "b.exr"],
        &["environment.file", "hot.exr"],
    );
}

#[test]
fn outputs_are_written_in_the_format_of_their_extension_or_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(
        root().join("scenes/env/courtyard_256.exr"),
        d.join("sky.exr"),
    )
    .unwrap();
    fails(
        d,
        &["sh", "project", "sky.exr", "--order", "1", "-o", "y.png"],
        &["y.png", ".exr"],
    );
    assert!(!d.join("y.png").exists());
    write(d, "s.toml", demo_scene());
    fails(d, &["render", "s.toml", "-o", "b.png"], &["b.png", ".exr"]);
    fails(d, &["direct", "s.toml", "-o", "b.jpg"], &["b.jpg"]);
}

#[test]
fn exposure_must_be_a_finite_number_of_stops() {
    let dir = tempfile::tempdir().unwrap();
    let basis = root().join("tests/data/basis_v1_multipart.exr");
    for ev in ["nan", "inf", "-1e9"] {
        fails(
            dir.path(),
            &[
                "apply",
                basis.to_str().unwrap(),
                "-o",
                "x.png",
                "--exposure",
                ev,
            ],
            &["--exposure", "must be a finite number of stops"],
        );
    }
    assert!(!dir.path().join("x.png").exists());
}

/// The bytes of `file` with the f32 attribute `name` set to `value` (its first occurrence).
fn patch_f32_attribute(bytes: &mut [u8], name: &str, value: f32) {
    let key = format!("{name}\0float\0");
    let at = bytes
        .windows(key.len())
        .position(|w| w == key.as_bytes())
        .unwrap_or_else(|| panic!("{name} not in the header"));
    let value_at = at + key.len() + 4; // after the attribute's size
    bytes[value_at..value_at + 4].copy_from_slice(&value.to_le_bytes());
}

#[test]
fn a_basis_header_with_a_nan_or_negative_default_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read(root().join("tests/data/basis_v3_single.exr")).unwrap();
    for (attribute, value, needle) in [
        (
            "relight.term.0.intensity",
            f32::NAN,
            "relight.intensity NaN",
        ),
        ("relight.term.0.intensity", -2.0, "relight.intensity -2"),
        ("relight.env.scale", f32::INFINITY, "relight.env.scale"),
    ] {
        let mut bytes = good.clone();
        patch_f32_attribute(&mut bytes, attribute, value);
        write(dir.path(), "bad.exr", bytes);
        let err = relight::BasisSet::load(&dir.path().join("bad.exr"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("bad.exr") && err.contains(needle), "{err}");
    }
}

#[test]
fn arrays_of_the_wrong_length_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for array in [
        "[0.5, 0.5, 0.5, 7]",
        "[0.5, 0.5, 0.5, 7, \"x\"]",
        "[0.5, 0.5]",
    ] {
        scene_with(
            dir.path(),
            "albedo = [0.8, 0.8, 0.8]",
            &format!("albedo = {array}"),
        );
        fails(
            dir.path(),
            &["info", "s.toml"],
            &["s.toml:17", "material[0].albedo"],
        );
    }
    write(
        dir.path(),
        "l.toml",
        "[light.key]\ncolor = [1.0, 1.0, 1.0, 1.0]\n",
    );
    let basis = root().join("tests/data/basis_v1_multipart.exr");
    fails(
        dir.path(),
        &["apply", basis.to_str().unwrap(), "l.toml", "-o", "x.png"],
        &["l.toml:2", "light.key.color", "invalid length 4"],
    );
}

#[test]
fn an_up_parallel_to_the_view_is_refused_in_every_orientation() {
    let dir = tempfile::tempdir().unwrap();
    // Straight down and straight up, from positions whose view directions round differently.
    for (position, look_at) in [
        ("[0.0, 5.0, 0.0]", "[0.0, 0.0, 0.0]"),
        ("[0.0, -5.0, 0.0]", "[0.0, 0.0, 0.0]"),
        ("[0.3, 5.0, 0.7]", "[0.3, 1.0, 0.7]"),
        ("[0.1, 0.3, 0.7]", "[0.1, 9.7, 0.7]"),
    ] {
        scene_with(
            dir.path(),
            "position = [0.0, 1.6, 6.5]\nlook_at = [0.0, 0.4, 0.0]",
            &format!("position = {position}\nlook_at = {look_at}"),
        );
        fails(
            dir.path(),
            &["info", "s.toml"],
            &["camera", "not parallel to `up`"],
        );
    }
}

#[test]
fn obj_faces_that_cannot_be_honoured_are_refused_with_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2 2/2 3/2\n",
            "line 4: the face refers to texture coordinate 2, but 0 are defined",
        ),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//4 2//4 3//4\n", "normal 4"),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",
            "line 4: a face needs at least 3 vertices, this one has 2",
        ),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "vertex 9"),
        ("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "degenerate"),
    ];
    for (obj, needle) in cases {
        write(dir.path(), "m.obj", obj);
        scene_with(
            dir.path(),
            "[[shape]]\ntype = \"sphere\"",
            "[[shape]]\ntype = \"mesh\"\nfile = \"m.obj\"\nmaterial = \"chalk\"\n\n[[shape]]\ntype = \"sphere\"",
        );
        fails(
            dir.path(),
            &["info", "s.toml"],
            &["shape[0].file", "m.obj", needle],
        );
    }
}

#[test]
fn a_camera_made_night_sky_with_small_negative_noise_loads_with_a_warning() {
    // A dark map (mean ≈ 0.02) with one texel as camera HDRIs have them: (0.31, 0.23, −0.0016).
    let dir = tempfile::tempdir().unwrap();
    let mut map = relight::environment::LatLong::from_fn(64, 32, |_| glam::Vec3::splat(0.015));
    map.data[100] = glam::Vec3::new(0.31, 0.23, -0.0016);
    let path = dir.path().join("night.exr");
    relight::environment::save_map(&map, &path).unwrap();
    let loaded = relight::environment::load_map(&path).unwrap();
    assert_eq!(
        loaded.data[100],
        glam::Vec3::new(0.31, 0.23, 0.0),
        "clamped to 0"
    );
    let out = run(dir.path(), &["sh", "project", "night.exr", "--order", "1"]);
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with("warning: ")
            && stderr.contains("1 texel(s) had small negative channels"),
        "{stderr}"
    );
    // A negative as large as the texel itself is no noise: refused.
    map.data[100] = glam::Vec3::new(0.31, 0.23, -0.2);
    relight::environment::save_map(&map, &path).unwrap();
    let err = relight::environment::load_map(&path)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("negative radiance") && err.contains("i = 36, j = 1"),
        "{err}"
    );
}

#[test]
fn messages_name_the_full_key_and_print_numbers_short() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 1e308 is out of f32 range: printed as 1e308, not 309 digits.
    scene_with(d, "intensity = 25.0", "intensity = 1e308");
    let line = fails(
        d,
        &["info", "s.toml"],
        &["`light[0].intensity`", "1e308 is out of the f32 range"],
    );
    assert!(!line.contains("00000000"), "{line}");
    // A type error names the key, not the value.
    scene_with(d, "seed = 1", "seed = true");
    fails(
        d,
        &["info", "s.toml"],
        &["s.toml:6", "`render.seed`", "invalid type: boolean"],
    );
    // A syntax error says so, and names no token as a key.
    scene_with(d, "seed = 1", "= 1");
    let line = fails(d, &["info", "s.toml"], &["s.toml:6", "`toml syntax`"]);
    assert!(!line.contains("`render.=`"), "{line}");
    // No internal type names; a missing nested key keeps its parent.
    let basis = root().join("tests/data/basis_v1_multipart.exr");
    let basis = basis.to_str().unwrap();
    write(d, "l.toml", "[environment]\nrotation = \"x\"\n");
    let line = fails(
        d,
        &["apply", basis, "l.toml", "-o", "x.png"],
        &["`environment.rotation`", "expected a table"],
    );
    assert!(!line.contains("Raw"), "{line}");
    write(
        d,
        "l.toml",
        "[environment]\nrotation = { axis = [0.0, 1.0, 0.0] }\n",
    );
    fails(
        d,
        &["apply", basis, "l.toml", "-o", "x.png"],
        &["`environment.rotation.degrees`", "missing field"],
    );
}

#[test]
fn a_half_written_output_is_never_left_behind_by_a_failed_write() {
    // The basis cannot be written (its folder does not exist): the render fails after all its
    // work, and nothing is left beside the scene, not even a temporary.
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "s.toml", demo_scene());
    fails(
        dir.path(),
        &["render", "s.toml", "-o", "missing/b.exr"],
        &["missing/b.exr", "does not exist"],
    );
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn default_weights_that_overflow_f32_are_refused_not_stored_as_infinity() {
    let dir = tempfile::tempdir().unwrap();
    let text = demo_scene().replacen("seed = 1", "seed = 1\nsh_order = 1", 1)
        + "\n[environment]\nsh = [[3e38, 1.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\nscale = 10.0\n";
    write(dir.path(), "s.toml", text);
    fails(
        dir.path(),
        &["render", "s.toml", "-o", "b.exr"],
        &["b.exr", "the default weight of sh.0.0 is not finite"],
    );
    assert!(!dir.path().join("b.exr").exists());
}
