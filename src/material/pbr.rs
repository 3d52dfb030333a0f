//! glTF's `pbrMetallicRoughness` in the engine's models: Torrance–Sparrow with GGX and Smith
//! masking, α = roughness² (at least [`MIN_ALPHA`]). Metallic 0 is a Lambertian base (the base
//! colour) under a dielectric coat of index 1.5 (F₀ = 0.04); metallic 1 a conductor whose
//! normal-incidence reflectance is the base colour (per channel η = (1 + √F₀)/(1 − √F₀), k = 0,
//! so that ((η − 1)/(η + 1))² = F₀; F₀ is capped at 0.999). A metallic value between them takes
//! the nearer one (blends are not modelled; the importer says so).

use super::fresnel::Fresnel;
use super::microfacet::{Distribution, Masking};
use super::texture::Texture;
use super::torrance_sparrow::{TorranceSparrow, TorranceSparrowParams, MIN_ALPHA};
use super::Material;
use glam::{Vec2, Vec3};
use std::sync::Arc;

/// The model of base colour `base` (RGB in [0, 1]), `metallic` and `roughness` (in [0, 1]).
pub fn metallic_roughness(base: Vec3, metallic: f32, roughness: f32) -> TorranceSparrow {
    let base = base.clamp(Vec3::ZERO, Vec3::ONE);
    let alpha = roughness.clamp(0.0, 1.0).powi(2).max(MIN_ALPHA);
    let (fresnel, diffuse_reflectance) = if metallic >= 0.5 {
        (conductor(base), Vec3::ZERO)
    } else {
        (Fresnel::Dielectric { ior: 1.5 }, base)
    };
    TorranceSparrow::new(TorranceSparrowParams {
        distribution: Distribution::Ggx,
        alpha,
        masking: Masking::Smith,
        fresnel,
        specular_reflectance: Vec3::ONE,
        diffuse_reflectance,
    })
}

/// The k = 0 conductor whose normal-incidence reflectance is `f0`.
fn conductor(f0: Vec3) -> Fresnel {
    let eta = f0.min(Vec3::splat(0.999)).to_array().map(|f| {
        let s = f.sqrt();
        (1.0 + s) / (1.0 - s)
    });
    Fresnel::Conductor {
        eta: Vec3::from_array(eta),
        k: Vec3::ZERO,
    }
}

/// A base-colour texture: the model at a point is that of `factor × texture(uv)` (glTF's
/// `baseColorFactor` times `baseColorTexture`).
#[derive(Clone, Debug, PartialEq)]
pub struct BaseColorMap {
    pub texture: Arc<Texture>,
    pub factor: Vec3,
    pub metallic: f32,
    /// The model at base colour 1 (its coat's averages computed once).
    template: TorranceSparrow,
}

impl BaseColorMap {
    pub fn new(texture: Arc<Texture>, factor: Vec3, metallic: f32, roughness: f32) -> Self {
        BaseColorMap {
            texture,
            factor,
            metallic,
            template: metallic_roughness(Vec3::ONE, metallic, roughness),
        }
    }

    /// The model at texture coordinates `uv`: exactly [`metallic_roughness`] of the texel's
    /// base colour.
    pub fn material(&self, uv: Vec2) -> Material {
        let base = (self.factor * self.texture.sample(uv)).clamp(Vec3::ZERO, Vec3::ONE);
        let model = if self.metallic >= 0.5 {
            let mut params = self.template.params;
            params.fresnel = conductor(base);
            TorranceSparrow::new(params)
        } else {
            self.template.with_diffuse(base)
        };
        Material::TorranceSparrow(model)
    }
}
