//! What Phong and Blinn–Phong share: a Lambertian base plus a normalised specular lobe,
//!
//! `f(wo, wi) = kd/π + ks · lobe(wo, wi)`,
//!
//! sampled by a mixture of cosine sampling and the lobe's own sampler, the lobe picked with
//! probability `p` = the share of ks in the luminance of kd + ks, the weight `f·cosθi / pdf` using
//! the mixture's pdf `p · pdf_lobe + (1 − p) · cosθi/π`. Each model keeps only its lobe, the
//! lobe's sampler and the lobe's density ([`DiffusePlusLobe`]); the functions here do the rest,
//! in the same floating-point order as when each model spelled them out.

use super::{luminance, sample_cosine};
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

/// The part of a "kd/π plus ks · lobe" model that differs between models.
pub(super) trait DiffusePlusLobe {
    /// kd, the colour of the Lambertian base.
    fn diffuse(&self) -> Vec3;
    /// ks, the colour of the lobe.
    fn specular(&self) -> Vec3;
    /// The scalar lobe for local directions (the horizon test is [`eval`]'s).
    fn lobe_value(&self, wo: Vec3, wi: Vec3) -> f32;
    /// A direction drawn by the lobe's sampler from `u` (already rescaled to the unit square),
    /// or `None` where the draw is not a sample of the lobe.
    fn sample_lobe(&self, wo: Vec3, u: (f32, f32)) -> Option<Vec3>;
    /// The density of [`DiffusePlusLobe::sample_lobe`] in `wi`.
    fn lobe_pdf(&self, wo: Vec3, wi: Vec3) -> f32;
}

/// `kd/π + ks · lobe(wo, wi)`; zero when either direction is below the surface.
#[inline]
pub(super) fn eval(m: &impl DiffusePlusLobe, wo: Vec3, wi: Vec3) -> Vec3 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return Vec3::ZERO;
    }
    m.diffuse() * FRAC_1_PI + m.specular() * m.lobe_value(wo, wi)
}

/// The ambient albedo: the diffuse colour kd.
pub(super) fn ambient_albedo(m: &impl DiffusePlusLobe) -> Vec3 {
    m.diffuse()
}

/// Whether the lobe reflects anything (ks ≠ 0).
pub(super) fn has_specular(m: &impl DiffusePlusLobe) -> bool {
    m.specular() != Vec3::ZERO
}

/// The probability of sampling the lobe rather than the cosine: the lobe's share of the
/// luminance of kd + ks.
#[inline]
fn specular_probability(m: &impl DiffusePlusLobe) -> f32 {
    let (d, s) = (luminance(m.diffuse()), luminance(m.specular()));
    if s > 0.0 {
        s / (d + s)
    } else {
        0.0
    }
}

/// Samples the mixture: the lobe with probability `p` (from `(u.0/p, u.1)`), else the cosine
/// (from `((u.0 − p)/(1 − p), u.1)`); `(wi, f·cosθi / pdf)` with the mixture's pdf.
#[inline]
pub(super) fn sample(m: &impl DiffusePlusLobe, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
    if wo.z <= 0.0 {
        return None;
    }
    let p = specular_probability(m);
    let wi = if u.0 < p {
        m.sample_lobe(wo, (u.0 / p, u.1))?
    } else {
        sample_cosine(((u.0 - p) / (1.0 - p), u.1))
    };
    if wi.z <= 0.0 {
        return None;
    }
    let pdf = pdf(m, wo, wi);
    (pdf > 0.0).then(|| (wi, eval(m, wo, wi) * (wi.z / pdf)))
}

/// The mixture's density `p · pdf_lobe + (1 − p) · cosθi/π`; zero for `wi` below the surface.
#[inline]
pub(super) fn pdf(m: &impl DiffusePlusLobe, wo: Vec3, wi: Vec3) -> f32 {
    if wi.z <= 0.0 {
        return 0.0;
    }
    let p = specular_probability(m);
    p * m.lobe_pdf(wo, wi) + (1.0 - p) * wi.z * FRAC_1_PI
}
