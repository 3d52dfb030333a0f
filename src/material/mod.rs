//! Reflectance models. A closed set: [`Material`] is an enum of values, and every model also
//! implements the small [`Brdf`] trait so that tests can be written once for all of them.
//!
//! Convention for every model: directions are in the local shading frame (z = shading normal),
//! both pointing away from the surface, and `eval` returns the BRDF value **without** the cosine
//! of the incident angle; the estimator multiplies by `cos θi`.
//!
//! The models: [`Lambert`], [`Phong`], [`BlinnPhong`], [`TorranceSparrow`] (microfacets: Beckmann
//! or GGX, Smith or V-groove masking, conductor or dielectric Fresnel, optional diffuse base) and
//! [`Measured`] (MERL tables), and the perfect [`Mirror`] (a delta: paths reflect on, see
//! `render/path.rs`), and [`Subsurface`] (the dipole BSSRDF: the light that enters and leaves
//! elsewhere is the renderer's, see `render/subsurface.rs`), and [`Fluorescent`] (a base material that re-emits light in other
//! channels: a matrix BRDF, see `channels.rs`). Each file opens with its formula, parameters and paper. Phong and Blinn–Phong
//! share their diffuse base and lobe-or-cosine mixture sampling (`diffuse_lobe.rs`).

mod blinn_phong;
mod channels;
mod diffuse_lobe;
pub mod fluorescent;
mod frame;
pub mod fresnel;
mod lambert;
mod measured;
pub mod microfacet;
mod mirror;
mod pbr;
mod phong;
pub mod subsurface;
mod torrance_sparrow;

pub use crate::image::texture::Texture;
pub use blinn_phong::BlinnPhong;
pub use channels::{shift_channels, ChannelMap};
pub use fluorescent::Fluorescent;
pub use frame::Frame;
pub use fresnel::Fresnel;
pub use lambert::Lambert;
pub use measured::{write_merl, Measured, MERL_DIMENSIONS, MERL_FILE_BYTES, MERL_SCALE};
pub use microfacet::{Distribution, Masking};
pub use mirror::Mirror;
pub use pbr::{metallic_roughness, GltfPbr, PbrMaps};
pub use phong::Phong;
pub use subsurface::{Subsurface, SubsurfaceEntry};
pub use torrance_sparrow::{TorranceSparrow, TorranceSparrowParams, MIN_ALPHA};

use crate::geometry::turns::sin_cos_turns;
use glam::Vec3;

/// A bidirectional reflectance distribution function in the local shading frame.
pub trait Brdf {
    /// `f(wo, wi)` per RGB channel, excluding `cos θi`; zero when either direction is below the surface.
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3;
    /// The diffuse albedo: what the notes' ambient term `i = aλ` multiplies (no shadows).
    fn ambient_albedo(&self) -> Vec3;
    /// Whether the model has a view-dependent (specular) lobe.
    fn has_specular(&self) -> bool;
    /// Samples an incident direction for `wo` from the uniform pair `u`: `(wi, f·cosθi / pdf)`,
    /// or `None` where the sample carries nothing (below the surface).
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)>;
    /// The density (per steradian) with which [`Brdf::sample`] picks `wi` for `wo`.
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32;
    /// For a perfect specular reflector (a delta lobe, never shaded), its reflectance: paths
    /// reflect on about the shading normal with this throughput. `None` for every other model.
    fn delta_reflectance(&self) -> Option<Vec3> {
        None
    }
    /// How wide the view-dependent lobe is, for choosing an SH order (`sh_order = "auto"`).
    fn lobe_width(&self) -> LobeWidth {
        LobeWidth::Diffuse
    }
    /// The value `eval` takes for every pair of directions above the surface, if it is one
    /// constant (Lambert's `albedo/π`): shading may then skip the incident direction's local
    /// coordinates. `None` for every model whose value depends on the directions.
    fn constant(&self) -> Option<Vec3> {
        None
    }
    /// Whether an unoccluded surface's SH transfer has the closed form `albedo/π · A_l · Y_lm(n)`
    /// (Ramamoorthi–Hanrahan), which holds for a Lambertian BRDF only.
    fn closed_form_sh_transfer(&self) -> bool {
        false
    }
}

/// The width of a model's view-dependent lobe, as far as SH lighting is concerned.
#[derive(Clone, Debug, PartialEq)]
pub enum LobeWidth {
    /// No lobe that SH must carry: a diffuse model, or a delta that is never shaded (what a
    /// mirror shows of the environment is the exact direction term).
    Diffuse,
    /// As wide as a Phong lobe of this exponent; `what` names the model's own parameter.
    PhongEquivalent { exponent: f64, what: String },
    /// A lobe of unknown width (a measured table) that needs this order, for the reason given.
    Order { order: u32, why: String },
}

