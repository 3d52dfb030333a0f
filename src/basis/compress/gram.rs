//! The Gram route's linear algebra (see the module docs of `compress.rs`): the channels' Gram
//! matrices accumulated in f64 over fixed blocks, the scaled Gram matrix's eigendecomposition
//! (checked orthonormal), and the components `C = fl32(A·M)`.

use super::{BLOCK_PIXELS, ORTHONORMALITY, SPLITS};
use crate::error::{Error, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par, Side};
use rayon::prelude::*;

/// How the pixels are cut: `count` blocks of [`BLOCK_PIXELS`] (the last may be shorter),
/// grouped into `ranges` contiguous ranges of `per_range` blocks.
struct Blocks {
    pixels: usize,
    count: usize,
    per_range: usize,
    ranges: usize,
}

impl Blocks {
    /// The blocks of `pixels` pixels, in at most [`SPLITS`] ranges.
    fn new(pixels: usize) -> Self {
        let count = pixels.div_ceil(BLOCK_PIXELS);
        let per_range = count.div_ceil(SPLITS).max(1);
        Blocks {
            pixels,
            count,
            per_range,
            ranges: count.div_ceil(per_range),
        }
    }
}

/// The three channels' Gram matrices `A_cᵀA_c` (K×K row-major, f64) of `data` = K images of n
/// interleaved RGB floats. Deterministic: fixed blocks, fixed ranges, summed in order.
pub(super) fn channel_grams(data: &[f32], k: usize, n: usize) -> [Vec<f64>; 3] {
    let blocks = Blocks::new(n / 3);
    let partial: Vec<[Mat<f64>; 3]> = (0..blocks.ranges)
        .into_par_iter()
        .map(|range| range_grams(data, k, n, &blocks, range))
        .collect();
    std::array::from_fn(|c| sum_in_order(&partial, c, k))
}

/// The three Gram matrices of the blocks of range `range`, accumulated block by block.
fn range_grams(data: &[f32], k: usize, n: usize, blocks: &Blocks, range: usize) -> [Mat<f64>; 3] {
    let mut gram: [Mat<f64>; 3] = std::array::from_fn(|_| Mat::zeros(k, k));
    let mut x: [Mat<f64>; 3] = std::array::from_fn(|_| Mat::zeros(BLOCK_PIXELS, k));
    let first = range * blocks.per_range;
    for block in first..(first + blocks.per_range).min(blocks.count) {
        let p0 = block * BLOCK_PIXELS;
        let len = BLOCK_PIXELS.min(blocks.pixels - p0);
        load_block(&mut x, data, k, n, p0, len);
        for c in 0..3 {
            let xc = x[c].subrows(0, len);
            matmul(
                gram[c].as_mut(),
                Accum::Add,
                xc.transpose(),
                xc,
                1.0,
                Par::Seq,
            );
        }
    }
    gram
}

/// Pixels `p0 .. p0 + len` of every term into the first `len` rows of `x`, one matrix per
/// channel, column t = term t, in f64.
fn load_block(x: &mut [Mat<f64>; 3], data: &[f32], k: usize, n: usize, p0: usize, len: usize) {
    for t in 0..k {
        let src = &data[t * n + 3 * p0..t * n + 3 * (p0 + len)];
        let [x0, x1, x2] = x;
        let (c0, c1, c2) = (
            x0.col_as_slice_mut(t),
            x1.col_as_slice_mut(t),
            x2.col_as_slice_mut(t),
        );
        for (p, rgb) in src.chunks_exact(3).enumerate() {
            c0[p] = rgb[0] as f64;
            c1[p] = rgb[1] as f64;
            c2[p] = rgb[2] as f64;
        }
    }
}

/// Channel c's Gram matrix: the ranges' partial matrices added in range order, then made
/// exactly symmetric.
fn sum_in_order(partial: &[[Mat<f64>; 3]], c: usize, k: usize) -> Vec<f64> {
    let mut sum = vec![0.0f64; k * k];
    for part in partial {
        for a in 0..k {
            for b in 0..k {
                sum[a * k + b] += part[c][(a, b)];
            }
        }
    }
    // Exactly symmetric (matmul's two triangles may round differently).
    for a in 0..k {
        for b in 0..a {
            sum[b * k + a] = sum[a * k + b];
        }
    }
    sum
}

/// G = G_R + G_G + G_B, K×K row-major.
pub(super) fn sum_channels(channel_grams: &[Vec<f64>; 3], k: usize) -> Vec<f64> {
    (0..k * k)
        .map(|i| channel_grams[0][i] + channel_grams[1][i] + channel_grams[2][i])
        .collect()
}

