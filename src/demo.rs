//! The built-in demo: a scene needing no input files (a chalk sphere and a red Phong sphere on a
//! ground plane, two coloured point lights, a sun, ambient), its basis, a few relit images and a
//! contact sheet of the basis images.

use crate::basis::{BasisSet, Precision};
use crate::error::{Error, Result};
use crate::image::Image;
use crate::io::{save_image, to_srgb8, write_atomic};
use crate::render::{render_basis, Plan, Progress};
use crate::scene::Lighting;
use crate::scene::Scene;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The demo scene, in the scene-file format.
pub const SCENE: &str = r#"
[render]
width = 640
height = 480
spp = 16
seed = 1

[camera]
position = [0.0, 1.6, 6.5]
look_at = [0.0, 0.4, 0.0]
up = [0.0, 1.0, 0.0]
fov_y = 38.0

[[material]]
name = "chalk"
type = "lambert"
albedo = [0.8, 0.8, 0.8]

[[material]]
name = "plastic"
type = "phong"
diffuse = [0.55, 0.08, 0.06]
specular = [0.35, 0.35, 0.35]
exponent = 60.0

[[material]]
name = "floor"
type = "lambert"
albedo = [0.5, 0.48, 0.45]

[[shape]]
type = "sphere"
center = [-1.1, 0.0, 0.0]
radius = 1.0
material = "chalk"

[[shape]]
type = "sphere"
center = [1.2, -0.25, 0.6]
radius = 0.75
material = "plastic"

[[shape]]
type = "quad"
corner = [-8.0, -1.0, 8.0]
u = [16.0, 0.0, 0.0]
v = [0.0, 0.0, -16.0]
material = "floor"

[[light]]
name = "key"
type = "point"
position = [3.0, 4.0, 3.0]
intensity = 25.0
color = [1.0, 0.85, 0.7]
attenuation = [0.0, 0.0, 1.0]

[[light]]
name = "fill"
type = "point"
position = [-4.0, 2.0, 2.5]
intensity = 8.0
color = [0.5, 0.7, 1.0]
attenuation = [1.0, 0.0, 0.5]

[[light]]
name = "sun"
type = "directional"
direction = [-0.4, -1.0, -0.6]
irradiance = 1.5
color = [1.0, 0.97, 0.9]

[ambient]
color = [0.04, 0.05, 0.07]
"#;

/// Relit configurations the demo writes: (file stem, lighting file).
pub const LIGHTINGS: &[(&str, &str)] = &[
    ("scene", ""),
    ("key_only", "[light.fill]\nenabled = false\n[light.sun]\nenabled = false\n[ambient]\nenabled = false\n"),
    ("blue_hour", "[light.key]\nenabled = false\n[light.sun]\nirradiance = 0.3\ncolor = [0.6, 0.7, 1.0]\n[light.fill]\nintensity = 20.0\n[ambient]\ncolor = [0.1, 0.13, 0.2]\n"),
    ("sunset", "[light.sun]\nirradiance = 2.5\ncolor = [1.0, 0.45, 0.15]\n[light.key]\nintensity = 5.0\n[light.fill]\ncolor = [0.3, 0.4, 1.0]\n"),
];

/// What the demo wrote and how long each stage took.
pub struct DemoReport {
    pub files: Vec<PathBuf>,
    pub render_time: Duration,
    pub relight_time: Duration,
    pub terms: Vec<String>,
}

/// Renders the demo into `dir` (created if missing).
pub fn run(dir: &Path, progress: &dyn Progress) -> Result<DemoReport> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::file(dir, format!("cannot create output folder: {e}")))?;
    let scene = Scene::from_toml(SCENE, "<demo>", ".")?;
    let plan = Plan::new(&scene);
    let start = Instant::now();
    let basis = render_basis(&scene, &plan, progress)?;
    let render_time = start.elapsed();
    let mut files = vec![dir.join("basis.exr")];
    basis.save(&files[0], Precision::F32)?;
    let mut image = Image::new(basis.meta.width, basis.meta.height);
    let mut relight_time = Duration::ZERO;
    for (stem, text) in LIGHTINGS {
        let rig = Lighting::from_toml(text, &format!("<demo {stem}>"))?.apply(&basis.rig)?;
        let start = Instant::now();
        basis.relight_rig_into(&rig, &mut image)?;
        relight_time += start.elapsed();
        for ext in ["png", "exr"] {
            let path = dir.join(format!("{stem}.{ext}"));
            save_image(&image, &path, 0.0)?;
            files.push(path);
        }
    }
    let sheet = dir.join("contact_sheet.png");
    write_atomic(&sheet, |w| {
        contact_sheet(&basis)
            .write_to(w, ::image::ImageFormat::Png)
            .map_err(|e| Error::file(&sheet, format!("cannot write PNG: {e}")))
    })?;
    files.push(sheet);
    Ok(DemoReport {
        files,
        render_time,
        relight_time,
        terms: basis.layer_names(),
    })
}

/// The basis images side by side in term order (a row of at most 4), each shown at an exposure
/// that maps its 99th-percentile value to 0.8, so that dim and bright terms are both visible.
pub fn contact_sheet(basis: &BasisSet) -> ::image::RgbImage {
    let (w, h) = (basis.meta.width, basis.meta.height);
    let columns = basis.terms.len().clamp(1, 4) as u32;
    let rows = (basis.terms.len() as u32).div_ceil(columns).max(1);
    let mut sheet = ::image::RgbImage::new(w * columns, h * rows);
    for k in 0..basis.terms.len() {
        let image = Image {
            data: basis.term_image(k).to_owned(),
        };
        let mut values: Vec<f32> = image
            .as_slice()
            .iter()
            .copied()
            .filter(|v| *v > 0.0)
            .collect();
        let exposure = if values.is_empty() {
            0.0
        } else {
            let p99 = (values.len() * 99 / 100).min(values.len() - 1);
            let (_, v, _) = values.select_nth_unstable_by(p99, f32::total_cmp);
            (0.8 / *v).log2()
        };
        let tile = to_srgb8(&image, exposure);
        let (x0, y0) = ((k as u32 % columns) * w, (k as u32 / columns) * h);
        for (x, y, p) in tile.enumerate_pixels() {
            sheet.put_pixel(x0 + x, y0 + y, *p);
        }
    }
    sheet
}
