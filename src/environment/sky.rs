//! A procedural clear sky, so scenes can be lit by an environment with no files.
//!
//! For a unit direction `d` with `y = d.y` (the sine of the elevation):
//! ```text
//! L(d) = horizon + (zenith − horizon)·√y      y ≥ 0   (the sky: bright at the horizon)
//!      = ground                               y < 0
//!      + sun_radiance   if y ≥ 0 and d·s ≥ cos r    (the sun disk, hidden below the horizon)
//! ```
//! where `s` is the unit direction to the sun and `r` its angular radius. The disk has constant
//! radiance, so the sun's irradiance at normal incidence is `sun_radiance · 2π(1 − cos r)`
//! ([`Sky::sun_irradiance`]) when the whole disk is above the horizon. The sky alone casts
//! `∫ L dω = 2π(horizon + ⅔(zenith − horizon))` over the upper hemisphere and `2π·ground` below.
//!
//! Parameters: colours are linear Rec.709 radiance (W·sr⁻¹·m⁻²), ≥ 0; `sun_direction` points to
//! the sun (normalised here; zero means no sun); `sun_angular_radius_degrees` in (0, 90).
//! [`Sky::to_map`] stores in each texel its mean radiance over the texel's solid angle: the
//! gradient's mean exactly (it depends on cos θ only, and `∫ √y dy = ⅔ y^{3/2}`); the sun by
//! splatting ≥ 2¹⁸ stratified, equal-solid-angle samples of its disk (≈ 4096 per texel it
//! covers) into the texels they fall in, so the map's sun power `Σ L·ΔΩ` is the analytic disk
//! power exactly (to f32 rounding) at any resolution, even for a disk smaller than a texel.

use super::LatLong;
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

/// A clear sky: horizon-to-zenith gradient, uniform ground, constant-radiance sun disk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sky {
    /// Radiance straight up (+y).
    pub zenith: Vec3,
    /// Radiance just above the horizon.
    pub horizon: Vec3,
    /// Radiance of every direction below the horizon.
    pub ground: Vec3,
    /// Unit direction pointing to the sun (towards where its light comes from).
    pub sun_direction: Vec3,
    /// Angular radius of the sun disk, degrees.
    pub sun_angular_radius_degrees: f32,
    /// Radiance of every direction within the sun disk (added to the sky there).
    pub sun_radiance: Vec3,
}

impl Default for Sky {
    /// A clear day at 45° sun elevation, in the units of the shipped maps (sky radiance ≈ 1):
    /// - zenith `(0.30, 0.50, 1.00)`, horizon `(0.90, 0.95, 1.00)`: a blue sky that whitens
    ///   towards the horizon; its horizontal irradiance is `π(0.2·horizon + 0.8·zenith)`
    ///   ≈ `(1.32, 1.85, π)`.
    /// - sun towards `(0.5, 0.7071, 0.5)` (45° up, between +x and +z), radius 0.27° (the real
    ///   sun's 16′), radiance `(2.3, 2.2, 2.0)·10⁵`: normal irradiance ≈ `(16.0, 15.3, 14.0)`,
    ///   about 5–8× the sky's, as on a clear day; 2·10⁵× the sky radiance.
    /// - ground `(0.60, 0.55, 0.50)`: a ground of albedo ≈ 0.15 lit by this sky and sun
    ///   (`albedo · E / π`, with E ≈ 13 on a horizontal surface).
    fn default() -> Self {
        Sky {
            zenith: Vec3::new(0.30, 0.50, 1.00),
            horizon: Vec3::new(0.90, 0.95, 1.00),
            ground: Vec3::new(0.60, 0.55, 0.50),
            sun_direction: Vec3::new(0.5, std::f32::consts::FRAC_1_SQRT_2, 0.5),
            sun_angular_radius_degrees: 0.27,
            sun_radiance: Vec3::new(2.3e5, 2.2e5, 2.0e5),
        }
    }
}

/// Samples of the sun disk per texel it covers, when rasterising.
const SUN_SAMPLES_PER_TEXEL: f64 = 4096.0;

