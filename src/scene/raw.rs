//! The serde mirror of the scene TOML: every field as written, with its span for error messages.
//! Nothing here is validated; `load.rs` turns it into a [`super::Scene`].

use serde::Deserialize;
use toml::Spanned;

pub type S<T> = Spanned<T>;

/// Exactly three numbers (`[x, y, z]`, `[r, g, b]`): a longer or shorter array is an error.
/// (serde's `[f64; 3]` stops after three elements and drops the rest without a word.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3Raw(pub [f64; 3]);

impl<'de> Deserialize<'de> for Vec3Raw {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let values = Vec::<f64>::deserialize(deserializer)?;
        <[f64; 3]>::try_from(values).map(Vec3Raw).map_err(|values| {
            serde::de::Error::invalid_length(values.len(), &"an array of length 3")
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    pub render: Option<S<RawRender>>,
    pub camera: Option<S<RawCamera>>,
    #[serde(default)]
    pub material: Vec<S<RawMaterial>>,
    #[serde(default)]
    pub shape: Vec<S<RawShape>>,
    #[serde(default)]
    pub light: Vec<S<RawLight>>,
    pub ambient: Option<S<RawAmbient>>,
    pub environment: Option<S<RawEnvironment>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRender {
    pub width: Option<S<i64>>,
    pub height: Option<S<i64>>,
    pub spp: Option<S<i64>>,
    pub sh_order: Option<S<toml::Value>>,
    pub max_bounces: Option<S<i64>>,
    pub seed: Option<S<i64>>,
    pub sampler: Option<S<String>>,
    pub view_rays: Option<S<toml::Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCamera {
    pub position: Option<S<Vec3Raw>>,
    pub look_at: Option<S<Vec3Raw>>,
    pub up: Option<S<Vec3Raw>>,
    pub fov_y: Option<S<f64>>,
}

/// One struct for every material type: which keys a type accepts is checked in `material.rs`,
/// because serde's internally tagged enums lose the spans that errors need.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    pub name: Option<S<String>>,
    #[serde(rename = "type")]
    pub kind: Option<S<String>>,
    pub albedo: Option<S<Vec3Raw>>,
    pub diffuse: Option<S<Vec3Raw>>,
    pub specular: Option<S<Vec3Raw>>,
    pub exponent: Option<S<f64>>,
    // torrance_sparrow
    pub distribution: Option<S<String>>,
    pub alpha: Option<S<f64>>,
    pub masking: Option<S<String>>,
    pub eta: Option<S<Vec3Raw>>,
    pub k: Option<S<Vec3Raw>>,
    pub ior: Option<S<f64>>,
    pub specular_reflectance: Option<S<Vec3Raw>>,
    pub diffuse_reflectance: Option<S<Vec3Raw>>,
    // measured
    pub file: Option<S<String>>,
    // mirror
    pub reflectance: Option<S<Vec3Raw>>,
    // gltf_pbr
    pub base_color: Option<S<Vec3Raw>>,
    pub metallic: Option<S<f64>>,
    pub roughness: Option<S<f64>>,
    // subsurface
    pub preset: Option<S<String>>,
    pub sigma_s_prime: Option<S<Vec3Raw>>,
    pub sigma_a: Option<S<Vec3Raw>>,
    pub scale: Option<S<f64>>,
    // fluorescent
    pub base: Option<S<String>>,
    pub reradiation: Option<S<Vec<Vec3Raw>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawShape {
    #[serde(rename = "type")]
    pub kind: Option<S<String>>,
    pub material: Option<S<String>>,
    pub center: Option<S<Vec3Raw>>,
    pub radius: Option<S<f64>>,
    pub corner: Option<S<Vec3Raw>>,
    pub u: Option<S<Vec3Raw>>,
    pub v: Option<S<Vec3Raw>>,
    pub file: Option<S<String>>,
    pub shading: Option<S<String>>,
    /// `type = "gltf"`: which of the file's cameras, and how its light units read.
    pub camera: Option<S<String>>,
    pub units: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLight {
    pub name: Option<S<String>>,
    #[serde(rename = "type")]
    pub kind: Option<S<String>>,
    pub position: Option<S<Vec3Raw>>,
    pub direction: Option<S<Vec3Raw>>,
    pub intensity: Option<S<f64>>,
    pub irradiance: Option<S<f64>>,
    pub color: Option<S<Vec3Raw>>,
    pub attenuation: Option<S<Vec3Raw>>,
    pub range: Option<S<f64>>,
    pub inner_cone: Option<S<f64>>,
    pub outer_cone: Option<S<f64>>,
    pub radiance: Option<S<f64>>,
    pub corner: Option<S<Vec3Raw>>,
    pub u: Option<S<Vec3Raw>>,
    pub v: Option<S<Vec3Raw>>,
    pub radius: Option<S<f64>>,
    pub two_sided: Option<S<bool>>,
    pub file: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAmbient {
    pub color: Option<S<Vec3Raw>>,
    pub occlusion: Option<S<bool>>,
    pub occlusion_distance: Option<S<f64>>,
}

/// `[environment]`, in a scene or a lighting file (which keys each accepts is checked on use).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEnvironment {
    pub file: Option<S<String>>,
    pub sh: Option<S<Vec<Vec3Raw>>>,
    #[serde(rename = "type")]
    pub kind: Option<S<String>>,
    pub scale: Option<S<f64>>,
    pub shadows: Option<S<bool>>,
    pub enabled: Option<S<bool>>,
    pub rotation: Option<S<RawRotation>>,
    pub window: Option<S<String>>,
    // The environment basis (scene files only).
    pub basis: Option<S<String>>,
    pub cube_size: Option<S<i64>>,
    pub wavelet_threshold: Option<S<f64>>,
    pub wavelet_kept: Option<S<i64>>,
    pub wavelet_samples: Option<S<i64>>,
    // The procedural sky (`type = "sky"`).
    pub zenith: Option<S<Vec3Raw>>,
    pub horizon: Option<S<Vec3Raw>>,
    pub ground: Option<S<Vec3Raw>>,
    pub sun_direction: Option<S<Vec3Raw>>,
    pub sun_radius: Option<S<f64>>,
    pub sun_radiance: Option<S<Vec3Raw>>,
}

/// `rotation = { axis = [x, y, z], degrees = a }` or `rotation = { yaw = a, pitch = b, roll = c }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRotation {
    pub axis: Option<S<Vec3Raw>>,
    pub degrees: Option<S<f64>>,
    pub yaw: Option<S<f64>>,
    pub pitch: Option<S<f64>>,
    pub roll: Option<S<f64>>,
}
