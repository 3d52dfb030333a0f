//! Fluorescence (the notes' luminescence: "surface shifts color of light; can reflect more light
//! of a color than is present in the source; this is why objects can glow in black light").
//!
//! `f(wo, wi) = f_base(wo, wi) + M / π`, a matrix BRDF: the base material reflects each channel
//! into itself, and of the light absorbed in channel i the share `M[j][i]` is re-emitted
//! diffusely (Lambertian) in channel j. Rows (emitted channels) may sum past anything: a green
//! row of 0.6 fed by blue makes a surface return more green than a green-less source has.
//! Columns may not: per absorbed channel, base albedo + re-emitted shares ≤ 1 (checked when
//! the scene loads), since a photon is re-emitted at most once.
//!
//! As a [`Brdf`], the model is its channel-preserving part `f_base + diag(M)/π` (what every
//! estimator evaluates); the re-emission that moves light `s` channels is the Lambertian albedo
//! [`Fluorescent::crossing`]`(s)` (see `material/channels.rs` for the split). Sampling is a
//! mixture of the base's sampler and the cosine lobe of the re-emission.
//!
//! RGB has no ultraviolet: the `black_light` preset takes **blue as the "UV"** channel. It
//! absorbs blue and re-emits it as green and some red, as optical brighteners and fluorescein
//! do. Why blue and not a fourth input channel: every material, light, lighting file and basis
//! term would need a fourth value that the camera never sees, for one effect; a real black
//! light (365–405 nm) also shows as deep violet, which blue stands in for.

use super::{sample_cosine, Brdf, ChannelMap, LobeWidth, Material};
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

/// The `black_light` preset's re-emission `M[emitted][absorbed]`: of absorbed blue, 0.6 comes
/// back green and 0.25 red (a highlighter's yellow-green glow); red and green are not absorbed
/// into anything else. The base must absorb at least 0.85 of blue.
pub const BLACK_LIGHT: [[f32; 3]; 3] = [[0.0, 0.0, 0.25], [0.0, 0.0, 0.6], [0.0, 0.0, 0.0]];

/// A base material with diffuse re-emission across channels.
#[derive(Clone, Debug, PartialEq)]
pub struct Fluorescent {
    /// What reflects each channel into itself: any model but a mirror, a translucent material
    /// or another fluorescent one.
    pub base: Box<Material>,
    /// `reradiation[j][i]`: the share of light absorbed in channel i re-emitted in channel j.
    pub reradiation: [[f32; 3]; 3],
    /// `reradiation` split by shift (`material/channels.rs`).
    map: ChannelMap,
    /// The chance that [`Brdf::sample`] draws from the cosine lobe rather than the base.
    cosine_share: f32,
}

impl Fluorescent {
    pub fn new(base: Material, reradiation: [[f32; 3]; 3]) -> Self {
        let emitted: f32 = reradiation.iter().flatten().sum::<f32>() / 3.0;
        let reflected =
            base.ambient_albedo().element_sum() / 3.0 + if base.has_specular() { 0.5 } else { 0.0 };
        let cosine_share = if reflected <= 0.0 {
            1.0
        } else {
            (emitted / (emitted + reflected)).clamp(0.05, 0.95)
        };
        Fluorescent {
            base: Box::new(base),
            reradiation,
            map: ChannelMap::from_matrix(reradiation),
            cosine_share,
        }
    }

    /// The re-emission as a channel map (`material/channels.rs`).
    pub fn map(&self) -> ChannelMap {
        self.map
    }

    /// The Lambertian albedo that moves light `s` channels: channel c gets
    /// `M[c][(c + s) mod 3]` per unit of channel (c + s) mod 3.
    pub fn crossing(&self, s: usize) -> Vec3 {
        self.map().shifts[s]
    }

    /// Whether any light changes channel (a diagonal `M` is ordinary diffuse reflection).
    pub fn crosses(&self) -> bool {
        !self.map().is_diagonal()
    }

    /// A sample of the whole matrix BRDF: `(wi, f·cosθi/pdf)` as a channel map, the same
    /// direction and density as [`Brdf::sample`] (whose weight is the map's shift 0).
    pub fn sample_map(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, ChannelMap)> {
        let (wi, weight) = self.sample(wo, u)?;
        let pdf = self.pdf(wo, wi);
        if pdf <= 0.0 {
            return None;
        }
        let diffuse = wi.z * FRAC_1_PI / pdf;
        let map = self.map();
        Some((
            wi,
            ChannelMap {
                shifts: [weight, map.shifts[1] * diffuse, map.shifts[2] * diffuse],
            },
        ))
    }

    fn diagonal(&self) -> Vec3 {
        self.map().shifts[0]
    }
}

