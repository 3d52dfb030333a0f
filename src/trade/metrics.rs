//! Error of an image against a reference: the three figures the trade reports.

use crate::image::Image;

/// The error of one image against a reference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorMetrics {
    /// `‖image − reference‖ / ‖reference‖` over all pixels and channels.
    pub relative_rmse: f64,
    /// The largest `|image − reference|` of any channel.
    pub max_abs: f64,
    /// The 99th percentile over pixels of the per-pixel relative error
    /// `‖Δ_p‖ / max(‖ref_p‖, 0.01 · mean_p ‖ref_p‖)` (RGB norms). The floor keeps black pixels
    /// (shadow cores, empty background) from turning 1e-9 into an infinite relative error.
    pub p99_relative: f64,
}

/// The share of the mean pixel norm below which a reference pixel counts as black.
pub const RELATIVE_FLOOR: f64 = 0.01;

impl ErrorMetrics {
    /// Measures `image` against `reference` over the pixels where `mask` is true (all when
    /// `None`). Sums are in f64.
    pub fn measure(image: &Image, reference: &Image, mask: Option<&[bool]>) -> Self {
        let (a, b) = (image.as_slice(), reference.as_slice());
        assert_eq!(a.len(), b.len(), "ErrorMetrics: image sizes differ");
        let pixels: Vec<([f64; 3], [f64; 3])> = a
            .chunks_exact(3)
            .zip(b.chunks_exact(3))
            .enumerate()
            .filter(|(p, _)| mask.is_none_or(|m| m[*p]))
            .map(|(_, (a, b))| {
                let d = [0, 1, 2].map(|c| a[c] as f64 - b[c] as f64);
                (d, [0, 1, 2].map(|c| b[c] as f64))
            })
            .collect();
        if pixels.is_empty() {
            return ErrorMetrics::default();
        }
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let (mut num, mut den, mut max_abs, mut mean_norm) = (0.0, 0.0, 0.0f64, 0.0);
        for (d, r) in &pixels {
            num += d.iter().map(|x| x * x).sum::<f64>();
            den += r.iter().map(|x| x * x).sum::<f64>();
            max_abs = d.iter().fold(max_abs, |m, x| m.max(x.abs()));
            mean_norm += norm(r);
        }
        let floor = RELATIVE_FLOOR * mean_norm / pixels.len() as f64;
        let mut relative: Vec<f64> = pixels
            .iter()
            .map(|(d, r)| norm(d) / norm(r).max(floor).max(f64::MIN_POSITIVE))
            .collect();
        let k = (relative.len() * 99 / 100).min(relative.len() - 1);
        let (_, p99, _) = relative.select_nth_unstable_by(k, f64::total_cmp);
        ErrorMetrics {
            relative_rmse: if den > 0.0 {
                (num / den).sqrt()
            } else if num > 0.0 {
                f64::INFINITY
            } else {
                0.0
            },
            max_abs,
            p99_relative: *p99,
        }
    }

    /// The mean over seeds: RMSE as the root of the mean square (so it is the RMSE of the
    /// pooled samples), the maximum of the maxima, the mean of the percentiles.
    pub fn pooled(runs: &[ErrorMetrics]) -> Self {
        let n = runs.len().max(1) as f64;
        ErrorMetrics {
            relative_rmse: (runs.iter().map(|m| m.relative_rmse.powi(2)).sum::<f64>() / n).sqrt(),
            max_abs: runs.iter().fold(0.0, |m, r| m.max(r.max_abs)),
            p99_relative: runs.iter().map(|m| m.p99_relative).sum::<f64>() / n,
        }
    }
}

/// Pixels away from edges: those whose reference differs from each of its 8 neighbours by at
/// most `tolerance` relative to its own norm (plus the black floor). On these the pixel
/// integrand is smooth, so the sampler's rate there is the one theory quotes for smooth terms.
pub fn smooth_mask(reference: &Image, tolerance: f64) -> Vec<bool> {
    let (w, h) = (reference.width() as i64, reference.height() as i64);
    let rgb = |x: i64, y: i64| reference.pixel(x as u32, y as u32).map(|v| v as f64);
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let mean = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| norm(rgb(x, y)))
        .sum::<f64>()
        / (w * h).max(1) as f64;
    let floor = RELATIVE_FLOOR * mean;
    let mut mask = vec![false; (w * h) as usize];
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let c = rgb(x, y);
            let scale = norm(c).max(floor);
            let smooth = (-1..=1).all(|dy| {
                (-1..=1).all(|dx| {
                    let n = rgb(x + dx, y + dy);
                    norm([n[0] - c[0], n[1] - c[1], n[2] - c[2]]) <= tolerance * scale
                })
            });
            mask[(y * w + x) as usize] = smooth && norm(c) > floor;
        }
    }
    mask
}

/// The least-squares slope of `ln y` against `ln x`: the convergence rate of an error that
/// behaves as `x^slope`. `None` with fewer than two usable points.
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let n = logs.len() as f64;
    let (mx, my) = (
        logs.iter().map(|p| p.0).sum::<f64>() / n,
        logs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(values: &[[f32; 3]], width: u32) -> Image {
        let mut im = Image::new(width, values.len() as u32 / width);
        for (p, v) in values.iter().enumerate() {
            for c in 0..3 {
                im.data[[p / width as usize, p % width as usize, c]] = v[c];
            }
        }
        im
    }

    #[test]
    fn metrics_of_a_known_difference() {
        let reference = image(&[[1.0, 0.0, 0.0], [0.0, 2.0, 0.0]], 2);
        let test = image(&[[1.5, 0.0, 0.0], [0.0, 2.0, 0.0]], 2);
        let m = ErrorMetrics::measure(&test, &reference, None);
        // ‖Δ‖² = 0.25, ‖ref‖² = 5: exact in f64 up to one rounding of the square root.
        assert!((m.relative_rmse - (0.25f64 / 5.0).sqrt()).abs() < 1e-15);
        assert_eq!(m.max_abs, 0.5);
        // Two pixels: the 99th percentile is the larger relative error, 0.5/1.
        assert_eq!(m.p99_relative, 0.5);
        assert_eq!(
            ErrorMetrics::measure(&reference, &reference, None),
            ErrorMetrics::default()
        );
    }

    #[test]
    fn slope_of_a_power_law() {
        let points: Vec<(f64, f64)> = (0..8)
            .map(|i| (2f64.powi(i), 3.0 * 2f64.powi(-i)))
            .collect();
        // A pure power law: exact up to f64 rounding of the logarithms.
        assert!((log_log_slope(&points).unwrap() + 1.0).abs() < 1e-12);
        assert_eq!(log_log_slope(&points[..1]), None);
    }

    #[test]
    fn edges_are_not_smooth() {
        let mut values = vec![[1.0f32; 3]; 25];
        values[12] = [5.0; 3];
        let mask = smooth_mask(&image(&values, 5), 0.05);
        assert!(!mask[12] && !mask[6] && mask.iter().filter(|m| **m).count() == 0);
        let flat = smooth_mask(&image(&[[1.0f32; 3]; 25], 5), 0.05);
        assert_eq!(flat.iter().filter(|m| **m).count(), 9);
    }
}
