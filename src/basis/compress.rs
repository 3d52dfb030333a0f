//! Low-rank bases: K term images compressed into r ≤ K *component* images and a K×r mixing
//! matrix, by a truncated SVD, so that a relight reads r images instead of K and stays exactly
//! linear in the weights.
//!
//! # The decomposition
//! The basis is the matrix A of size N×K, N = H·W·3: column k is term k's pixels, RGB interleaved
//! (`data[k]` in memory order). A raw term image is per unit of its own quantity (W/sr for a
//! point light, W/m² for a directional one, one unit of an SH coefficient), so the SVD of A
//! itself depends on those units: in the demo scene it all but drops the key light (25 W/sr at
//! 5.8 m makes a dim unit image), and rank 3 of 4 keeps all but 0.4% of A yet errs by 16% on the
//! scene's own lighting. So the columns are first scaled to the scene's lighting, A·D with
//! D = diag(d_k) from [`lighting_scales`] (each term's default weight, SH terms by band, rounded
//! to powers of two so that scaling is exact). With A·D = U Σ Vᵀ (σ₁ ≥ … ≥ σ_K ≥ 0) the
//! components are C = A·D·V_r (N×r, column j = image `pc.<j>`) and the mixing matrix is
//! M = D⁻¹·V_r. For term weights w_k[c],
//!
//! `Σ_k w_k[c]·B_k = Σ_j v_j[c]·C_j` with `v_j[c] = Σ_k w_k[c]·M[k][j]`
//!
//! exactly at r = K (V is orthogonal), and at r < K the error is `A·D·(I − V_r V_rᵀ)·D⁻¹·w`, the
//! smallest any rank-r basis can make for all weights at once in the metric of D (Eckart–Young
//! on A·D): its relative Frobenius size, over weights `w = D·x` with x isotropic, is
//! `e_r = sqrt(Σ_{j>r} σ_j² / Σ_j σ_j²)` ([`truncation_error`], what [`Rank::MaxError`] bounds).
//! For one weight vector the error is exactly [`Decomposition::predicted_error`], from the SVD
//! and per-channel Gram matrices (for weights equal in R, G and B it is
//! `sqrt(Σ_{j>r} σ_j² (v_jᵀD⁻¹w)²)` relative to the same sum over all j). Measured
//! (`tests/compress.rs`, docs/performance.md "Low-rank bases"): on `scenes/city.toml` (K = 81) the scaled
//! basis at rank 25 errs by 2.4% on the scene's sky, 2.2% on it rotated 90° and 4.8% under
//! another map; the SVD of A itself by 12%, 5.4% and 32%.
//!
//! Nothing but the weights changes the relight: the component weights v_j are formed in f64
//! (each product of two f32 is exact in f64) and rounded to f32 once, then the same kernel sums
//! `v_j ⊙ C_j`. So scaling every weight by 2ᵏ is still bit-exact (barring f32 under- or
//! overflow), and superposition holds to rounding.
//!
//! # The Gram route, and why not a thin SVD of A
//! Neither A nor A·D is formed in f64. The Gram matrices `G_c = A_cᵀA_c` of the three channels'
//! rows are accumulated in f64 over blocks of 2048 pixels (each block converted to f64 and
//! multiplied by faer's matmul), the blocks grouped into 32 fixed ranges summed in order, so the
//! result does not depend on the thread count. `D·G·D` (G = G_R + G_G + G_B, K×K; exact, D being
//! powers of two) goes to faer's symmetric eigensolver: `D·G·D = V Λ Vᵀ`, `σ_j² = λ_j`
//! (eigenvalues below 0 from rounding are clamped). The components are then `C = A·P`,
//! P = D·fl32(V_r), in f64 per block of rows (faer matmul again), each value rounded to f32
//! once; M = D⁻¹·fl32(V_r) is the same rounded V_r, exactly rescaled.
//!
//! Accuracy. Forming G squares the condition number: in f64 the eigenvalues carry an absolute
//! error ≈ K·u₆₄·σ₁² (u₆₄ = 2⁻⁵³), so σ_j is accurate to about u₆₄·σ₁²/σ_j and v_j to about
//! u₆₄·σ₁²/(σ_j·gap_j), and the components C_j to about u₆₄·(σ₁/σ_j)² relative. An SVD of A
//! itself would give u₆₄·σ₁/σ_j, but A is only known to f32: its values carry a relative
//! rounding error u₃₂ = 2⁻²⁴ already, which perturbs the singular subspaces by u₃₂·σ₁/σ_j. The
//! Gram route's error is below that data error wherever u₆₄(σ₁/σ_j)² ≤ u₃₂·σ₁/σ_j, i.e. for
//! σ_j/σ₁ ≥ u₆₄/u₃₂ = 2⁻²⁹ ≈ 2·10⁻⁹: every component above f32 noise. Components below that are
//! noise in either route, and they matter only at ranks whose truncation error is already at the
//! rounding level. What exactness at r = K and the truncation error need is that V be orthonormal
//! (checked: |VᵀV − I| ≤ 10⁻¹⁰; faer's eigenvectors are orthonormal to ~K·u₆₄ however close the
//! eigenvalues), not that each v_j be accurate: `A·D·V_r V_rᵀ` loses exactly the energy
//! `Σ_{j>r} v_jᵀ(DGD)v_j` of the computed vectors, which faer's backward-stable solver makes equal
//! to the optimum to ≈ K·u₆₄·σ₁².
//!
//! Cost, measured on this 2-core machine (the ignored test `gram_route_vs_thin_svd` in
//! `tests/compress.rs`): N = 640·480·3, K = 25: the Gram route takes 0.05 s and 0.02 s for r = 6
//! components, with K² f64 per thread; faer's `thin_svd` of A takes 0.11 s to copy A to f64
//! (176 MiB) and 0.67 s. N = 3·10⁶, K = 100: 1.5 s, and 0.76 s for r = 25 components; the thin SVD
//! 4.9 s to copy (2.3 GiB) and 24 s. Their singular values agree to 2·10⁻¹³ and 3·10⁻¹⁰ of σ₁
//! (σ_K/σ₁ = 1.8·10⁻³ and 10⁻⁶). The Gram route it is.
//!
//! # Relighting, term images and the file
//! A compressed [`BasisSet`] keeps its K `terms` and its rig (lighting files and weights work
//! unchanged); `data` holds the r components and `mixing` the [`Mixing`]. `relight_into` maps K
//! term weights to r component weights ([`Mixing::component_weights_into`]) and runs the kernel
//! over the components; `term_image(k)` reconstructs term k as `Σ_j M[k][j]·C_j` (f64, rounded
//! once), `stored_image(j)` is component j. The file format is in `exr_io.rs`.

