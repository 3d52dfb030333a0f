//! The `relight.*` header attributes: the image's render settings and environment defaults,
//! each term's default setting, and the term table of the single-part and compressed layouts.
//! Every value read back is checked (type, range, finiteness); errors are short reasons that the
//! reader prefixes with the file and the layer.

use super::Precision;
use crate::basis::{BasisMeta, BasisSet, Mixing, Shard};
use crate::environment::LatLong;
use crate::error::{Error, Result};
use crate::light::{parse_window, window_name};
use crate::lighting::{AmbientSetting, EnvironmentSetting, LightSetting, LightType, Rig, TermId};
use crate::sh::{ShRgb, Window};
use exr::prelude::*;
use glam::{Mat3, Vec3};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

pub(super) type Attributes = HashMap<Text, AttributeValue>;

/// A getter of attributes by their name without the `relight.` prefix.
pub(super) type Get<'a> = dyn Fn(&str) -> Option<&'a AttributeValue> + 'a;

pub(super) fn key(name: &str) -> Text {
    Text::from(format!("relight.{name}").as_str())
}

/// Text for EXR attributes and channel names; `Text::from` panics on non-Latin-1, so check first.
pub(super) fn text(value: &str, path: &Path) -> Result<Text> {
    if value.chars().all(|c| (c as u32) < 256) {
        Ok(Text::from(value))
    } else {
        Err(Error::file(
            path,
            format!("'{value}' cannot be stored in an EXR attribute (Latin-1 only)"),
        ))
    }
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
        AttributeValue::Custom { kind, bytes } if kind.eq(FLOAT_VECTOR) && bytes.len() % 4 == 0 => {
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

/// The image attributes: format version, render settings, the environment's defaults.
pub(super) fn image_attributes(basis: &BasisSet, version: i32) -> Attributes {
    let mut other = Attributes::new();
    other.insert(key("version"), AttributeValue::I32(version));
    other.insert(key("spp"), AttributeValue::I32(basis.meta.spp as i32));
    other.insert(
        key("view_rays"),
        AttributeValue::I32(basis.meta.view_rays as i32),
    );
    other.insert(
        key("seed"),
        AttributeValue::Text(Text::from(basis.meta.seed.to_string().as_str())),
    );
    if let Some(f) = basis.meta.fingerprint {
        other.insert(
            key("fingerprint"),
            AttributeValue::Text(Text::from(format!("{f:016x}").as_str())),
        );
    }
    if let Some(shard) = basis.meta.shard {
        other.insert(
            key("shard"),
            AttributeValue::Text(Text::from(shard.to_string().as_str())),
        );
    }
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
    }
    other
}

/// The default setting of one term, as attributes named by `key` (`relight.<a>` on a
/// multi-part term layer, `relight.term.<k>.<a>` in a term table).
pub(super) fn term_attributes(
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
        // Informational: a reader takes the weight from the source term.
        TermId::Cross { .. } => ("cross", Vec3::from(rig.weight(term)), true),
    };
    a.insert(key("term"), AttributeValue::Text(Text::from(kind)));
    a.insert(
        key("color"),
        AttributeValue::FloatVec3((color.x, color.y, color.z)),
    );
    a.insert(key("enabled"), AttributeValue::I32(enabled as i32));
    Ok(a)
}

/// The term table of every term and, for a compressed basis, the mixing.
pub(super) fn term_table(basis: &BasisSet, path: &Path) -> Result<Attributes> {
    let light_names = basis.rig.light_names();
    let mut table = Attributes::new();
    let mut names = Vec::with_capacity(basis.terms.len());
    for (k, term) in basis.terms.iter().enumerate() {
        names.push(text(&term.layer_name(&light_names), path)?);
        let term_key = |a: &str| key(&format!("term.{k}.{a}"));
        table.extend(term_attributes(basis, *term, &term_key)?);
        if let Some(mixing) = &basis.mixing {
            let r = mixing.rank;
            table.insert(
                term_key("mixing"),
                float_vector(&mixing.matrix[k * r..(k + 1) * r]),
            );
        }
    }
    // EXR has no empty string vector: a basis of no terms (a wavelet environment alone)
    // says so by `term_count = 0`.
    if names.is_empty() {
        table.insert(key("term_count"), AttributeValue::I32(0));
    } else {
        table.insert(key("terms"), AttributeValue::TextVector(names));
    }
    if let Some(mixing) = &basis.mixing {
        table.insert(key("rank"), AttributeValue::I32(mixing.rank as i32));
        let sigma = mixing.singular_values.iter();
        table.insert(
            key("singular_values"),
            AttributeValue::TextVector(
                sigma
                    .map(|s| Text::from(format!("{s:e}").as_str()))
                    .collect(),
            ),
        );
    }
    Ok(table)
}

/// The version, spp, seed, fingerprint and shard of a basis file's image attributes.
pub(super) struct Header {
    pub version: i32,
    pub spp: u32,
    pub view_rays: u32,
    pub seed: u64,
    pub fingerprint: Option<u64>,
    pub shard: Option<Shard>,
}

