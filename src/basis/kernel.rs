//! The relight kernel: `out = Σ_k w_k ⊙ B_k` over interleaved RGB images, for f32 or f16 bases.
//!
//! Blocked so that each output chunk (192 KiB) stays in cache while all K terms are added into
//! it, four terms per pass, so the basis is read once; rayon across chunks; the inner loop runs
//! over 24 floats (8 RGB pixels) with a weight pattern repeated to match: on x86-64 with AVX as
//! three 8-lane vectors, each term's stream prefetched 1 KiB (f32) or 2 KiB (f16) ahead;
//! elsewhere a portable loop with the same operations. No allocation per call: the active terms
//! are gathered on the stack, four at a time. The basis buffers themselves are in huge pages
//! ([`crate::image::buffer`]).
//!
//! Accumulation is plain f32 `mul` then `add`, terms in index order, and terms whose three
//! weights are zero are skipped. Hence: scaling all weights by 2ᵏ scales every product and sum
//! exactly (bit-exact, barring overflow/underflow); a disabled term is bit-identical to a basis
//! without it; and the error against the exact sum is at most γ_K · Σ_k |w_k B_k| with
//! γ_K = K·u/(1 − K·u), u = 2⁻²⁴ (Higham, Accuracy and Stability, §3.1). FMA would tighten the
//! bound but is not available on every target without a slow software fallback. An f16 basis
//! is widened to f32 exactly (F16C `vcvtph2ps`, 8 values per instruction), so the same holds for
//! the stored f16 values; storing them rounds each basis value once by at most 2⁻¹¹ relative.

use crate::lighting::Weight;
use half::f16;
use rayon::prelude::*;

/// Floats per output chunk: a multiple of 3 (channel phase) and of 24 (vector pattern); 192 KiB
/// of output stays in L2 while every term is added into it, and each term is read in 192 KiB
/// runs (48 KiB ran 5–8% slower at K = 25–64 on this machine: more stream restarts).
const CHUNK: usize = 3 * 16384;
/// Floats per vector step: 8 RGB pixels.
const STEP: usize = 24;
/// Terms read together per pass over a chunk: enough streams to keep the prefetchers busy,
/// few enough for the registers (8 measured no faster).
const GROUP: usize = 4;
/// How far ahead (in bytes) each term's stream is prefetched: 1 KiB of f32 values, 2 KiB of
/// f16. Measured in round-robin runs at 1024² with 0 to 16 KiB ahead (docs/performance.md,
/// "Prefetch distance"): on the Zen 5 host f32 ran fastest with 0–1 KiB (4 KiB, the
/// earlier choice, was 1.13–1.15× slower at K = 64, 1.02–1.05× at K = 9–25), f16 with 2 KiB
/// (up to 1.14× no prefetch's speed); on the earlier host 4 KiB of f32 had been worth up to
/// 20% at K = 9 against none.
const PREFETCH_F32: usize = 1024;
const PREFETCH_F16: usize = 2048;

/// A basis value type the kernel reads: f32, or f16 widened exactly to f32.
pub trait BasisValue: Copy + Send + Sync {
    /// Adds (or, when `first`, stores) `Σ_t w_t ⊙ b_t` into `out`, terms in order.
    fn accumulate<const N: usize>(
        out: &mut [f32],
        terms: &[(&[Self], [f32; STEP]); N],
        first: bool,
    );
}

