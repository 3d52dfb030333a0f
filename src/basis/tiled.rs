//! The tiled layout of an f16 basis, and its relight: for each block of 16 RGB pixels (48
//! values), every term's values of that block together, so that a relight reads one
//! sequential stream and writes each output block once. (Streamed stores past the cache
//! were measured no faster: docs/performance.md.)
//!
//! The planar kernel ([`super::relight_into`]) reads K streams per output chunk and reads
//! its output back for ownership between groups of terms; with few terms that output is a
//! large share of the traffic. Tiled, an f16 relight at 1024² ran 1.01–1.27× as fast at
//! K = 9, 1.06–1.10× at K = 25 and 0.98–1.06× at K = 64 (docs/performance.md, "An f16 basis
//! in tiles"), so the relighter (`relight::Relighter`) keeps its f16 copy tiled up to
//! [`MAX_TERMS`] images.
//!
//! The sums are the planar kernel's: per value, `w₀b₀` first, then `+ wₜbₜ` for each
//! further term whose weights are not all zero, in term order, plain `vmulps` then `vaddps`
//! on the exactly widened f16 values. Every output value is therefore bit-identical to the
//! planar kernel's on the same f16 values, and the exactness properties carry over.

use crate::lighting::Weight;
use half::f16;
use rayon::prelude::*;

/// Values per block: 16 RGB pixels, a multiple of 3 (channel phase) and of 8 (vectors).
const BLOCK: usize = 48;
/// Blocks per rayon task: 192 KiB of output, the planar kernel's chunk.
const TASK_BLOCKS: usize = 1024;
/// The most terms a tiled basis has (their weight patterns live on the stack of each task).
pub const MAX_TERMS: usize = 32;
/// How far ahead (bytes) the one stream is prefetched.
const PREFETCH: usize = 2048;

/// Where value `i` of a tiled basis of `k` images of `n` values each comes from in the
/// planar layout (`t · n + j`): whole blocks first, block by block and term by term, then each
/// term's tail (`n % BLOCK` values) in term order.
fn planar_index(i: usize, n: usize, k: usize) -> usize {
    let blocks = n / BLOCK;
    let whole = blocks * BLOCK * k;
    if i < whole {
        let (b, r) = (i / (BLOCK * k), i % (BLOCK * k));
        (r / BLOCK) * n + b * BLOCK + r % BLOCK
    } else {
        let tail = n - blocks * BLOCK;
        let r = i - whole;
        (r / tail) * n + blocks * BLOCK + r % tail
    }
}

/// The tiled f16 copy of `planar` (`k` images of `n` values each, each value rounded to f16
/// once), in huge pages like every basis buffer.
pub fn tile_f16(planar: &[f32], n: usize, k: usize) -> Vec<f16> {
    assert_eq!(planar.len(), n * k, "tile_f16: buffer sizes do not match");
    crate::image::buffer::from_fn(planar.len(), |i| {
        f16::from_f32(planar[planar_index(i, n, k)])
    })
}

/// `out[i] = Σ_k weights[k][i % 3] · basis_k[i]` for a basis tiled by [`tile_f16`].
///
/// # Panics
/// If the sizes do not match, `out.len()` is not a multiple of 3, or there are more than
/// [`MAX_TERMS`] terms.
pub fn relight_tiled_into(tiled: &[f16], weights: &[Weight], out: &mut [f32]) {
    let (n, k) = (out.len(), weights.len());
    assert!(
        n % 3 == 0 && tiled.len() == n * k && k <= MAX_TERMS,
        "relight_tiled_into: buffer sizes do not match"
    );
    let blocks = n / BLOCK;
    out.par_chunks_mut(BLOCK * TASK_BLOCKS)
        .enumerate()
        .for_each(|(task, out)| {
            let first = task * TASK_BLOCKS;
            let whole = blocks.saturating_sub(first).min(TASK_BLOCKS);
            let (body, tail) = out.split_at_mut(whole * BLOCK);
            let src = &tiled[first * BLOCK * k..][..whole * BLOCK * k];
            blocks_into(src, weights, body);
            if !tail.is_empty() {
                tail_into(&tiled[blocks * BLOCK * k..], weights, tail, blocks * BLOCK);
            }
        });
}

