//! Projection of a lat-long radiance map onto SH, and reconstruction of the truncated map.
//!
//! The coefficients of radiance `f` are `c_lm = ∫ f(ω) Y_lm(ω) dω`, estimated by the midpoint
//! rule over texels with their exact solid angles (Ramamoorthi & Hanrahan, "An Efficient
//! Representation for Irradiance Environment Maps", SIGGRAPH 2001):
//!
//! ```text
//! c_lm ≈ Σ_(i,j) f_ij · Y_lm(ω_ij) · ΔΩ_j,   ΔΩ_j = (2π/W) (cos θ_j,top − cos θ_j,bottom)
//! ```
//!
//! with `ω_ij` the texel centre direction of [`LatLong::texel_direction`] (the map's own
//! orientation: +y up). For a band-limited `f` the sum over a row is exact (a trigonometric
//! polynomial sampled uniformly) and the error is the midpoint rule's in θ: for a map of height
//! H it is `−(h²/24) (c_lm − 2π (fY)(+y) − 2π (fY)(−y)) + O(h⁴)`, `h = π/H` (the tests check
//! this prediction). The sum is accumulated in f64 over fixed blocks of rows in parallel, then
//! the blocks in order, so the result does not depend on the number of threads.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use super::{coefficient_count, eval::for_each_basis, ShRgb};
use crate::environment::LatLong;

/// Blocks of rows summed independently; a fixed count keeps the sum order deterministic.
const BLOCKS: usize = 64;

impl ShRgb {
    /// Projects `map` onto the SH bands `0..=order` (see the module docs for the estimator).
    ///
    /// ```
    /// use relight::{environment::LatLong, sh::ShRgb};
    /// use glam::Vec3;
    /// let map = LatLong::constant(64, 32, Vec3::new(1.0, 0.5, 0.25));
    /// let sh = ShRgb::project(&map, 1);
    /// // A constant a has c00 = a·√(4π) and nothing else.
    /// assert!((sh.coefficients[0].x - (4.0 * std::f32::consts::PI).sqrt()).abs() < 1e-5);
    /// assert!(sh.coefficients[1..].iter().all(|c| c.abs().max_element() < 1e-6));
    /// ```
    #[must_use]
    pub fn project(map: &LatLong, order: usize) -> ShRgb {
        let count = coefficient_count(order);
        let rows_per_block = map.height.div_ceil(BLOCKS).max(1);
        let blocks: Vec<Vec<DVec3>> = (0..map.height.div_ceil(rows_per_block))
            .into_par_iter()
            .map(|b| {
                let rows = b * rows_per_block..((b + 1) * rows_per_block).min(map.height);
                let mut sum = vec![DVec3::ZERO; count];
                for j in rows {
                    add_row(map, j, order, &mut sum);
                }
                sum
            })
            .collect();
        let mut total = vec![DVec3::ZERO; count];
        for block in &blocks {
            for (t, b) in total.iter_mut().zip(block) {
                *t += *b;
            }
        }
        ShRgb {
            order,
            coefficients: total.iter().map(|c| c.as_vec3()).collect(),
        }
    }

    /// The truncated function sampled at the texel centres of a `width × height` map.
    ///
    /// ```
    /// use relight::{environment::LatLong, sh::ShRgb};
    /// let mut sh = ShRgb::zero(1);
    /// sh.coefficients[relight::sh::index(1, 1)] = glam::Vec3::ONE; // 0.488603 x
    /// let map = sh.reconstruct(64, 32);
    /// let (i, j) = map.texel_of(glam::Vec3::X);
    /// assert!((map.data[j * 64 + i].x - 0.4886).abs() < 1e-2);
    /// ```
    #[must_use]
    pub fn reconstruct(&self, width: usize, height: usize) -> LatLong {
        let mut data = vec![Vec3::ZERO; width * height];
        if width > 0 {
            data.par_chunks_mut(width).enumerate().for_each(|(j, row)| {
                for (i, texel) in row.iter_mut().enumerate() {
                    *texel = self.eval(LatLong::texel_direction(width, height, i, j));
                }
            });
        }
        LatLong {
            width,
            height,
            data,
        }
    }
}

/// Adds row `j`'s `Σ_i f_ij Y(ω_ij) ΔΩ_j` to `sum`.
fn add_row(map: &LatLong, j: usize, order: usize, sum: &mut [DVec3]) {
    let solid_angle = map.texel_solid_angle(j);
    for i in 0..map.width {
        let weighted = map.data[j * map.width + i].as_dvec3() * solid_angle;
        let d = LatLong::texel_direction(map.width, map.height, i, j).as_dvec3();
        for_each_basis(order, d, |_, k, y| sum[k] += weighted * y);
    }
}
