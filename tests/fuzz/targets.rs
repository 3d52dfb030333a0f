//! The fuzz targets shared by the bounded run in `cargo test` (`tests/fuzz.rs`) and the long
//! campaign (`cargo bench --bench fuzz`): every loader of the engine, fed bytes that start from
//! the repository's own files (seeds) and are mutated, or are arbitrary. A target must either
//! accept the input or refuse it with a one-line message; a panic fails the run, and an
//! allocation over [`ALLOCATION_CAP`] aborts it (see the capped allocator in each driver).

#![allow(dead_code)] // each driver uses a different part

use proptest::prelude::*;
use std::path::{Path, PathBuf};

/// The largest single allocation a loader may make on fuzzed input: every size a file declares
/// is checked against the memory budget, which the drivers lower to [`FUZZ_BUDGET`] (no input
/// here is legitimately larger than a few MiB), so an allocation past 1 GiB is a size trusted
/// before it was checked.
pub const ALLOCATION_CAP: usize = 1 << 30;

/// The memory budget under fuzzing: well below [`ALLOCATION_CAP`].
pub const FUZZ_BUDGET: u64 = 256 << 20;

/// Lowers the engine's memory budget to [`FUZZ_BUDGET`]; call before any loader runs.
pub fn limit_budget() {
    relight::io::set_memory_budget(FUZZ_BUDGET);
    assert_eq!(relight::io::memory_budget(), FUZZ_BUDGET);
}

