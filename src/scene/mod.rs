//! The input files: scenes (`raw.rs` mirrors the TOML, `load.rs` validates it, with the tables
//! of `material.rs`, `shape.rs`, `light.rs` and `environment.rs`), lighting files
//! (`lighting.rs`) and sweep files (`sweep.rs`), all parsed with the same spanned raw types and
//! value checks (`check.rs`), so every invalid input is an [`Error::Config`](crate::Error::Config)
//! naming file, line and key. `rig.rs` turns a scene's lights into its default [`Rig`](crate::Rig).

mod check;
mod environment;
mod gltf_import;
mod light;
mod lighting;
mod load;
mod material;
mod raw;
mod rig;
mod shape;
mod source;
mod sweep;

pub use gltf_import::{import as import_gltf, GltfScene, Units, LUMENS_PER_WATT, READ_EXTENSIONS};
pub use lighting::{sh_lighting_toml, Lighting, MapCache};
pub use rig::lobe_order;
pub use source::Source;
pub use sweep::SweepFile;

use crate::geometry::{Camera, Shape};
use crate::light::{Ambient, Environment, Light};
use crate::material::NamedMaterial;
use std::path::{Path, PathBuf};

/// How the sub-pixel positions of a pixel's samples are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PixelSampler {
    /// Owen-scrambled Sobol points (Burley 2020), one independent sequence per pixel. Default.
    Sobol,
    /// Independent uniform random points (for convergence comparisons).
    Random,
    /// Every sample at the pixel centre (x + 0.5, y + 0.5): for closed-form tests.
    Center,
}

/// `[render] sh_order`: the highest SH band rendered for the environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShOrder {
    Fixed(u32),
    /// Chosen from the materials by the plan (which says why).
    Auto,
}

/// `[render] view_rays`: how many camera rays per sample resolve what the camera sees
/// directly (the emitting side of area lights and the environment, also through mirrors).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewRays {
    /// A power of two, 1 … [`MAX_VIEW_RAYS`]; 1 lets the shaded camera ray see them itself.
    Fixed(u32),
    /// [`AUTO_VIEW_RAYS`] where the scene has an area light and direct lighting only
    /// (`max_bounces = 1`), else 1: with interreflection the paths' own noise outweighs the
    /// emitters' edges (measured on the Cornell box: docs/performance.md, "View rays").
    Auto,
}

/// The most view rays per sample accepted.
pub const MAX_VIEW_RAYS: u32 = 64;

/// The view rays per sample `auto` gives a scene with area lights: measured on the area-light
/// scene of the render benchmark (docs/performance.md, "View rays").
pub const AUTO_VIEW_RAYS: u32 = 4;

/// The highest SH order accepted (the evaluation stays accurate well beyond it).
pub const MAX_SH_ORDER: u32 = 30;

/// The `[render]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub sh_order: ShOrder,
    pub max_bounces: u32,
    pub seed: u64,
    pub sampler: PixelSampler,
    pub view_rays: ViewRays,
}

impl RenderSettings {
    /// The view rays per sample for a scene that has area lights (`area_lights`) or not:
    /// `view_rays`, resolved, and lowered where spp · n would pass the [`MAX_SPP`] points a
    /// pixel's sequence holds (to the largest power of two that fits, so that 1/n stays exact).
    pub fn view_rays(&self, area_lights: bool) -> u32 {
        let n = match self.view_rays {
            ViewRays::Fixed(n) => n,
            ViewRays::Auto if area_lights && self.max_bounces == 1 => AUTO_VIEW_RAYS,
            ViewRays::Auto => 1,
        };
        let room = (MAX_SPP / self.spp.max(1)).max(1);
        // The largest power of two ≤ room, so that 1/n stays exact.
        n.min(1 << room.ilog2())
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 256,
            height: 256,
            spp: 64,
            sh_order: ShOrder::Fixed(2),
            max_bounces: 1,
            seed: 0,
            sampler: PixelSampler::Sobol,
            view_rays: ViewRays::Auto,
        }
    }
}

/// The largest `max_bounces` accepted (each bounce past the first multiplies the render's cost).
pub const MAX_BOUNCES: u32 = 16;

/// The largest `spp` the Sobol sampler supports (2¹⁶ points per sequence).
pub const MAX_SPP: u32 = 1 << 16;

/// Checks a samples-per-pixel count given outside a scene file (an option, an API call):
/// `1 ≤ spp ≤ MAX_SPP`, the range `[render] spp` has.
pub fn check_spp(spp: u32) -> std::result::Result<u32, String> {
    if (1..=MAX_SPP).contains(&spp) {
        Ok(spp)
    } else {
        Err(format!("must be between 1 and {MAX_SPP}, not {spp}"))
    }
}

/// Checks a view-ray count given outside a scene file (an option): a power of two
/// 1 … [`MAX_VIEW_RAYS`], as `[render] view_rays`.
pub fn check_view_rays(n: u32) -> std::result::Result<u32, String> {
    if n.is_power_of_two() && n <= MAX_VIEW_RAYS {
        Ok(n)
    } else {
        Err(format!(
            "must be a power of two 1 … {MAX_VIEW_RAYS}, not {n}"
        ))
    }
}

