//! The relight kernel against the machine's bandwidth limit, and the sweep path, in one run.
//!
//! ```text
//! cargo bench --bench relight                        # the tables below, printed as markdown
//! cargo bench --bench relight -- --json results.json # also as JSON (tools/numpy_relight.py)
//! cargo bench --bench relight -- --quick             # 5 rounds instead of 25 (a smoke run)
//! cargo bench --bench relight -- --only sweep        # one table: `kernel`, `sweep` or `write`
//! cargo bench --bench relight -- --warm              # without reading a 1 GiB buffer first
//! ```
//!
//! **Kernel table** (1024², K = 9, 25, 64, and 512² at K = 8, 25). All variants of one size run
//! round-robin on the same buffers, `rounds` times, and the median of each is reported, so a
//! slow spell of the machine falls on all of them alike. Before each timed run the bench reads a
//! 1 GiB buffer, so every variant starts from DRAM (with `--warm` it does not, and a variant
//! that follows another on the same buffer finds part of it in the host's cache; at 1024², K = 9
//! that favoured f32 over f16, whose copy is read by nobody else). The readers, candidates for
//! the limit:
//! - `read_1`: a parallel sum over the basis in one stream per core, 64 floats per step into 8
//!   independent AVX accumulators (AVX-512 below when the CPU has it, otherwise portable);
//! - `read_4`: the same sum in the kernel's access pattern (4 terms' streams at once, per
//!   192 KiB chunk of the image);
//! - `read_512`: `read_1` with 16-lane AVX-512 loads (x86-64 with AVX-512F only).
//!
//! **The limit** is the fastest reader's GB/s. Each kernel is reported in ms, in GB/s of the
//! bytes it must read (f16: half of f32's; rank r: r images) and as a fraction of the limit;
//! `memcpy` (reads and writes) and the `naive` per-pixel loop are references, not limits.
//! `f16` is `Relighter`'s f16 path (its copy tiled up to 32 images, planar beyond);
//! `f16_planar` the planar kernel on a planar f16 copy, the layout it replaced there.
//! The basis buffers are in huge pages, as the library allocates them (`relight::image::buffer`).
//!
//! **Sweep table**: frames/s of `Relighter::sweep` for an environment turntable on a basis of
//! SH terms with a direction term (half the pixels see the sky), per frame: the weights (SH
//! rotation of the coefficients), the kernel and the direction term, each timed alone.
//!
//! **Write table**: encoding a rendered basis as OpenEXR, in memory, with the `exr` crate's own
//! writer (ZIP at deflate level 4, how relight wrote a basis before) and with relight's
//! (`relight::io::write_exr`: the same ZIP at level 1, every core), on the same image, round
//! robin; and `BasisSet::save`, the whole file write with its `fsync`. Two bases, rendered
//! first: `scenes/city.toml` (320×240, 81 SH terms and the sky's direction term, 8 spp) and
//! `scenes/gltf/shelf.glb` (960×480, 2 lights, 4 spp).

use rayon::prelude::*;
use relight::basis::{Background, BasisMeta, Rank};
use relight::environment::load_map;
use relight::image::buffer;
use relight::light::EnvironmentSource;
use relight::lighting::{EnvironmentSetting, Rig, Sweep, SweepParameter, Weight};
use relight::{BasisSet, Image, Precision, Relighter, TermId};
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// Floats per rayon task in the single-stream readers and memcpy (1 MiB).
const PASS_CHUNK: usize = 256 * 1024;
/// Floats per image chunk in the 4-stream reader: the kernel's chunk.
const PATTERN_CHUNK: usize = 3 * 16384;

/// One measured variant: its name, the bytes it reads, and its closure.
struct Variant<'a> {
    name: String,
    bytes: usize,
    run: Box<dyn FnMut() + 'a>,
}

