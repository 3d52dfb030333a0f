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
//! D = diag(d_k) from [`lighting_scales`] (each term's default weight, SH terms by band; scales
//! given explicitly are rounded to powers of two, the scene's own are used as computed: the
//! mixing M = D⁻¹·V_r undoes whichever D was used, so the relit error does not depend on it). With A·D = U Σ Vᵀ (σ₁ ≥ … ≥ σ_K ≥ 0) the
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
//! (`benches/compress.rs`, docs/performance.md "Low-rank bases"): on `scenes/city.toml` (K = 81) the scaled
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
//! Cost, measured on this 2-core machine (`gram_route_vs_thin_svd` in `benches/compress.rs`,
//! `cargo bench --bench compress`): N = 640·480·3, K = 25: the Gram route takes 0.05 s and 0.02 s for r = 6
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
//! once), `stored_image(j)` is component j. The file format is in `file/`.
//!
//! # The files
//! `decomposition.rs`: [`Decomposition`] (checks, scales, rank, predicted error, the cut);
//! `gram.rs`: the Gram matrices, the eigensolver and the component product; `scales.rs`:
//! [`lighting_scales`]; `mixing.rs`: [`Mixing`]; `metrics.rs`: [`truncation_error`],
//! [`relative_rmse`].

mod decomposition;
mod gram;
mod metrics;
mod mixing;
mod scales;

pub use decomposition::Decomposition;
pub use metrics::{relative_rmse, truncation_error};
pub use mixing::Mixing;
pub use scales::lighting_scales;

use super::BasisSet;
use crate::error::Result;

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

/// Compresses an (uncompressed) basis to the rank `rank` asks for; see the module docs.
pub fn compress(basis: &BasisSet, rank: Rank) -> Result<BasisSet> {
    let decomposition = Decomposition::new(basis)?;
    let r = decomposition.rank(rank)?;
    decomposition.compress(basis, r)
}
