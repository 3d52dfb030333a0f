//! Per-band (zonal) factors: ringing windows and the Lambert clamped-cosine kernel.
//!
//! Multiplying band l by `σ_l` convolves the function with a kernel symmetric about the pole.
//!
//! **Windows** (P.-P. Sloan, "Stupid Spherical Harmonics (SH) Tricks", GDC 2008, §"Windowing")
//! trade sharpness for less ringing — the negative lobes a truncated series shows around a
//! bright source of a high-dynamic-range map. For order L (bands `0..=L`), width `w = L + 1`:
//!
//! ```text
//! None:     σ_l = 1
//! Hanning:  σ_l = (1 + cos(π l / w)) / 2
//! Lanczos:  σ_l = sinc(π l / w) = sin(π l / w) / (π l / w),   σ_0 = 1
//! ```
//!
//! and `σ_l = 0` for `l > L` (both windows reach 0 at l = w).
//!
//! **Lambert** (R. Ramamoorthi and P. Hanrahan, "On the relationship between radiance and
//! irradiance: determining the illumination from images of a convex Lambertian object",
//! JOSA A 18(10), 2448–2459, 2001; also their SIGGRAPH 2001 paper): irradiance
//! `E(n) = Σ A_l L_lm Y_lm(n)` with the clamped-cosine coefficients
//!
//! ```text
//! A_0 = π,  A_1 = 2π/3,  A_l = 0 for odd l > 1,
//! A_l = 2π (−1)^(l/2 − 1) / ((l + 2)(l − 1)) · l! / (2^l ((l/2)!)²)   for even l ≥ 2
//! ```
//!
//! with `l! / (2^l ((l/2)!)²) = C(l, l/2) / 2^l = Π_(i=1..l/2) (2i − 1)/(2i)`, a product of
//! ratios below 1: no factorial, finite for any l.

use std::f64::consts::PI;

/// A ringing-reduction window over the bands of one order (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Window {
    /// No attenuation: the plain truncated series.
    #[default]
    None,
    /// `σ_l = (1 + cos(π l / (L + 1))) / 2`.
    Hanning,
    /// `σ_l = sinc(π l / (L + 1))`.
    Lanczos,
}

impl Window {
    /// `σ_l` for a series of order `order`; 1 at l = 0, 0 for `l > order` (except `None`: 1).
    ///
    /// ```
    /// use relight::sh::Window;
    /// assert_eq!(Window::Hanning.factor(0, 4), 1.0);
    /// assert!((Window::Hanning.factor(2, 3) - 0.5).abs() < 1e-15); // (1 + cos(π/2))/2
    /// assert_eq!(Window::Lanczos.factor(5, 4), 0.0);
    /// ```
    #[must_use]
    pub fn factor(self, l: usize, order: usize) -> f64 {
        let t = PI * l as f64 / (order + 1) as f64;
        match self {
            Window::None => 1.0,
            _ if l > order => 0.0,
            _ if l == 0 => 1.0,
            Window::Hanning => 0.5 * (1.0 + t.cos()),
            Window::Lanczos => t.sin() / t,
        }
    }
}

/// `σ_0 … σ_L` of `window` for order `order` (length `order + 1`).
///
/// ```
/// use relight::sh::{window_factors, Window};
/// let s = window_factors(Window::Lanczos, 3);
/// assert_eq!(s.len(), 4);
/// assert_eq!(s[0], 1.0);
/// assert!(s.windows(2).all(|p| p[1] < p[0]));
/// ```
#[must_use]
pub fn window_factors(window: Window, order: usize) -> Vec<f32> {
    (0..=order)
        .map(|l| window.factor(l, order) as f32)
        .collect()
}

/// `A_l`, the band-l coefficient of the clamped cosine `max(0, cos θ)` scaled so that
/// irradiance is `E(n) = Σ A_l L_lm Y_lm(n)` (module docs).
///
/// ```
/// use relight::sh::lambert_convolution;
/// use std::f64::consts::PI;
/// assert_eq!(lambert_convolution(0), PI);
/// assert!((lambert_convolution(2) - PI / 4.0).abs() < 1e-15);
/// assert_eq!(lambert_convolution(3), 0.0);
/// ```
#[must_use]
pub fn lambert_convolution(l: usize) -> f64 {
    match l {
        0 => PI,
        1 => 2.0 * PI / 3.0,
        l if l % 2 == 1 => 0.0,
        l => {
            let central: f64 = (1..=l / 2)
                .map(|i| (2 * i - 1) as f64 / (2 * i) as f64)
                .product();
            let sign = if (l / 2) % 2 == 1 { 1.0 } else { -1.0 }; // (−1)^(l/2 − 1)
            2.0 * PI * sign / ((l + 2) * (l - 1)) as f64 * central
        }
    }
}