impl Brdf for Fluorescent {
    #[inline]
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        self.base.eval(wo, wi) + self.diagonal() * FRAC_1_PI
    }
    fn ambient_albedo(&self) -> Vec3 {
        self.base.ambient_albedo() + self.diagonal()
    }
    fn has_specular(&self) -> bool {
        self.base.has_specular()
    }
    /// The cosine lobe with chance `cosine_share`, else the base's sampler; the weight is the
    /// whole channel-preserving `f·cosθ` over the mixture's density.
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        if wo.z <= 0.0 {
            return None;
        }
        let q = self.cosine_share;
        let wi = if u.0 < q {
            sample_cosine((u.0 / q, u.1))
        } else {
            self.base.sample(wo, ((u.0 - q) / (1.0 - q), u.1))?.0
        };
        let pdf = self.pdf(wo, wi);
        if wi.z <= 0.0 || pdf <= 0.0 {
            return None;
        }
        Some((wi, self.eval(wo, wi) * (wi.z / pdf)))
    }
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let q = self.cosine_share;
        let base = if q < 1.0 { self.base.pdf(wo, wi) } else { 0.0 };
        q * wi.z.max(0.0) * FRAC_1_PI + (1.0 - q) * base
    }
    fn lobe_width(&self) -> LobeWidth {
        self.base.lobe_width()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{Lambert, Phong};

    fn patch() -> Fluorescent {
        let base = Material::Phong(Phong {
            diffuse: Vec3::new(0.5, 0.4, 0.1),
            specular: Vec3::splat(0.04),
            exponent: 40.0,
        });
        Fluorescent::new(base, BLACK_LIGHT)
    }

    /// The mixture sampler is unbiased for every shift: the mean of `f·cosθ/pdf` over many
    /// samples equals ∫ f cosθ dω by quadrature. For shifts 1, 2 that is the crossing albedo
    /// (Lambertian); for shift 0 the base's directional albedo plus diag(M), by midpoint
    /// quadrature of the base over the hemisphere. Tolerance: 4 standard errors of the mean
    /// (measured from the samples) plus the quadrature's 2e-3.
    #[test]
    fn sampler_is_unbiased_for_every_shift() {
        let m = patch();
        let wo = Vec3::new(0.3, 0.1, 0.95).normalize();
        let n = 400_000;
        let mut sum = [Vec3::ZERO; 3];
        let mut square = [Vec3::ZERO; 3];
        for k in 0..n {
            let u = (
                (k as f32 + 0.5) / n as f32,
                ((k as u64 * 2654435761) % n as u64) as f32 / n as f32,
            );
            if let Some((_, w)) = m.sample_map(wo, u) {
                for s in 0..3 {
                    sum[s] += w.shifts[s];
                    square[s] += w.shifts[s] * w.shifts[s];
                }
            }
        }
        let steps = 400;
        let mut quadrature = Vec3::ZERO;
        for i in 0..steps {
            for j in 0..4 * steps {
                let theta = (i as f32 + 0.5) / steps as f32 * std::f32::consts::FRAC_PI_2;
                let phi = (j as f32 + 0.5) / (4 * steps) as f32 * std::f32::consts::TAU;
                let wi = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                let d_omega = theta.sin()
                    * (std::f32::consts::FRAC_PI_2 / steps as f32)
                    * (std::f32::consts::TAU / (4 * steps) as f32);
                quadrature += m.eval(wo, wi) * wi.z * d_omega;
            }
        }
        let expected = [quadrature, m.crossing(1), m.crossing(2)];
        for s in 0..3 {
            let mean = sum[s] / n as f32;
            let sd = (square[s] / n as f32 - mean * mean).max(Vec3::ZERO);
            let bound = (sd / n as f32).powf(0.5) * 4.0 + Vec3::splat(2e-3);
            assert!(
                (mean - expected[s]).abs().cmple(bound).all(),
                "shift {s}: {mean} vs {}",
                expected[s]
            );
        }
        // black_light moves blue only: red gets 0.25 of blue (shift 2 at red), green 0.6
        // (shift 1 at green).
        assert_eq!(m.crossing(1), Vec3::new(0.0, 0.6, 0.0));
        assert_eq!(m.crossing(2), Vec3::new(0.25, 0.0, 0.0));
    }

    #[test]
    fn a_diagonal_matrix_is_diffuse_reflection() {
        let m = Fluorescent::new(
            Material::Lambert(Lambert {
                albedo: Vec3::splat(0.2),
            }),
            [[0.3, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.0]],
        );
        assert!(!m.crosses());
        assert_eq!(m.ambient_albedo(), Vec3::new(0.5, 0.3, 0.2));
        let (wo, wi) = (Vec3::Z, Vec3::new(0.6, 0.0, 0.8));
        let f = m.eval(wo, wi) * std::f32::consts::PI;
        assert!((f - Vec3::new(0.5, 0.3, 0.2)).abs().max_element() < 1e-6);
    }
}
