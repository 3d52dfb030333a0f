//! The basis file: a multi-layer (multi-part) OpenEXR with one layer per term, channels R, G, B.
//!
//! Layers: `light.<name>`, `ambient`, `sh.<l>.<m>` (the weighted terms); with an environment
//! also `env.direction` (x, y, z of the mean escaping camera direction in R, G, B),
//! `env.throughput` (the escaping fraction times the reflectance of any mirrors on the way, RGB) and `env.map` (the scene's environment map at its
//! own resolution, so that the file alone reproduces the scene's background).
//!
//! Attributes (all prefixed `relight.`): on the image, `version` (i32), `spp` (i32), `seed`
//! (text, decimal u64) and, with an environment, `env.scale` (f32), `env.rotation` (3×3),
//! `env.window` (text), `env.enabled` (i32); on each term layer, `term` (`light`, `ambient` or
//! `sh`) and the term's default setting: `light_type` (text), `intensity` (f32), `color` (3 ×
//! f32; for SH terms the scene's unrotated coefficient), `enabled` (i32). Pixels are f32 or f16,
//! ZIP-compressed per 16 scanlines (lossless: the file reads back bit-exactly).
//!
//! A **compressed** (low-rank) basis has `version` 2 (so a build that predates it says it cannot
//! read it, rather than misreading it) and no term layers: its weighted layers are the r
//! components `pc.0` … `pc.<r−1>` (channels R, G, B, f32 or f16), and the terms, which have no
//! image of their own, are described by a table of attributes on the header of layer `pc.0`
//! (once: image attributes are repeated in every part's header, and the table of K = 81 terms
//! on 41 parts would take 1.1 MB):
//! - `terms` (string vector): the K term names (`light.<name>`, `ambient`, `sh.<l>.<m>`), in
//!   weight order;
//! - `term.<k>.term`, `term.<k>.light_type`, `term.<k>.intensity`, `term.<k>.color`,
//!   `term.<k>.enabled`: term k's default setting, the same attributes with the same types as
//!   on an uncompressed term layer, keyed by the term's index (not its name, so that no light
//!   name can make an attribute name exceed EXR's 255 characters);
//! - `term.<k>.mixing` (OpenEXR's `floatvector`: r little-endian f32): row k of the mixing
//!   matrix M, so term k = Σ_j M[k][j] · `pc.<j>`;
//! - `rank` (i32): r; `singular_values` (string vector): all K singular values of the
//!   lighting-scaled basis (`compress.rs`), descending, as shortest round-trip decimals (exact
//!   f64).
//!
//! The `env.*` layers and image attributes are as above.

use super::{
    Background, BasisMeta, BasisSet, Mixing, TermId, COMPRESSED_FORMAT_VERSION, FORMAT_VERSION,
};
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

/// OpenEXR's `floatvector` attribute type: little-endian f32 values.
const FLOAT_VECTOR: &str = "floatvector";

fn float_vector(values: &[f32]) -> AttributeValue {
    AttributeValue::Custom {
        kind: Text::from(FLOAT_VECTOR),
        bytes: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
    }
}

fn read_float_vector(value: &AttributeValue) -> Option<Vec<f32>> {
    match value {
        AttributeValue::Custom { kind, bytes }
            if kind.to_string() == FLOAT_VECTOR && bytes.len() % 4 == 0 =>
        {
            Some(
                bytes
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                    .collect(),
            )
        }
        _ => None,
    }
}

