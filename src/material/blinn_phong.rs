//! Normalised Blinn–Phong (Blinn 1977, "Models of light reflection for computer synthesized
//! pictures"; the energy normalisation of Akenine-Möller et al., *Real-Time Rendering*): a
//! Lambertian base plus a lobe around the normal in the half vector,
//!
//! `f(wo, wi) = kd/π + ks · (n + 8)/(8π) · cosⁿθh`, with `h = (wo + wi)/|wo + wi|`, `cosθh = h·n`.
//!
//! Symmetric in `wo` and `wi` by construction (`h` is computed from `wo + wi`, which is exactly
//! `wi + wo` in floating point). Parameters as for `phong`: `diffuse` kd and `specular` ks (RGB,
//! ≥ 0; the (n + 8)/(8π) normalisation is approximate and the lobe reflects up to 7.5% more than
//! it receives, worst near n = 10, so kd + 1.075·ks ≤ 1 keeps the albedo ≤ 1), `exponent`
//! n ≥ 0 (n = 1e6 stays finite since `cosθh ≤ 1`; the peak is (n + 8)/(8π)·ks). The lobe
//! alone reflects, at normal incidence,
//! `(n + 8)·[2/(n+4) − 1/(n+2) − 2^(1−(n+4)/2)/(n+4) + 2^(−(n+2)/2)/(n+2)]` (→ 1 as n → ∞, = 1 at
//! n = 0); `tests/materials.rs` checks it. A Blinn–Phong exponent n is close to a Phong exponent n/4
//! (`cosⁿ(α/2) ≈ exp(−nα²/8)`).
//!
//! Sampling: a mixture of cosine sampling and the half-vector lobe `pdf_h = (n + 1)/(2π)·cosⁿθh`
//! (`cosθh = u^(1/(n+1))`), reflected about `h` and converted by the Jacobian `1/(4 wo·h)`; the
//! lobe is picked with the share of ks in the luminance of kd + ks. Reflected directions below
//! the surface are dropped, so the pdf integrates to ≤ 1 over the upper hemisphere. The diffuse
//! base and the mixture are shared with Phong (`diffuse_lobe.rs`); this file holds the lobe, its
//! sampler and its density.

use super::diffuse_lobe::{self, DiffusePlusLobe};
use super::{sample_power_cosine, Brdf, LobeWidth};
use glam::Vec3;
use std::f32::consts::PI;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlinnPhong {
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub exponent: f32,
}

/// `cosθh` of the half vector of `wo` and `wi` and `wo·h`, both from `s = wo + wi` so that they
/// are exactly symmetric in the two directions; `None` when `s` vanishes (opposite directions).
#[inline]
pub(crate) fn half_vector(wo: Vec3, wi: Vec3) -> Option<(Vec3, f32)> {
    let s = wo + wi;
    let length = s.length();
    (length > 0.0).then(|| (s / length, 0.5 * length))
}

impl BlinnPhong {
    /// The scalar lobe `(n + 8)/(8π) · cosⁿθh` (no horizon test).
    #[inline]
    pub fn lobe(&self, wo: Vec3, wi: Vec3) -> f32 {
        match half_vector(wo, wi) {
            Some((h, _)) if h.z > 0.0 => {
                (self.exponent + 8.0) / (8.0 * PI) * h.z.min(1.0).powf(self.exponent)
            }
            _ => 0.0,
        }
    }
}

impl DiffusePlusLobe for BlinnPhong {
    fn diffuse(&self) -> Vec3 {
        self.diffuse
    }
    fn specular(&self) -> Vec3 {
        self.specular
    }
    #[inline]
    fn lobe_value(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.lobe(wo, wi)
    }
    /// A half vector `cosθh = u^(1/(n+1))`, `wo` reflected about it.
    #[inline]
    fn sample_lobe(&self, wo: Vec3, u: (f32, f32)) -> Option<Vec3> {
        let h = sample_power_cosine(self.exponent, u);
        // A facet facing away from wo would reflect through it: not a sample of the lobe.
        let wo_dot_h = wo.dot(h);
        if wo_dot_h <= 0.0 {
            return None;
        }
        Some(2.0 * wo_dot_h * h - wo)
    }
    /// The density of the lobe sampler in `wi`: `(n + 1)/(2π)·cosⁿθh / (4 wo·h)`.
    #[inline]
    fn lobe_pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match half_vector(wo, wi) {
            Some((h, wo_dot_h)) if h.z > 0.0 => {
                (self.exponent + 1.0) / (2.0 * PI) * h.z.min(1.0).powf(self.exponent)
                    / (4.0 * wo_dot_h)
            }
            _ => 0.0,
        }
    }
}

impl Brdf for BlinnPhong {
    #[inline]
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        diffuse_lobe::eval(self, wo, wi)
    }
    fn ambient_albedo(&self) -> Vec3 {
        diffuse_lobe::ambient_albedo(self)
    }
    fn has_specular(&self) -> bool {
        diffuse_lobe::has_specular(self)
    }
    /// `cosⁿ(α/2) ≈ exp(−nα²/8)`: a Blinn–Phong n is about as wide as a Phong n/4.
    fn lobe_width(&self) -> LobeWidth {
        if !self.has_specular() {
            return LobeWidth::Diffuse;
        }
        LobeWidth::PhongEquivalent {
            exponent: self.exponent as f64 / 4.0,
            what: format!(
                "a blinn_phong lobe of exponent {} (≈ phong n/4)",
                self.exponent
            ),
        }
    }
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        diffuse_lobe::sample(self, wo, u)
    }
    /// The mixture's density; zero also for `wo` below the surface (unlike Phong's).
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 {
            return 0.0;
        }
        diffuse_lobe::pdf(self, wo, wi)
    }
}
