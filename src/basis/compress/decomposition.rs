//! [`Decomposition`]: the SVD of a lighting-scaled basis through its Gram matrix, from which
//! any rank can be cut.

use super::gram::{channel_grams, components, descending_eigen, scaled_gram, sum_channels};
use super::scales::term_scales;
use super::{truncation_error, Mixing, Rank};
use crate::basis::BasisSet;
use crate::error::{Error, Result};
use crate::lighting::Weight;
use ndarray::Array4;

/// The SVD of a basis (through its Gram matrix), from which any rank can be cut.
#[derive(Clone, Debug)]
pub struct Decomposition {
    /// σ_j, descending, K values.
    pub singular_values: Vec<f64>,
    /// V, K×K row-major: `vectors[k·K + j]` is entry k of right singular vector j of A·D. Each
    /// vector's sign makes its largest-magnitude entry positive.
    pub vectors: Vec<f64>,
    /// D: the power-of-two scale of each term (see [`lighting_scales`](super::lighting_scales)).
    pub scales: Vec<f64>,
    /// `A_cᵀA_c` for the rows of channel c, K×K row-major.
    channel_grams: [Vec<f64>; 3],
    /// Floats per term image (N).
    len: usize,
}

impl Decomposition {
    /// Decomposes an uncompressed basis with its terms scaled to the scene's lighting
    /// ([`lighting_scales`](super::lighting_scales)); an error for a basis that is already
    /// compressed.
    pub fn new(basis: &BasisSet) -> Result<Decomposition> {
        Self::with_scales(basis, None)
    }

    /// Decomposes A·D for the given term scales, each rounded to a power of two (`None`: the
    /// scene's lighting, [`lighting_scales`](super::lighting_scales); all 1: the SVD of A itself).
    pub fn with_scales(basis: &BasisSet, scales: Option<&[f64]>) -> Result<Decomposition> {
        let (data, k) = uncompressed_data(basis)?;
        let n = data.len() / k;
        let channel_grams = channel_grams(data, k, n);
        let unscaled = sum_channels(&channel_grams, k);
        let scales = term_scales(basis, scales, &unscaled, k)?;
        let gram = scaled_gram(&unscaled, &scales, k)?;
        let (singular_values, vectors) = descending_eigen(&gram, k)?;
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
            wavelet: basis.wavelet.clone(),
            mixing: Some(Mixing {
                rank: r,
                matrix,
                singular_values: self.singular_values.clone(),
            }),
        })
    }
}

/// The data of an uncompressed basis of K ≥ 1 terms in standard layout, and K; an error for a
/// compressed basis, one without terms or one whose images do not match its terms.
fn uncompressed_data(basis: &BasisSet) -> Result<(&[f32], usize)> {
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
    Ok((data, k))
}