/// A variant's result: median and fastest time (ms) over the rounds, and its bytes.
struct Timing {
    name: String,
    bytes: usize,
    median_ms: f64,
    min_ms: f64,
}

impl Timing {
    fn gb_per_s(&self) -> f64 {
        self.bytes as f64 / self.median_ms / 1e6
    }
}

/// A buffer larger than every cache of the machine (the host's L3 reports 480 MiB here),
/// read through before each timed run so that every variant starts from DRAM: otherwise the
/// variant that runs right after another one on the same buffer finds part of it in cache.
struct Evict(Vec<f32>);

impl Evict {
    fn new() -> Self {
        Evict(buffer::from_fn(256 << 20, |i| i as f32)) // 1 GiB
    }

    /// Reads one float per cache line, in parallel; untimed.
    fn run(&self) {
        black_box(
            self.0
                .par_chunks(PASS_CHUNK)
                .map(|c| c.iter().step_by(16).sum::<f32>())
                .sum::<f32>(),
        );
    }
}

/// Runs every variant `rounds` times, one of each per round (after two warm-up rounds), each
/// timed run preceded by `evict` (when given).
fn round_robin(
    mut variants: Vec<Variant<'_>>,
    rounds: usize,
    evict: Option<&Evict>,
) -> Vec<Timing> {
    for v in variants.iter_mut() {
        (v.run)();
        (v.run)();
    }
    let mut times = vec![Vec::with_capacity(rounds); variants.len()];
    for _ in 0..rounds {
        for (v, t) in variants.iter_mut().zip(&mut times) {
            if let Some(evict) = evict {
                evict.run();
            }
            let start = Instant::now();
            (v.run)();
            t.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    variants
        .into_iter()
        .zip(times)
        .map(|(v, mut t)| {
            t.sort_by(f64::total_cmp);
            Timing {
                name: v.name,
                bytes: v.bytes,
                median_ms: t[t.len() / 2],
                min_ms: t[0],
            }
        })
        .collect()
}

/// A basis of K smooth, non-trivial, correlated images (as rendered terms are): term k is a
/// mixture of a few spatial patterns, plus a little per-pixel hash noise.
fn synthetic_basis(size: usize, terms: Vec<TermId>, rig: Rig) -> BasisSet {
    let (n, k) = (size * size * 3, terms.len());
    let mut data = buffer::zeroed::<f32>(k * n);
    data.par_chunks_mut(n).enumerate().for_each(|(t, image)| {
        for (i, v) in image.iter_mut().enumerate() {
            let (p, c) = (i / 3, i % 3);
            let (x, y) = (
                (p % size) as f32 / size as f32,
                (p / size) as f32 / size as f32,
            );
            let h = ((i as u64 ^ (t as u64) << 40).wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 40)
                as f32
                / (1u64 << 24) as f32;
            *v = (1.0
                + (x * (1 + t % 5) as f32 * 3.1).sin() * (y * (1 + t % 3) as f32 * 2.3).cos())
                * (0.5 + 0.1 * c as f32)
                + 0.01 * h;
        }
    });
    BasisSet {
        meta: BasisMeta {
            width: size as u32,
            height: size as u32,
            spp: 1,
            view_rays: 1,
            seed: 0,
            fingerprint: None,
            shard: None,
        },
        rig,
        terms,
        data: ndarray::Array4::from_shape_vec((k, size, size, 3), data).unwrap(),
        background: None,
        mixing: None,
        wavelet: None,
    }
}

fn point_lights(k: usize) -> (Vec<TermId>, Rig) {
    let lights = (0..k)
        .map(|t| relight::lighting::LightSetting {
            name: format!("l{t}"),
            kind: relight::lighting::LightType::Point,
            intensity: 1.0 + t as f32 * 0.1,
            color: glam::Vec3::ONE,
            enabled: true,
        })
        .collect();
    let rig = Rig {
        lights,
        ambient: None,
        environment: None,
    };
    ((0..k).map(TermId::Light).collect(), rig)
}

/// The sum of `chunk` in one stream: AVX-512 (16 lanes) or AVX (8 lanes) loads into 8
/// independent accumulators, 64/128 floats per step; portable elsewhere.
fn sum_stream(chunk: &[f32], wide: bool) -> f32 {
    #[cfg(target_arch = "x86_64")]
    {
        if wide && std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F is present (checked just above).
            return unsafe { simd::sum_avx512(chunk) };
        }
        if !wide && std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: AVX is present (checked just above).
            return unsafe { simd::sum_streams_avx(&[chunk]) };
        }
    }
    let mut acc = [0.0f32; 16];
    let mut it = chunk.chunks_exact(16);
    for v in &mut it {
        for j in 0..16 {
            acc[j] += v[j];
        }
    }
    acc.iter().sum::<f32>() + it.remainder().iter().sum::<f32>()
}

