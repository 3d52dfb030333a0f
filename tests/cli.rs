//! The command-line contract, through the built binary: bad input fails with exit status ≠ 0,
//! exactly one `error:` line on stderr naming the file, line and key (or the file), and no output
//! file or temporary left behind; good input writes what the library computes.
//!
//! Every fixture is built from the small table builders below (8×6 pixels, 1 spp), so each
//! render takes milliseconds.

use relight::BasisSet;
use std::path::PathBuf;
use std::process::{Command, Output};
use tempfile::TempDir;

const BIN: &str = env!("CARGO_BIN_EXE_relight");

// ---------------------------------------------------------------------------------------------
// Scene and lighting builders

fn render_table(width: u32, height: u32, spp: u32) -> String {
    format!("[render]\nwidth = {width}\nheight = {height}\nspp = {spp}\n")
}

fn camera_table() -> String {
    "[camera]\nposition = [0.0, 1.0, 6.0]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\n\
     fov_y = 40.0\n"
        .to_string()
}

fn lambert(name: &str, albedo: [f64; 3]) -> String {
    format!(
        "[[material]]\nname = \"{name}\"\ntype = \"lambert\"\nalbedo = {}\n",
        vec3(albedo)
    )
}

fn phong(name: &str) -> String {
    format!(
        "[[material]]\nname = \"{name}\"\ntype = \"phong\"\ndiffuse = [0.5, 0.1, 0.1]\n\
         specular = [0.4, 0.4, 0.4]\nexponent = 50.0\n"
    )
}

fn sphere(material: &str) -> String {
    format!(
        "[[shape]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n\
         material = \"{material}\"\n"
    )
}

fn quad(material: &str) -> String {
    format!(
        "[[shape]]\ntype = \"quad\"\ncorner = [-5.0, -1.0, 5.0]\nu = [10.0, 0.0, 0.0]\n\
         v = [0.0, 0.0, -10.0]\nmaterial = \"{material}\"\n"
    )
}

fn mesh(file: &str, material: &str) -> String {
    format!("[[shape]]\ntype = \"mesh\"\nfile = \"{file}\"\nmaterial = \"{material}\"\n")
}

fn point_light(name: &str) -> String {
    format!(
        "[[light]]\nname = \"{name}\"\ntype = \"point\"\nposition = [2.0, 3.0, 2.0]\n\
         intensity = 30.0\ncolor = [1.0, 0.9, 0.8]\nattenuation = [0.0, 0.0, 1.0]\n"
    )
}

fn directional_light(name: &str) -> String {
    format!(
        "[[light]]\nname = \"{name}\"\ntype = \"directional\"\ndirection = [-1.0, -1.0, -1.0]\n\
         irradiance = 2.0\ncolor = [1.0, 1.0, 1.0]\n"
    )
}

fn ambient_table() -> String {
    "[ambient]\ncolor = [0.05, 0.05, 0.05]\n".to_string()
}

fn vec3(v: [f64; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

/// The base scene at `width`×`height`, `spp`: materials `chalk` (lambert) and `plastic` (phong),
/// shapes `[0]` a plastic sphere and `[1]` a chalk floor quad, lights `[0]` point `key` and `[1]`
/// directional `sun`, and ambient.
fn scene_sized(width: u32, height: u32, spp: u32) -> String {
    [
        render_table(width, height, spp),
        camera_table(),
        lambert("chalk", [0.8, 0.8, 0.8]),
        phong("plastic"),
        sphere("plastic"),
        quad("chalk"),
        point_light("key"),
        directional_light("sun"),
        ambient_table(),
    ]
    .join("\n")
}

/// The base scene, 8×6 at 1 spp.
fn base_scene() -> String {
    scene_sized(8, 6, 1)
}

/// The names of the base scene's terms, as `info` and the basis file show them.
const TERMS: [&str; 3] = ["light.key", "light.sun", "ambient"];

/// `text` with the single occurrence of `from` replaced by `to` (a fixture typo is caught here).
fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(
        text.matches(from).count(),
        1,
        "fixture: `{from}` must occur exactly once in\n{text}"
    );
    text.replacen(from, to, 1)
}

/// The 1-based line of `text` holding `needle`, which must be on exactly one line.
fn line_of(text: &str, needle: &str) -> usize {
    let hits: Vec<usize> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.contains(needle))
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(
        hits.len(),
        1,
        "fixture: `{needle}` must be on exactly one line of\n{text}"
    );
    hits[0]
}

