//! glTF's `pbrMetallicRoughness`, as the specification's reference model (glTF 2.0, Appendix B,
//! "BRDF Implementation"), `type = "gltf_pbr"` in a scene file:
//!
//! `f = (1 − m)·[(1 − F(0.04))·c/π + F(0.04)·S] + m·F(c)·S`,
//!
//! with base colour `c`, metallic `m`, the GGX specular lobe `S = D(h)·G(wo, wi)/(4 cosθo cosθi)`
//! (α = roughness², at least [`MIN_ALPHA`]; Smith G of GGX) and Schlick's Fresnel
//! `F(f₀) = f₀ + (1 − f₀)(1 − wo·h)⁵` at the half vector. The dielectric part is the
//! specification's `fresnel_mix` (the base under the layer, weighted once by 1 − F at the half
//! vector), the metal part its `conductor_fresnel`, and the two blend linearly by `m`.
//!
//! `ambient_albedo` (what the ambient term multiplies) is the diffuse part seen at normal
//! incidence, `(1 − m)(1 − 0.04)·c`. Sampling picks the specular lobe with probability
//! `lum(F̂)/(lum(F̂) + lum((1 − m)(1 − 0.04)c))`, `F̂ = (1 − m)·0.04 + m·c`, draws `h ∝ D cosθh`
//! and reflects; otherwise a cosine direction. Computed in f64, returned in f32.

use super::microfacet::{sample_lobe_or_cosine, Distribution, Masking};
use super::torrance_sparrow::MIN_ALPHA;
use super::{luminance, Brdf, LobeWidth, Material};
use crate::image::texture::Texture;
use glam::{DVec3, Vec2, Vec3};
use std::f64::consts::FRAC_1_PI;
use std::sync::Arc;

/// glTF's metallic–roughness model (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GltfPbr {
    pub base_color: Vec3,
    pub metallic: f32,
    pub alpha: f32,
}

/// The reflectance of a dielectric at normal incidence in glTF's model (index 1.5).
const DIELECTRIC_F0: f64 = 0.04;

impl GltfPbr {
    /// The model of base colour `base` (RGB, clamped to [0, 1]), `metallic` and `roughness`
    /// (clamped to [0, 1]).
    pub fn new(base: Vec3, metallic: f32, roughness: f32) -> Self {
        GltfPbr {
            base_color: base.clamp(Vec3::ZERO, Vec3::ONE),
            metallic: metallic.clamp(0.0, 1.0),
            alpha: roughness.clamp(0.0, 1.0).powi(2).max(MIN_ALPHA),
        }
    }

    fn diffuse_weight(&self) -> DVec3 {
        self.base_color.as_dvec3() * ((1.0 - self.metallic as f64) * (1.0 - DIELECTRIC_F0))
    }

    fn specular_probability(&self) -> f64 {
        let m = self.metallic as f64;
        let f = (1.0 - m) * DIELECTRIC_F0 + m * luminance(self.base_color) as f64;
        let d = luminance(self.diffuse_weight().as_vec3()) as f64;
        if f + d > 0.0 {
            f / (f + d)
        } else {
            1.0
        }
    }

    fn eval_f64(&self, wo: DVec3, wi: DVec3) -> DVec3 {
        let s = wo + wi;
        let length = s.length();
        if length <= 0.0 {
            return DVec3::ZERO;
        }
        let (h, vh) = (s / length, 0.5 * length);
        let alpha = self.alpha as f64;
        let d = Distribution::Ggx.d(alpha, h);
        let specular = if d > 0.0 {
            d * Masking::Smith.g(Distribution::Ggx, alpha, wo, wi, h, vh) / (4.0 * wo.z * wi.z)
        } else {
            0.0
        };
        let schlick = (1.0 - vh.clamp(0.0, 1.0)).powi(5);
        let (m, c) = (self.metallic as f64, self.base_color.as_dvec3());
        let f_dielectric = DIELECTRIC_F0 + (1.0 - DIELECTRIC_F0) * schlick;
        let f_metal = c + (DVec3::ONE - c) * schlick;
        let dielectric =
            c * ((1.0 - f_dielectric) * FRAC_1_PI) + DVec3::splat(f_dielectric * specular);
        dielectric * (1.0 - m) + f_metal * (specular * m)
    }

