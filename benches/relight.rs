//! The relight kernel against the memory-bandwidth limits of the machine.
//!
//! For each (image size, K) group, three passes over the same K·W·H·3 f32 basis, each reported
//! as GB/s of basis bytes:
//! - `kernel`: `relight::relight::relight_into`, the weighted sum;
//! - `read_only`: a parallel reduction that reads every float once and writes nothing — the
//!   bandwidth limit of a relight, which must read every basis byte;
//! - `memcpy`: a parallel copy of the basis into a second buffer (counts the bytes copied; it
//!   also writes them, so it is not the limit for a relight).
//!
//! All buffers are allocated once per group, outside the timed closures.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rayon::prelude::*;
use relight::relight::{relight_into, Weight};
use std::hint::black_box;
use std::time::Duration;

/// Floats per rayon task in the read-only and memcpy passes (256 KiB).
const PASS_CHUNK: usize = 64 * 1024;
/// Independent accumulators in the read-only pass.
const LANES: usize = 8;

/// Deterministic, non-trivial values in [0, 1): a multiplicative hash of the index.
fn fill_basis(basis: &mut [f32]) {
    basis.par_iter_mut().enumerate().for_each(|(i, v)| {
        let h = (i as u64 ^ 0x9e37_79b9).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        *v = (h >> 40) as f32 / (1u64 << 24) as f32;
    });
}

/// Non-zero weights, a different colour per term.
fn make_weights(k: usize) -> Vec<Weight> {
    (0..k)
        .map(|t| {
            let t = t as f32;
            [0.5 + 0.03 * t, 1.0 - 0.02 * t, 0.25 + 0.01 * t]
        })
        .collect()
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
            let tail: f32 = it.remainder().iter().sum();
            acc.iter().sum::<f32>() + tail
        })
        .sum()
}

/// Copies `src` into `dst` (same length), in parallel.
fn parallel_copy(dst: &mut [f32], src: &[f32]) {
    dst.par_chunks_mut(PASS_CHUNK)
        .zip(src.par_chunks(PASS_CHUNK))
        .for_each(|(d, s)| d.copy_from_slice(s));
}

fn bench_relight(c: &mut Criterion) {
    for size in [512usize, 1024] {
        for k in [8usize, 25] {
            let n = size * size * 3;
            let mut basis = vec![0.0f32; k * n];
            fill_basis(&mut basis);
            let weights = make_weights(k);
            let mut out = vec![0.0f32; n];
            let mut copy = vec![0.0f32; k * n];
            let bytes = (basis.len() * std::mem::size_of::<f32>()) as u64;

            let mut group = c.benchmark_group(format!("relight/{size}x{size}/K{k}"));
            group
                .throughput(Throughput::Bytes(bytes))
                .measurement_time(Duration::from_secs(3))
                .warm_up_time(Duration::from_secs(1))
                .sample_size(20);
            group.bench_function(BenchmarkId::from_parameter("kernel"), |b| {
                b.iter(|| {
                    relight_into(black_box(&basis), black_box(&weights), &mut out);
                    black_box(&mut out);
                })
            });
            group.bench_function(BenchmarkId::from_parameter("read_only"), |b| {
                b.iter(|| black_box(read_only_sum(black_box(&basis))))
            });
            group.bench_function(BenchmarkId::from_parameter("memcpy"), |b| {
                b.iter(|| {
                    parallel_copy(&mut copy, black_box(&basis));
                    black_box(&mut copy);
                })
            });
            group.finish();
        }
    }
}

criterion_group!(benches, bench_relight);
criterion_main!(benches);