// ---------------------------------------------------------------------------------------------
// A working folder: inputs at its top, outputs in `out/`, the binary run from inside it so that
// messages name files by the short relative paths given on the command line.

struct Work {
    dir: TempDir,
}

impl Work {
    fn new() -> Work {
        let dir = tempfile::tempdir().expect("temporary folder");
        std::fs::create_dir(dir.path().join("out")).expect("out folder");
        Work { dir }
    }

    fn path(&self, relative: &str) -> PathBuf {
        self.dir.path().join(relative)
    }

    fn write(&self, relative: &str, contents: impl AsRef<[u8]>) {
        std::fs::write(self.path(relative), contents).expect("write fixture");
    }

    fn run(&self, args: &[&str]) -> Output {
        self.run_with(args, &[])
    }

    /// Runs a command with the environment variables `vars` set.
    fn run_with(&self, args: &[&str], vars: &[(&str, &str)]) -> Output {
        Command::new(BIN)
            .args(args)
            .envs(vars.iter().copied())
            .current_dir(self.dir.path())
            .output()
            .expect("run relight")
    }

    /// Runs a command that must succeed; returns its stdout.
    fn ok(&self, args: &[&str]) -> String {
        self.ok_with(args, &[])
    }

    /// [`ok`](Self::ok) with the environment variables `vars` set.
    fn ok_with(&self, args: &[&str], vars: &[(&str, &str)]) -> String {
        let out = self.run_with(args, vars);
        assert!(
            out.status.success(),
            "relight {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).expect("stdout is UTF-8")
    }

    /// Writes `scene` to `scene.toml` and renders it to `basis.exr` (at the top, not in `out/`).
    fn basis(&self, scene: &str) -> PathBuf {
        self.write("scene.toml", scene);
        self.ok(&["render", "scene.toml", "-o", "basis.exr"]);
        self.path("basis.exr")
    }

    /// Asserts that `out/` holds nothing: no file called `name`, no `.name.tmp-*`, nothing else.
    fn assert_no_output(&self, name: &str) {
        let entries: Vec<String> = std::fs::read_dir(self.path("out"))
            .expect("read out folder")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        let temp = format!(".{name}.tmp-");
        assert!(
            !entries.iter().any(|e| e == name || e.starts_with(&temp)),
            "output or temporary of {name} left behind: {entries:?}"
        );
        assert!(entries.is_empty(), "out/ should be empty: {entries:?}");
    }

    /// Asserts that `out/` holds exactly `names` (no temporaries).
    fn assert_outputs(&self, names: &[&str]) {
        let mut entries: Vec<String> = std::fs::read_dir(self.path("out"))
            .expect("read out folder")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        entries.sort();
        let mut expected: Vec<String> = names.iter().map(|s| s.to_string()).collect();
        expected.sort();
        assert_eq!(entries, expected);
    }
}

/// Asserts a clean failure: non-zero status, stderr exactly one line starting with
/// `error: {prefix}`. Returns that line.
fn assert_error(out: &Output, prefix: &str) -> String {
    assert!(
        !out.status.success(),
        "expected failure, got {:?}; stdout: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout)
    );
    let stderr = String::from_utf8(out.stderr.clone()).expect("stderr is UTF-8");
    assert_eq!(
        stderr.lines().count(),
        1,
        "stderr must be exactly one line:\n{stderr}"
    );
    assert!(stderr.ends_with('\n'), "stderr line must end: {stderr:?}");
    let line = stderr.trim_end().to_string();
    let expected = format!("error: {prefix}");
    assert!(
        line.starts_with(&expected),
        "stderr should start with `{expected}`:\n{line}"
    );
    line
}

/// Asserts a TOML error `error: FILE:LINE: `KEY`: …`. Returns the stderr line.
fn assert_config_error(out: &Output, file: &str, line: usize, key: &str) -> String {
    assert_error(out, &format!("{file}:{line}: `{key}`: "))
}

/// Runs `render`, `direct` and `info` on a bad `scene`: each must fail with the same one-line
/// error at the line holding `needle`, about `key`, and write nothing. Returns the error line.
fn bad_scene(scene: &str, needle: &str, key: &str) -> String {
    let work = Work::new();
    work.write("scene.toml", scene);
    let line = line_of(scene, needle);
    let render = assert_config_error(
        &work.run(&["render", "scene.toml", "-o", "out/basis.exr"]),
        "scene.toml",
        line,
        key,
    );
    work.assert_no_output("basis.exr");
    let direct = assert_config_error(
        &work.run(&["direct", "scene.toml", "-o", "out/direct.png"]),
        "scene.toml",
        line,
        key,
    );
    work.assert_no_output("direct.png");
    let info = assert_config_error(&work.run(&["info", "scene.toml"]), "scene.toml", line, key);
    assert_eq!(render, direct);
    assert_eq!(render, info);
    render
}

/// Renders the base scene, then applies `lighting` with `apply` (and with `direct`): both must
/// fail at the line holding `needle`, about `key`, and write nothing. Returns the error line.
fn bad_lighting(lighting: &str, needle: &str, key: &str) -> String {
    let work = Work::new();
    work.basis(&base_scene());
    work.write("lighting.toml", lighting);
    let line = line_of(lighting, needle);
    let apply = assert_config_error(
        &work.run(&["apply", "basis.exr", "lighting.toml", "-o", "out/image.exr"]),
        "lighting.toml",
        line,
        key,
    );
    work.assert_no_output("image.exr");
    let direct = assert_config_error(
        &work.run(&[
            "direct",
            "scene.toml",
            "lighting.toml",
            "-o",
            "out/image.png",
        ]),
        "lighting.toml",
        line,
        key,
    );
    work.assert_no_output("image.png");
    assert_eq!(apply, direct);
    apply
}

// ---------------------------------------------------------------------------------------------
// Bad scenes

#[test]
fn unknown_key_in_shape() {
    let scene = replace_once(&base_scene(), "radius = 1.0", "radiuss = 1.0");
    let msg = bad_scene(&scene, "radiuss", "shape[0].radiuss");
    assert!(msg.contains("unknown field"), "{msg}");
}

#[test]
fn unknown_material_type() {
    let scene = replace_once(&base_scene(), "type = \"lambert\"", "type = \"glass\"");
    let msg = bad_scene(&scene, "\"glass\"", "material[0].type");
    assert!(msg.contains("'glass'") && msg.contains("lambert"), "{msg}");
}

#[test]
fn nan_intensity() {
    let scene = replace_once(&base_scene(), "intensity = 30.0", "intensity = nan");
    let msg = bad_scene(&scene, "intensity = nan", "light[0].intensity");
    assert!(msg.contains("finite"), "{msg}");
}

#[test]
fn negative_intensity() {
    let scene = replace_once(&base_scene(), "intensity = 30.0", "intensity = -30.0");
    let msg = bad_scene(&scene, "intensity = -30.0", "light[0].intensity");
    assert!(msg.contains("negative"), "{msg}");
    let scene = replace_once(&base_scene(), "irradiance = 2.0", "irradiance = -2.0");
    let msg = bad_scene(&scene, "irradiance = -2.0", "light[1].irradiance");
    assert!(msg.contains("negative"), "{msg}");
}

#[test]
fn zero_length_direction() {
    let scene = replace_once(
        &base_scene(),
        "direction = [-1.0, -1.0, -1.0]",
        "direction = [0.0, 0.0, 0.0]",
    );
    let msg = bad_scene(&scene, "direction = [0.0", "light[1].direction");
    assert!(msg.contains("non-zero"), "{msg}");
}

#[test]
fn all_zero_attenuation() {
    let scene = replace_once(
        &base_scene(),
        "attenuation = [0.0, 0.0, 1.0]",
        "attenuation = [0.0, 0.0, 0.0]",
    );
    let msg = bad_scene(&scene, "attenuation", "light[0].attenuation");
    assert!(msg.contains("zero"), "{msg}");
}

#[test]
fn missing_mesh_file() {
    // Appended after [ambient]: shape index 2.
    let scene = base_scene() + "\n" + &mesh("meshes/missing.obj", "chalk");
    let msg = bad_scene(&scene, "missing.obj", "shape[2].file");
    assert!(msg.contains("missing.obj"), "{msg}");
}

#[test]
fn unknown_material_reference() {
    let scene = replace_once(
        &base_scene(),
        "material = \"plastic\"",
        "material = \"gold\"",
    );
    let msg = bad_scene(&scene, "\"gold\"", "shape[0].material");
    assert!(msg.contains("'gold'"), "{msg}");
    for known in ["chalk", "plastic"] {
        assert!(msg.contains(known), "should list `{known}`: {msg}");
    }
}

// ---------------------------------------------------------------------------------------------
// Bad lighting files

#[test]
fn unknown_light_in_lighting_file() {
    let lighting = "[light.key]\nintensity = 50.0\n\n[light.fill]\nintensity = 1.0\n";
    let msg = bad_lighting(lighting, "[light.fill]", "light.fill");
    assert!(msg.contains("'fill'"), "{msg}");
    let (_, known) = msg
        .split_once("known")
        .unwrap_or_else(|| panic!("should list the known lights: {msg}"));
    for name in ["key", "sun"] {
        assert!(known.contains(name), "should list `{name}`: {msg}");
    }
}

#[test]
fn lighting_file_moving_a_light_needs_rerender() {
    let lighting = "[light.key]\nintensity = 50.0\nposition = [1.0, 2.0, 3.0]\n";
    let msg = bad_lighting(lighting, "position", "light.key.position");
    assert!(msg.contains("re-render"), "{msg}");
    let lighting = "[light.sun]\nirradiance = 1.0\ndirection = [0.0, -1.0, 0.0]\n";
    let msg = bad_lighting(lighting, "direction", "light.sun.direction");
    assert!(msg.contains("re-render"), "{msg}");
}

// ---------------------------------------------------------------------------------------------
// Bad basis files and output paths

/// Deterministic garbage (xorshift64).
fn garbage(len: usize, mut state: u64) -> Vec<u8> {
    (0..len)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 24) as u8
        })
        .collect()
}