/// The sum of the 4-stream reader over one image chunk: terms `t..t+4` side by side.
fn sum_pattern(data: &[f32], n: usize, k: usize, start: usize, len: usize) -> f32 {
    let mut total = 0.0;
    for t in (0..k).step_by(4) {
        // Up to 4 streams, gathered on the stack (no allocation inside a timed reader).
        let count = k.min(t + 4) - t;
        let all: [&[f32]; 4] =
            std::array::from_fn(|j| &data[(t + j.min(count - 1)) * n + start..][..len]);
        let streams = &all[..count];
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: AVX is present (checked just above).
            total += unsafe { simd::sum_streams_avx(streams) };
            continue;
        }
        total += streams.iter().map(|s| sum_stream(s, false)).sum::<f32>();
    }
    total
}

// The AVX-512 intrinsics are stable since Rust 1.89, above the library's MSRV (1.85); the
// benches and tests need a newer toolchain anyway (proptest 1.12 asks for 1.88).
#[cfg(target_arch = "x86_64")]
#[allow(clippy::incompatible_msrv)]
mod simd {
    use std::arch::x86_64::*;

    /// Sums up to 4 equally long streams read side by side, 8 AVX accumulators per step.
    #[target_feature(enable = "avx")]
    pub unsafe fn sum_streams_avx(streams: &[&[f32]]) -> f32 {
        let len = streams[0].len();
        let whole = len - len % 64;
        let mut acc = [_mm256_setzero_ps(); 8];
        let mut i = 0;
        while i < whole {
            for s in streams {
                let p = s.as_ptr().add(i);
                for (j, a) in acc.iter_mut().enumerate() {
                    *a = _mm256_add_ps(*a, _mm256_loadu_ps(p.add(8 * j)));
                }
            }
            i += 64;
        }
        let mut lanes = [0.0f32; 8];
        let sum = acc[1..].iter().fold(acc[0], |s, a| _mm256_add_ps(s, *a));
        _mm256_storeu_ps(lanes.as_mut_ptr(), sum);
        let tail: f32 = streams.iter().flat_map(|s| &s[whole..]).sum();
        lanes.iter().sum::<f32>() + tail
    }

    /// One stream, 8 AVX-512 accumulators of 16 lanes.
    #[target_feature(enable = "avx512f")]
    pub unsafe fn sum_avx512(c: &[f32]) -> f32 {
        let whole = c.len() - c.len() % 128;
        let mut acc = [_mm512_setzero_ps(); 8];
        let mut i = 0;
        while i < whole {
            for (j, a) in acc.iter_mut().enumerate() {
                *a = _mm512_add_ps(*a, _mm512_loadu_ps(c.as_ptr().add(i + 16 * j)));
            }
            i += 128;
        }
        let sum = acc[1..].iter().fold(acc[0], |s, a| _mm512_add_ps(s, *a));
        _mm512_reduce_add_ps(sum) + c[whole..].iter().sum::<f32>()
    }
}

