//! Torrance–Sparrow microfacet reflection (Torrance & Sparrow 1967, "Theory for off-specular
//! reflection from roughened surfaces"; Cook & Torrance 1982; Walter et al. 2007 for GGX), with
//! an optional Lambertian base under a dielectric coat:
//!
//! `f(wo, wi) = ks · D(h)·G(wo, wi)·F(wo·h) / (4 cosθo cosθi)  +  kd/π · (1 − F(cosθi))(1 − F(cosθo))`,
//!
//! `h = (wo + wi)/|wo + wi|`. Parameters (named as Mitsuba 3's `roughconductor`,
//! `roughdielectric` and `roughplastic` name them where they mean the same):
//! - `distribution`: `"beckmann"` (default) or `"ggx"`; `alpha` ≥ 1e-6 (default 0.1; Mitsuba's
//!   `alpha`, the RMS slope for Beckmann). Below 1e-6 the peak 1/(πα²) nears f32's range: use a
//!   mirror.
//! - `masking`: `"smith"` (default; `G1(wo)·G1(wi)` of the distribution, see `microfacet.rs`) or
//!   `"v_groove"` (Torrance–Sparrow's V-cavities; not derived for D, so not energy-bounded in
//!   theory; it is ≤ 1 in `tests/materials.rs`' furnace cases).
//! - Fresnel `F`, exactly one of: a conductor `eta` + `k` (RGB, complex index η + ik, exact
//!   unpolarised Fresnel, as Mitsuba's `roughconductor`), or a dielectric `ior` (scalar > 0,
//!   exact unpolarised Fresnel; Mitsuba's `int_ior` with `ext_ior = 1`).
//! - `specular_reflectance` ks (RGB ≥ 0, default [1, 1, 1]) scales the microfacet term, as in Mitsuba.
//! - `diffuse_reflectance` kd (RGB in [0, 1], only with `ior`): a Lambertian base under the
//!   coat, weighted by the *smooth* dielectric transmittances `(1 − F(cosθi))(1 − F(cosθo))` at
//!   the macro-surface angles. This keeps the model reciprocal and its albedo ≤ 1: at most
//!   `F(θo) + kd (1 − F(θo))(1 − F̄)` for a smooth coat, where `F̄ = 2∫F(c)c dc` (0.092 for
//!   η = 1.5). Mitsuba's `roughplastic` (default `nonlinear = false`) instead uses
//!   `kd/π · t(θi) t(θo) / (η² (1 − F̄_int))` with `t` the *rough* transmittance
//!   (1 − the microfacet albedo, tabulated per α) and `F̄_int` the internal diffuse reflectance;
//!   since `η²(1 − F̄_int) = 1 − F̄`, its base is brighter than ours by `1/(1 − F̄)` (×1.10 at
//!   η = 1.5) and its angular falloff follows the rough, not the smooth, transmittance. We keep
//!   the plain product: with smooth transmittances the extra factor can push the albedo of a
//!   rough coat over 1.
//!
//! `ambient_albedo` (what the ambient term `i = aλ` multiplies) is the base's albedo seen at
//! normal incidence, `kd (1 − F(1))(1 − F̄)`; zero without a base. Sampling picks the microfacet
//! lobe with probability `lum(ks)·F(cosθo) / (lum(ks)·F(cosθo) + lum(kd)(1 − F(cosθo)))` (1 for
//! a conductor), draws `h ∝ D(h) cosθh` and reflects `wo` about it (pdf `D cosθh/(4 wo·h)`);
//! otherwise a cosine direction. Reflections below the surface are dropped, so the pdf integrates
//! to ≤ 1 over the upper hemisphere. Values are computed in f64 and returned in f32, capped at
//! f32::MAX (reached only far beyond α = 1e-6 at cosθ = 1e-7).

use super::fresnel::{dielectric, dielectric_average, Fresnel};
use super::microfacet::{sample_lobe_or_cosine, Distribution, Masking};
use super::{luminance, Brdf, LobeWidth};
use glam::{DVec3, Vec3};
use std::f64::consts::FRAC_1_PI;

/// The parameters of a [`TorranceSparrow`] surface, as written in a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorranceSparrowParams {
    pub distribution: Distribution,
    pub alpha: f32,
    pub masking: Masking,
    pub fresnel: Fresnel,
    pub specular_reflectance: Vec3,
    /// The Lambertian base (zero for none); only meaningful with a dielectric `fresnel`.
    pub diffuse_reflectance: Vec3,
}

/// A microfacet surface; built by [`TorranceSparrow::new`], which precomputes the base's albedo.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorranceSparrow {
    pub params: TorranceSparrowParams,
    ambient: Vec3,
    /// `(1 − F(1))(1 − F̄)` of a dielectric coat (0 for a conductor): the base's share.
    transmitted: f32,
}

/// The smallest `alpha` accepted.
pub const MIN_ALPHA: f32 = 1e-6;