impl Sky {
    /// The radiance arriving from direction `d` (need not be unit; zero gives the horizon).
    #[must_use]
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        let d = d.as_dvec3().normalize_or_zero();
        let sun = if self.in_sun(d) {
            self.sun_radiance
        } else {
            Vec3::ZERO
        };
        self.sky(d.y) + sun
    }

    /// The sun's irradiance on a surface facing it, `sun_radiance · 2π(1 − cos r)` (the whole
    /// disk above the horizon).
    #[must_use]
    pub fn sun_irradiance(&self) -> Vec3 {
        self.sun_radiance * self.sun_solid_angle() as f32
    }

    /// The solid angle of the sun disk, `2π(1 − cos r)`, steradians.
    #[must_use]
    pub fn sun_solid_angle(&self) -> f64 {
        let r = (self.sun_angular_radius_degrees as f64).to_radians();
        4.0 * PI * (0.5 * r).sin().powi(2) // = 2π(1 − cos r) without cancellation
    }

    /// The sky as a `width × height` lat-long map: each texel the mean radiance over its solid
    /// angle (see the module docs for the sampling).
    #[must_use]
    pub fn to_map(&self, width: usize, height: usize) -> LatLong {
        let mut data = Vec::with_capacity(width * height);
        for j in 0..height {
            let (top, bottom) = (j as f64 / height as f64, (j + 1) as f64 / height as f64);
            let sky = self.row_mean((PI * bottom).cos(), (PI * top).cos());
            data.extend(std::iter::repeat_n(sky, width));
        }
        let mut map = LatLong {
            width,
            height,
            data,
        };
        self.splat_sun(&mut map);
        map
    }

    /// Adds the sun to `map`: stratified samples of the disk, uniform in solid angle (cos α
    /// uniform in [cos r, 1] from the sun's centre, β uniform around it), each carrying
    /// `sun_radiance · Ω_disk / N` of power into the texel it falls in (divided by that texel's
    /// solid angle). The power added is exactly the disk's, less the samples below the horizon.
    fn splat_sun(&self, map: &mut LatLong) {
        let sun = self.sun_direction.as_dvec3().normalize_or_zero();
        if sun == DVec3::ZERO || self.sun_radiance == Vec3::ZERO {
            return;
        }
        let omega = self.sun_solid_angle();
        // About SUN_SAMPLES_PER_TEXEL samples in each texel the disk covers (by the equator's
        // texel size), within [2¹⁸, 2²⁴] samples in all.
        let equator_texel = 2.0 * PI / map.width as f64 * (PI / map.height as f64);
        let texels = omega / equator_texel;
        let scale = (SUN_SAMPLES_PER_TEXEL * texels / (1 << 18) as f64).clamp(1.0, 64.0);
        let rings = (scale.sqrt() * 256.0).round() as usize; // 4·rings² ∈ [2¹⁸, 2²⁴]
        let sectors = 4 * rings;
        let (e1, e2) = sun.any_orthonormal_pair();
        let one_minus_cos_r = omega / (2.0 * PI);
        let weight = omega / (rings * sectors) as f64;
        let mut power = vec![0.0f64; map.width * map.height];
        for a in 0..rings {
            let one_minus_cos = one_minus_cos_r * (a as f64 + 0.5) / rings as f64;
            let cos_alpha = 1.0 - one_minus_cos;
            let sin_alpha = (one_minus_cos * (2.0 - one_minus_cos)).sqrt();
            for b in 0..sectors {
                let (sin_beta, cos_beta) = (2.0 * PI * (b as f64 + 0.5) / sectors as f64).sin_cos();
                let d = sun * cos_alpha + (e1 * cos_beta + e2 * sin_beta) * sin_alpha;
                if d.y >= 0.0 {
                    let (i, j) = map.texel_of(d.as_vec3());
                    power[j * map.width + i] += weight;
                }
            }
        }
        for (k, p) in power.iter().enumerate().filter(|(_, p)| **p > 0.0) {
            let coverage = p / map.texel_solid_angle(k / map.width);
            map.data[k] += self.sun_radiance * coverage as f32;
        }
    }

    /// The exact mean of the sky gradient over `y = cos θ ∈ [lo, hi]` (a row of texels; the
    /// gradient does not depend on φ): `∫ √y dy = ⅔ y^{3/2}` above the horizon, `ground` below.
    fn row_mean(&self, lo: f64, hi: f64) -> Vec3 {
        let (above_lo, above_hi) = (lo.max(0.0), hi.max(0.0));
        let below = (hi.min(0.0) - lo.min(0.0)) / (hi - lo);
        let above = (above_hi - above_lo) / (hi - lo);
        let root_mean = if above_hi > above_lo {
            2.0 / 3.0 * (above_hi.powf(1.5) - above_lo.powf(1.5)) / (above_hi - above_lo)
        } else {
            0.0
        };
        let sky = self.horizon.as_dvec3() * above
            + (self.zenith - self.horizon).as_dvec3() * (root_mean * above);
        (sky + self.ground.as_dvec3() * below).as_vec3()
    }

    /// The sky gradient (no sun) at `y`, the sine of the elevation.
    fn sky(&self, y: f64) -> Vec3 {
        if y >= 0.0 {
            self.horizon + (self.zenith - self.horizon) * y.sqrt() as f32
        } else {
            self.ground
        }
    }

    /// Whether unit direction `d` is within the sun disk and above the horizon.
    fn in_sun(&self, d: DVec3) -> bool {
        let sun = self.sun_direction.as_dvec3().normalize_or_zero();
        let r = (self.sun_angular_radius_degrees as f64).to_radians();
        // |d − s|² ≤ 4 sin²(r/2) ⇔ d·s ≥ cos r, without cancellation near 1.
        sun != DVec3::ZERO
            && d.y >= 0.0
            && (d - sun).length_squared() <= 4.0 * (0.5 * r).sin().powi(2)
    }
}