/// The weight pattern of term `w` over 48 values starting on channel 0.
fn pattern(w: &Weight) -> [f32; BLOCK] {
    std::array::from_fn(|j| w[j % 3])
}

/// Whether a term takes part: weights not all zero (a disabled term is skipped, as the planar
/// kernel skips it, so that it is bit-identical to its absence).
fn active(w: &Weight) -> bool {
    *w != [0.0; 3]
}

/// Whole blocks: `out` holds `out.len() / BLOCK` blocks, `src` their terms.
fn blocks_into(src: &[f16], weights: &[Weight], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") && std::arch::is_x86_feature_detected!("f16c") {
        // SAFETY: the CPU supports AVX and F16C (checked just above).
        unsafe { avx::blocks_into(src, weights, out) };
        return;
    }
    blocks_portable(src, weights, out);
}

/// `p₀ + p₁ + …` from the left, starting from the first product (0 with none): the planar
/// kernel's order, which keeps a −0.0 first product where a sum from +0.0 would not.
fn sum_in_order(mut products: impl Iterator<Item = f32>) -> f32 {
    products
        .next()
        .map_or(0.0, |first| products.fold(first, |acc, p| acc + p))
}

/// The portable loop over whole blocks: the same operations, value by value.
fn blocks_portable(src: &[f16], weights: &[Weight], out: &mut [f32]) {
    let k = weights.len();
    let mut terms = [(0usize, [0.0f32; BLOCK]); MAX_TERMS];
    let mut count = 0;
    for (t, w) in weights.iter().enumerate().filter(|(_, w)| active(w)) {
        terms[count] = (t, pattern(w));
        count += 1;
    }
    let patterns = &terms[..count];
    for (b, o) in out.chunks_exact_mut(BLOCK).enumerate() {
        let block = &src[b * BLOCK * k..][..BLOCK * k];
        for (j, o) in o.iter_mut().enumerate() {
            *o = sum_in_order(
                patterns
                    .iter()
                    .map(|(t, w)| w[j] * block[t * BLOCK + j].to_f32()),
            );
        }
    }
}

/// The tail (the last `n % BLOCK` values, starting at value `start` of the image): each
/// term's tail lies whole in `tails`, term after term.
fn tail_into(tails: &[f16], weights: &[Weight], out: &mut [f32], start: usize) {
    let len = out.len();
    for (j, o) in out.iter_mut().enumerate() {
        let c = (start + j) % 3;
        *o = sum_in_order(
            weights
                .iter()
                .enumerate()
                .filter(|(_, w)| active(w))
                .map(|(t, w)| w[c] * tails[t * len + j].to_f32()),
        );
    }
}

