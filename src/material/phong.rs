//! Normalised Phong (Phong 1975; normalisation of Lewis 1994): a Lambertian base plus a lobe
//! around the mirror direction,
//!
//! `f(wo, wi) = kd/π + ks · (n + 2)/(2π) · max(0, cos α)ⁿ`, with `cos α = r(wi) · wo`,
//!
//! where `r(wi)` is `wi` mirrored about the normal. The expression is symmetric in `wo` and
//! `wi` (Helmholtz reciprocity). Parameters: `diffuse` kd and `specular` ks (RGB, ≥ 0; kd + ks ≤ 1
//! keeps the albedo ≤ 1), `exponent` n ≥ 0 (large n approaches a mirror; 1e6 stays finite since
//! `cos α ≤ 1`). The specular colour is that of the source ("good model for plastic").

use super::Brdf;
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
}
