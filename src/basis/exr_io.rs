//! The basis file: a multi-layer (multi-part) OpenEXR with one layer per term, channels R, G, B.
//!
//! Layers: `light.<name>`, `ambient`, `sh.<l>.<m>` (the weighted terms); with an environment
//! also `env.direction` (x, y, z of the mean escaping camera direction in R, G, B),
//! `env.throughput` (the escaping fraction) and `env.map` (the scene's environment map at its
//! own resolution, so that the file alone reproduces the scene's background).
//!
//! Attributes (all prefixed `relight.`): on the image, `version` (i32), `spp` (i32), `seed`
//! (text, decimal u64) and, with an environment, `env.scale` (f32), `env.rotation` (3×3),
//! `env.window` (text), `env.enabled` (i32); on each term layer, `term` (`light`, `ambient` or
//! `sh`) and the term's default setting: `light_type` (text), `intensity` (f32), `color` (3 ×
//! f32; for SH terms the scene's unrotated coefficient), `enabled` (i32). Pixels are f32 or f16,
//! ZIP-compressed per 16 scanlines (lossless: the file reads back bit-exactly).

use super::{Background, BasisMeta, BasisSet, TermId, FORMAT_VERSION};
use crate::environment::LatLong;
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::light::{parse_window, window_name};
use crate::relight::{AmbientSetting, EnvironmentSetting, LightSetting, LightType, Rig};
use crate::sh::{ShRgb, Window};
use exr::prelude::*;
use glam::{Mat3, Vec3};
use ndarray::{Array3, Array4, ArrayView3};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// Storage precision of basis pixels on disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Precision {
    #[default]
    F32,
    /// IEEE half: 11 significant bits (relative rounding error ≤ 2⁻¹¹), max 65504.
    F16,
}

type Attributes = HashMap<Text, AttributeValue>;
type RgbLayer = Layer<AnyChannels<FlatSamples>>;

fn key(name: &str) -> Text {
    Text::from(format!("relight.{name}").as_str())
}

/// Text for EXR attributes; `Text::from` panics on non-Latin-1, so check first.
fn text(value: &str, path: &Path) -> Result<Text> {
    if value.chars().all(|c| (c as u32) < 256) {
        Ok(Text::from(value))
    } else {
        Err(Error::file(
            path,
            format!("'{value}' cannot be stored in an EXR attribute (Latin-1 only)"),
        ))
    }
}