/// Checks an SH order given outside a scene file: at most [`MAX_SH_ORDER`], as `[render] sh_order`.
pub fn check_sh_order(order: u32) -> std::result::Result<u32, String> {
    if order <= MAX_SH_ORDER {
        Ok(order)
    } else {
        Err(format!("must be at most {MAX_SH_ORDER}, not {order}"))
    }
}

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Where the scene came from, for messages (`<demo>` for the built-in one).
    pub name: String,
    pub render: RenderSettings,
    pub camera: Camera,
    pub materials: Vec<NamedMaterial>,
    pub shapes: Vec<Shape>,
    pub lights: Vec<Light>,
    pub ambient: Option<Ambient>,
    pub environment: Option<Environment>,
    /// What was imported from glTF files and how (`relight info` prints these): the units,
    /// what was ignored.
    pub notes: Vec<String>,
}

/// The image size for a glTF camera of aspect ratio `aspect` (width/height; 4:3 when the
/// file gives none): the sides given kept, a missing one from the other by the aspect, 480
/// pixels high when neither is given.
pub(crate) fn gltf_image_size(
    aspect: Option<f32>,
    width: Option<u32>,
    height: Option<u32>,
) -> (u32, u32) {
    let aspect = aspect.unwrap_or(4.0 / 3.0);
    let side = |x: f32| (x.round() as u32).clamp(1, 1 << 15);
    match (width, height) {
        (Some(w), Some(h)) => (w, h),
        (Some(w), None) => (w, side(w as f32 / aspect)),
        (None, Some(h)) => (side(h as f32 * aspect), h),
        (None, None) => (side(480.0 * aspect), 480),
    }
}

/// Whether `path` names a glTF file (`.gltf` or `.glb`).
pub fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

impl Scene {
    /// Reads and validates a scene file; mesh paths are relative to its folder.
    ///
    /// ```
    /// let scene = relight::Scene::from_toml(
    ///     r#"
    ///     [camera]
    ///     position = [0.0, 0.0, 5.0]
    ///     look_at = [0.0, 0.0, 0.0]
    ///     [[material]]
    ///     name = "chalk"
    ///     type = "lambert"
    ///     albedo = [0.8, 0.8, 0.8]
    ///     [[shape]]
    ///     type = "sphere"
    ///     center = [0.0, 0.0, 0.0]
    ///     radius = 1.0
    ///     material = "chalk"
    ///     [[light]]
    ///     name = "key"
    ///     type = "point"
    ///     position = [2.0, 2.0, 2.0]
    ///     intensity = 10.0
    ///     "#,
    ///     "example.toml",
    ///     ".",
    /// )?;
    /// assert_eq!(scene.lights[0].name, "key");
    /// # Ok::<(), relight::Error>(())
    /// ```
    pub fn load(path: &Path) -> crate::Result<Scene> {
        if is_gltf(path) {
            return Scene::from_gltf(path, None, Units::Photometric);
        }
        let text = crate::io::read_text(path, "scene")?;
        let base = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Scene::from_toml(&text, &path.display().to_string(), &base)
    }

    /// Validates scene TOML `text`, reported as `name`; relative mesh paths start at `base`.
    pub fn from_toml(text: &str, name: &str, base: impl AsRef<Path>) -> crate::Result<Scene> {
        let source = Source {
            name: name.to_string(),
            text: text.to_string(),
        };
        load::load(&source, base.as_ref())
    }

    /// [`Scene::load`], with the glTF camera `camera` when given (only for a `.gltf`/`.glb`
    /// path: a scene file names it in its glTF shape's `camera` key).
    pub fn load_with_camera(path: &Path, camera: Option<&str>) -> crate::Result<Scene> {
        match camera {
            None => Scene::load(path),
            Some(name) if is_gltf(path) => Scene::from_gltf(path, Some(name), Units::Photometric),
            Some(_) => Err(crate::Error::file(
                path,
                "--camera picks a camera of a .gltf/.glb file; in a scene file give `camera = \"NAME\"` in its gltf [[shape]]",
            )),
        }
    }

    /// A scene of a glTF file alone: its meshes, lights and materials, the camera `camera` (by
    /// name; the first without one), 480 pixels high at the camera's aspect ratio (4:3 without
    /// one), 64 spp, no ambient, no environment.
    pub fn from_gltf(path: &Path, camera: Option<&str>, units: Units) -> crate::Result<Scene> {
        let g = import_gltf(path, units)?;
        let (camera, aspect) =
            gltf_import::pick_camera(&g, camera).map_err(|m| crate::Error::file(path, m))?;
        let (width, height) = gltf_image_size(aspect, None, None);
        let notes = gltf_import::notes(path, &g, units);
        Ok(Scene {
            name: path.display().to_string(),
            render: RenderSettings {
                width,
                height,
                ..RenderSettings::default()
            },
            camera,
            materials: g.materials,
            shapes: g.shapes,
            lights: g.lights,
            ambient: None,
            environment: None,
            notes,
        })
    }

    /// The index of the light called `name`.
    pub fn light_index(&self, name: &str) -> Option<usize> {
        self.lights.iter().position(|l| l.name == name)
    }
}
