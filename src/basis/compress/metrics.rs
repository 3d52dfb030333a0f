//! The error metrics: the truncation error of a rank and the relative RMSE of two images.

use rayon::prelude::*;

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