    fn pdf_f64(&self, wo: DVec3, wi: DVec3) -> f64 {
        let s = wo + wi;
        let length = s.length();
        let p = self.specular_probability();
        let lobe = if length > 0.0 {
            let h = s / length;
            Distribution::Ggx.d(self.alpha as f64, h) * h.z / (2.0 * length)
        } else {
            0.0
        };
        p * lobe + (1.0 - p) * wi.z * FRAC_1_PI
    }
}

fn to_f32(v: DVec3) -> Vec3 {
    v.min(DVec3::splat(f32::MAX as f64)).as_vec3()
}

impl Brdf for GltfPbr {
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        to_f32(self.eval_f64(wo.as_dvec3(), wi.as_dvec3()))
    }
    fn ambient_albedo(&self) -> Vec3 {
        self.diffuse_weight().as_vec3()
    }
    fn has_specular(&self) -> bool {
        true
    }
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        if wo.z <= 0.0 {
            return None;
        }
        let wo64 = wo.as_dvec3();
        let p = self.specular_probability();
        let wi = sample_lobe_or_cosine(Distribution::Ggx, self.alpha as f64, p, wo64, u)?;
        let wi64 = wi.as_dvec3();
        let pdf = self.pdf_f64(wo64, wi64);
        if pdf.is_nan() || pdf <= 0.0 {
            return None;
        }
        Some((wi, to_f32(self.eval_f64(wo64, wi64) * (wi64.z / pdf))))
    }
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        self.pdf_f64(wo.as_dvec3(), wi.as_dvec3()) as f32
    }
    /// As Torrance–Sparrow's: a GGX α as a Phong exponent (2/α² − 2)/4.
    fn lobe_width(&self) -> LobeWidth {
        let alpha = self.alpha as f64;
        LobeWidth::PhongEquivalent {
            exponent: (2.0 / (alpha * alpha) - 2.0).max(0.0) / 4.0,
            what: format!("a glTF GGX lobe of alpha {alpha} (≈ phong (2/α² − 2)/4)"),
        }
    }
}

/// The model of base colour `base`, `metallic` and `roughness` (glTF's factors).
pub fn metallic_roughness(base: Vec3, metallic: f32, roughness: f32) -> Material {
    Material::GltfPbr(GltfPbr::new(base, metallic, roughness))
}

/// A glTF material's textures: the model at a point is that of `factor × base_colour(uv)`
/// (glTF's `baseColorFactor` times `baseColorTexture`), metallic `metallic × B(uv)` and
/// roughness `roughness × G(uv)` (the `metallicRoughnessTexture`'s blue and green channels,
/// linear).
#[derive(Clone, Debug, PartialEq)]
pub struct PbrMaps {
    pub base_color: Option<Arc<Texture>>,
    pub metallic_roughness: Option<Arc<Texture>>,
    pub factor: Vec3,
    pub metallic: f32,
    pub roughness: f32,
}

impl PbrMaps {
    /// The model at texture coordinates `uv`: [`metallic_roughness`] of the texels' values.
    pub fn material(&self, uv: Vec2) -> Material {
        let base = match &self.base_color {
            Some(t) => self.factor * t.sample(uv),
            None => self.factor,
        };
        let (metallic, roughness) = match &self.metallic_roughness {
            Some(t) => {
                let texel = t.sample(uv);
                (self.metallic * texel.z, self.roughness * texel.y)
            }
            None => (self.metallic, self.roughness),
        };
        metallic_roughness(base, metallic, roughness)
    }
}