/// The straightforward weighted sum: per pixel, per channel, a loop over all terms.
fn naive(basis: &[f32], weights: &[Weight], out: &mut [f32], size: usize) {
    let n = out.len();
    out.par_chunks_mut(3 * size)
        .enumerate()
        .for_each(|(row, out)| {
            for (i, o) in out.iter_mut().enumerate() {
                let at = row * 3 * size + i;
                *o = weights
                    .iter()
                    .enumerate()
                    .map(|(k, w)| w[at % 3] * basis[k * n + at])
                    .sum();
            }
        });
}

/// Measures one (size, K): readers, memcpy, the f32/f16/rank-K/4 kernels and the naive loop.
fn kernel_group(size: usize, k: usize, rounds: usize, evict: Option<&Evict>) -> Vec<Timing> {
    let (terms, rig) = point_lights(k);
    let basis = synthetic_basis(size, terms, rig);
    let weights: Vec<Weight> = (0..k)
        .map(|t| [0.5 + 0.03 * t as f32, 1.0 - 0.01 * t as f32, 0.25])
        .collect();
    let f32_relighter = Relighter::new(&basis, Precision::F32).unwrap();
    let f16_relighter = Relighter::new(&basis, Precision::F16).unwrap();
    let rank = (k / 4).max(1);
    let compressed = basis.compress(Rank::Fixed(rank)).unwrap();
    let rank_relighter = Relighter::new(&compressed, Precision::F32).unwrap();
    let flat = basis.data.as_slice().unwrap();
    let n = size * size * 3;
    let bytes = flat.len() * 4;
    let mut copy = buffer::zeroed::<f32>(flat.len());
    let weights = &weights;

    let mut variants = vec![
        Variant {
            name: "read_1".into(),
            bytes,
            run: Box::new(|| {
                black_box(
                    flat.par_chunks(PASS_CHUNK)
                        .map(|c| sum_stream(c, false))
                        .sum::<f32>(),
                );
            }),
        },
        Variant {
            name: "read_4".into(),
            bytes,
            run: Box::new(move || {
                let chunks = n.div_ceil(PATTERN_CHUNK);
                black_box(
                    (0..chunks)
                        .into_par_iter()
                        .map(|c| {
                            let start = c * PATTERN_CHUNK;
                            sum_pattern(flat, n, k, start, PATTERN_CHUNK.min(n - start))
                        })
                        .sum::<f32>(),
                );
            }),
        },
    ];
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        variants.push(Variant {
            name: "read_512".into(),
            bytes,
            run: Box::new(|| {
                black_box(
                    flat.par_chunks(PASS_CHUNK)
                        .map(|c| sum_stream(c, true))
                        .sum::<f32>(),
                );
            }),
        });
    }
    variants.push(Variant {
        name: "memcpy".into(),
        bytes,
        run: Box::new(move || {
            copy.par_chunks_mut(PASS_CHUNK)
                .zip(flat.par_chunks(PASS_CHUNK))
                .for_each(|(d, s)| d.copy_from_slice(s));
            black_box(&mut copy);
        }),
    });
    for (name, relighter, read) in [
        ("f32", &f32_relighter, bytes),
        ("f16", &f16_relighter, bytes / 2),
        ("rank_K/4", &rank_relighter, bytes / k * rank),
    ] {
        let mut image = Image::new(size as u32, size as u32);
        variants.push(Variant {
            name: name.into(),
            bytes: read,
            run: Box::new(move || {
                relighter
                    .relight_into(black_box(weights), &mut image)
                    .unwrap();
                black_box(&mut image);
            }),
        });
    }
    // The f16 copy planar, as `Relighter` keeps it past 32 images (tiled up to 32).
    let planar_f16: Vec<half::f16> = buffer::from_fn(flat.len(), |i| half::f16::from_f32(flat[i]));
    let mut image = Image::new(size as u32, size as u32);
    variants.push(Variant {
        name: "f16_planar".into(),
        bytes: bytes / 2,
        run: Box::new(move || {
            relight::basis::relight_into(&planar_f16, black_box(weights), image.as_mut_slice());
            black_box(&mut image);
        }),
    });
    let mut image = Image::new(size as u32, size as u32);
    variants.push(Variant {
        name: "naive".into(),
        bytes,
        run: Box::new(move || {
            naive(flat, weights, image.as_mut_slice(), size);
            black_box(&mut image);
        }),
    });
    round_robin(variants, rounds, evict)
}

