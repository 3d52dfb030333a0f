//! Real spherical harmonics: evaluation, projection of environment maps, rotation, windows.
//!
//! The convention is a contract (docs/format.md, "Conventions"): real, orthonormal SH written
//! as polynomials of the **world** direction (x, y, z), θ measured from +z, φ from +x towards
//! +y, **no** Condon–Shortley phase, flattened by `index(l, m) = l² + l + m`:
//!
//! ```text
//! Y_lm = √2 K_l^m P_l^m(cos θ) cos(mφ)     m > 0    (∝ Re (x + iy)^m)
//! Y_l0 =    K_l^0 P_l^0(cos θ)
//! Y_lm = √2 K_l^|m| P_l^|m|(cos θ) sin(|m|φ) m < 0  (∝ Im (x + iy)^|m|)
//! K_l^m = √((2l+1)/(4π) · (l−m)!/(l+m)!),  P_l^m ≥ 0 near the +z pole
//! Y00 = 0.282095;  Y1-1 = 0.488603 y,  Y10 = 0.488603 z,  Y11 = 0.488603 x;
//! Y2-2 = 1.092548 xy,  Y2-1 = 1.092548 yz,  Y20 = 0.315392 (3z² − 1),
//! Y21 = 1.092548 xz,  Y22 = 0.546274 (x² − y²)
//! ```
//!
//! (the polynomials listed by Ramamoorthi & Hanrahan, "An Efficient Representation for
//! Irradiance Environment Maps", SIGGRAPH 2001, with the same signs and `z` as the polar
//! axis). "Order L" means bands `0..=L`, `(L + 1)²` coefficients.
//!
//! Files: `eval.rs` ([`eval_into`]: the basis by recurrence), `project.rs` (map ↔ coefficients),
//! `rotate.rs` ([`ShRotation`], Ivanic–Ruedenberg), `window.rs` ([`Window`] and
//! [`lambert_convolution`]).
//!
//! ```
//! use relight::environment::LatLong;
//! use relight::sh::{rotation_from_axis_angle, ShRgb, Window};
//! use glam::Vec3;
//! // A sky brighter towards +x: radiance 1 + x.
//! let map = LatLong::from_fn(128, 64, |d| Vec3::splat(1.0 + d.x));
//! let sh = ShRgb::project(&map, 2);
//! assert!((sh.eval(Vec3::X) - Vec3::splat(2.0)).abs().max_element() < 1e-3);
//! // Rotated 90° about +y, light that came from +x comes from −z.
//! let turned = sh.rotated(rotation_from_axis_angle(Vec3::Y, 90.0));
//! assert!((turned.eval(-Vec3::Z) - Vec3::splat(2.0)).abs().max_element() < 1e-3);
//! let soft = sh.windowed(Window::Hanning);
//! assert_eq!(soft.coefficients[0], sh.coefficients[0]);
//! ```

mod eval;
mod project;
mod rotate;
mod window;

pub use eval::{eval, eval_into, eval_into_f64};
pub use rotate::{
    rotation_from_axis_angle, rotation_from_yaw_pitch_roll, yaw_pitch_roll, ShRotation,
};
pub use window::{lambert_convolution, window_factors, Window};

use glam::{DVec3, Vec3};

/// The number of coefficients of order `order` (bands `0..=order`): `(order + 1)²`.
///
/// ```
/// assert_eq!(relight::sh::coefficient_count(2), 9);
/// ```
#[must_use]
pub const fn coefficient_count(order: usize) -> usize {
    (order + 1) * (order + 1)
}

/// The flat position of `Y_lm`: `l² + l + m`.
///
/// ```
/// use relight::sh::index;
/// assert_eq!((index(0, 0), index(1, -1), index(1, 1), index(2, -2)), (0, 1, 3, 4));
/// ```
///
/// # Panics
/// In debug builds, if `|m| > l`.
#[must_use]
pub const fn index(l: usize, m: i32) -> usize {
    debug_assert!(m.unsigned_abs() as usize <= l);
    (l * l + l).wrapping_add_signed(m as isize)
}

/// The order L of `count` coefficients, if `count = (L + 1)²` for some L.
///
/// ```
/// assert_eq!(relight::sh::order_of_count(16), Some(3));
/// assert_eq!(relight::sh::order_of_count(10), None);
/// ```
#[must_use]
pub fn order_of_count(count: usize) -> Option<usize> {
    let root = (count as f64).sqrt().round() as usize;
    (root >= 1 && root * root == count).then(|| root - 1)
}

/// RGB SH coefficients of a radiance function: `coefficients[index(l, m)]` holds the
/// `(r, g, b)` weights of `Y_lm`. Invariant: `coefficients.len() == coefficient_count(order)`
/// (the methods panic on a shorter vector).
#[derive(Clone, Debug, PartialEq)]
pub struct ShRgb {
    pub order: usize,
    pub coefficients: Vec<Vec3>,
}