#[test]
fn corrupted_basis_fails_cleanly() {
    let work = Work::new();
    let basis = std::fs::read(work.basis(&base_scene())).expect("read basis");
    let exr_magic = [0x76, 0x2f, 0x31, 0x01];
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("half.exr", basis[..basis.len() / 2].to_vec()),
        ("short.exr", basis[..basis.len() - 1].to_vec()),
        ("garbage.exr", garbage(basis.len(), 0x9e37_79b9_7f4a_7c15)),
        (
            "magic.exr",
            [&exr_magic[..], &garbage(basis.len() - 4, 42)].concat(),
        ),
        ("empty.exr", Vec::new()),
    ];
    for (name, bytes) in cases {
        work.write(name, bytes);
        let apply = work.run(&["apply", name, "-o", "out/image.exr"]);
        let msg = assert_error(&apply, &format!("{name}: "));
        assert!(!msg.contains("panicked"), "{msg}");
        work.assert_no_output("image.exr");
        let png = work.run(&["apply", name, "-o", "out/image.png"]);
        assert_error(&png, &format!("{name}: "));
        work.assert_no_output("image.png");
        let info = work.run(&["info", name]);
        assert_error(&info, &format!("{name}: "));
        assert!(info.stdout.is_empty(), "info printed for a bad basis");
    }
}