/// A cosine-distributed direction about +z (Malley's method): pdf = cosθ/π.
#[inline]
pub fn sample_cosine(u: (f32, f32)) -> Vec3 {
    let r = u.0.sqrt();
    let (sin, cos) = sin_cos_turns(u.1);
    Vec3::new(r * cos, r * sin, (1.0 - u.0).max(0.0).sqrt())
}

/// Rec.709 luminance of a linear RGB colour (the share a mixture sampler gives each lobe).
#[inline]
pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// A direction about +z distributed as `cosⁿθ` (the Phong and Blinn–Phong lobe samplers):
/// `cos θ = u₀^(1/(n+1))`, so pdf = `(n + 1)/(2π)·cosⁿθ`.
#[inline]
pub fn sample_power_cosine(exponent: f32, u: (f32, f32)) -> Vec3 {
    let cos = u.0.powf(1.0 / (exponent + 1.0));
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let (sin_phi, cos_phi) = sin_cos_turns(u.1);
    Vec3::new(sin * cos_phi, sin * sin_phi, cos)
}

/// A named material of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedMaterial {
    pub name: String,
    pub model: Material,
    /// glTF textures (base colour, metallic–roughness), which make the model vary over the
    /// surface.
    pub maps: Option<PbrMaps>,
}

impl NamedMaterial {
    /// A material without a texture.
    pub fn new(name: impl Into<String>, model: Material) -> Self {
        NamedMaterial {
            name: name.into(),
            model,
            maps: None,
        }
    }

    /// The model at a surface point with texture coordinates `uv`: the model itself, or with
    /// textures the model of the texels' values.
    #[inline]
    pub fn at(&self, uv: Option<glam::Vec2>) -> std::borrow::Cow<'_, Material> {
        match (&self.maps, uv) {
            (Some(map), Some(uv)) => std::borrow::Cow::Owned(map.material(uv)),
            _ => std::borrow::Cow::Borrowed(&self.model),
        }
    }
}

/// Every reflectance model the engine knows.
#[derive(Clone, Debug, PartialEq)]
pub enum Material {
    Lambert(Lambert),
    Phong(Phong),
    BlinnPhong(BlinnPhong),
    TorranceSparrow(TorranceSparrow),
    GltfPbr(GltfPbr),
    Measured(Measured),
    Mirror(Mirror),
    Subsurface(Subsurface),
    /// A base material that re-emits light in other channels (fluorescence).
    Fluorescent(Fluorescent),
    /// Where light enters a [`Subsurface`] surface (the renderer's, never in a scene file).
    SubsurfaceEntry(SubsurfaceEntry),
}

/// Applies `$body` to the model inside any [`Material`]: the one place that lists the variants
/// for forwarding.
macro_rules! each_model {
    ($material:expr, $m:ident => $body:expr) => {
        match $material {
            Material::Lambert($m) => $body,
            Material::Phong($m) => $body,
            Material::BlinnPhong($m) => $body,
            Material::TorranceSparrow($m) => $body,
            Material::GltfPbr($m) => $body,
            Material::Measured($m) => $body,
            Material::Mirror($m) => $body,
            Material::Subsurface($m) => $body,
            Material::Fluorescent($m) => $body,
            Material::SubsurfaceEntry($m) => $body,
        }
    };
}

impl Material {
    /// The lowercase type name used in scene files.
    pub fn type_name(&self) -> &'static str {
        match self {
            Material::Lambert(_) => "lambert",
            Material::Phong(_) => "phong",
            Material::BlinnPhong(_) => "blinn_phong",
            Material::TorranceSparrow(_) => "torrance_sparrow",
            Material::GltfPbr(_) => "gltf_pbr",
            Material::Measured(_) => "measured",
            Material::Mirror(_) => "mirror",
            Material::Subsurface(_) => "subsurface",
            Material::Fluorescent(_) => "fluorescent",
            Material::SubsurfaceEntry(_) => "subsurface_entry",
        }
    }
}

impl Brdf for Material {
    #[inline]
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        each_model!(self, m => m.eval(wo, wi))
    }
    fn ambient_albedo(&self) -> Vec3 {
        each_model!(self, m => m.ambient_albedo())
    }
    fn has_specular(&self) -> bool {
        each_model!(self, m => m.has_specular())
    }
    #[inline]
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        each_model!(self, m => m.sample(wo, u))
    }
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        each_model!(self, m => m.pdf(wo, wi))
    }
    fn delta_reflectance(&self) -> Option<Vec3> {
        each_model!(self, m => m.delta_reflectance())
    }
    fn lobe_width(&self) -> LobeWidth {
        each_model!(self, m => m.lobe_width())
    }
    #[inline]
    fn constant(&self) -> Option<Vec3> {
        each_model!(self, m => m.constant())
    }
    fn closed_form_sh_transfer(&self) -> bool {
        each_model!(self, m => m.closed_form_sh_transfer())
    }
}