/// One loader under test.
pub struct Target {
    pub name: &'static str,
    /// The repository files mutations start from.
    pub seeds: Vec<Vec<u8>>,
    /// The file name the input is written to (its extension selects the loader's format).
    pub file_name: &'static str,
    pub run: fn(&Path) -> Result<(), String>,
}

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &str) -> Vec<u8> {
    std::fs::read(root().join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A small map as Radiance HDR bytes (the repository keeps only EXR maps).
fn hdr_seed() -> Vec<u8> {
    let (w, h) = (16u32, 8u32);
    let pixels: Vec<image::Rgb<f32>> = (0..w * h)
        .map(|i| image::Rgb([1.0 + (i % 7) as f32, 0.5, 0.25 * (i % 3) as f32]))
        .collect();
    let mut bytes = Vec::new();
    image::codecs::hdr::HdrEncoder::new(&mut bytes)
        .encode(&pixels, w as usize, h as usize)
        .unwrap();
    bytes
}

/// A MERL header and a short body: mutations of its size and dimensions exercise the checks
/// without writing 33 MB per case.
fn merl_seed() -> Vec<u8> {
    let mut bytes = Vec::new();
    for d in relight::material::MERL_DIMENSIONS {
        bytes.extend((d as i32).to_le_bytes());
    }
    bytes.extend(std::iter::repeat_n(0u8, 4096));
    bytes
}

/// The demo rig, which lighting files and sweeps are applied to.
fn demo_rig() -> relight::Rig {
    relight::Scene::from_toml(relight::demo::SCENE, "demo.toml", ".")
        .unwrap()
        .rig()
}

fn text(path: &Path) -> Result<String, String> {
    relight::io::read_text(path, "input").map_err(|e| e.to_string())
}

pub fn targets() -> Vec<Target> {
    let scenes = [
        "scenes/demo.toml",
        "scenes/materials.toml",
        "scenes/shading.toml",
        "scenes/subsurface.toml",
        "scenes/area_lights.toml",
        "scenes/fluorescence.toml",
    ];
    vec![
        Target {
            name: "scene",
            seeds: scenes.iter().map(|p| read(p)).collect(),
            file_name: "scene.toml",
            run: |path| {
                // Relative mesh and map paths resolve against the repository's scenes/.
                let text = text(path)?;
                relight::Scene::from_toml(&text, "scene.toml", root().join("scenes"))
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
        },
        Target {
            name: "lighting",
            seeds: vec![
                read("scenes/lighting/sunset.toml"),
                b"[light.key]\nenabled = false\n[ambient]\ncolor = [0.1, 0.2, 0.3]\n[environment]\ntype = \"sky\"\nrotation = { axis = [0.0, 1.0, 0.0], degrees = 90.0 }\nscale = 2.0\n".to_vec(),
                b"[light.key]\ntemperature = 3200.0\nexposure = -1.5\n[light.sun]\ntemperature = 5600\ncolor = [1.0, 0.9, 0.8]\nexposure = 2\n".to_vec(),
            ],
            file_name: "lighting.toml",
            run: |path| {
                let lighting = relight::Lighting::load(path).map_err(|e| e.to_string())?;
                lighting.apply(&demo_rig()).map(|_| ()).map_err(|e| e.to_string())
            },
        },
        Target {
            name: "sweep",
            seeds: vec![
                b"frames = 36\nparameter = \"environment.rotation\"\nfrom = 0.0\nto = 360.0\naxis = [0.0, 1.0, 0.0]\nendpoint = false\nformat = \"png\"\nexposure = 0.0\n".to_vec(),
                b"frames = 4\nparameter = \"light.key.color\"\nfrom = [1.0, 0.5, 0.2]\nto = [0.2, 0.5, 1.0]\nformat = \"exr\"\n".to_vec(),
                b"frames = 5\nparameter = \"light.key.temperature\"\nfrom = 2000.0\nto = 9000.0\n".to_vec(),
                b"frames = 5\nparameter = \"light.sun.exposure\"\nfrom = -3.0\nto = 3.0\n".to_vec(),
            ],
            file_name: "sweep.toml",
            run: |path| {
                let file = relight::scene::SweepFile::load(path).map_err(|e| e.to_string())?;
                file.sweep.rig(&demo_rig(), 0).map(|_| ()).map_err(|e| e.to_string())
            },
        },
        Target {
            name: "obj",
            seeds: vec![read("scenes/meshes/icosphere.obj")],
            file_name: "mesh.obj",
            run: |path| relight::geometry::load_obj(path).map(|_| ()),
        },
        Target {
            name: "merl",
            seeds: vec![merl_seed()],
            file_name: "table.binary",
            run: |path| {
                relight::material::Measured::load(path)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
        },
        Target {
            name: "hdr",
            seeds: vec![hdr_seed()],
            file_name: "map.hdr",
            run: |path| {
                relight::environment::load_map(path)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
        },
        Target {
            name: "exr_map",
            seeds: vec![read("scenes/env/courtyard_256.exr")],
            file_name: "map.exr",
            run: |path| {
                relight::environment::load_map(path)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
        },
        Target {
            name: "gltf",
            seeds: vec![
                read("scenes/gltf/cornell.glb"),
                read("scenes/gltf/studio.glb"),
                // Normal maps with TANGENTs, a mirrored quad.
                read("tests/data/gltf/tangents.glb"),
            ],
            file_name: "scene.glb",
            run: |path| {
                relight::Scene::from_gltf(path, None, relight::scene::Units::Photometric)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
        },
        Target {
            name: "basis",
            seeds: vec![
                read("tests/data/basis_v1_multipart.exr"),
                read("tests/data/basis_v2_multipart_rank2.exr"),
                read("tests/data/basis_v3_single.exr"),
                read("tests/data/basis_v3_wavelet.exr"),
            ],
            file_name: "basis.exr",
            run: |path| relight::BasisSet::load(path).map(|_| ()).map_err(|e| e.to_string()),
        },
    ]
}

/// Tokens that mutations insert: TOML syntax, extreme and invalid numbers, OBJ and EXR words.
pub const TOKENS: [&str; 28] = [
    "[",
    "]",
    "[[",
    "]]",
    "=",
    "\"",
    "{",
    "}",
    ",",
    ".",
    "\n",
    "#",
    "1e309",
    "-1",
    "-0.0",
    "nan",
    "inf",
    "1e-320",
    "4294967297",
    "true",
    "[[shape]]",
    "[environment]",
    "type = \"sky\"",
    "f 1 2",
    "v 1e39 0 0",
    "vt 0 0",
    "f -1/-1/-1 1/1/1 2/2/2",
    "\u{0}",
];

/// One edit of an input. Positions are fractions of the input's length, so a strategy can draw
/// them without knowing the input.
#[derive(Clone, Debug)]
pub enum Mutation {
    Flip {
        at: f64,
        byte: u8,
    },
    Delete {
        at: f64,
        len: usize,
    },
    Insert {
        at: f64,
        token: usize,
    },
    Truncate {
        at: f64,
    },
    Repeat {
        at: f64,
        len: usize,
        times: usize,
    },
    /// Replace the `which`-th number in the text by an extreme value.
    Number {
        which: usize,
        token: usize,
    },
}

fn index(at: f64, len: usize) -> usize {
    ((at.clamp(0.0, 1.0) * len as f64) as usize).min(len)
}

/// `seed` with `mutations` applied in order.
pub fn mutate(seed: &[u8], mutations: &[Mutation]) -> Vec<u8> {
    let mut out = seed.to_vec();
    for m in mutations {
        let n = out.len();
        match *m {
            Mutation::Flip { at, byte } => {
                if n > 0 {
                    let i = index(at, n - 1);
                    out[i] ^= byte | 1;
                }
            }
            Mutation::Delete { at, len } => {
                let i = index(at, n);
                out.drain(i..(i + len).min(n));
            }
            Mutation::Insert { at, token } => {
                let i = index(at, n);
                let t = TOKENS[token % TOKENS.len()].as_bytes();
                out.splice(i..i, t.iter().copied());
            }
            Mutation::Truncate { at } => out.truncate(index(at, n)),
            Mutation::Repeat { at, len, times } => {
                let i = index(at, n);
                let piece = out[i..(i + len).min(n)].to_vec();
                for _ in 0..times.min(64) {
                    out.splice(i..i, piece.iter().copied());
                }
            }
            Mutation::Number { which, token } => {
                let starts: Vec<usize> = (0..n)
                    .filter(|&i| {
                        out[i].is_ascii_digit() && (i == 0 || !out[i - 1].is_ascii_alphanumeric())
                    })
                    .collect();
                if let Some(&i) = starts.get(which % starts.len().max(1)) {
                    let end = (i..n)
                        .find(|&j| !(out[j].is_ascii_digit() || b".eE-+".contains(&out[j])))
                        .unwrap_or(n);
                    let extremes = ["1e309", "-1e39", "0", "nan", "-inf", "1e-45", "99999999999"];
                    let t = extremes[token % extremes.len()].as_bytes();
                    out.splice(i..end, t.iter().copied());
                }
            }
        }
    }
    out
}

/// Runs `target` on `bytes` (written to a file in `dir`) and judges the outcome: acceptance, or
/// a refusal whose message is one line. A panic propagates to the driver.
pub fn check(target: &Target, bytes: &[u8], dir: &Path) -> Result<(), String> {
    let path = dir.join(target.file_name);
    std::fs::write(&path, bytes).unwrap();
    match (target.run)(&path) {
        Ok(()) => Ok(()),
        Err(message) if message.contains('\n') || message.is_empty() => Err(format!(
            "{}: a refusal must be one non-empty line, got {message:?}",
            target.name
        )),
        Err(_) => Ok(()),
    }
}

/// The corpus kept in the repository for `target`: inputs the campaign found worth keeping.
pub fn corpus_dir(target: &Target) -> PathBuf {
    root().join("tests/fuzz_corpus").join(target.name)
}

/// A global allocator that refuses (so the process aborts) any single allocation over
/// [`ALLOCATION_CAP`]: a loader that trusts a declared size fails the run instead of quietly
/// taking the machine's memory.
pub struct CappedAllocator;

unsafe impl std::alloc::GlobalAlloc for CappedAllocator {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        if layout.size() > ALLOCATION_CAP {
            eprintln!("fuzz: an allocation of {} bytes was refused", layout.size());
            return std::ptr::null_mut();
        }
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new: usize) -> *mut u8 {
        if new > ALLOCATION_CAP {
            eprintln!("fuzz: a reallocation to {new} bytes was refused");
            return std::ptr::null_mut();
        }
        unsafe { std::alloc::System.realloc(ptr, layout, new) }
    }
}

/// One random [`Mutation`].
pub fn mutation() -> impl Strategy<Value = Mutation> {
    let at = 0.0..1.0f64;
    prop_oneof![
        (at.clone(), any::<u8>()).prop_map(|(at, byte)| Mutation::Flip { at, byte }),
        (at.clone(), 1..64usize).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (at.clone(), 0..TOKENS.len()).prop_map(|(at, token)| Mutation::Insert { at, token }),
        at.clone().prop_map(|at| Mutation::Truncate { at }),
        (at, 1..256usize, 1..8usize).prop_map(|(at, len, times)| Mutation::Repeat {
            at,
            len,
            times
        }),
        (0..64usize, 0..8usize).prop_map(|(which, token)| Mutation::Number { which, token }),
    ]
}

/// Inputs for `target`: four in five are a seed with up to `mutations` edits, one in five is
/// up to `random_bytes` arbitrary bytes.
pub fn input(target: &Target, mutations: usize, random_bytes: usize) -> BoxedStrategy<Vec<u8>> {
    let seeds = target.seeds.clone();
    let mutated = (
        0..seeds.len(),
        prop::collection::vec(mutation(), 1..mutations),
    )
        .prop_map(move |(k, ms)| mutate(&seeds[k], &ms));
    prop_oneof![
        4 => mutated,
        1 => prop::collection::vec(any::<u8>(), 0..random_bytes),
    ]
    .boxed()
}