#[test]
fn wrong_output_extension() {
    let work = Work::new();
    work.basis(&base_scene());
    for args in [
        ["apply", "basis.exr", "-o", "out/image.jpg"],
        ["direct", "scene.toml", "-o", "out/image.jpg"],
        ["render", "scene.toml", "-o", "out/image.jpg"],
    ] {
        let msg = assert_error(&work.run(&args), "out/image.jpg: ");
        assert!(msg.contains(".exr"), "{args:?}: {msg}");
        work.assert_no_output("image.jpg");
    }
}

// ---------------------------------------------------------------------------------------------
// Good input

#[test]
fn apply_without_lighting_reproduces_scene_lighting() {
    let work = Work::new();
    let basis_path = work.basis(&base_scene());
    let stdout = work.ok(&["apply", "basis.exr", "-o", "out/image.exr"]);
    assert!(stdout.contains("out/image.exr"), "{stdout}");
    work.assert_outputs(&["image.exr"]);

    let basis = BasisSet::load(&basis_path).expect("load basis");
    let expected = basis
        .relight(&basis.default_weights())
        .expect("relight with default weights");
    let written = relight::io::read_exr_rgb(&work.path("out/image.exr")).expect("read output");
    assert_eq!(
        (written.width(), written.height()),
        (expected.width(), expected.height())
    );
    let bits = |img: &relight::Image| {
        img.as_slice()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        bits(&written),
        bits(&expected),
        "apply must write Σ default weights × terms"
    );
    assert!(
        expected.as_slice().iter().any(|&v| v > 0.0),
        "the fixture should not render black"
    );
}