/// The default setting of one term, as attributes named by `key` (`relight.<a>` on a term
/// layer, `relight.term.<k>.<a>` in a compressed basis' term table).
fn term_attributes(
    basis: &BasisSet,
    term: TermId,
    key: &dyn Fn(&str) -> Text,
) -> Result<Attributes> {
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
    if let Some(v) = basis.data.iter().find(|v| !v.is_finite()) {
        return Err(Error::file(
            path,
            format!("refusing to write a basis with a non-finite value ({v})"),
        ));
    }
    if precision == Precision::F16 {
        let throughput = basis.background.iter().flat_map(|b| b.throughput.iter());
        if let Some(v) = basis
            .data
            .iter()
            .chain(throughput)
            .find(|v| !(v.abs() <= f16::MAX.to_f32()))
        {
            return Err(Error::file(
                path,
                format!("basis value {v} overflows f16 (max 65504): save as f32"),
            ));
        }
    }
    let light_names = basis.rig.light_names();
    let mut layers = Vec::with_capacity(basis.data.dim().0 + 3);
    // A compressed basis' term table, stored once, on layer pc.0.
    let mut table = Attributes::new();
    match &basis.mixing {
        None => {
            for (k, term) in basis.terms.iter().enumerate() {
                let name = text(&term.layer_name(&light_names), path)?;
                layers.push(rgb_layer(
                    name,
                    basis.stored_image(k),
                    precision,
                    term_attributes(basis, *term, &key)?,
                ));
            }
        }
        Some(mixing) => {
            mixing
                .check(basis.terms.len(), basis.data.dim().0)
                .map_err(|e| Error::file(path, e))?;
            let r = mixing.rank;
            let mut names = Vec::with_capacity(basis.terms.len());
            for (k, term) in basis.terms.iter().enumerate() {
                names.push(text(&term.layer_name(&light_names), path)?);
                let term_key = |a: &str| key(&format!("term.{k}.{a}"));
                table.extend(term_attributes(basis, *term, &term_key)?);
                table.insert(
                    term_key("mixing"),
                    float_vector(&mixing.matrix[k * r..(k + 1) * r]),
                );
            }
            table.insert(key("terms"), AttributeValue::TextVector(names));
            table.insert(key("rank"), AttributeValue::I32(r as i32));
            let sigma = mixing.singular_values.iter();
            table.insert(
                key("singular_values"),
                AttributeValue::TextVector(
                    sigma
                        .map(|s| Text::from(format!("{s:e}").as_str()))
                        .collect(),
                ),
            );
            for j in 0..r {
                layers.push(rgb_layer(
                    Text::from(format!("pc.{j}").as_str()),
                    basis.stored_image(j),
                    precision,
                    if j == 0 {
                        std::mem::take(&mut table)
                    } else {
                        Attributes::new()
                    },
                ));
            }
        }
    }
    if layers.is_empty() {
        return Err(Error::file(path, "a basis with no terms cannot be written (the scene has no lights, ambient or environment)"));
    }
    let (width, height) = (basis.meta.width as usize, basis.meta.height as usize);
    let mut attributes = ImageAttributes::new(IntegerBounds::from_dimensions((width, height)));
    let other = &mut attributes.other;
    let version = match basis.mixing {
        None => FORMAT_VERSION,
        Some(_) => COMPRESSED_FORMAT_VERSION,
    };
    other.insert(key("version"), AttributeValue::I32(version));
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
    let compressed = match global("version") {
        Some(AttributeValue::I32(v)) if *v == FORMAT_VERSION => false,
        Some(AttributeValue::I32(v)) if *v == COMPRESSED_FORMAT_VERSION => true,
        Some(AttributeValue::I32(v)) => {
            return Err(bad(format!(
                "basis format version {v} is not supported (this build reads {FORMAT_VERSION} and {COMPRESSED_FORMAT_VERSION})"
            )))
        }
        _ => {
            return Err(bad(
                "not a relight basis file (no relight.version attribute)".into(),
            ))
        }
    };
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
    let (mut components, mut table) = (Vec::new(), None);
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
            _ if compressed => {
                let j = name
                    .strip_prefix("pc.")
                    .and_then(|j| j.parse::<usize>().ok())
                    .ok_or_else(|| {
                        at(
                            "is not a component (a compressed basis has layers pc.<j> and env.*)"
                                .into(),
                        )
                    })?;
                if j == 0 {
                    table = Some(&layer.attributes.other);
                }
                components.push((j, rgb));
            }
            _ => {
                let get = |a: &str| layer.attributes.other.get(&key(a));
                let term = read_term(&name, &get, &mut rig, &mut sh_defaults).map_err(at)?;
                if terms.contains(&term) {
                    return Err(at("appears twice".to_string()));
                }
                terms.push(term);
                images.push(rgb);
            }
        }
    }
    let mixing = if compressed {
        let table = table.ok_or_else(|| bad("a compressed basis needs a layer pc.0".into()))?;
        let get = |name: &str| table.get(&key(name));
        let (mixing, table_terms) =
            read_term_table(&get, &mut rig, &mut sh_defaults).map_err(|m| bad(m))?;
        terms = table_terms;
        components.sort_by_key(|(j, _)| *j);
        if components.len() != mixing.rank
            || components.iter().enumerate().any(|(i, (j, _))| i != *j)
        {
            return Err(bad(format!(
                "a basis of rank {} needs exactly the layers pc.0 … pc.{}",
                mixing.rank,
                mixing.rank - 1
            )));
        }
        images = components.into_iter().map(|(_, image)| image).collect();
        Some(mixing)
    } else {
        None
    };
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
    let mut data = Array4::<f32>::zeros((images.len(), height, width, 3));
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
        mixing,
    })
}

