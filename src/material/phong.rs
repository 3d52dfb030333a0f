//! Normalised Phong (Phong 1975; normalisation of Lewis 1994): a Lambertian base plus a lobe
//! around the mirror direction,
//!
//! `f(wo, wi) = kd/π + ks · (n + 2)/(2π) · max(0, cos α)ⁿ`, with `cos α = r(wi) · wo`,
//!
//! where `r(wi)` is `wi` mirrored about the normal. The expression is symmetric in `wo` and
//! `wi` (Helmholtz reciprocity). Parameters: `diffuse` kd and `specular` ks (RGB, ≥ 0; kd + ks ≤ 1
//! keeps the albedo ≤ 1), `exponent` n ≥ 0 (large n approaches a mirror; 1e6 stays finite since
//! `cos α ≤ 1`). The specular colour is that of the source ("good model for plastic").

use super::{luminance, sample_cosine, sample_power_cosine, Brdf, Frame, LobeWidth};
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, PI};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phong {
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub exponent: f32,
}

impl Phong {
    /// The scalar lobe `(n + 2)/(2π) · max(0, cos α)ⁿ` for local directions.
    #[inline]
    pub fn lobe(&self, wo: Vec3, wi: Vec3) -> f32 {
        let cos_alpha = -wi.x * wo.x - wi.y * wo.y + wi.z * wo.z;
        if cos_alpha <= 0.0 {
            return 0.0;
        }
        (self.exponent + 2.0) / (2.0 * PI) * cos_alpha.min(1.0).powf(self.exponent)
    }
}

impl Phong {
    /// The probability of sampling the specular lobe rather than the cosine: the lobe's share
    /// of the luminance of kd + ks.
    fn specular_probability(&self) -> f32 {
        let (d, s) = (luminance(self.diffuse), luminance(self.specular));
        if s > 0.0 {
            s / (d + s)
        } else {
            0.0
        }
    }

    /// The density of the lobe sampler: `(n + 1)/(2π) · cosⁿα` about the mirror direction.
    fn lobe_pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let cos_alpha = -wi.x * wo.x - wi.y * wo.y + wi.z * wo.z;
        if cos_alpha <= 0.0 {
            return 0.0;
        }
        (self.exponent + 1.0) / (2.0 * PI) * cos_alpha.min(1.0).powf(self.exponent)
    }
}

impl Brdf for Phong {
    #[inline]
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        self.diffuse * FRAC_1_PI + self.specular * self.lobe(wo, wi)
    }
    fn ambient_albedo(&self) -> Vec3 {
        self.diffuse
    }
    fn has_specular(&self) -> bool {
        self.specular != Vec3::ZERO
    }
    fn lobe_width(&self) -> LobeWidth {
        if !self.has_specular() {
            return LobeWidth::Diffuse;
        }
        LobeWidth::PhongEquivalent {
            exponent: self.exponent as f64,
            what: format!("a phong lobe of exponent {}", self.exponent),
        }
    }
    /// A mixture of cosine sampling and the lobe `cos α = u^(1/(n+1))` about the mirror direction,
    /// chosen by the lobe's share of the luminance of kd + ks; the weight uses the mixture's pdf.
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        if wo.z <= 0.0 {
            return None;
        }
        let p = self.specular_probability();
        let wi = if u.0 < p {
            let mirror = Vec3::new(-wo.x, -wo.y, wo.z);
            Frame::from_normal(mirror)
                .world_from_local(sample_power_cosine(self.exponent, (u.0 / p, u.1)))
        } else {
            sample_cosine(((u.0 - p) / (1.0 - p), u.1))
        };
        if wi.z <= 0.0 {
            return None;
        }
        let pdf = self.pdf(wo, wi);
        (pdf > 0.0).then(|| (wi, self.eval(wo, wi) * (wi.z / pdf)))
    }
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wi.z <= 0.0 {
            return 0.0;
        }
        let p = self.specular_probability();
        p * self.lobe_pdf(wo, wi) + (1.0 - p) * wi.z * FRAC_1_PI
    }
}