/// A layer with channels R, G, B from an (height, width, 3) view.
fn rgb_layer(
    name: Text,
    image: ArrayView3<f32>,
    precision: Precision,
    other: Attributes,
) -> RgbLayer {
    let (height, width, _) = image.dim();
    let channel = |c: usize| {
        let values = image
            .slice(ndarray::s![.., .., c])
            .iter()
            .copied()
            .collect::<Vec<f32>>();
        let samples = match precision {
            Precision::F32 => FlatSamples::F32(values),
            Precision::F16 => FlatSamples::F16(values.into_iter().map(f16::from_f32).collect()),
        };
        AnyChannel::new(["R", "G", "B"][c], samples)
    };
    let mut attributes = LayerAttributes::named(name);
    attributes.other = other;
    let encoding = Encoding {
        compression: Compression::ZIP16,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    Layer::new(
        (width, height),
        attributes,
        encoding,
        AnyChannels::sort(SmallVec::from_vec(vec![channel(0), channel(1), channel(2)])),
    )
}

/// The default setting of one term, as layer attributes.
fn term_attributes(basis: &BasisSet, term: TermId) -> Result<Attributes> {
    let mut a = Attributes::new();
    let rig = &basis.rig;
    let missing = |what: &str| {
        Error::Invalid(format!(
            "a basis with {what} terms needs an {what} setting in its rig"
        ))
    };
    let (kind, color, enabled) = match term {
        TermId::Light(i) => {
            let l = &rig.lights[i];
            a.insert(
                key("light_type"),
                AttributeValue::Text(Text::from(l.kind.name())),
            );
            a.insert(key("intensity"), AttributeValue::F32(l.intensity));
            ("light", l.color, l.enabled)
        }
        TermId::Ambient => {
            let ambient = rig.ambient.ok_or_else(|| missing("ambient"))?;
            ("ambient", ambient.color, ambient.enabled)
        }
        TermId::Sh { .. } => {
            let env = rig
                .environment
                .as_ref()
                .ok_or_else(|| missing("environment"))?;
            let c = term
                .sh_index()
                .and_then(|k| env.sh.coefficients.get(k).copied())
                .unwrap_or(Vec3::ZERO);
            ("sh", c, true)
        }
    };
    a.insert(key("term"), AttributeValue::Text(Text::from(kind)));
    a.insert(
        key("color"),
        AttributeValue::FloatVec3((color.x, color.y, color.z)),
    );
    a.insert(key("enabled"), AttributeValue::I32(enabled as i32));
    Ok(a)
}

pub(super) fn save(basis: &BasisSet, path: &Path, precision: Precision) -> Result<()> {
    if precision == Precision::F16 {
        let throughput = basis.background.iter().flat_map(|b| b.throughput.iter());
        if let Some(v) = basis
            .data
            .iter()
            .chain(throughput)
            .find(|v| v.abs() > f16::MAX.to_f32())
        {
            return Err(Error::file(
                path,
                format!("basis value {v} overflows f16 (max 65504): save as f32"),
            ));
        }
    }
    let light_names = basis.rig.light_names();
    let mut layers = Vec::with_capacity(basis.terms.len() + 3);
    for (k, term) in basis.terms.iter().enumerate() {
        let name = text(&term.layer_name(&light_names), path)?;
        layers.push(rgb_layer(
            name,
            basis.term_image(k),
            precision,
            term_attributes(basis, *term)?,
        ));
    }
    if layers.is_empty() {
        return Err(Error::file(path, "a basis with no terms cannot be written (the scene has no lights, ambient or environment)"));
    }
    let (width, height) = (basis.meta.width as usize, basis.meta.height as usize);
    let mut attributes = ImageAttributes::new(IntegerBounds::from_dimensions((width, height)));
    let other = &mut attributes.other;
    other.insert(key("version"), AttributeValue::I32(FORMAT_VERSION));
    other.insert(key("spp"), AttributeValue::I32(basis.meta.spp as i32));
    other.insert(
        key("seed"),
        AttributeValue::Text(Text::from(basis.meta.seed.to_string().as_str())),
    );
    if let Some(env) = &basis.rig.environment {
        other.insert(key("env.scale"), AttributeValue::F32(env.scale));
        other.insert(
            key("env.rotation"),
            AttributeValue::Matrix3x3(env.rotation.to_cols_array()),
        );
        other.insert(
            key("env.window"),
            AttributeValue::Text(Text::from(window_name(env.window))),
        );
        other.insert(key("env.enabled"), AttributeValue::I32(env.enabled as i32));
        if let Some(map) = &env.map {
            let view = ArrayView3::from_shape((map.height, map.width, 3), bytemuck_vec3(&map.data))
                .expect("map size");
            layers.push(rgb_layer(
                Text::from("env.map"),
                view,
                Precision::F32,
                Attributes::new(),
            ));
        }
    }
    if let Some(b) = &basis.background {
        layers.push(rgb_layer(
            Text::from("env.direction"),
            b.directions.view(),
            Precision::F32,
            Attributes::new(),
        ));
        layers.push(rgb_layer(
            Text::from("env.throughput"),
            b.throughput.view(),
            precision,
            Attributes::new(),
        ));
    }
    let image = Image::from_layers(attributes, layers);
    write_atomic(path, |w| {
        image
            .write()
            .to_buffered(w)
            .map_err(|e| Error::file(path, format!("cannot write basis EXR: {e}")))
    })
}

fn bytemuck_vec3(data: &[Vec3]) -> &[f32] {
    // Vec3 is three f32 with no padding (glam's scalar-math Vec3 is #[repr(C)]).
    bytemuck::cast_slice(data)
}

/// The R, G, B channels of a layer as (height, width, 3).
fn read_rgb(layer: &RgbLayer) -> std::result::Result<Array3<f32>, String> {
    let (width, height) = (layer.size.width(), layer.size.height());
    let mut out = Array3::<f32>::zeros((height, width, 3));
    for (c, channel_name) in ["R", "G", "B"].iter().enumerate() {
        let channel = layer
            .channel_data
            .list
            .iter()
            .find(|ch| ch.name.to_string() == *channel_name)
            .ok_or_else(|| format!("has no {channel_name} channel"))?;
        if channel.sample_data.len() != width * height {
            return Err(format!(
                "channel {channel_name} has {} samples, expected {}",
                channel.sample_data.len(),
                width * height
            ));
        }
        for (t, v) in out
            .slice_mut(ndarray::s![.., .., c])
            .iter_mut()
            .zip(channel.sample_data.values_as_f32())
        {
            *t = v;
        }
    }
    if let Some(v) = out.iter().find(|v| !v.is_finite()) {
        return Err(format!("holds a non-finite value ({v})"));
    }
    Ok(out)
}

pub(super) fn load(path: &Path) -> Result<BasisSet> {
    let bad = |message: String| Error::file(path, message);
    let file =
        std::fs::File::open(path).map_err(|e| bad(format!("cannot open basis file: {e}")))?;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_buffered(std::io::BufReader::new(file))
        .map_err(|e| {
            bad(format!(
                "not a readable OpenEXR basis file: {}",
                crate::error::one_line(&e.to_string())
            ))
        })?;
    let first = image
        .layer_data
        .first()
        .ok_or_else(|| bad("the EXR file has no layers".into()))?;
    // Image attributes may come back on the image or on every layer: look in both.
    let global = |name: &str| {
        image
            .attributes
            .other
            .get(&key(name))
            .or_else(|| first.attributes.other.get(&key(name)))
    };
    match global("version") {
        Some(AttributeValue::I32(v)) if *v == FORMAT_VERSION => {}
        Some(AttributeValue::I32(v)) => {
            return Err(bad(format!(
                "basis format version {v} is not supported (this build reads {FORMAT_VERSION})"
            )))
        }
        _ => {
            return Err(bad(
                "not a relight basis file (no relight.version attribute)".into(),
            ))
        }
    }
    let spp = match global("spp") {
        Some(AttributeValue::I32(v)) if *v > 0 => *v as u32,
        _ => {
            return Err(bad(
                "relight.spp attribute is missing or not a positive integer".into(),
            ))
        }
    };
    let seed = match global("seed") {
        Some(AttributeValue::Text(t)) => t
            .to_string()
            .parse::<u64>()
            .map_err(|_| bad(format!("relight.seed '{t}' is not an integer")))?,
        _ => return Err(bad("relight.seed attribute is missing".into())),
    };
    let (width, height) = (first.size.width(), first.size.height());
    let mut rig = Rig {
        lights: Vec::new(),
        ambient: None,
        environment: None,
    };
    let (mut terms, mut images, mut sh_defaults) = (Vec::new(), Vec::new(), Vec::new());
    let (mut map, mut directions, mut throughput) = (None, None, None);
    for layer in &image.layer_data {
        let name = layer
            .attributes
            .layer_name
            .as_ref()
            .map(Text::to_string)
            .unwrap_or_default();
        let at = |m: String| bad(format!("layer '{name}': {m}"));
        let rgb = read_rgb(layer).map_err(at)?;
        if name == "env.map" {
            let (h, w, _) = rgb.dim();
            map = Some(LatLong {
                width: w,
                height: h,
                data: rgb
                    .as_slice()
                    .expect("standard")
                    .chunks_exact(3)
                    .map(Vec3::from_slice)
                    .collect(),
            });
            continue;
        }
        if (layer.size.width(), layer.size.height()) != (width, height) {
            return Err(at(format!(
                "is {}×{}, the first layer {width}×{height}",
                layer.size.width(),
                layer.size.height()
            )));
        }
        match name.as_str() {
            "env.direction" => directions = Some(rgb),
            "env.throughput" => throughput = Some(rgb),
            _ => {
                let term = read_term(&name, &layer.attributes.other, &mut rig, &mut sh_defaults)
                    .map_err(at)?;
                if terms.contains(&term) {
                    return Err(at("appears twice".to_string()));
                }
                terms.push(term);
                images.push(rgb);
            }
        }
    }
    if !sh_defaults.is_empty() {
        rig.environment = Some(read_environment(&global, sh_defaults, map).map_err(|m| bad(m))?);
    }
    let background = match (directions, throughput) {
        (Some(directions), Some(throughput)) => Some(Background {
            directions,
            throughput,
        }),
        (None, None) => None,
        _ => {
            return Err(bad(
                "env.direction and env.throughput must come together".into()
            ))
        }
    };
    let mut data = Array4::<f32>::zeros((terms.len(), height, width, 3));
    for (k, image) in images.into_iter().enumerate() {
        data.slice_mut(ndarray::s![k, .., .., ..]).assign(&image);
    }
    let meta = BasisMeta {
        width: width as u32,
        height: height as u32,
        spp,
        seed,
    };
    Ok(BasisSet {
        meta,
        rig,
        terms,
        data,
        background,
    })
}

/// The environment setting from the image attributes and the SH layers' defaults.
fn read_environment<'a>(
    global: &impl Fn(&str) -> Option<&'a AttributeValue>,
    sh_defaults: Vec<(usize, Vec3)>,
    map: Option<LatLong>,
) -> std::result::Result<EnvironmentSetting, String> {
    let count = sh_defaults.iter().map(|(k, _)| k + 1).max().unwrap_or(0);
    let mut coefficients = vec![Vec3::ZERO; count];
    for (k, c) in sh_defaults {
        coefficients[k] = c;
    }
    let sh = ShRgb::from_coefficients(coefficients)
        .ok_or("the sh.<l>.<m> layers do not form complete bands")?;
    let scale = match global("env.scale") {
        Some(AttributeValue::F32(v)) => *v,
        _ => return Err("relight.env.scale attribute is missing".into()),
    };
    let rotation = match global("env.rotation") {
        Some(AttributeValue::Matrix3x3(m)) => Mat3::from_cols_array(m),
        _ => return Err("relight.env.rotation attribute is missing".into()),
    };
    let window = match global("env.window") {
        Some(AttributeValue::Text(t)) => {
            parse_window(&t.to_string()).ok_or(format!("unknown window '{t}'"))?
        }
        _ => Window::None,
    };
    let enabled = !matches!(global("env.enabled"), Some(AttributeValue::I32(0)));
    Ok(EnvironmentSetting {
        map: map.map(Arc::new),
        sh,
        scale,
        rotation,
        window,
        enabled,
    })
}

