//! What the mixer page asks of a basis: the image of a lighting, the image as a file, the rig a
//! lighting gives. The page's state travels as lighting TOML and goes through [`Lighting`], the
//! parser `relight apply` uses, so the page shows exactly what `apply` writes.

use crate::basis::{BasisSet, Entries};
use crate::error::{Error, Result};
use crate::image::Image;
use crate::io::{check_exposure, encode_image, to_srgba8_into, OutputFormat};
use crate::lighting::{CubeLight, Rig};
use crate::scene::{Lighting, MapCache};
use crate::sh::yaw_pitch_roll;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// The name lighting TOML from the page is reported under in errors.
const LIGHTING_NAME: &str = "lighting";

/// A map offered by `--maps`: its file name and its canonical path (what the page writes as the
/// lighting's `[environment] file`, so that the saved lighting works from any folder).
#[derive(Clone, Debug)]
pub struct OfferedMap {
    pub name: String,
    pub path: String,
}

/// A basis and the maps offered with it.
pub struct Viewer {
    basis: BasisSet,
    maps: Vec<OfferedMap>,
    cache: MapCache,
    /// The relit image, reused from frame to frame.
    frame: Mutex<Image>,
    /// The wavelet light vector's buffers (and its map's splat), reused from frame to frame.
    light: Mutex<CubeLight>,
}

/// Where a frame's time went on the server, in milliseconds.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameTiming {
    /// Parsing the lighting and deriving the weights (SH rotation included).
    pub lighting: f64,
    /// The weighted sum.
    pub sum: f64,
    /// The environment's direction term (background and mirrors) and wavelet transport.
    pub background: f64,
    /// Display encoding to sRGB bytes.
    pub encode: f64,
}

impl Viewer {
    /// A viewer of `basis`, offering the `.exr` and `.hdr` maps of `maps` (if given).
    pub fn new(basis: BasisSet, maps: Option<&Path>) -> Result<Viewer> {
        let maps = match maps {
            None => Vec::new(),
            Some(dir) => {
                if basis.rig.environment.is_none() {
                    return Err(Error::file(
                        dir,
                        "--maps needs a basis with environment terms (render a scene with [environment])",
                    ));
                }
                offered_maps(dir)?
            }
        };
        let frame = Mutex::new(Image::new(basis.meta.width, basis.meta.height));
        Ok(Viewer {
            basis,
            maps,
            cache: MapCache::default(),
            frame,
            light: Mutex::new(CubeLight::default()),
        })
    }

    pub fn basis(&self) -> &BasisSet {
        &self.basis
    }

    pub fn maps(&self) -> &[OfferedMap] {
        &self.maps
    }

    /// The rig that lighting TOML `text` gives the basis, as `relight apply` would; a map it
    /// names must be one of the offered ones.
    pub fn rig(&self, text: &str) -> Result<Rig> {
        self.parsed(text).map(|(_, rig)| rig)
    }

    /// The parsed lighting of `text` and the rig it gives the basis (see [`Viewer::rig`]).
    fn parsed(&self, text: &str) -> Result<(Lighting, Rig)> {
        let lighting = Lighting::from_toml(text, LIGHTING_NAME)?;
        if let Some(file) = lighting.environment_file() {
            if !self.maps.iter().any(|m| m.path == file) {
                return Err(Error::Invalid(format!(
                    "{LIGHTING_NAME}: `environment.file`: '{file}' is not one of the maps offered \
                     (start `relight view` with --maps DIR)"
                )));
            }
        }
        let rig = lighting.apply_cached(&self.basis.rig, &self.cache)?;
        Ok((lighting, rig))
    }

    /// The frame of lighting `text` at display exposure `exposure` (EV) as RGBA bytes, row 0
    /// at the top: the bytes of the PNG `relight apply --exposure` writes, plus alpha 255.
    pub fn frame(&self, text: &str, exposure: f32) -> Result<(Vec<u8>, FrameTiming)> {
        let exposure = check_display_exposure(exposure)?;
        let mut timing = FrameTiming::default();
        let mut clock = Clock::start();
        let rig = self.rig(text)?;
        let weights = rig.weights(&self.basis.terms);
        timing.lighting = clock.lap();
        let mut image = self.frame.lock().unwrap_or_else(|p| p.into_inner());
        self.basis.relight_into(&weights, &mut image)?;
        timing.sum = clock.lap();
        self.basis.add_direction_term(&rig, &mut image)?;
        if let Some(w) = &self.basis.wavelet {
            let mut light = self.light.lock().unwrap_or_else(|p| p.into_inner());
            self.basis
                .add_wavelet(&rig, Entries::F32(&w.entries), &mut light, &mut image)?;
        }
        check_finite(&image)?;
        timing.background = clock.lap();
        let mut rgba = Vec::new();
        to_srgba8_into(&image, exposure, &mut rgba);
        timing.encode = clock.lap();
        Ok((rgba, timing))
    }