/// `out[i] = Σ_k weights[k][i % 3] · basis[k · out.len() + i]`, for f32 or f16 basis values.
///
/// # Panics
/// If `basis.len() != weights.len() · out.len()` or `out.len()` is not a multiple of 3.
pub fn relight_into<T: BasisValue>(basis: &[T], weights: &[Weight], out: &mut [f32]) {
    let n = out.len();
    assert!(
        n % 3 == 0 && basis.len() == weights.len() * n,
        "relight_into: buffer sizes do not match"
    );
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(chunk, out)| {
            let start = chunk * CHUNK;
            let len = out.len();
            let term = |k: usize| -> (&[T], [f32; STEP]) {
                (
                    &basis[k * n + start..][..len],
                    std::array::from_fn(|j| weights[k][j % 3]),
                )
            };
            let (mut group, mut count, mut first) = ([0usize; GROUP], 0, true);
            let mut flush = |group: &[usize], first: bool| match *group {
                [a] => T::accumulate(out, &[term(a)], first),
                [a, b] => T::accumulate(out, &[term(a), term(b)], first),
                [a, b, c] => T::accumulate(out, &[term(a), term(b), term(c)], first),
                [a, b, c, d] => T::accumulate(out, &[term(a), term(b), term(c), term(d)], first),
                _ => {}
            };
            for (k, w) in weights.iter().enumerate() {
                if *w == [0.0; 3] {
                    continue;
                }
                group[count] = k;
                count += 1;
                if count == GROUP {
                    flush(&group, first);
                    (count, first) = (0, false);
                }
            }
            if count > 0 {
                flush(&group[..count], first);
            } else if first {
                out.fill(0.0);
            }
        });
}

impl BasisValue for f32 {
    #[inline]
    fn accumulate<const N: usize>(
        out: &mut [f32],
        terms: &[(&[f32], [f32; STEP]); N],
        first: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU supports AVX (checked just above).
            unsafe { avx::accumulate_f32(out, terms, first) };
            return;
        }
        accumulate_with(out, terms, first, |b, i| b[i]);
    }
}

impl BasisValue for f16 {
    #[inline]
    fn accumulate<const N: usize>(
        out: &mut [f32],
        terms: &[(&[f16], [f32; STEP]); N],
        first: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("f16c") && std::arch::is_x86_feature_detected!("avx")
        {
            // SAFETY: the CPU supports F16C and AVX (checked just above).
            unsafe { avx::accumulate_f16(out, terms, first) };
            return;
        }
        accumulate_with(out, terms, first, |b, i| b[i].to_f32());
    }
}

/// The portable loop: `acc = out; acc += w₀b₀; acc += w₁b₁; …` — the same rounding as one pass
/// per term, with one load and store of `out` per group.
#[inline(always)]
fn accumulate_with<T, const N: usize>(
    out: &mut [f32],
    terms: &[(&[T], [f32; STEP]); N],
    first: bool,
    get: impl Fn(&[T], usize) -> f32,
) {
    let len = out.len();
    let whole = len - len % STEP;
    for base in (0..whole).step_by(STEP) {
        let o: &mut [f32; STEP] = (&mut out[base..base + STEP]).try_into().unwrap();
        let b: [&[T]; N] = std::array::from_fn(|t| &terms[t].0[base..base + STEP]);
        for j in 0..STEP {
            let p0 = terms[0].1[j] * get(b[0], j);
            let mut acc = if first { p0 } else { o[j] + p0 };
            for t in 1..N {
                acc += terms[t].1[j] * get(b[t], j);
            }
            o[j] = acc;
        }
    }
    for i in whole..len {
        let j = i - whole;
        let p0 = terms[0].1[j] * get(terms[0].0, i);
        let mut acc = if first { p0 } else { out[i] + p0 };
        for t in 1..N {
            acc += terms[t].1[j] * get(terms[t].0, i);
        }
        out[i] = acc;
    }
}