impl ShRgb {
    /// All-zero coefficients of order `order`.
    #[must_use]
    pub fn zero(order: usize) -> Self {
        ShRgb {
            order,
            coefficients: vec![Vec3::ZERO; coefficient_count(order)],
        }
    }

    /// Wraps `coefficients` (in `index` order), or `None` if their number is not `(L + 1)²`.
    #[must_use]
    pub fn from_coefficients(coefficients: Vec<Vec3>) -> Option<Self> {
        let order = order_of_count(coefficients.len())?;
        Some(ShRgb {
            order,
            coefficients,
        })
    }

    /// The function's value `Σ c_lm Y_lm(d)` at unit direction `d` (f64 sum, no allocation).
    ///
    /// ```
    /// use relight::sh::ShRgb;
    /// let mut sh = ShRgb::zero(1);
    /// sh.coefficients[0] = glam::Vec3::splat(1.0 / 0.282_094_8); // constant 1
    /// assert!((sh.eval(glam::Vec3::Y) - glam::Vec3::ONE).abs().max_element() < 1e-6);
    /// ```
    #[must_use]
    pub fn eval(&self, d: Vec3) -> Vec3 {
        let c = &self.coefficients[..coefficient_count(self.order)];
        let mut sum = DVec3::ZERO;
        eval::for_each_basis(self.order, d.as_dvec3(), |_, k, y| {
            sum += c[k].as_dvec3() * y
        });
        sum.as_vec3()
    }

    /// Irradiance `E(n) = ∫ L(ω) max(0, n·ω) dω = Σ A_l c_lm Y_lm(n)` at unit normal `n`, with
    /// the clamped-cosine kernel [`lambert_convolution`] (Ramamoorthi & Hanrahan 2001). A white
    /// Lambertian surface facing `n` has radiance `E(n)/π`.
    ///
    /// ```
    /// use relight::sh::ShRgb;
    /// let mut sh = ShRgb::zero(2);
    /// sh.coefficients[0] = glam::Vec3::splat(2.0 / 0.282_094_8); // radiance 2 everywhere
    /// let e = sh.irradiance(glam::Vec3::Z);
    /// assert!((e.x - 2.0 * std::f32::consts::PI).abs() < 1e-5);
    /// ```
    #[must_use]
    pub fn irradiance(&self, n: Vec3) -> Vec3 {
        let c = &self.coefficients[..coefficient_count(self.order)];
        let mut sum = DVec3::ZERO; // A_l is an O(l) product: cheaper than a table for small L
        eval::for_each_basis(self.order, n.as_dvec3(), |l, k, y| {
            sum += c[k].as_dvec3() * (lambert_convolution(l) * y)
        });
        sum.as_vec3()
    }

    /// Every coefficient times `factor`.
    #[must_use]
    pub fn scaled(&self, factor: f32) -> Self {
        ShRgb {
            order: self.order,
            coefficients: self.coefficients.iter().map(|c| *c * factor).collect(),
        }
    }

    /// Band l's coefficients times `factor(l)` (a zonal convolution).
    #[must_use]
    pub fn per_band(&self, factor: impl Fn(usize) -> f64) -> Self {
        let mut out = self.clone();
        for l in 0..=self.order {
            let f = factor(l);
            for c in &mut out.coefficients[l * l..(l + 1) * (l + 1)] {
                *c = (c.as_dvec3() * f).as_vec3();
            }
        }
        out
    }

    /// The coefficients of the irradiance function: band l times `A_l` (see [`Self::irradiance`]).
    #[must_use]
    pub fn lambert_convolved(&self) -> Self {
        self.per_band(lambert_convolution)
    }

    /// Band l times the window's `σ_l` for this order (see [`Window`]), to tame ringing.
    #[must_use]
    pub fn windowed(&self, window: Window) -> Self {
        self.per_band(|l| window.factor(l, self.order))
    }

    /// The lighting rotated by `rotation` (a proper rotation matrix): the result is
    /// `g(ω) = f(R⁻¹ω)`, so light arriving from `d` arrives from `R d`. See [`ShRotation`].
    #[must_use]
    pub fn rotated(&self, rotation: glam::Mat3) -> Self {
        let coefficients = ShRotation::new(rotation, self.order).apply(&self.coefficients);
        ShRgb {
            order: self.order,
            coefficients,
        }
    }

    /// `Σ_m c_lm²` per channel: the band's energy, invariant under rotation. Zero for `l > order`.
    #[must_use]
    pub fn band_energy(&self, l: usize) -> Vec3 {
        if l > self.order {
            return Vec3::ZERO;
        }
        let band = &self.coefficients[l * l..(l + 1) * (l + 1)];
        band.iter()
            .map(|c| c.as_dvec3() * c.as_dvec3())
            .sum::<DVec3>()
            .as_vec3()
    }
}