use super::BasisSet;
use crate::error::{Error, Result};
use crate::lighting::TermId;
use crate::lighting::Weight;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par, Side};
use ndarray::Array4;
use rayon::prelude::*;

/// Pixels per block of the Gram accumulation; 3× that many floats per block of the product.
const BLOCK_PIXELS: usize = 2048;
/// Number of contiguous block ranges whose Gram matrices are summed in order.
const SPLITS: usize = 32;
/// The largest |VᵀV − I| accepted from the eigensolver.
const ORTHONORMALITY: f64 = 1e-10;

/// How many components to keep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rank {
    /// Exactly r components, 1 ≤ r ≤ K (r = K is exact up to rounding).
    Fixed(usize),
    /// The smallest r whose relative Frobenius truncation error
    /// `sqrt(Σ_{j>r} σ_j² / Σ_j σ_j²)` is at most e, 0 < e < 1.
    MaxError(f64),
}

/// How a compressed basis maps its K terms to its r components.
#[derive(Clone, Debug, PartialEq)]
pub struct Mixing {
    /// r, the number of component images in `data`.
    pub rank: usize,
    /// M, K×r row-major: term k = Σ_j `matrix[k·r + j]` · component j.
    pub matrix: Vec<f32>,
    /// All K singular values of the (lighting-scaled) uncompressed basis A·D, descending; the
    /// first r are kept.
    pub singular_values: Vec<f64>,
}

impl Mixing {
    /// K, the number of terms.
    pub fn terms(&self) -> usize {
        self.singular_values.len()
    }