/// The vector loop: six 8-lane accumulators per block, the values widened by `vcvtph2ps`.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{active, pattern, MAX_TERMS, PREFETCH};
    use super::{Weight, BLOCK};
    use half::f16;
    use std::arch::x86_64::*;

    #[target_feature(enable = "avx,f16c")]
    pub(super) unsafe fn blocks_into(src: &[f16], weights: &[Weight], out: &mut [f32]) {
        let k = weights.len();
        // The active terms' offsets in a block and their three weight vectors, on the stack.
        let mut terms = [(0usize, [_mm256_setzero_ps(); 3]); MAX_TERMS];
        let mut count = 0;
        for (t, w) in weights.iter().enumerate().filter(|(_, w)| active(w)) {
            let p = pattern(w);
            terms[count] = (
                t * BLOCK,
                std::array::from_fn(|v| _mm256_loadu_ps(p.as_ptr().add(8 * v))),
            );
            count += 1;
        }
        if count == 0 {
            out.fill(0.0);
            return;
        }
        let (head, rest) = terms[..count].split_first().expect("count > 0");
        let load = |p: *const f16| _mm256_cvtph_ps(_mm_loadu_si128(p as *const __m128i));
        let mut p = src.as_ptr();
        let mut o = out.as_mut_ptr();
        for _ in 0..out.len() / BLOCK {
            _mm_prefetch::<_MM_HINT_T0>((p as *const i8).wrapping_add(PREFETCH));
            let mut acc: [__m256; 6] =
                std::array::from_fn(|v| _mm256_mul_ps(head.1[v % 3], load(p.add(head.0 + 8 * v))));
            for (offset, w) in rest {
                let q = p.add(*offset);
                // A hint only: the address may lie past the slice (never dereferenced).
                _mm_prefetch::<_MM_HINT_T0>((q as *const i8).wrapping_add(PREFETCH));
                for (v, a) in acc.iter_mut().enumerate() {
                    *a = _mm256_add_ps(*a, _mm256_mul_ps(w[v % 3], load(q.add(8 * v))));
                }
            }
            for (v, a) in acc.iter().enumerate() {
                _mm256_storeu_ps(o.add(8 * v), *a);
            }
            p = p.add(k * BLOCK);
            o = o.add(BLOCK);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The straightforward sum in the planar kernel's order, on the f16-rounded values.
    fn naive(planar: &[f32], weights: &[Weight], n: usize) -> Vec<f32> {
        let widened: Vec<f32> = planar.iter().map(|v| f16::from_f32(*v).to_f32()).collect();
        super::super::kernel::tests::naive(&widened, weights, n)
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn the_tiled_index_visits_every_planar_value_once() {
        for (n, k) in [(3, 1), (48, 2), (51, 3), (99, 4), (48 * 5 + 45, 5)] {
            let mut seen = vec![false; n * k];
            for i in 0..n * k {
                let j = planar_index(i, n, k);
                assert!(!seen[j], "n = {n}, k = {k}: {j} twice");
                seen[j] = true;
            }
        }
    }

    /// Sizes below, at and past one block and one task, with and without a tail; K from 0 to
    /// 9 with a disabled term; negative weights on zero values (−0.0 products must stay −0.0
    /// where the naive sum starts from one).
    #[test]
    fn tiled_relight_matches_the_naive_sum_bit_for_bit() {
        for pixels in [
            1usize,
            5,
            16,
            17,
            1025,
            16 * TASK_BLOCKS,
            16 * TASK_BLOCKS + 7,
            40003,
        ] {
            for k in [0usize, 1, 2, 4, 5, 9] {
                let n = pixels * 3;
                let weights: Vec<Weight> = (0..k)
                    .map(|t| match t {
                        1 => [0.0; 3],
                        2 => [-1.0, 0.5, -0.0],
                        _ => [0.5 + t as f32, -2.0, 3.0 / (t + 1) as f32],
                    })
                    .collect();
                let planar: Vec<f32> = (0..n * k)
                    .map(|i| match i % 11 {
                        0 => 0.0,
                        _ => ((i * 7919) % 1000) as f32 / 999.0 - 0.3,
                    })
                    .collect();
                let tiled = tile_f16(&planar, n, k);
                let mut out = vec![f32::NAN; n];
                relight_tiled_into(&tiled, &weights, &mut out);
                assert_eq!(
                    bits(&out),
                    bits(&naive(&planar, &weights, n)),
                    "{pixels} px, K = {k}"
                );
            }
        }
    }

    /// The vector loop and the portable loop are the same operations.
    #[test]
    fn vector_and_portable_blocks_agree_bit_for_bit() {
        let (k, blocks) = (7, 37);
        let values: Vec<f16> = (0..k * blocks * BLOCK)
            .map(|i| f16::from_f32(((i * 2654435761) % 10007) as f32 / 997.0 - 5.0))
            .collect();
        let weights: Vec<Weight> = (0..k)
            .map(|t| {
                if t == 3 {
                    [0.0; 3]
                } else {
                    [1.5 + t as f32, -0.25, 1e-3 * (t + 1) as f32]
                }
            })
            .collect();
        let mut portable = vec![0.0f32; blocks * BLOCK];
        blocks_portable(&values, &weights, &mut portable);
        // Aligned or not: the loads and stores take any address.
        let mut buffer = crate::image::buffer::zeroed::<f32>(blocks * BLOCK + 8);
        for shift in [0usize, 1, 4] {
            let out = &mut buffer[shift..shift + blocks * BLOCK];
            blocks_into(&values, &weights, out);
            assert_eq!(bits(out), bits(&portable), "shift {shift}");
        }
    }
}
