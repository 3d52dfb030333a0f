//! The basis file: a multi-layer (multi-part) OpenEXR with one layer per term, channels R, G, B.
//!
//! Attributes (all prefixed `relight.`): on the image, `version` (i32), `spp` (i32), `seed`
//! (text, decimal u64); on each layer, `term` (`light` or `ambient`) and the term's default
//! setting: `light_type` (text), `intensity` (f32), `color` (3 × f32), `enabled` (i32). The
//! default weight of a term is `intensity × color`, zero when disabled. Pixels are f32 or f16,
//! ZIP-compressed per 16 scanlines (lossless: the file reads back bit-exactly).

use super::{BasisMeta, BasisSet, TermId, FORMAT_VERSION};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::relight::{AmbientSetting, LightSetting, LightType, Rig};
use exr::prelude::*;
use glam::Vec3;
use ndarray::Array4;
use std::collections::HashMap;
use std::path::Path;

/// Storage precision of basis pixels on disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Precision {
    #[default]
    F32,
    /// IEEE half: 11 significant bits (relative rounding error ≤ 2⁻¹¹), max 65504.
    F16,
}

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

pub(super) fn save(basis: &BasisSet, path: &Path, precision: Precision) -> Result<()> {
    let (width, height) = (basis.meta.width as usize, basis.meta.height as usize);
    if precision == Precision::F16 {
        if let Some(v) = basis.data.iter().find(|v| v.abs() > f16::MAX.to_f32()) {
            return Err(Error::file(
                path,
                format!("basis value {v} overflows f16 (max 65504): save as f32"),
            ));
        }
    }
    let mut layers = Vec::with_capacity(basis.terms.len());
    for (k, term) in basis.terms.iter().enumerate() {
        let image = basis.term_image(k);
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
        let mut attributes = LayerAttributes::named(text(&term.layer_name(&basis.rig), path)?);
        let (kind, light_type, intensity, color, enabled) = match *term {
            TermId::Light(i) => {
                let l = &basis.rig.lights[i];
                (
                    "light",
                    Some(l.kind.name()),
                    l.intensity,
                    l.color,
                    l.enabled,
                )
            }
            TermId::Ambient => {
                let a = basis.rig.ambient.ok_or_else(|| {
                    Error::Invalid("an ambient term needs an ambient setting".into())
                })?;
                ("ambient", None, 1.0, a.color, a.enabled)
            }
        };
        attributes
            .other
            .insert(key("term"), AttributeValue::Text(Text::from(kind)));
        if let Some(t) = light_type {
            attributes
                .other
                .insert(key("light_type"), AttributeValue::Text(Text::from(t)));
            attributes
                .other
                .insert(key("intensity"), AttributeValue::F32(intensity));
        }
        attributes.other.insert(
            key("color"),
            AttributeValue::FloatVec3((color.x, color.y, color.z)),
        );
        attributes
            .other
            .insert(key("enabled"), AttributeValue::I32(enabled as i32));
        let encoding = Encoding {
            compression: Compression::ZIP16,
            blocks: Blocks::ScanLines,
            line_order: LineOrder::Increasing,
        };
        layers.push(Layer::new(
            (width, height),
            attributes,
            encoding,
            AnyChannels::sort(SmallVec::from_vec(vec![channel(0), channel(1), channel(2)])),
        ));
    }
    if layers.is_empty() {
        return Err(Error::file(
            path,
            "a basis with no terms cannot be written (the scene has no lights and no ambient)",
        ));
    }
    let mut attributes = ImageAttributes::new(IntegerBounds::from_dimensions((width, height)));
    attributes
        .other
        .insert(key("version"), AttributeValue::I32(FORMAT_VERSION));
    attributes
        .other
        .insert(key("spp"), AttributeValue::I32(basis.meta.spp as i32));
    attributes.other.insert(
        key("seed"),
        AttributeValue::Text(Text::from(basis.meta.seed.to_string().as_str())),
    );
    let image = Image::from_layers(attributes, layers);
    write_atomic(path, |w| {
        image
            .write()
            .to_buffered(w)
            .map_err(|e| Error::file(path, format!("cannot write basis EXR: {e}")))
    })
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
    };
    let mut terms = Vec::new();
    let mut data = Array4::<f32>::zeros((image.layer_data.len(), height, width, 3));
    for (k, layer) in image.layer_data.iter().enumerate() {
        let name = layer
            .attributes
            .layer_name
            .as_ref()
            .map(Text::to_string)
            .unwrap_or_default();
        let at = |m: String| bad(format!("layer '{name}': {m}"));
        if (layer.size.width(), layer.size.height()) != (width, height) {
            return Err(at(format!(
                "is {}×{}, the first layer {width}×{height}",
                layer.size.width(),
                layer.size.height()
            )));
        }
        let term = read_term(&name, &layer.attributes.other, &mut rig).map_err(at)?;
        if terms.contains(&term) {
            return Err(at("appears twice".to_string()));
        }
        terms.push(term);
        for (c, channel_name) in ["R", "G", "B"].iter().enumerate() {
            let channel = layer
                .channel_data
                .list
                .iter()
                .find(|ch| ch.name.to_string() == *channel_name)
                .ok_or_else(|| at(format!("has no {channel_name} channel")))?;
            let mut target = data.slice_mut(ndarray::s![k, .., .., c]);
            if channel.sample_data.len() != width * height {
                return Err(at(format!(
                    "channel {channel_name} has {} samples, expected {}",
                    channel.sample_data.len(),
                    width * height
                )));
            }
            for (t, v) in target.iter_mut().zip(channel.sample_data.values_as_f32()) {
                *t = v;
            }
        }
    }
    if let Some(v) = data.iter().find(|v| !v.is_finite()) {
        return Err(bad(format!("basis holds a non-finite value ({v})")));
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
    })
}

/// Parses one layer's term and default setting into `rig`; the error is a short reason.
fn read_term(
    name: &str,
    attributes: &HashMap<Text, AttributeValue>,
    rig: &mut Rig,
) -> Result<TermId, String> {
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
    let light = name
        .strip_prefix("light.")
        .ok_or_else(|| format!("unknown term kind (expected light.<name> or ambient)"))?;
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