/// A compressed basis' term table (the attributes of layer pc.0): the mixing and the terms
/// (their defaults into `rig` and `sh_defaults`); the error is a short reason.
fn read_term_table<'a>(
    global: &impl Fn(&str) -> Option<&'a AttributeValue>,
    rig: &mut Rig,
    sh_defaults: &mut Vec<(usize, Vec3)>,
) -> std::result::Result<(Mixing, Vec<TermId>), String> {
    let rank = match global("rank") {
        Some(AttributeValue::I32(r)) if *r > 0 => *r as usize,
        _ => return Err("relight.rank attribute is missing or not a positive integer".into()),
    };
    let names: Vec<String> = match global("terms") {
        Some(AttributeValue::TextVector(v)) => v.iter().map(Text::to_string).collect(),
        _ => return Err("relight.terms attribute is missing".into()),
    };
    if rank > names.len() {
        return Err(format!("rank {rank} exceeds the {} terms", names.len()));
    }
    let (mut terms, mut matrix) = (Vec::with_capacity(names.len()), Vec::new());
    for (k, name) in names.iter().enumerate() {
        let at = |m: String| format!("term {k} ('{name}'): {m}");
        let get = |a: &str| global(&format!("term.{k}.{a}"));
        let term = read_term(name, &get, rig, sh_defaults).map_err(at)?;
        if terms.contains(&term) {
            return Err(at("appears twice".into()));
        }
        terms.push(term);
        let row = get("mixing")
            .and_then(read_float_vector)
            .filter(|row| row.len() == rank && row.iter().all(|v| v.is_finite()))
            .ok_or_else(|| {
                at(format!(
                    "relight.term.{k}.mixing is missing or not {rank} finite floats"
                ))
            })?;
        matrix.extend(row);
    }
    let singular_values = match global("singular_values") {
        Some(AttributeValue::TextVector(v)) => v
            .iter()
            .map(|t| {
                t.to_string()
                    .parse::<f64>()
                    .ok()
                    .filter(|s| s.is_finite() && *s >= 0.0)
            })
            .collect::<Option<Vec<f64>>>(),
        _ => None,
    }
    .filter(|s| s.len() == names.len())
    .ok_or_else(|| {
        format!(
            "relight.singular_values is missing or not {} non-negative numbers",
            names.len()
        )
    })?;
    Ok((
        Mixing {
            rank,
            matrix,
            singular_values,
        },
        terms,
    ))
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
fn read_term<'a>(
    name: &str,
    get: &dyn Fn(&str) -> Option<&'a AttributeValue>,
    rig: &mut Rig,
    sh_defaults: &mut Vec<(usize, Vec3)>,
) -> std::result::Result<TermId, String> {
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
