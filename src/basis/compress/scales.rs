//! D, the scale of each term in the scene's own lighting (see the module docs of `compress.rs`
//! for why), and the power-of-two rounding of scales given explicitly.

use crate::basis::BasisSet;
use crate::error::{Error, Result};
use crate::lighting::{Source, TermId};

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
/// norm; an all-black term gets 1. `norms[k]` = ‖B_k‖. Unrounded.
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
    // (A cross term of an SH band rotates with its band: its own group.)
    let band = |t: usize| match basis.terms[t] {
        TermId::Sh { l, .. } => Some((l, 0)),
        TermId::Cross {
            of: Source::Sh { l, .. },
            shift,
        } => Some((l, shift)),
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

/// D: the given term `scales`, each rounded to a power of two; for `None`, the scene's lighting
/// ([`lighting_scales`] of the term norms on the diagonal of the Gram matrix `unscaled`), used
/// unrounded (the mixing matrix undoes them, so they need not be exact).
pub(super) fn term_scales(
    basis: &BasisSet,
    scales: Option<&[f64]>,
    unscaled: &[f64],
    k: usize,
) -> Result<Vec<f64>> {
    match scales {
        Some(s) if s.len() == k && s.iter().all(|s| s.is_finite() && *s > 0.0) => {
            Ok(s.iter().map(|&s| power_of_two(s)).collect())
        }
        Some(s) => Err(Error::Invalid(format!(
            "{} term scales for {k} terms, or not all positive and finite",
            s.len()
        ))),
        None => {
            let norms: Vec<f64> = (0..k).map(|t| unscaled[t * k + t].sqrt()).collect();
            Ok(lighting_scales(basis, &norms))
        }
    }
}