impl TorranceSparrow {
    /// # Panics
    /// If `alpha` is below [`MIN_ALPHA`] or not finite, or a base is given with a conductor
    /// (the scene loader reports both as errors first).
    pub fn new(params: TorranceSparrowParams) -> Self {
        assert!(params.alpha >= MIN_ALPHA && params.alpha.is_finite());
        let transmitted = match params.fresnel {
            Fresnel::Dielectric { ior } => {
                let ior = ior as f64;
                ((1.0 - dielectric(1.0, ior)) * (1.0 - dielectric_average(ior))) as f32
            }
            Fresnel::Conductor { .. } => {
                assert!(
                    params.diffuse_reflectance == Vec3::ZERO,
                    "a conductor has no base"
                );
                0.0
            }
        };
        TorranceSparrow {
            params,
            ambient: params.diffuse_reflectance * transmitted,
            transmitted,
        }
    }

    /// The same surface with the diffuse base `kd` (a dielectric coat's base; a texel's
    /// colour), without recomputing the coat's average reflectance: the same value as
    /// [`TorranceSparrow::new`] with that base.
    pub fn with_diffuse(&self, kd: Vec3) -> TorranceSparrow {
        let mut params = self.params;
        params.diffuse_reflectance = kd;
        TorranceSparrow {
            params,
            ambient: kd * self.transmitted,
            transmitted: self.transmitted,
        }
    }

    /// The smooth dielectric reflectance at the macro-surface cosine (0 for a conductor: no base).
    #[inline]
    fn coat(&self, cos: f64) -> f64 {
        match self.params.fresnel {
            Fresnel::Dielectric { ior } => dielectric(cos, ior as f64),
            Fresnel::Conductor { .. } => 0.0,
        }
    }

    /// The probability of sampling the microfacet lobe rather than the cosine, for `wo`.
    fn specular_probability(&self, wo_z: f64) -> f64 {
        let kd = luminance(self.params.diffuse_reflectance) as f64;
        if kd <= 0.0 {
            return 1.0;
        }
        let f = self.coat(wo_z);
        let s = luminance(self.params.specular_reflectance) as f64 * f;
        let d = kd * (1.0 - f);
        if s + d > 0.0 {
            s / (s + d)
        } else {
            1.0
        }
    }

    /// `f` in f64: the half vector from `wo + wi` (exactly symmetric in the two directions).
    fn eval_f64(&self, wo: DVec3, wi: DVec3) -> DVec3 {
        let p = &self.params;
        let s = wo + wi;
        let length = s.length();
        if length <= 0.0 {
            return DVec3::ZERO;
        }
        let (h, wo_dot_h) = (s / length, 0.5 * length);
        let alpha = p.alpha as f64;
        let d = p.distribution.d(alpha, h);
        let mut f = DVec3::ZERO;
        if d > 0.0 {
            let g = p.masking.g(p.distribution, alpha, wo, wi, h, wo_dot_h);
            let scale = d * g / (4.0 * wo.z * wi.z);
            f = p.fresnel.eval(wo_dot_h) * p.specular_reflectance.as_dvec3() * scale;
        }
        if p.diffuse_reflectance != Vec3::ZERO {
            let t = (1.0 - self.coat(wo.z)) * (1.0 - self.coat(wi.z));
            f += p.diffuse_reflectance.as_dvec3() * (FRAC_1_PI * t);
        }
        f
    }

    fn pdf_f64(&self, wo: DVec3, wi: DVec3) -> f64 {
        let s = wo + wi;
        let length = s.length();
        let p = self.specular_probability(wo.z);
        let lobe = if length > 0.0 {
            let h = s / length;
            self.params.distribution.d(self.params.alpha as f64, h) * h.z / (2.0 * length)
        } else {
            0.0
        };
        p * lobe + (1.0 - p) * wi.z * FRAC_1_PI
    }
}

/// f64 → f32, capped at f32::MAX so that an extreme peak stays finite.
#[inline]
fn to_f32(v: f64) -> f32 {
    v.min(f32::MAX as f64) as f32
}

impl Brdf for TorranceSparrow {
    #[inline]
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        let f = self.eval_f64(wo.as_dvec3(), wi.as_dvec3());
        Vec3::new(to_f32(f.x), to_f32(f.y), to_f32(f.z))
    }
    fn ambient_albedo(&self) -> Vec3 {
        self.ambient
    }
    fn has_specular(&self) -> bool {
        true
    }
    /// Walter et al. 2007: a Beckmann α matches a half-vector exponent 2/α² − 2, then /4 as for
    /// Blinn–Phong.
    fn lobe_width(&self) -> LobeWidth {
        let alpha = self.params.alpha as f64;
        LobeWidth::PhongEquivalent {
            exponent: (2.0 / (alpha * alpha) - 2.0).max(0.0) / 4.0,
            what: format!("a microfacet lobe of alpha {alpha} (≈ phong (2/α² − 2)/4)"),
        }
    }
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        if wo.z <= 0.0 {
            return None;
        }
        let wo64 = wo.as_dvec3();
        let p = self.specular_probability(wo64.z);
        let alpha = self.params.alpha as f64;
        let wi = sample_lobe_or_cosine(self.params.distribution, alpha, p, wo64, u)?;
        let (wi64, pdf) = (wi.as_dvec3(), self.pdf_f64(wo64, wi.as_dvec3()));
        if pdf.is_nan() || pdf <= 0.0 {
            return None;
        }
        let weight = self.eval_f64(wo64, wi64) * (wi64.z / pdf);
        Some((
            wi,
            Vec3::new(to_f32(weight.x), to_f32(weight.y), to_f32(weight.z)),
        ))
    }
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        to_f32(self.pdf_f64(wo.as_dvec3(), wi.as_dvec3()))
    }
}
