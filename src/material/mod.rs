//! Reflectance models. A closed set: [`Material`] is an enum of values, and every model also
//! implements the small [`Brdf`] trait so that tests can be written once for all of them.
//!
//! Convention for every model: directions are in the local shading frame (z = shading normal),
//! both pointing away from the surface, and `eval` returns the BRDF value **without** the cosine
//! of the incident angle; the estimator multiplies by `cos θi`.

mod frame;
mod lambert;
mod mirror;
mod phong;

pub use frame::Frame;
pub use lambert::Lambert;
pub use mirror::Mirror;
pub use phong::Phong;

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
}

/// A cosine-distributed direction about +z (Malley's method): pdf = cosθ/π.
#[inline]
pub fn sample_cosine(u: (f32, f32)) -> Vec3 {
    let r = u.0.sqrt();
    let phi = 2.0 * std::f32::consts::PI * u.1;
    Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u.0).max(0.0).sqrt())
}

/// A named material of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedMaterial {
    pub name: String,
    pub model: Material,
}

/// Every reflectance model the engine knows.
#[derive(Clone, Debug, PartialEq)]
pub enum Material {
    Lambert(Lambert),
    Phong(Phong),
    Mirror(Mirror),
}

impl Material {
    /// The lowercase type name used in scene files.
    pub fn type_name(&self) -> &'static str {
        match self {
            Material::Lambert(_) => "lambert",
            Material::Phong(_) => "phong",
            Material::Mirror(_) => "mirror",
        }
    }
}

impl Brdf for Material {
    #[inline]
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        match self {
            Material::Lambert(m) => m.eval(wo, wi),
            Material::Phong(m) => m.eval(wo, wi),
            Material::Mirror(m) => m.eval(wo, wi),
        }
    }
    fn ambient_albedo(&self) -> Vec3 {
        match self {
            Material::Lambert(m) => m.ambient_albedo(),
            Material::Phong(m) => m.ambient_albedo(),
            Material::Mirror(m) => m.ambient_albedo(),
        }
    }
    fn has_specular(&self) -> bool {
        match self {
            Material::Lambert(m) => m.has_specular(),
            Material::Phong(m) => m.has_specular(),
            Material::Mirror(m) => m.has_specular(),
        }
    }
    #[inline]
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        match self {
            Material::Lambert(m) => m.sample(wo, u),
            Material::Phong(m) => m.sample(wo, u),
            Material::Mirror(m) => m.sample(wo, u),
        }
    }
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Material::Lambert(m) => m.pdf(wo, wi),
            Material::Phong(m) => m.pdf(wo, wi),
            Material::Mirror(m) => m.pdf(wo, wi),
        }
    }
}