    /// The relative Frobenius truncation error `sqrt(Σ_{j>r} σ_j² / Σ_j σ_j²)`.
    pub fn truncation_error(&self) -> f64 {
        truncation_error(&self.singular_values, self.rank)
    }

    /// `out[j][c] = fl32(Σ_k weights[k][c] · M[k][j])`, summed in f64 in term order.
    ///
    /// # Panics
    /// If `weights.len()` is not K or `out.len()` is not r.
    pub fn component_weights_into(&self, weights: &[Weight], out: &mut [Weight]) {
        let r = self.rank;
        assert!(
            weights.len() * r == self.matrix.len() && out.len() == r,
            "component_weights_into: sizes do not match"
        );
        for (j, o) in out.iter_mut().enumerate() {
            let mut s = [0.0f64; 3];
            for (w, row) in weights.iter().zip(self.matrix.chunks_exact(r)) {
                let m = row[j] as f64;
                for c in 0..3 {
                    s[c] += w[c] as f64 * m;
                }
            }
            *o = s.map(|v| v as f32);
        }
    }

    /// The r component weights of K term weights (see [`Mixing::component_weights_into`]).
    pub fn component_weights(&self, weights: &[Weight]) -> Vec<Weight> {
        let mut out = vec![[0.0; 3]; self.rank];
        self.component_weights_into(weights, &mut out);
        out
    }

    /// Checks the sizes against a basis of `terms` terms and `images` stored images.
    pub(crate) fn check(&self, terms: usize, images: usize) -> Result<()> {
        if self.rank == 0
            || self.rank > terms
            || self.rank != images
            || self.singular_values.len() != terms
            || self.matrix.len() != terms * self.rank
        {
            return Err(Error::Invalid(format!(
                "inconsistent low-rank basis: rank {}, {} terms, {} images, {} mixing values, {} singular values",
                self.rank,
                terms,
                images,
                self.matrix.len(),
                self.singular_values.len()
            )));
        }
        Ok(())
    }
}

/// `sqrt(Σ_{j≥r} σ_j² / Σ_j σ_j²)` for descending σ (0-based j: the values dropped when keeping
/// r); 0 when every σ is 0.
pub fn truncation_error(singular_values: &[f64], r: usize) -> f64 {
    // Smallest first, so that a small tail is not lost next to σ₁².
    let tail: f64 = singular_values.iter().skip(r).rev().map(|s| s * s).sum();
    let total: f64 = tail
        + singular_values
            .iter()
            .take(r)
            .rev()
            .map(|s| s * s)
            .sum::<f64>();
    if total > 0.0 {
        (tail / total).sqrt()
    } else {
        0.0
    }
}

