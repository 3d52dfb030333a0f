//! Importance sampling of a lat-long map, for the ground-truth renderer (pbrt-v3 §14.2.4,
//! "Infinite area lights", with solid-angle weights in place of the sin θ factor).
//!
//! The texel distribution is piecewise constant, `p(i, j) = Y(i, j)·ΔΩ_j / Σ Y·ΔΩ`, where
//! `Y = 0.2126 R + 0.7152 G + 0.0722 B` (Rec.709 luminance) and `ΔΩ_j` is the exact solid angle
//! of a texel in row j. Maps with negative values (SH reconstructions; files are non-negative)
//! use `Y(|R|, |G|, |B|)`, positive wherever the radiance is not zero, so the estimator
//! `L/pdf` stays unbiased for signed maps; non-finite texels count as 0. A row is drawn from the
//! marginal CDF with `u2`, a column within it from the row's conditional CDF with `u1` (binary
//! searches; all in f64, so a sun 10⁶× the sky keeps the sky's texels), and the direction
//! uniformly within the texel: uniform in φ and in cos θ across it, with the two remainders of
//! the searches. The density per steradian is therefore `p(i, j)/ΔΩ_j = Y(i, j)/Σ Y·ΔΩ`, which
//! is what [`MapSampler::pdf`] returns. With this density `L/pdf = (Σ Y·ΔΩ)·L/Y` per texel:
//! constant up to the texel's chromaticity, so the estimator of `∫ L dω` has tiny variance.
//!
//! A map that is zero everywhere has no distribution: [`MapSampler::sample`] then
//! returns pdf 0 and radiance 0 (callers skip samples with pdf 0), and [`MapSampler::pdf`] is 0.
//! Sampling allocates nothing.

use super::LatLong;
use glam::Vec3;
use std::f64::consts::PI;

/// Rec.709 luminance weights of linear R, G, B.
pub const LUMINANCE: Vec3 = Vec3::new(0.2126, 0.7152, 0.0722);

/// Importance sampler of a lat-long map ∝ luminance × solid angle (see the module docs).
#[derive(Clone, Debug)]
pub struct MapSampler {
    map: LatLong,
    /// `height + 1` entries: 0, …, 1; row j has probability `marginal[j + 1] − marginal[j]`.
    marginal: Vec<f64>,
    /// `height × (width + 1)` entries: per row its conditional CDF 0, …, 1 over columns.
    conditional: Vec<f64>,
    /// `cos(π j / height)` for j = 0..=height: the cos θ edges of the rows.
    cos_edges: Vec<f64>,
    /// `Σ Y·ΔΩ`, the integral of luminance over the sphere.
    total: f64,
    /// `1 / total`, or 0 for a black map.
    inv_total: f64,
}

/// The sampling weight of a radiance: the luminance of its channel magnitudes (the luminance
/// itself for a non-negative radiance); non-finite counts as 0.
fn weight(radiance: Vec3) -> f64 {
    let y = radiance.abs().as_dvec3().dot(LUMINANCE.as_dvec3());
    if y.is_finite() && y > 0.0 {
        y
    } else {
        0.0
    }
}

/// Cumulative sums of `cdf[1..]` (with `cdf[0] = 0` in place), normalised so the last entry is
/// exactly 1 (`x / x = 1` in IEEE arithmetic); returns the sum. A zero sum leaves a uniform CDF
/// (never used: its row has probability 0).
fn accumulate(cdf: &mut [f64]) -> f64 {
    cdf[0] = 0.0;
    for k in 1..cdf.len() {
        cdf[k] += cdf[k - 1];
    }
    let sum = cdf[cdf.len() - 1];
    let n = (cdf.len() - 1) as f64;
    for (k, c) in cdf.iter_mut().enumerate() {
        *c = if sum > 0.0 { *c / sum } else { k as f64 / n };
    }
    sum
}

/// The bin `k` with `cdf[k] ≤ u < cdf[k + 1]` (never a bin of probability 0, as `u < 1`) and the
/// remainder `(u − cdf[k]) / (cdf[k + 1] − cdf[k])` ∈ [0, 1).
fn search(cdf: &[f64], u: f32) -> (usize, f64) {
    let u = (u as f64).clamp(0.0, 1.0 - f64::EPSILON / 2.0);
    let k = cdf[1..].partition_point(|&c| c <= u).min(cdf.len() - 2);
    let width = cdf[k + 1] - cdf[k];
    let rest = if width > 0.0 {
        (u - cdf[k]) / width
    } else {
        0.5
    };
    (k, rest.clamp(0.0, 1.0))
}