impl Header {
    /// Reads and checks the image attributes; `supported` lists the versions this build reads.
    pub fn read(global: &Get, supported: &[i32]) -> std::result::Result<Header, String> {
        let version = match global("version") {
            Some(AttributeValue::I32(v)) if supported.contains(v) => *v,
            Some(AttributeValue::I32(v)) => {
                return Err(format!(
                    "basis format version {v} is not supported (this build reads {supported:?})"
                ))
            }
            _ => return Err("not a relight basis file (no relight.version attribute)".into()),
        };
        let spp = match global("spp") {
            Some(AttributeValue::I32(v)) if *v > 0 => *v as u32,
            _ => return Err("relight.spp attribute is missing or not a positive integer".into()),
        };
        // Files from before view rays have none: the camera ray looked itself.
        let view_rays = match global("view_rays") {
            None => 1,
            Some(AttributeValue::I32(v)) => u32::try_from(*v)
                .map_err(|_| format!("relight.view_rays {v} is negative"))
                .and_then(|n| {
                    crate::scene::check_view_rays(n).map_err(|e| format!("relight.view_rays {e}"))
                })?,
            Some(_) => return Err("relight.view_rays is not an integer".into()),
        };
        let seed = match global("seed") {
            Some(AttributeValue::Text(t)) => t
                .to_string()
                .parse::<u64>()
                .map_err(|_| format!("relight.seed '{t}' is not an integer"))?,
            _ => return Err("relight.seed attribute is missing".into()),
        };
        let fingerprint = match global("fingerprint") {
            None => None,
            Some(AttributeValue::Text(t)) => Some(
                u64::from_str_radix(&t.to_string(), 16)
                    .map_err(|_| format!("relight.fingerprint '{t}' is not 16 hex digits"))?,
            ),
            Some(_) => return Err("relight.fingerprint is not text".into()),
        };
        let shard = match global("shard") {
            None => None,
            Some(AttributeValue::Text(t)) => {
                Some(Shard::parse(&t.to_string()).map_err(|e| format!("relight.shard: {e}"))?)
            }
            Some(_) => return Err("relight.shard is not text".into()),
        };
        Ok(Header {
            version,
            spp,
            view_rays,
            seed,
            fingerprint,
            shard,
        })
    }

    pub fn meta(&self, width: usize, height: usize) -> BasisMeta {
        BasisMeta {
            width: width as u32,
            height: height as u32,
            spp: self.spp,
            view_rays: self.view_rays,
            seed: self.seed,
            fingerprint: self.fingerprint,
            shard: self.shard,
        }
    }
}

/// Whether a term table describes a compressed basis.
pub(super) fn is_compressed(table: &Get) -> bool {
    table("rank").is_some()
}

/// The terms of a term table, in weight order, their defaults read into `rig` and `sh_defaults`.
pub(super) fn read_term_table(
    table: &Get,
    rig: &mut Rig,
    sh_defaults: &mut Vec<(usize, Vec3)>,
) -> std::result::Result<Vec<TermId>, String> {
    let names = table_names(table)?;
    let mut terms = Vec::with_capacity(names.len());
    for (k, name) in names.iter().enumerate() {
        let get = |a: &str| table(&format!("term.{k}.{a}"));
        let term = read_term(name, &get, rig, sh_defaults)
            .map_err(|m| format!("term {k} ('{name}'): {m}"))?;
        if terms.contains(&term) {
            return Err(format!("term {k} ('{name}'): appears twice"));
        }
        terms.push(term);
    }
    Ok(terms)
}

/// The layer names of a term table.
pub(super) fn table_names(table: &Get) -> std::result::Result<Vec<String>, String> {
    match table("terms") {
        Some(AttributeValue::TextVector(v)) => Ok(v.iter().map(Text::to_string).collect()),
        _ if matches!(table("term_count"), Some(AttributeValue::I32(0))) => Ok(Vec::new()),
        _ => Err("relight.terms attribute is missing".into()),
    }
}