/// `render` reports its time and, within it, the BVH build's, in the form
/// `tools/render_bench.py` reads (it leaves the build out, as Mitsuba's time leaves out the
/// scene's loading).
#[test]
fn render_reports_its_time_and_the_bvh_build() {
    let work = Work::new();
    work.write("scene.toml", scene_sized(16, 16, 2));
    let out = work.ok(&["render", "scene.toml", "-o", "out/basis.exr"]);
    let number = |before: &str, after: &str| -> f64 {
        let start = out.find(before).map(|i| i + before.len());
        let start = start.unwrap_or_else(|| panic!("no {before:?} in {out:?}"));
        let end = start + out[start..].find(after).expect("the number's end");
        out[start..end].parse().expect("a number")
    };
    let total = number(") in ", " s (");
    let bvh = number(" s (", " s of it building the BVH)");
    // Both rounded to 0.001 s, monotonically: the part stays within the whole.
    assert!((0.0..=total).contains(&bvh), "{out}");
    // To the millisecond (render_bench.py's time per sample on a fast scene at 64 spp is a
    // total of about 0.1 s, which hundredths would resolve only to 10%).
    for after in [" s (", " s of it building the BVH)"] {
        let end = out.find(after).expect("the number's end");
        let digits = out[..end].rsplit('.').next().expect("a decimal point");
        assert_eq!(digits.len(), 3, "{out}");
    }
}

