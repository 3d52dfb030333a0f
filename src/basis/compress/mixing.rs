//! [`Mixing`]: how a compressed basis maps its K terms to its r components.

use super::truncation_error;
use crate::error::{Error, Result};
use crate::lighting::Weight;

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