/// Pinhole directions for a `size²` image (60° field of view, looking along −z) and the
/// throughput of the direction term: one where the ray looks above −0.1 (sky), else zero.
fn background(size: usize) -> Background {
    let mut directions = ndarray::Array3::<f32>::zeros((size, size, 3));
    let mut throughput = ndarray::Array3::<f32>::zeros((size, size, 3));
    let half = (30f32).to_radians().tan();
    for y in 0..size {
        for x in 0..size {
            let (u, v) = (
                (2.0 * (x as f32 + 0.5) / size as f32 - 1.0) * half,
                (1.0 - 2.0 * (y as f32 + 0.5) / size as f32) * half,
            );
            let d = glam::Vec3::new(u, v + 0.05, -1.0).normalize();
            for c in 0..3 {
                directions[[y, x, c]] = d[c];
                throughput[[y, x, c]] = if d.y > -0.1 { 1.0 } else { 0.0 };
            }
        }
    }
    // Each pixel's footprint: half its angular size, as a render at several spp stores it.
    let footprint = ndarray::Array3::from_elem((size, size, 3), half / size as f32);
    Background {
        directions,
        throughput,
        footprint: Some(footprint),
    }
}

/// Measures an environment turntable of `frames` frames at SH order `order`.
fn sweep_group(
    size: usize,
    order: u32,
    frames: usize,
    rounds: usize,
    evict: Option<&Evict>,
) -> Vec<Timing> {
    let map = load_map(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/env/city.exr"))
        .expect("scenes/env/city.exr");
    let source = EnvironmentSource::Map {
        map: Arc::new(map),
        origin: "city.exr".into(),
    };
    let rig = Rig {
        lights: Vec::new(),
        ambient: None,
        environment: Some(EnvironmentSetting::new(&source, order as usize)),
    };
    let terms: Vec<TermId> = (0..=order)
        .flat_map(|l| (-(l as i32)..=l as i32).map(move |m| TermId::Sh { l, m }))
        .collect();
    let mut basis = synthetic_basis(size, terms, rig);
    basis.background = Some(background(size));
    let sweep = Sweep {
        parameter: SweepParameter::EnvironmentRotation {
            axis: glam::Vec3::Y,
        },
        from: glam::Vec3::ZERO,
        to: glam::Vec3::splat(360.0),
        frames,
        endpoint: false,
    };
    let f32_relighter = Relighter::new(&basis, Precision::F32).unwrap();
    let f16_relighter = Relighter::new(&basis, Precision::F16).unwrap();
    let rigs: Vec<Rig> = sweep.rigs(&basis.rig).map(|r| r.unwrap()).collect();
    let (basis, sweep, rigs) = (&basis, &sweep, &rigs);
    let (f32_relighter, f16_relighter) = (&f32_relighter, &f16_relighter);
    let mut variants = Vec::new();
    for (name, relighter) in [("sweep_f32", f32_relighter), ("sweep_f16", f16_relighter)] {
        variants.push(Variant {
            name: name.into(),
            bytes: 0,
            run: Box::new(move || {
                relighter
                    .sweep(&basis.rig, sweep, |_, image| {
                        black_box(image);
                        Ok(())
                    })
                    .unwrap();
            }),
        });
    }
    variants.push(Variant {
        name: "weights".into(),
        bytes: 0,
        run: Box::new(move || {
            for rig in rigs {
                black_box(rig.weights(&basis.terms));
            }
        }),
    });
    let all_weights: Vec<Vec<Weight>> = rigs.iter().map(|r| r.weights(&basis.terms)).collect();
    let mut image = Image::new(size as u32, size as u32);
    variants.push(Variant {
        name: "kernel_f32".into(),
        bytes: 0,
        run: Box::new(move || {
            for w in &all_weights {
                f32_relighter.relight_into(w, &mut image).unwrap();
                black_box(&mut image);
            }
        }),
    });
    let mut image = Image::new(size as u32, size as u32);
    variants.push(Variant {
        name: "direction_term".into(),
        bytes: 0,
        run: Box::new(move || {
            for rig in rigs {
                basis.add_background(rig, &mut image).unwrap();
                black_box(&mut image);
            }
        }),
    });
    round_robin(variants, rounds, evict)
}

/// Encodes the basis of `scene` (rendered at `spp`) both ways, and saves it.
fn write_group(scene: &str, spp: u32, rounds: usize) -> (Vec<Timing>, Vec<(String, usize)>) {
    use exr::prelude::{read_all_flat_layers_from_file, WritableImage};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(scene);
    let mut scene = relight::Scene::load(&path).expect("the scene loads");
    scene.render.spp = spp;
    let plan = relight::Plan::new(&scene);
    let basis = relight::render_basis(&scene, &plan, &relight::NoProgress).expect("it renders");
    let dir = std::env::temp_dir().join(format!("relight-write-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let file = dir.join("basis.exr");
    basis.save(&file, Precision::F32).expect("the basis saves");
    let image = read_all_flat_layers_from_file(&file).expect("the basis reads back");
    let samples: usize = image
        .layer_data
        .iter()
        .flat_map(|l| l.channel_data.list.iter())
        .map(|c| c.sample_data.len() * 4)
        .sum();
    // The image encoded in memory, by relight's writer or by exr's own (a copyable closure:
    // it holds only a reference).
    let image = &image;
    let encode = move |ours: bool| {
        let mut out = std::io::Cursor::new(Vec::new());
        if ours {
            relight::io::write_exr(image, &mut out).expect("encodes");
        } else {
            image.write().to_buffered(&mut out).expect("encodes");
        }
        out.into_inner()
    };
    let names = ["exr_zip_level_4", "relight_zip_level_1"];
    let sizes = [false, true]
        .iter()
        .zip(names)
        .map(|(&ours, name)| (name.to_string(), encode(ours).len()))
        .collect();
    let (basis, file) = (&basis, &file);
    let mut variants: Vec<Variant> = [false, true]
        .into_iter()
        .zip(names)
        .map(|(ours, name)| Variant {
            name: name.into(),
            bytes: samples,
            run: Box::new(move || {
                black_box(encode(ours));
            }),
        })
        .collect();
    variants.push(Variant {
        name: "save_to_file".into(),
        bytes: samples,
        run: Box::new(move || basis.save(file, Precision::F32).unwrap()),
    });
    let timings = round_robin(variants, rounds, None);
    std::fs::remove_dir_all(&dir).expect("the temporary folder goes");
    (timings, sizes)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let json = args
        .iter()
        .position(|a| a == "--json")
        .map(|i| args.get(i + 1).expect("--json needs a path").clone());
    let rounds = if args.iter().any(|a| a == "--quick") {
        5
    } else {
        25
    };
    let only = args
        .iter()
        .position(|a| a == "--only")
        .map(|i| args.get(i + 1).expect("--only kernel|sweep|write").as_str());
    let warm = args.iter().any(|a| a == "--warm");
    let evict = (!warm).then(Evict::new);
    let threads = rayon::current_num_threads();
    let start = if warm {
        "as the previous run left the caches (--warm)"
    } else {
        "each from DRAM (a 1 GiB buffer read before each)"
    };
    println!("relight kernel, {threads} threads, median of {rounds} round-robin rounds, {start}");
    let table = |name: &str| only.is_none_or(|o| o == name);
    if table("kernel") {
        println!("\n| size | K | variant | ms (median) | ms (min) | GB/s read | of the limit |");
        println!("|---|---|---|---|---|---|---|");
    }
    let mut records = Vec::new();
    let kernel_sizes = [(1024, 9), (1024, 25), (1024, 64), (512, 8), (512, 25)];
    for (size, k) in kernel_sizes.into_iter().filter(|_| table("kernel")) {
        let timings = kernel_group(size, k, rounds, evict.as_ref());
        let limit = timings
            .iter()
            .filter(|t| t.name.starts_with("read_"))
            .map(Timing::gb_per_s)
            .fold(0.0, f64::max);
        for t in &timings {
            println!(
                "| {size}² | {k} | {} | {:.2} | {:.2} | {:.1} | {:.2} |",
                t.name,
                t.median_ms,
                t.min_ms,
                t.gb_per_s(),
                t.gb_per_s() / limit
            );
            records.push(format!(
                "{{\"size\": {size}, \"k\": {k}, \"variant\": \"{}\", \"median_ms\": {:.4}, \"min_ms\": {:.4}, \"bytes\": {}, \"limit_gb_s\": {:.3}}}",
                t.name, t.median_ms, t.min_ms, t.bytes, limit
            ));
        }
    }
    let frames = 36;
    if table("sweep") {
        println!("\nEnvironment turntable, {frames} frames, city map, half the pixels see the sky");
        println!("\n| size | SH order (K) | step | ms per frame | frames/s |");
        println!("|---|---|---|---|---|");
    }
    let sweep_sizes = [(1024, 4), (1024, 8), (512, 8)];
    for (size, order) in sweep_sizes.into_iter().filter(|_| table("sweep")) {
        let k = (order + 1) * (order + 1);
        for t in sweep_group(size, order, frames, rounds.min(7), evict.as_ref()) {
            let per_frame = t.median_ms / frames as f64;
            println!(
                "| {size}² | {order} ({k}) | {} | {per_frame:.2} | {:.0} |",
                t.name,
                1e3 / per_frame
            );
            records.push(format!(
                "{{\"size\": {size}, \"k\": {k}, \"variant\": \"{}\", \"median_ms\": {per_frame:.4}, \"frames\": {frames}}}",
                t.name
            ));
        }
    }
    if table("write") {
        println!("\nWriting a rendered basis: encoded in memory both ways, and the whole save");
        println!("\n| basis | variant | ms (median) | ms (min) | MB/s of samples | file MB |");
        println!("|---|---|---|---|---|---|");
    }
    let bases = [("scenes/city.toml", 8), ("scenes/gltf/shelf.glb", 4)];
    for (scene, spp) in bases.into_iter().filter(|_| table("write")) {
        let (timings, sizes) = write_group(scene, spp, rounds.min(9));
        let size_of = |name: &str| sizes.iter().find(|(n, _)| n == name).map(|(_, s)| *s);
        for t in &timings {
            let mb = size_of(&t.name).map_or("".into(), |s| format!("{:.2}", s as f64 / 1e6));
            println!(
                "| {scene} | {} | {:.1} | {:.1} | {:.0} | {mb} |",
                t.name,
                t.median_ms,
                t.min_ms,
                t.gb_per_s() * 1e3
            );
            records.push(format!(
                "{{\"basis\": \"{scene}\", \"variant\": \"{}\", \"median_ms\": {:.4}, \"min_ms\": {:.4}, \"bytes\": {}}}",
                t.name, t.median_ms, t.min_ms, t.bytes
            ));
        }
    }
    if let Some(path) = json {
        std::fs::write(&path, format!("[\n{}\n]\n", records.join(",\n"))).expect("--json path");
        println!("\nwrote {path}");
    }
}
