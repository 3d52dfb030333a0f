//! The relight kernel: `out = Σ_k w_k ⊙ B_k` over interleaved RGB images.
//!
//! Blocked so that each output chunk (48 KiB) stays in cache while all K terms are added into it,
//! four terms per pass, so the basis is read once; rayon across chunks; the inner loop runs over
//! 24 floats (8 RGB pixels) with a weight pattern repeated to match, so it vectorises.
//!
//! Accumulation is plain f32 `mul` then `add`, terms in index order, and terms whose three
//! weights are zero are skipped. Hence: scaling all weights by 2ᵏ scales every product and sum
//! exactly (bit-exact, barring overflow/underflow); a disabled term is bit-identical to a basis
//! without it; and the error against the exact sum is at most γ_K · Σ_k |w_k B_k| with
//! γ_K = K·u/(1 − K·u), u = 2⁻²⁴ (Higham, Accuracy and Stability, §3.1). FMA would tighten the
//! bound but is not available on every target without a slow software fallback.

use super::Weight;
use rayon::prelude::*;

/// Floats per output chunk: a multiple of 3 (channel phase) and of 24 (vector pattern); 48 KiB
/// of output stays in L2 while every term is added into it.
const CHUNK: usize = 3 * 4096;
/// Floats per vector step: 8 RGB pixels.
const STEP: usize = 24;
/// Terms read together per pass over a chunk: enough streams to keep the prefetchers busy,
/// few enough for the registers.
const GROUP: usize = 4;

/// `out[i] = Σ_k weights[k][i % 3] · basis[k · out.len() + i]`.
///
/// # Panics
/// If `basis.len() != weights.len() · out.len()` or `out.len()` is not a multiple of 3.
pub fn relight_into(basis: &[f32], weights: &[Weight], out: &mut [f32]) {
    let n = out.len();
    assert!(
        n % 3 == 0 && basis.len() == weights.len() * n,
        "relight_into: buffer sizes do not match"
    );
    let active: Vec<(usize, [f32; STEP])> = weights
        .iter()
        .enumerate()
        .filter(|(_, w)| **w != [0.0; 3])
        .map(|(k, w)| (k, std::array::from_fn(|j| w[j % 3])))
        .collect();
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(chunk, out)| {
            let start = chunk * CHUNK;
            if active.is_empty() {
                out.fill(0.0);
            }
            for (g, group) in active.chunks(GROUP).enumerate() {
                let terms: Vec<(&[f32], &[f32; STEP])> = group
                    .iter()
                    .map(|(k, w)| (&basis[k * n + start..][..out.len()], w))
                    .collect();
                accumulate(out, &terms, g == 0);
            }
        });
}

/// Adds the terms' products into `out` in term order (`out` is overwritten when `first`):
/// `acc = out; acc += w₀b₀; acc += w₁b₁; …` — the same rounding as one pass per term, with
/// one load and store of `out` per group.
#[inline]
fn accumulate(out: &mut [f32], terms: &[(&[f32], &[f32; STEP])], first: bool) {
    match terms.len() {
        1 => accumulate_n::<1>(out, terms.try_into().unwrap(), first),
        2 => accumulate_n::<2>(out, terms.try_into().unwrap(), first),
        3 => accumulate_n::<3>(out, terms.try_into().unwrap(), first),
        _ => accumulate_n::<4>(out, terms.try_into().unwrap(), first),
    }
}

#[inline]
fn accumulate_n<const N: usize>(out: &mut [f32], terms: &[(&[f32], &[f32; STEP]); N], first: bool) {
    let len = out.len();
    let whole = len - len % STEP;
    for base in (0..whole).step_by(STEP) {
        let o: &mut [f32; STEP] = (&mut out[base..base + STEP]).try_into().unwrap();
        let b: [&[f32; STEP]; N] =
            std::array::from_fn(|t| terms[t].0[base..base + STEP].try_into().unwrap());
        for j in 0..STEP {
            let mut acc = if first {
                terms[0].1[j] * b[0][j]
            } else {
                o[j] + terms[0].1[j] * b[0][j]
            };
            for t in 1..N {
                acc += terms[t].1[j] * b[t][j];
            }
            o[j] = acc;
        }
    }
    for i in whole..len {
        let j = i - whole;
        let mut acc = if first {
            terms[0].1[j] * terms[0].0[i]
        } else {
            out[i] + terms[0].1[j] * terms[0].0[i]
        };
        for t in 1..N {
            acc += terms[t].1[j] * terms[t].0[i];
        }
        out[i] = acc;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_naive_sum_on_odd_sizes() {
        for pixels in [1usize, 7, 1025, 4099] {
            let n = pixels * 3;
            let weights: Vec<Weight> = vec![[0.5, -2.0, 3.0], [0.0; 3], [1.25, 0.75, -0.125]];
            let basis: Vec<f32> = (0..n * weights.len())
                .map(|i| ((i * 7919) % 1000) as f32 / 999.0)
                .collect();
            let mut out = vec![f32::NAN; n];
            relight_into(&basis, &weights, &mut out);
            for i in 0..n {
                let mut naive = 0.0f32;
                let mut first = true;
                for (k, w) in weights.iter().enumerate().filter(|(_, w)| **w != [0.0; 3]) {
                    let p = w[i % 3] * basis[k * n + i];
                    naive = if first { p } else { naive + p };
                    first = false;
                }
                // Same operations in the same order: bit-identical.
                assert_eq!(out[i].to_bits(), naive.to_bits(), "pixel float {i} of {n}");
            }
        }
    }
}