/// The vector loops: three 8-lane AVX vectors per 24-float step, `vmulps` then `vaddps` (the
/// portable loop's operations, lane by lane), each stream prefetched [`PREFETCH_F32`] or
/// [`PREFETCH_F16`] bytes ahead.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{accumulate_with, PREFETCH_F16, PREFETCH_F32, STEP};
    use half::f16;
    use std::arch::x86_64::*;

    /// f32 values, 8 per `vmovups`.
    #[target_feature(enable = "avx")]
    pub(super) unsafe fn accumulate_f32<const N: usize>(
        out: &mut [f32],
        terms: &[(&[f32], [f32; STEP]); N],
        first: bool,
    ) {
        accumulate::<_, N, PREFETCH_F32>(out, terms, first, |p| _mm256_loadu_ps(p));
        let (whole, tail) = tail(out.len(), terms);
        accumulate_with(&mut out[whole..], &tail, first, |b, i| b[i]);
    }

    /// f16 values widened exactly, 8 per `vcvtph2ps`.
    #[target_feature(enable = "avx,f16c")]
    pub(super) unsafe fn accumulate_f16<const N: usize>(
        out: &mut [f32],
        terms: &[(&[f16], [f32; STEP]); N],
        first: bool,
    ) {
        accumulate::<_, N, PREFETCH_F16>(out, terms, first, |p| {
            _mm256_cvtph_ps(_mm_loadu_si128(p as *const __m128i))
        });
        let (whole, tail) = tail(out.len(), terms);
        accumulate_with(&mut out[whole..], &tail, first, |b, i| b[i].to_f32());
    }

    /// The whole 24-float steps of `out`, each stream prefetched `AHEAD` bytes ahead; inlined
    /// into the callers above, whose target features the intrinsics need.
    #[inline(always)]
    unsafe fn accumulate<T, const N: usize, const AHEAD: usize>(
        out: &mut [f32],
        terms: &[(&[T], [f32; STEP]); N],
        first: bool,
        load: impl Fn(*const T) -> __m256,
    ) {
        let whole = out.len() - out.len() % STEP;
        let w: [[__m256; 3]; N] = std::array::from_fn(|t| {
            std::array::from_fn(|v| _mm256_loadu_ps(terms[t].1.as_ptr().add(8 * v)))
        });
        let o = out.as_mut_ptr();
        let mut base = 0;
        while base < whole {
            for (b, _) in terms {
                // A hint only: the address may lie past the slice (never dereferenced).
                let ahead = b.as_ptr().wrapping_add(base) as *const i8;
                _mm_prefetch::<_MM_HINT_T0>(ahead.wrapping_add(AHEAD));
            }
            for v in 0..3 {
                let at = base + 8 * v;
                let p0 = _mm256_mul_ps(w[0][v], load(terms[0].0.as_ptr().add(at)));
                let mut acc = if first {
                    p0
                } else {
                    _mm256_add_ps(_mm256_loadu_ps(o.add(at)), p0)
                };
                for t in 1..N {
                    acc = _mm256_add_ps(
                        acc,
                        _mm256_mul_ps(w[t][v], load(terms[t].0.as_ptr().add(at))),
                    );
                }
                _mm256_storeu_ps(o.add(at), acc);
            }
            base += STEP;
        }
    }

    /// The start of the tail (< 8 pixels) and the terms from there, on the same phase of the
    /// weight pattern, for the portable loop.
    #[allow(clippy::type_complexity)]
    fn tail<'a, T, const N: usize>(
        len: usize,
        terms: &[(&'a [T], [f32; STEP]); N],
    ) -> (usize, [(&'a [T], [f32; STEP]); N]) {
        let whole = len - len % STEP;
        (
            whole,
            std::array::from_fn(|t| (&terms[t].0[whole..], terms[t].1)),
        )
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// The straightforward sum in the kernel's order: the reference both paths (and the tiled
    /// relight, `tiled.rs`) must match exactly.
    pub(in crate::basis) fn naive(basis: &[f32], weights: &[Weight], n: usize) -> Vec<f32> {
        (0..n)
            .map(|i| {
                let mut sum: Option<f32> = None;
                for (k, w) in weights.iter().enumerate().filter(|(_, w)| **w != [0.0; 3]) {
                    let p = w[i % 3] * basis[k * n + i];
                    sum = Some(sum.map_or(p, |s| s + p));
                }
                sum.unwrap_or(0.0)
            })
            .collect()
    }

    #[test]
    fn f32_and_f16_match_the_naive_sum_bit_for_bit_on_odd_sizes() {
        // Sizes below, at and past one chunk (16384 px), with and without a tail of < 8 pixels.
        for pixels in [1usize, 7, 1025, 4099, 16384, 16384 + 5, 40003] {
            for k in [0usize, 1, 3, 4, 5, 9] {
                let n = pixels * 3;
                let weights: Vec<Weight> = (0..k)
                    .map(|t| {
                        if t == 1 {
                            [0.0; 3]
                        } else {
                            [0.5 + t as f32, -2.0, 3.0 / (t + 1) as f32]
                        }
                    })
                    .collect();
                let basis: Vec<f32> = (0..n * k)
                    .map(|i| ((i * 7919) % 1000) as f32 / 999.0)
                    .collect();
                let mut out = vec![f32::NAN; n];
                relight_into(&basis, &weights, &mut out);
                let want = naive(&basis, &weights, n);
                // Same operations in the same order: bit-identical.
                assert!(
                    out.iter()
                        .zip(&want)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "f32, {pixels} px, K = {k}"
                );
                let halves: Vec<f16> = basis.iter().map(|v| f16::from_f32(*v)).collect();
                let widened: Vec<f32> = halves.iter().map(|v| v.to_f32()).collect();
                relight_into(&halves, &weights, &mut out);
                let want = naive(&widened, &weights, n);
                assert!(
                    out.iter()
                        .zip(&want)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "f16, {pixels} px, K = {k}"
                );
            }
        }
    }

    /// The vector loops and the portable loop are the same operations: on a CPU with AVX (and
    /// F16C) the dispatching `accumulate` takes the vector path, and must match `accumulate_with`
    /// bit for bit, for every group size and both `first` states.
    #[test]
    fn vector_and_portable_loops_agree_bit_for_bit() {
        let len = 3 * 1001; // 125 whole steps and a 3-pixel tail
        let values: Vec<f32> = (0..4 * len)
            .map(|i| ((i * 2654435761) % 10007) as f32 / 997.0 - 5.0)
            .collect();
        let halves: Vec<f16> = values.iter().map(|v| f16::from_f32(*v)).collect();
        let pattern = |t: usize| -> [f32; STEP] {
            std::array::from_fn(|j| [1.5 + t as f32, -0.25, 1e-3 * (t + 1) as f32][j % 3])
        };
        fn check<T: BasisValue, const N: usize>(
            data: &[T],
            len: usize,
            pattern: &dyn Fn(usize) -> [f32; STEP],
            get: impl Fn(&[T], usize) -> f32 + Copy,
        ) {
            let terms: [(&[T], [f32; STEP]); N] =
                std::array::from_fn(|t| (&data[t * len..(t + 1) * len], pattern(t)));
            for first in [true, false] {
                let start: Vec<f32> = (0..len).map(|i| (i % 17) as f32 * 0.5).collect();
                let (mut fast, mut portable) = (start.clone(), start);
                T::accumulate(&mut fast, &terms, first);
                accumulate_with(&mut portable, &terms, first, get);
                assert!(
                    fast.iter()
                        .zip(&portable)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "N = {N}, first = {first}"
                );
            }
        }
        check::<f32, 1>(&values, len, &pattern, |b, i| b[i]);
        check::<f32, 2>(&values, len, &pattern, |b, i| b[i]);
        check::<f32, 3>(&values, len, &pattern, |b, i| b[i]);
        check::<f32, 4>(&values, len, &pattern, |b, i| b[i]);
        check::<f16, 1>(&halves, len, &pattern, |b, i| b[i].to_f32());
        check::<f16, 4>(&halves, len, &pattern, |b, i| b[i].to_f32());
    }
}
