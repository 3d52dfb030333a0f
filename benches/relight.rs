//! The relight kernel against the memory-bandwidth limits of the machine, in one run on the same
//! buffers. For each (size, K) group, reported as GB/s of the basis bytes each variant reads:
//! - `read_only`: a parallel reduction that reads every f32 basis float once and writes nothing —
//!   the bandwidth limit of a relight, which must read every basis byte;
//! - `memcpy`: a parallel copy of the basis (counts the bytes copied; it also writes them);
//! - `f32`: the kernel on the f32 basis; `f16`: on the same basis stored as half floats (half
//!   the bytes; its throughput is counted in f32-equivalent bytes so frames/s compare directly);
//! - `rank_K/4`: the kernel on a rank-K/4 compression (K/4 component images + mixing);
//! - `naive`: a per-pixel loop over all K terms (no blocking), the straightforward weighted sum.
//!
//! All buffers are allocated once per group, outside the timed closures.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rayon::prelude::*;
use relight::basis::{BasisMeta, Rank};
use relight::lighting::{LightSetting, LightType, Rig, Weight};
use relight::Relighter;
use relight::{BasisSet, Image, Precision, TermId};
use std::hint::black_box;
use std::time::Duration;

/// Floats per rayon task in the read-only and memcpy passes (256 KiB).
const PASS_CHUNK: usize = 64 * 1024;
/// Independent accumulators in the read-only pass.
const LANES: usize = 8;

/// A basis of K smooth, non-trivial, correlated images (as rendered terms are): term k is a
/// mixture of a few spatial patterns, plus a little per-pixel hash noise.
fn synthetic_basis(size: usize, k: usize) -> BasisSet {
    let n = size * size * 3;
    let mut data = vec![0.0f32; k * n];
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
    let lights = (0..k)
        .map(|t| LightSetting {
            name: format!("l{t}"),
            kind: LightType::Point,
            intensity: 1.0 + t as f32 * 0.1,
            color: glam::Vec3::ONE,
            enabled: true,
        })
        .collect();
    BasisSet {
        meta: BasisMeta {
            width: size as u32,
            height: size as u32,
            spp: 1,
            seed: 0,
        },
        rig: Rig {
            lights,
            ambient: None,
            environment: None,
        },
        terms: (0..k).map(TermId::Light).collect(),
        data: ndarray::Array4::from_shape_vec((k, size, size, 3), data).unwrap(),
        background: None,
        mixing: None,
    }
}

/// Reads every float of `data` once, in parallel; returns their sum (so nothing can be elided).
fn read_only_sum(data: &[f32]) -> f32 {
    data.par_chunks(PASS_CHUNK)
        .map(|chunk| {
            let mut acc = [0.0f32; LANES];
            let mut it = chunk.chunks_exact(LANES);
            for v in &mut it {
                for j in 0..LANES {
                    acc[j] += v[j];
                }
            }
            acc.iter().sum::<f32>() + it.remainder().iter().sum::<f32>()
        })
        .sum()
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

fn bench_relight(c: &mut Criterion) {
    // 512² and 1024² at K = 8 and 25 (the core issue's sizes), and 1024² at K = 9, 25, 64.
    for (size, k) in [
        (512usize, 8usize),
        (512, 25),
        (1024, 8),
        (1024, 9),
        (1024, 25),
        (1024, 64),
    ] {
        let basis = synthetic_basis(size, k);
        let weights: Vec<Weight> = (0..k)
            .map(|t| [0.5 + 0.03 * t as f32, 1.0 - 0.01 * t as f32, 0.25])
            .collect();
        let f32_relighter = Relighter::new(&basis, Precision::F32).unwrap();
        let f16_relighter = Relighter::new(&basis, Precision::F16).unwrap();
        let compressed = basis.compress(Rank::Fixed((k / 4).max(1))).unwrap();
        let rank_relighter = Relighter::new(&compressed, Precision::F32).unwrap();
        let mut image = Image::new(size as u32, size as u32);
        let flat = basis.data.as_slice().unwrap();
        let mut copy = vec![0.0f32; flat.len()];
        let bytes = (flat.len() * 4) as u64;

        let mut group = c.benchmark_group(format!("relight/{size}x{size}/K{k}"));
        group
            .measurement_time(Duration::from_secs(3))
            .warm_up_time(Duration::from_secs(1))
            .sample_size(20);
        group.throughput(Throughput::Bytes(bytes));
        group.bench_function(BenchmarkId::from_parameter("read_only"), |b| {
            b.iter(|| black_box(read_only_sum(black_box(flat))))
        });
        group.bench_function(BenchmarkId::from_parameter("memcpy"), |b| {
            b.iter(|| {
                copy.par_chunks_mut(PASS_CHUNK)
                    .zip(flat.par_chunks(PASS_CHUNK))
                    .for_each(|(d, s)| d.copy_from_slice(s));
                black_box(&mut copy);
            })
        });
        for (name, relighter) in [
            ("f32", &f32_relighter),
            ("f16", &f16_relighter),
            ("rank_K/4", &rank_relighter),
        ] {
            group.bench_function(BenchmarkId::from_parameter(name), |b| {
                b.iter(|| {
                    relighter
                        .relight_into(black_box(&weights), &mut image)
                        .unwrap();
                    black_box(&mut image);
                })
            });
        }
        group.bench_function(BenchmarkId::from_parameter("naive"), |b| {
            b.iter(|| {
                naive(
                    black_box(flat),
                    black_box(&weights),
                    image.as_mut_slice(),
                    size,
                );
                black_box(&mut image);
            })
        });
        group.finish();
    }
}

criterion_group!(benches, bench_relight);
criterion_main!(benches);