impl MapSampler {
    /// Builds the distribution of `map` (the sampler keeps a copy, see [`MapSampler::map`]).
    ///
    /// ```
    /// use glam::Vec3;
    /// use relight::environment::{LatLong, MapSampler};
    /// let mut map = LatLong::constant(64, 32, Vec3::splat(0.1));
    /// map.data[10 * 64 + 20] = Vec3::splat(1e6); // a sun
    /// let sampler = MapSampler::new(&map);
    /// let (direction, pdf, radiance) = sampler.sample(0.3, 0.7);
    /// assert_eq!(pdf, sampler.pdf(direction));
    /// assert_eq!(radiance, map.lookup(direction));
    /// ```
    #[must_use]
    pub fn new(map: &LatLong) -> Self {
        let (width, height) = (map.width, map.height);
        assert_eq!(map.data.len(), width * height, "map of {width}×{height}");
        let mut conditional = vec![0.0; height * (width + 1)];
        let mut marginal = vec![0.0; height + 1];
        for j in 0..height {
            let row = &mut conditional[j * (width + 1)..(j + 1) * (width + 1)];
            for i in 0..width {
                row[i + 1] = weight(map.data[j * width + i]);
            }
            marginal[j + 1] = accumulate(row) * map.texel_solid_angle(j);
        }
        let total = accumulate(&mut marginal);
        let cos_edges = (0..=height)
            .map(|j| (PI * j as f64 / height as f64).cos())
            .collect();
        let inv_total = if total > 0.0 { 1.0 / total } else { 0.0 };
        MapSampler {
            map: map.clone(),
            marginal,
            conditional,
            cos_edges,
            total,
            inv_total,
        }
    }

    /// The map this sampler draws from.
    #[must_use]
    pub fn map(&self) -> &LatLong {
        &self.map
    }

    /// `∫ Y dω = Σ Y·ΔΩ`, the luminance integral over the sphere (of the channel magnitudes for
    /// a signed map; 0 for a black map).
    #[must_use]
    pub fn luminance_integral(&self) -> f64 {
        self.total
    }

    /// Whether the map is zero (or non-finite) everywhere: then every pdf is 0.
    #[must_use]
    pub fn is_black(&self) -> bool {
        self.total == 0.0
    }

    /// Draws a direction from `u1, u2` ∈ [0, 1): `(direction, pdf per steradian, radiance)`.
    ///
    /// `u2` picks the row and `u1` the column (see the module docs). The pdf and radiance are
    /// those of the texel the returned (f32) direction falls in, so they equal
    /// [`MapSampler::pdf`] and [`LatLong::lookup`] of it exactly; that is the drawn texel except
    /// for directions within f32 rounding of its edge. A black map returns `(+y, 0, 0)`.
    #[must_use]
    pub fn sample(&self, u1: f32, u2: f32) -> (Vec3, f32, Vec3) {
        if self.inv_total == 0.0 {
            return (Vec3::Y, 0.0, Vec3::ZERO);
        }
        let width = self.map.width;
        let (j, v) = search(&self.marginal, u2);
        let (i, u) = search(
            &self.conditional[j * (width + 1)..(j + 1) * (width + 1)],
            u1,
        );
        let phi = 2.0 * PI * (i as f64 + u) / width as f64;
        let cos_theta = self.cos_edges[j] + v * (self.cos_edges[j + 1] - self.cos_edges[j]);
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let (sin_phi, cos_phi) = phi.sin_cos();
        let direction = Vec3::new(
            (sin_phi * sin_theta) as f32,
            cos_theta as f32,
            (-cos_phi * sin_theta) as f32,
        );
        let radiance = self.map.lookup(direction);
        (direction, self.density(radiance), radiance)
    }

    /// The density per steradian with which [`MapSampler::sample`] draws unit direction `d`:
    /// `Y(texel of d) / Σ Y·ΔΩ` (0 for a black map).
    #[must_use]
    pub fn pdf(&self, d: Vec3) -> f32 {
        self.density(self.map.lookup(d))
    }

    fn density(&self, radiance: Vec3) -> f32 {
        (weight(radiance) * self.inv_total) as f32
    }
}