/// `‖image − reference‖ / ‖reference‖` over all floats, in f64 (the relative RMSE); 0 when
/// both are 0, infinite when only the reference is.
pub fn relative_rmse(image: &[f32], reference: &[f32]) -> f64 {
    assert_eq!(image.len(), reference.len(), "relative_rmse: sizes differ");
    let (num, den) = image
        .par_iter()
        .zip(reference)
        .with_min_len(1 << 14)
        .map(|(&a, &b)| {
            let d = a as f64 - b as f64;
            (d * d, b as f64 * b as f64)
        })
        .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    if den > 0.0 {
        (num / den).sqrt()
    } else if num > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// Compresses an (uncompressed) basis to the rank `rank` asks for; see the module docs.
pub fn compress(basis: &BasisSet, rank: Rank) -> Result<BasisSet> {
    let decomposition = Decomposition::new(basis)?;
    let r = decomposition.rank(rank)?;
    decomposition.compress(basis, r)
}

/// The SVD of a basis (through its Gram matrix), from which any rank can be cut.
#[derive(Clone, Debug)]
pub struct Decomposition {
    /// σ_j, descending, K values.
    pub singular_values: Vec<f64>,
    /// V, K×K row-major: `vectors[k·K + j]` is entry k of right singular vector j of A·D. Each
    /// vector's sign makes its largest-magnitude entry positive.
    pub vectors: Vec<f64>,
    /// D: the power-of-two scale of each term (see [`lighting_scales`]).
    pub scales: Vec<f64>,
    /// `A_cᵀA_c` for the rows of channel c, K×K row-major.
    channel_grams: [Vec<f64>; 3],
    /// Floats per term image (N).
    len: usize,
}

impl Decomposition {
    /// Decomposes an uncompressed basis with its terms scaled to the scene's lighting
    /// ([`lighting_scales`]); an error for a basis that is already compressed.
    pub fn new(basis: &BasisSet) -> Result<Decomposition> {
        Self::with_scales(basis, None)
    }

    /// Decomposes A·D for the given term scales, each rounded to a power of two (`None`: the
    /// scene's lighting, [`lighting_scales`]; all 1: the SVD of A itself).
    pub fn with_scales(basis: &BasisSet, scales: Option<&[f64]>) -> Result<Decomposition> {
        if let Some(m) = &basis.mixing {
            return Err(Error::Invalid(format!(
                "the basis is already compressed (rank {} of {} terms)",
                m.rank,
                m.terms()
            )));
        }
        let k = basis.terms.len();
        if k == 0 || basis.data.dim().0 != k {
            return Err(Error::Invalid(format!(
                "a basis of {} terms and {} images cannot be compressed",
                k,
                basis.data.dim().0
            )));
        }
        let data = basis
            .data
            .as_slice()
            .ok_or_else(|| Error::Invalid("basis data must be in standard (C) layout".into()))?;
        let n = data.len() / k;
        let channel_grams = channel_grams(data, k, n);
        let unscaled: Vec<f64> = (0..k * k)
            .map(|i| channel_grams[0][i] + channel_grams[1][i] + channel_grams[2][i])
            .collect();
        let scales: Vec<f64> = match scales {
            Some(s) if s.len() == k && s.iter().all(|s| s.is_finite() && *s > 0.0) => {
                s.iter().map(|&s| power_of_two(s)).collect()
            }
            Some(s) => {
                return Err(Error::Invalid(format!(
                    "{} term scales for {k} terms, or not all positive and finite",
                    s.len()
                )))
            }
            None => {
                let norms: Vec<f64> = (0..k).map(|t| unscaled[t * k + t].sqrt()).collect();
                lighting_scales(basis, &norms)
            }
        };
        // (A·D)ᵀ(A·D) = D·G·D: exact, the scales being powers of two.
        let gram: Vec<f64> = (0..k * k)
            .map(|i| unscaled[i] * scales[i / k] * scales[i % k])
            .collect();
        if let Some(v) = gram.iter().find(|v| !v.is_finite()) {
            return Err(Error::Invalid(format!(
                "the basis' Gram matrix holds {v}: values too large to compress"
            )));
        }
        // Symmetric, so row- and column-major are the same matrix.
        let evd = MatRef::from_column_major_slice(&gram, k, k)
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
        Ok(Decomposition {
            singular_values,
            vectors,
            scales,
            channel_grams,
            len: n,
        })
    }

    /// K, the number of terms.
    pub fn terms(&self) -> usize {
        self.singular_values.len()
    }

    /// The number of components `rank` asks for; an error for r = 0, r > K or e ∉ (0, 1).
    pub fn rank(&self, rank: Rank) -> Result<usize> {
        let k = self.terms();
        match rank {
            Rank::Fixed(r) if (1..=k).contains(&r) => Ok(r),
            Rank::Fixed(r) => Err(Error::Invalid(format!(
                "rank {r} is out of range: it must be between 1 and {k}, the basis' number of terms"
            ))),
            Rank::MaxError(e) if e > 0.0 && e < 1.0 => Ok((1..=k)
                .find(|&r| truncation_error(&self.singular_values, r) <= e)
                .unwrap_or(k)),
            Rank::MaxError(e) => Err(Error::Invalid(format!(
                "max error {e} is out of range: it must be strictly between 0 and 1"
            ))),
        }
    }

    /// The relative Frobenius truncation error of rank r (see [`truncation_error`]).
    pub fn truncation_error(&self, r: usize) -> f64 {
        truncation_error(&self.singular_values, r)
    }

    /// The relative error `‖relit_r − relit‖ / ‖relit‖` that rank r makes on the term sum of
    /// `weights`, in exact arithmetic and with the f64 V: `Σ_c y_cᵀ G_c y_c / Σ_c w_cᵀ G_c w_c`
    /// with `y_c = Σ_{j>r} v_j (v_jᵀ w_c)`, under the square root. For weights equal in R, G and
    /// B this is `sqrt(Σ_{j>r} σ_j² (v_jᵀw)² / Σ_j σ_j² (v_jᵀw)²)`.
    ///
    /// # Panics
    /// If `weights.len()` is not K or r > K.
    pub fn predicted_error(&self, r: usize, weights: &[Weight]) -> f64 {
        let k = self.terms();
        assert!(
            weights.len() == k && r <= k,
            "predicted_error: sizes do not match"
        );
        let (v, d) = (&self.vectors, &self.scales);
        let quadratic = |g: &[f64], y: &[f64]| -> f64 {
            (0..k)
                .map(|a| y[a] * (0..k).map(|b| g[a * k + b] * y[b]).sum::<f64>())
                .sum()
        };
        let (mut num, mut den) = (0.0, 0.0);
        for c in 0..3 {
            let w: Vec<f64> = weights.iter().map(|w| w[c] as f64).collect();
            // The error is A·D·(Σ_{j>r} v_j v_jᵀ)·D⁻¹·w =: A·y.
            let mut y = vec![0.0f64; k];
            for j in r..k {
                let dot: f64 = (0..k).map(|t| v[t * k + j] * w[t] / d[t]).sum();
                for t in 0..k {
                    y[t] += d[t] * v[t * k + j] * dot;
                }
            }
            num += quadratic(&self.channel_grams[c], &y);
            den += quadratic(&self.channel_grams[c], &w);
        }
        if den > 0.0 {
            (num.max(0.0) / den).sqrt()
        } else {
            0.0
        }
    }

    /// The basis cut to r components: `data` = C = fl32(A·P) with P = D·fl32(V_r), `mixing` =
    /// M = D⁻¹·fl32(V_r) (both exact scalings of one rounded V_r, D being powers of two).
    /// `basis` must be the one decomposed.
    pub fn compress(&self, basis: &BasisSet, r: usize) -> Result<BasisSet> {
        let k = self.terms();
        let r = self.rank(Rank::Fixed(r))?;
        let data = basis.data.as_slice().filter(|d| {
            basis.mixing.is_none() && basis.data.dim().0 == k && d.len() == k * self.len
        });
        let data = data
            .ok_or_else(|| Error::Invalid("the basis is not the one that was decomposed".into()))?;
        let rounded = |i: usize| self.vectors[(i / r) * k + i % r] as f32;
        let matrix: Vec<f32> = (0..k * r)
            .map(|i| rounded(i) / self.scales[i / r] as f32)
            .collect();
        let product: Vec<f32> = (0..k * r)
            .map(|i| rounded(i) * self.scales[i / r] as f32)
            .collect();
        let components = components(data, k, self.len, &product, r);
        let (_, h, w, _) = basis.data.dim();
        let data = Array4::from_shape_vec((r, h, w, 3), components).expect("component shape");
        Ok(BasisSet {
            meta: basis.meta.clone(),
            rig: basis.rig.clone(),
            terms: basis.terms.clone(),
            data,
            background: basis.background.clone(),
            mixing: Some(Mixing {
                rank: r,
                matrix,
                singular_values: self.singular_values.clone(),
            }),
        })
    }
}

/// The nearest power of two (in the log), within 2⁻⁴⁰ … 2⁴⁰.
fn power_of_two(s: f64) -> f64 {
    2f64.powi(s.log2().round().clamp(-40.0, 40.0) as i32)
}

/// The scale of each term in the scene's own lighting, D in A·D: the RMS over R, G, B of the
/// term's default weight with every light, the ambient and the environment enabled; for an SH
/// term the RMS over its whole band l (all m), so that rotating the environment, which mixes
/// the m of a band orthogonally, keeps its size in this metric. A term
/// whose default contribution ‖B_k‖·d_k is zero (a zero SH coefficient, a black or zero-weight
/// term) gets the geometric mean of the other terms' contributions instead, divided by its
/// norm; an all-black term gets 1. `norms[k]` = ‖B_k‖. Unrounded (the decomposition rounds
/// them to powers of two).
/// Why: see the module docs (the SVD of A itself depends on each term's unit).
pub fn lighting_scales(basis: &BasisSet, norms: &[f64]) -> Vec<f64> {
    let mut rig = basis.rig.clone();
    rig.lights.iter_mut().for_each(|l| l.enabled = true);
    rig.ambient.iter_mut().for_each(|a| a.enabled = true);
    rig.environment.iter_mut().for_each(|e| e.enabled = true);
    let squares: Vec<f64> = rig
        .weights(&basis.terms)
        .iter()
        .map(|w| w.iter().map(|&c| c as f64 * c as f64).sum::<f64>() / 3.0)
        .collect();
    // SH terms: the RMS over their band, which a rotation of the environment preserves.
    let band = |t: usize| match basis.terms[t] {
        TermId::Sh { l, .. } => Some(l),
        _ => None,
    };
    let sizes: Vec<f64> = (0..squares.len())
        .map(|t| match band(t) {
            None => squares[t].sqrt(),
            Some(l) => {
                let same: Vec<f64> = (0..squares.len())
                    .filter(|&s| band(s) == Some(l))
                    .map(|s| squares[s])
                    .collect();
                (same.iter().sum::<f64>() / same.len() as f64).sqrt()
            }
        })
        .collect();
    let contributions: Vec<f64> = sizes.iter().zip(norms).map(|(s, n)| s * n).collect();
    let logs: Vec<f64> = contributions
        .iter()
        .filter(|c| c.is_finite() && **c > 0.0)
        .map(|c| c.ln())
        .collect();
    let typical = if logs.is_empty() {
        1.0
    } else {
        (logs.iter().sum::<f64>() / logs.len() as f64).exp()
    };
    (0..sizes.len())
        .map(|t| {
            if contributions[t].is_finite() && contributions[t] > 0.0 {
                sizes[t]
            } else if norms[t] > 0.0 {
                typical / norms[t]
            } else {
                1.0
            }
        })
        .collect()
}

/// The three channels' Gram matrices `A_cᵀA_c` (K×K row-major, f64) of `data` = K images of n
/// interleaved RGB floats. Deterministic: fixed blocks, fixed ranges, summed in order.
fn channel_grams(data: &[f32], k: usize, n: usize) -> [Vec<f64>; 3] {
    let pixels = n / 3;
    let blocks = pixels.div_ceil(BLOCK_PIXELS);
    let per_range = blocks.div_ceil(SPLITS).max(1);
    let ranges = blocks.div_ceil(per_range);
    let partial: Vec<[Mat<f64>; 3]> = (0..ranges)
        .into_par_iter()
        .map(|range| {
            let mut gram: [Mat<f64>; 3] = std::array::from_fn(|_| Mat::zeros(k, k));
            let mut x: [Mat<f64>; 3] = std::array::from_fn(|_| Mat::zeros(BLOCK_PIXELS, k));
            for block in range * per_range..((range + 1) * per_range).min(blocks) {
                let p0 = block * BLOCK_PIXELS;
                let len = BLOCK_PIXELS.min(pixels - p0);
                for t in 0..k {
                    let src = &data[t * n + 3 * p0..t * n + 3 * (p0 + len)];
                    let [x0, x1, x2] = &mut x;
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
        })
        .collect();
    std::array::from_fn(|c| {
        let mut sum = vec![0.0f64; k * k];
        for part in &partial {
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
    })
}

/// `C = fl32(A·M)`: r images of n floats, from K images and the K×r row-major f32 matrix M,
/// each value summed in f64 (per block of rows, faer matmul) and rounded once.
fn components(data: &[f32], k: usize, n: usize, matrix: &[f32], r: usize) -> Vec<f32> {
    const BLOCK: usize = 3 * BLOCK_PIXELS;
    let m = Mat::<f64>::from_fn(k, r, |a, j| matrix[a * r + j] as f64);
    let mut out = vec![0.0f32; r * n];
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