#[test]
fn render_is_independent_of_thread_count() {
    let work = Work::new();
    // Several 16-pixel tiles and several samples, so that the threads really split the work.
    work.write("scene.toml", scene_sized(40, 24, 4));
    work.ok(&["render", "--threads", "1", "scene.toml", "-o", "out/t1.exr"]);
    work.ok(&["render", "--threads", "2", "scene.toml", "-o", "out/t2.exr"]);
    work.assert_outputs(&["t1.exr", "t2.exr"]);
    let one = BasisSet::load(&work.path("out/t1.exr")).expect("load t1");
    let two = BasisSet::load(&work.path("out/t2.exr")).expect("load t2");
    assert_eq!(one.meta, two.meta);
    assert_eq!(one.terms, two.terms);
    assert_eq!(one.rig, two.rig);
    let bits = |b: &BasisSet| b.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&one),
        bits(&two),
        "basis pixels differ between 1 and 2 threads"
    );
}

/// The camera's batch work runs compiled for AVX2 where the CPU has it; `RELIGHT_PORTABLE=1`
/// keeps the portable build. The basis is the same bit for bit, camera rays and view rays
/// alike. (On a CPU without AVX2 both runs take the portable build; the unit test in
/// `render/camera_rays.rs` says so.)
#[test]
fn render_is_independent_of_the_cpus_vector_instructions() {
    let work = Work::new();
    work.write("scene.toml", scene_sized(40, 24, 12));
    for (value, name) in [("1", "portable.exr"), ("0", "detected.exr")] {
        let output = format!("out/{name}");
        let args = ["render", "scene.toml", "--view-rays", "2", "-o", &output];
        work.ok_with(&args, &[("RELIGHT_PORTABLE", value)]);
    }
    work.assert_outputs(&["detected.exr", "portable.exr"]);
    let load = |name: &str| BasisSet::load(&work.path(&format!("out/{name}"))).expect("load");
    let (portable, detected) = (load("portable.exr"), load("detected.exr"));
    assert_eq!(portable.terms, detected.terms);
    let bits = |b: &BasisSet| b.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert!(
        bits(&portable) == bits(&detected),
        "basis pixels differ between the portable and the AVX2 build"
    );
}

/// A value of `RELIGHT_PORTABLE` that is neither 1 nor 0 is named in a warning, and the
/// render goes on.
#[cfg(target_arch = "x86_64")]
#[test]
fn an_unknown_relight_portable_value_is_named_and_ignored() {
    let work = Work::new();
    work.write("scene.toml", base_scene());
    let out = work.run_with(
        &["render", "scene.toml", "-o", "out/basis.exr"],
        &[("RELIGHT_PORTABLE", "yes")],
    );
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("RELIGHT_PORTABLE 'yes' is neither 1 nor 0: ignored"),
        "{stderr}"
    );
    work.assert_outputs(&["basis.exr"]);
}

#[test]
fn info_lists_every_term() {
    let work = Work::new();
    work.basis(&base_scene());
    for file in ["scene.toml", "basis.exr"] {
        let stdout = work.ok(&["info", file]);
        let words: Vec<&str> = stdout.split_whitespace().collect();
        for term in TERMS {
            assert!(
                words.contains(&term),
                "info {file} should name `{term}`:\n{stdout}"
            );
        }
    }
}

#[test]
fn direct_writes_png() {
    let work = Work::new();
    work.write("scene.toml", base_scene());
    work.ok(&["direct", "scene.toml", "-o", "out/direct.png"]);
    work.assert_outputs(&["direct.png"]);
    let png = image::open(work.path("out/direct.png"))
        .expect("decode PNG")
        .to_rgb8();
    assert_eq!(png.dimensions(), (8, 6));
    assert!(png.as_raw().iter().any(|&b| b > 0), "PNG is all black");
}

// ---------------------------------------------------------------------------------------------
// Environment lighting through the CLI

/// The base scene without point lights and ambient, lit by the map `sky.exr` at `sh_order = 2`.
fn environment_scene() -> String {
    [
        "[render]\nwidth = 8\nheight = 6\nspp = 2\nsh_order = 2\n".to_string(),
        camera_table(),
        lambert("chalk", [0.8, 0.8, 0.8]),
        phong("plastic"),
        sphere("plastic"),
        quad("chalk"),
        "[environment]\nfile = \"sky.exr\"\nshadows = true\n".to_string(),
    ]
    .join("\n")
}