/// `D·G·D` for the term scales D; an error if it overflows.
pub(super) fn scaled_gram(unscaled: &[f64], scales: &[f64], k: usize) -> Result<Vec<f64>> {
    // (A·D)ᵀ(A·D) = D·G·D: exact, the scales being powers of two.
    let gram: Vec<f64> = (0..k * k)
        .map(|i| unscaled[i] * scales[i / k] * scales[i % k])
        .collect();
    if let Some(v) = gram.iter().find(|v| !v.is_finite()) {
        return Err(Error::Invalid(format!(
            "the basis' Gram matrix holds {v}: values too large to compress"
        )));
    }
    Ok(gram)
}

/// The eigendecomposition of the symmetric `gram`: σ_j = sqrt(max(λ_j, 0)) descending and V
/// (K×K row-major, each vector's largest-magnitude entry positive); an error if the solver does
/// not converge or V is not orthonormal to [`ORTHONORMALITY`].
pub(super) fn descending_eigen(gram: &[f64], k: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    // Symmetric, so row- and column-major are the same matrix.
    let evd = MatRef::from_column_major_slice(gram, k, k)
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| Error::Invalid(format!("eigendecomposition did not converge: {e:?}")))?;
    let (values, u) = (evd.S().column_vector(), evd.U());
    let mut singular_values = Vec::with_capacity(k);
    let mut vectors = vec![0.0f64; k * k];
    for j in 0..k {
        let src = k - 1 - j; // faer sorts eigenvalues ascending
        singular_values.push(values[src].max(0.0).sqrt());
        let col = u.col(src);
        let mut big = 0;
        for t in 1..k {
            if col[t].abs() > col[big].abs() {
                big = t;
            }
        }
        let sign = if col[big] < 0.0 { -1.0 } else { 1.0 };
        for t in 0..k {
            vectors[t * k + j] = sign * col[t];
        }
    }
    check_orthonormal(&vectors, k)?;
    Ok((singular_values, vectors))
}

/// An error if `max |VᵀV − I|` exceeds [`ORTHONORMALITY`] (or is NaN).
fn check_orthonormal(vectors: &[f64], k: usize) -> Result<()> {
    let mut worst = 0.0f64;
    for a in 0..k {
        for b in 0..k {
            let dot: f64 = (0..k)
                .map(|t| vectors[t * k + a] * vectors[t * k + b])
                .sum();
            worst = worst.max((dot - (a == b) as u8 as f64).abs());
        }
    }
    if worst.is_nan() || worst > ORTHONORMALITY {
        return Err(Error::Invalid(format!(
            "the eigensolver's vectors are not orthonormal (|VᵀV − I| = {worst:e})"
        )));
    }
    Ok(())
}

/// `C = fl32(A·M)`: r images of n floats, from K images and the K×r row-major f32 matrix M,
/// each value summed in f64 (per block of rows, faer matmul) and rounded once.
pub(super) fn components(data: &[f32], k: usize, n: usize, matrix: &[f32], r: usize) -> Vec<f32> {
    const BLOCK: usize = 3 * BLOCK_PIXELS;
    let m = Mat::<f64>::from_fn(k, r, |a, j| matrix[a * r + j] as f64);
    let mut out = crate::image::buffer::zeroed(r * n);
    // pieces[b][j]: block b of component j — disjoint slices, one task per block.
    let mut pieces: Vec<Vec<&mut [f32]>> = (0..n.div_ceil(BLOCK))
        .map(|_| Vec::with_capacity(r))
        .collect();
    for component in out.chunks_mut(n) {
        for (b, piece) in component.chunks_mut(BLOCK).enumerate() {
            pieces[b].push(piece);
        }
    }
    pieces.into_par_iter().enumerate().for_each_init(
        || (Mat::<f64>::zeros(BLOCK, k), Mat::<f64>::zeros(BLOCK, r)),
        |(x, y), (b, pieces)| {
            let (i0, len) = (b * BLOCK, pieces[0].len());
            for t in 0..k {
                let dst = &mut x.col_as_slice_mut(t)[..len];
                for (d, s) in dst.iter_mut().zip(&data[t * n + i0..t * n + i0 + len]) {
                    *d = *s as f64;
                }
            }
            matmul(
                y.subrows_mut(0, len),
                Accum::Replace,
                x.subrows(0, len),
                m.as_ref(),
                1.0,
                Par::Seq,
            );
            for (j, piece) in pieces.into_iter().enumerate() {
                for (d, s) in piece.iter_mut().zip(y.col_as_slice(j)) {
                    *d = *s as f32;
                }
            }
        },
    );
    out
}