    /// The image of lighting `text` as a `format` file (PNG at display exposure `exposure`; EXR
    /// linear), the bytes `relight apply` writes.
    pub fn image_file(&self, text: &str, exposure: f32, format: OutputFormat) -> Result<Vec<u8>> {
        let exposure = check_display_exposure(exposure)?;
        let image = self.basis.relight_rig(&self.rig(text)?)?;
        check_finite(&image)?;
        let mut bytes = std::io::Cursor::new(Vec::new());
        encode_image(&image, format, exposure, &mut bytes, Path::new("image"))?;
        Ok(bytes.into_inner())
    }

    /// The page's description of the basis: size, terms, the default rig, the offered maps.
    pub fn info(&self) -> Value {
        let meta = &self.basis.meta;
        json!({
            "width": meta.width,
            "height": meta.height,
            "spp": meta.spp,
            "view_rays": meta.view_rays,
            "terms": self.basis.terms.len(),
            "stored_images": self.basis.data.shape()[0],
            "rig": rig_json(&self.basis.rig, None),
            "maps": self.maps.iter().map(|m| json!({"name": m.name, "path": m.path})).collect::<Vec<_>>(),
        })
    }

    /// The rig of lighting `text` as the page's controls read it (for "Load lighting").
    pub fn lighting_json(&self, text: &str) -> Result<Value> {
        let (lighting, rig) = self.parsed(text)?;
        Ok(rig_json(&rig, lighting.environment_file()))
    }
}

/// A rig as JSON: every light's scale (in its unit), colour and switch, the ambient colour, the
/// environment's scale, switch and rotation as yaw/pitch/roll degrees.
fn rig_json(rig: &Rig, map: Option<&str>) -> Value {
    let lights: Vec<Value> = rig
        .lights
        .iter()
        .map(|l| {
            json!({
                "name": l.name,
                "type": l.kind.name(),
                "key": l.kind.scale_key(),
                "unit": match l.kind {
                    crate::lighting::LightType::Point | crate::lighting::LightType::Spot => "W/sr",
                    crate::lighting::LightType::Directional => "W/m²",
                    crate::lighting::LightType::Area(_) => "W/m²/sr",
                },
                "value": short(l.intensity),
                "color": l.color.to_array().map(short),
                "enabled": l.enabled,
            })
        })
        .collect();
    let ambient = rig
        .ambient
        .map(|a| json!({"color": a.color.to_array().map(short), "enabled": a.enabled}));
    let environment = rig.environment.as_ref().map(|e| {
        json!({
            "scale": short(e.scale),
            "enabled": e.enabled,
            "rotation": yaw_pitch_roll(e.rotation).map(short),
            "sh_order": e.sh.order,
            "has_map": e.map.is_some(),
            "map": map,
        })
    });
    json!({"lights": lights, "ambient": ambient, "environment": environment})
}

/// An f32 as the f64 of its shortest decimal form, so that JSON (and the TOML the page writes
/// from it) shows `0.04`, not `0.03999999910593033`; both read back as the same f32.
fn short(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(x as f64)
}

/// The `.exr` and `.hdr` files of `dir`, by name.
fn offered_maps(dir: &Path) -> Result<Vec<OfferedMap>> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| Error::file(dir, format!("cannot list maps: {e}")))?;
    let mut maps = Vec::new();
    for entry in entries {
        let path = entry
            .map_err(|e| Error::file(dir, format!("cannot list maps: {e}")))?
            .path();
        let is_map = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("exr") || e.eq_ignore_ascii_case("hdr"));
        if !is_map || !path.is_file() {
            continue;
        }
        let canonical: PathBuf = path
            .canonicalize()
            .map_err(|e| Error::file(&path, format!("cannot resolve: {e}")))?;
        let (Some(name), Some(text)) = (
            path.file_name().and_then(|n| n.to_str()),
            canonical.to_str(),
        ) else {
            return Err(Error::file(&path, "map paths must be UTF-8"));
        };
        maps.push(OfferedMap {
            name: name.to_string(),
            path: text.to_string(),
        });
    }
    if maps.is_empty() {
        return Err(Error::file(dir, "holds no .exr or .hdr map"));
    }
    maps.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(maps)
}

fn check_display_exposure(ev: f32) -> Result<f32> {
    check_exposure(ev).map_err(|m| Error::Invalid(format!("exposure {m}")))
}

/// A relit value that overflowed f32 is refused, as `apply` refuses to write it.
fn check_finite(image: &Image) -> Result<()> {
    match image.as_slice().iter().find(|v| !v.is_finite()) {
        Some(v) => Err(Error::Invalid(format!(
            "the relit image has a non-finite value ({v}): lower the intensities"
        ))),
        None => Ok(()),
    }
}

/// Milliseconds between laps.
struct Clock(Instant);

impl Clock {
    fn start() -> Self {
        Clock(Instant::now())
    }

    fn lap(&mut self) -> f64 {
        let now = Instant::now();
        let ms = (now - self.0).as_secs_f64() * 1e3;
        self.0 = now;
        ms
    }
}