fn write_sky(work: &Work, name: &str, brightness: f32) {
    let map = relight::environment::LatLong::from_fn(64, 32, |d| {
        glam::Vec3::new(1.0 + d.y.max(0.0), 0.8, 0.6 + d.x.abs()) * brightness
    });
    relight::environment::save_map(&map, &work.path(name)).expect("write map");
}

#[test]
fn sh_project_prints_lighting_that_apply_accepts() {
    let work = Work::new();
    write_sky(&work, "sky.exr", 1.0);
    write_sky(&work, "other.exr", 3.0);
    work.basis(&environment_scene());
    let toml = work.ok(&[
        "sh",
        "project",
        "other.exr",
        "--order",
        "2",
        "-o",
        "out/truncated.exr",
    ]);
    assert_eq!(
        toml.matches("],").count(),
        9,
        "9 coefficients for order 2:\n{toml}"
    );
    work.write("projected.toml", &toml);
    work.write("file.toml", "[environment]\nfile = \"other.exr\"\n");
    work.ok(&[
        "apply",
        "basis.exr",
        "projected.toml",
        "-o",
        "out/projected.exr",
    ]);
    work.ok(&["apply", "basis.exr", "file.toml", "-o", "out/file.exr"]);
    let projected = relight::io::read_exr_rgb(&work.path("out/projected.exr")).unwrap();
    let file = relight::io::read_exr_rgb(&work.path("out/file.exr")).unwrap();
    let basis = BasisSet::load(&work.path("basis.exr")).unwrap();
    let surface = basis
        .background
        .as_ref()
        .unwrap()
        .throughput
        .iter()
        .step_by(3)
        .map(|t| *t == 0.0)
        .collect::<Vec<_>>();
    for (i, (a, b)) in projected
        .as_slice()
        .chunks_exact(3)
        .zip(file.as_slice().chunks_exact(3))
        .enumerate()
    {
        if surface[i] {
            // Same coefficients, printed with `{:?}` (shortest round-trip form): identical terms.
            assert_eq!(
                a, b,
                "pixel {i}: printed coefficients relight as the projected file"
            );
        }
    }
    let info = work.ok(&["info", "basis.exr"]);
    assert!(
        info.contains("sh.2.2") && info.contains("9 terms"),
        "{info}"
    );
    assert!(work.path("out/truncated.exr").exists());
}

#[test]
fn environment_errors_name_the_key() {
    let work = Work::new();
    write_sky(&work, "sky.exr", 1.0);
    let scene = environment_scene();
    let missing = replace_once(&scene, "file = \"sky.exr\"", "file = \"nowhere.exr\"");
    bad_scene(&missing, "nowhere.exr", "environment.file");
    let both = replace_once(&scene, "shadows = true", "shadows = true\ntype = \"sky\"");
    bad_scene(&both, "type = \"sky\"", "environment.type");
    // bad_scene runs in a fresh folder without sky.exr: use the procedural sky here.
    let sky = replace_once(&scene, "file = \"sky.exr\"", "type = \"sky\"");
    let window = replace_once(&sky, "shadows = true", "window = \"gauss\"");
    bad_scene(&window, "gauss", "environment.window");
}

#[test]
fn render_sh_order_flag_overrides_the_scene() {
    let work = Work::new();
    write_sky(&work, "sky.exr", 1.0);
    work.write("scene.toml", environment_scene());
    work.ok(&["render", "scene.toml", "-o", "b3.exr", "--sh-order", "3"]);
    let basis = BasisSet::load(&work.path("b3.exr")).unwrap();
    // Bands 0..=3: 16 SH terms (the scene says 2, which would be 9), and no other term.
    assert_eq!(basis.terms.len(), 16);
    assert!(basis.terms.contains(&relight::TermId::Sh { l: 3, m: -3 }));
}