/// The mixing of a compressed basis' term table of `terms` terms.
pub(super) fn read_mixing(table: &Get, terms: usize) -> std::result::Result<Mixing, String> {
    let rank = match table("rank") {
        Some(AttributeValue::I32(r)) if *r > 0 => *r as usize,
        _ => return Err("relight.rank attribute is missing or not a positive integer".into()),
    };
    if rank > terms {
        return Err(format!("rank {rank} exceeds the {terms} terms"));
    }
    let mut matrix = Vec::with_capacity(terms * rank);
    for k in 0..terms {
        let row = table(&format!("term.{k}.mixing"))
            .and_then(read_float_vector)
            .filter(|row| row.len() == rank && row.iter().all(|v| v.is_finite()))
            .ok_or_else(|| {
                format!("relight.term.{k}.mixing is missing or not {rank} finite floats")
            })?;
        matrix.extend(row);
    }
    let singular_values = match table("singular_values") {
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
    .filter(|s| s.len() == terms)
    .ok_or_else(|| {
        format!("relight.singular_values is missing or not {terms} non-negative numbers")
    })?;
    Ok(Mixing {
        rank,
        matrix,
        singular_values,
    })
}

/// The environment setting from the image attributes and the SH terms' defaults.
pub(super) fn read_environment(
    global: &Get,
    sh_defaults: Vec<(usize, Vec3)>,
    map: Option<LatLong>,
) -> std::result::Result<EnvironmentSetting, String> {
    let count = sh_defaults.iter().map(|(k, _)| k + 1).max().unwrap_or(0);
    let mut coefficients = vec![Vec3::ZERO; count];
    for (k, c) in sh_defaults {
        coefficients[k] = c;
    }
    let sh = match (&map, count) {
        // A wavelet basis: no SH terms; its setting's SH is the map's constant band.
        (Some(map), 0) => ShRgb::project(map, 0),
        _ => ShRgb::from_coefficients(coefficients)
            .ok_or("the sh.<l>.<m> layers do not form complete bands")?,
    };
    let scale = match global("env.scale") {
        Some(AttributeValue::F32(v)) if v.is_finite() && *v >= 0.0 => *v,
        Some(_) => return Err("relight.env.scale is not a finite non-negative number".into()),
        None => return Err("relight.env.scale attribute is missing".into()),
    };
    let rotation = match global("env.rotation") {
        Some(AttributeValue::Matrix3x3(m)) if m.iter().all(|v| v.is_finite()) => {
            Mat3::from_cols_array(m)
        }
        Some(_) => return Err("relight.env.rotation is not a finite 3×3 matrix".into()),
        None => return Err("relight.env.rotation attribute is missing".into()),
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

/// Parses one term's name and default setting into `rig` (SH defaults into `sh_defaults`).
pub(super) fn read_term(
    name: &str,
    get: &Get,
    rig: &mut Rig,
    sh_defaults: &mut Vec<(usize, Vec3)>,
) -> std::result::Result<TermId, String> {
    if name.starts_with("cross") {
        return TermId::from_layer_name(name, rig).ok_or_else(|| {
            "is not cross1.<term> or cross2.<term> of a term listed before it".into()
        });
    }
    let color = match get("color") {
        Some(AttributeValue::FloatVec3((r, g, b))) => Vec3::new(*r, *g, *b),
        _ => return Err("relight.color attribute is missing".into()),
    };
    if !color.is_finite() {
        return Err(format!("relight.color {color} is not finite"));
    }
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
    let light = name.strip_prefix("light.").ok_or(
        "unknown term kind (expected light.<name>, ambient, sh.<l>.<m> or cross<s>.<term>)",
    )?;
    let kind = match get("light_type") {
        Some(AttributeValue::Text(t)) => {
            LightType::parse(&t.to_string()).ok_or_else(|| format!("unknown light type '{t}'"))?
        }
        _ => return Err("relight.light_type attribute is missing".into()),
    };
    let intensity = match get("intensity") {
        Some(AttributeValue::F32(v)) if v.is_finite() && *v >= 0.0 => *v,
        Some(AttributeValue::F32(v)) => {
            return Err(format!(
                "relight.intensity {v} is not a finite non-negative number"
            ))
        }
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

/// What a basis may store: finite pixels and finite default weights (a reader refuses anything
/// else), and at f16 values within its range.
pub(super) fn check_storable(basis: &BasisSet, path: &Path, precision: Precision) -> Result<()> {
    let names = basis.rig.light_names();
    let weights = basis.default_weights();
    if let Some((term, w)) = basis
        .terms
        .iter()
        .zip(&weights)
        .find(|(_, w)| !w.iter().all(|v| v.is_finite()))
    {
        return Err(Error::file(
            path,
            format!(
                "the default weight of {} is not finite ({w:?}): the scene's intensity × colour (or environment scale × coefficient) overflows f32",
                term.layer_name(&names)
            ),
        ));
    }
    if let Some(v) = basis.data.iter().find(|v| !v.is_finite()) {
        return Err(Error::file(
            path,
            format!("refusing to write a basis with a non-finite value ({v})"),
        ));
    }
    if let Some(w) = &basis.wavelet {
        w.check((basis.meta.width * basis.meta.height) as usize)
            .map_err(|e| Error::file(path, e))?;
    }
    if precision == Precision::F16 {
        let throughput = basis.background.iter().flat_map(|b| b.throughput.iter());
        let wavelet = basis
            .wavelet
            .iter()
            .flat_map(|w| w.entries.iter().flat_map(|e| &e[..3]));
        if let Some(v) = basis
            .data
            .iter()
            .chain(throughput)
            .chain(wavelet)
            .find(|v| v.is_nan() || v.abs() > half::f16::MAX.to_f32())
        {
            return Err(Error::file(
                path,
                format!("basis value {v} overflows f16 (max 65504): save as f32"),
            ));
        }
    }
    Ok(())
}
