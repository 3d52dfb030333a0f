//! The relight kernel: `out = Σ_k w_k ⊙ B_k` over interleaved RGB images.
//!
//! Blocked so that each output chunk (12 KiB) stays in L1 while all K terms are added into it,
//! one pass over the basis bytes; rayon across chunks; the inner loop runs over 24 floats
//! (8 RGB pixels) with a weight pattern repeated to match, so it vectorises.
//!
//! Accumulation is plain f32 `mul` then `add`, terms in index order, and terms whose three
//! weights are zero are skipped. Hence: scaling all weights by 2ᵏ scales every product and sum
//! exactly (bit-exact, barring overflow/underflow); a disabled term is bit-identical to a basis
//! without it; and the error against the exact sum is at most γ_K · Σ_k |w_k B_k| with
//! γ_K = K·u/(1 − K·u), u = 2⁻²⁴ (Higham, Accuracy and Stability, §3.1). FMA would tighten the
//! bound but is not available on every target without a slow software fallback.

use super::Weight;
use rayon::prelude::*;

/// Floats per output chunk: a multiple of 3 (channel phase) and of 24 (vector pattern).
const CHUNK: usize = 3 * 1024;
/// Floats per vector step: 8 RGB pixels.
const STEP: usize = 24;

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
            match active.split_first() {
                None => out.fill(0.0),
                Some((first, rest)) => {
                    scaled(out, &basis[first.0 * n + start..][..out.len()], &first.1);
                    for (k, pattern) in rest {
                        add_scaled(out, &basis[k * n + start..][..out.len()], pattern);
                    }
                }
            }
        });
}

#[inline]
fn scaled(out: &mut [f32], b: &[f32], w: &[f32; STEP]) {
    let mut o = out.chunks_exact_mut(STEP);
    let mut i = b.chunks_exact(STEP);
    for (o, b) in (&mut o).zip(&mut i) {
        for j in 0..STEP {
            o[j] = w[j] * b[j];
        }
    }
    for (j, (o, b)) in o.into_remainder().iter_mut().zip(i.remainder()).enumerate() {
        *o = w[j] * b;
    }
}

#[inline]
fn add_scaled(out: &mut [f32], b: &[f32], w: &[f32; STEP]) {
    let mut o = out.chunks_exact_mut(STEP);
    let mut i = b.chunks_exact(STEP);
    for (o, b) in (&mut o).zip(&mut i) {
        for j in 0..STEP {
            o[j] += w[j] * b[j];
        }
    }
    for (j, (o, b)) in o.into_remainder().iter_mut().zip(i.remainder()).enumerate() {
        *o += w[j] * b;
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
