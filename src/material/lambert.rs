//! Lambertian reflection: `f = albedo / π`, the same in every direction (the notes' "Surfaces
//! reflect light: Lambertian"; chalk, cloth, matte paint).
//!
//! Parameter: `albedo`, RGB in [0, 1] for energy conservation (values above 1 are accepted but
//! create energy). A white (`albedo = 1`) surface under a uniform environment of radiance `a`
//! has radiance `a`.

use super::{sample_cosine, Brdf};
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lambert {
    pub albedo: Vec3,
}

impl Lambert {
    /// `f` wherever both directions lie above the surface.
    #[inline]
    fn value(&self) -> Vec3 {
        self.albedo * FRAC_1_PI
    }
}

impl Brdf for Lambert {
    #[inline]
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        self.value()
    }
    #[inline]
    fn constant(&self) -> Option<Vec3> {
        Some(self.value())
    }
    fn ambient_albedo(&self) -> Vec3 {
        self.albedo
    }
    fn has_specular(&self) -> bool {
        false
    }
    fn closed_form_sh_transfer(&self) -> bool {
        true
    }
    /// Cosine sampling: `f·cosθ/pdf = albedo` exactly.
    #[inline]
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        let wi = sample_cosine(u);
        (wo.z > 0.0 && wi.z > 0.0).then_some((wi, self.albedo))
    }
    fn pdf(&self, _wo: Vec3, wi: Vec3) -> f32 {
        wi.z.max(0.0) * FRAC_1_PI
    }
}
