//! Normalised Phong (Phong 1975; normalisation of Lewis 1994): a Lambertian base plus a lobe
//! around the mirror direction,
//!
//! `f(wo, wi) = kd/π + ks · (n + 2)/(2π) · max(0, cos α)ⁿ`, with `cos α = r(wi) · wo`,
//!
//! where `r(wi)` is `wi` mirrored about the normal. The expression is symmetric in `wo` and
//! `wi` (Helmholtz reciprocity). Parameters: `diffuse` kd and `specular` ks (RGB, ≥ 0; kd + ks ≤ 1
//! keeps the albedo ≤ 1), `exponent` n ≥ 0 (large n approaches a mirror; 1e6 stays finite since
//! `cos α ≤ 1`). The specular colour is that of the source ("good model for plastic").
//!
//! The diffuse base and the cosine/lobe mixture sampling are shared with Blinn–Phong
//! (`diffuse_lobe.rs`); this file holds the lobe, its sampler and its density.

use super::diffuse_lobe::{self, DiffusePlusLobe};
use super::{sample_power_cosine, Brdf, Frame, LobeWidth};
use glam::Vec3;
use std::f32::consts::PI;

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

impl DiffusePlusLobe for Phong {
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
    /// The lobe `cos α = u^(1/(n+1))` about the mirror direction.
    #[inline]
    fn sample_lobe(&self, wo: Vec3, u: (f32, f32)) -> Option<Vec3> {
        let mirror = Vec3::new(-wo.x, -wo.y, wo.z);
        Some(Frame::from_normal(mirror).world_from_local(sample_power_cosine(self.exponent, u)))
    }
    /// The density of the lobe sampler: `(n + 1)/(2π) · cosⁿα` about the mirror direction.
    #[inline]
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
        diffuse_lobe::eval(self, wo, wi)
    }
    fn ambient_albedo(&self) -> Vec3 {
        diffuse_lobe::ambient_albedo(self)
    }
    fn has_specular(&self) -> bool {
        diffuse_lobe::has_specular(self)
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
        diffuse_lobe::sample(self, wo, u)
    }
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        diffuse_lobe::pdf(self, wo, wi)
    }
}