/// Parses one term layer and its default setting into `rig` (SH defaults into `sh_defaults`);
/// the error is a short reason.
fn read_term(
    name: &str,
    attributes: &Attributes,
    rig: &mut Rig,
    sh_defaults: &mut Vec<(usize, Vec3)>,
) -> std::result::Result<TermId, String> {
    let get = |a: &str| attributes.get(&key(a));
    let color = match get("color") {
        Some(AttributeValue::FloatVec3((r, g, b))) => Vec3::new(*r, *g, *b),
        _ => return Err("relight.color attribute is missing".into()),
    };
    let enabled = !matches!(get("enabled"), Some(AttributeValue::I32(0)));
    if name == "ambient" {
        if rig.ambient.is_some() {
            return Err("appears twice".into());
        }
        rig.ambient = Some(AmbientSetting { color, enabled });
        return Ok(TermId::Ambient);
    }
    if name.starts_with("sh.") {
        let term = TermId::from_layer_name(name, rig).ok_or("is not a valid sh.<l>.<m> name")?;
        sh_defaults.push((term.sh_index().expect("an SH term"), color));
        return Ok(term);
    }
    let light = name
        .strip_prefix("light.")
        .ok_or("unknown term kind (expected light.<name>, ambient or sh.<l>.<m>)")?;
    let kind = match get("light_type") {
        Some(AttributeValue::Text(t)) => {
            LightType::parse(&t.to_string()).ok_or_else(|| format!("unknown light type '{t}'"))?
        }
        _ => return Err("relight.light_type attribute is missing".into()),
    };
    let intensity = match get("intensity") {
        Some(AttributeValue::F32(v)) => *v,
        _ => return Err("relight.intensity attribute is missing".into()),
    };
    if rig.light_index(light).is_some() {
        return Err("appears twice".into());
    }
    rig.lights.push(LightSetting {
        name: light.to_string(),
        kind,
        intensity,
        color,
        enabled,
    });
    Ok(TermId::Light(rig.lights.len() - 1))
}
