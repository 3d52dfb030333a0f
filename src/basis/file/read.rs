//! Reading a basis file of either layout (see the module docs of `file`): the parts and
//! channels are first gathered into named RGB layers, whatever the layout, then assembled.

use super::attributes::{
    is_compressed, key, read_environment, read_mixing, read_term, read_term_table, Attributes, Get,
    Header,
};
use super::blocks;
use super::{MULTIPART_COMPRESSED_VERSION, MULTIPART_VERSION, SINGLE_PART_VERSION};
use crate::basis::{entry, Background, BasisSet, Mixing, WaveletSettings, WaveletTransport};
use crate::environment::LatLong;
use crate::error::{one_line, Error, Result};
use crate::image::buffer;
use crate::lighting::{Rig, TermId};
use exr::meta::header::Header as Part;
use exr::prelude::{AttributeValue, FlatSamples, Text};
use glam::Vec3;
use ndarray::{Array3, Array4};
use std::path::Path;

/// The samples of every channel not in the basis: per part, per channel (`blocks::Decoded`).
type Kept = [Vec<Option<FlatSamples>>];

/// One RGB layer of the file, from a part of its own or from the channels `<name>.R/G/B`.
struct NamedLayer<'a> {
    name: String,
    rgb: Rgb,
    /// The attributes of the part it came from.
    attributes: &'a Attributes,
}

/// Where the R, G, B channels of one layer are in the file (part, and channel in the part),
/// each `width × height` samples (checked). A weighted layer's are decoded straight into the
/// basis (`blocks`), any other's kept apart and copied out ([`Rgb::to_array`]).
#[derive(Clone, Copy)]
struct Rgb {
    part: usize,
    channels: [usize; 3],
    width: usize,
    height: usize,
}

/// The layers of a basis file sorted by role.
#[derive(Default)]
struct Roles<'a> {
    /// Terms or components, in file order.
    weighted: Vec<NamedLayer<'a>>,
    map: Option<Rgb>,
    directions: Option<Rgb>,
    throughput: Option<Rgb>,
    footprint: Option<Rgb>,
}

/// What the weighted layers turn into: the terms (or components) and their layers (name and
/// channels), in order.
struct Weighted {
    terms: Vec<TermId>,
    images: Vec<(String, Rgb)>,
    mixing: Option<Mixing>,
}

/// Reads a basis file written by [`save`](super::save) in either layout, or by an earlier release.
///
/// The headers come first and say, before any pixel is read, which layer is which and where
/// each channel goes; the blocks are then decoded straight into the basis (`blocks`).
pub fn load(path: &Path) -> Result<BasisSet> {
    let bad = |message: String| Error::file(path, message);
    let unreadable = |message: String| {
        bad(format!(
            "not a readable OpenEXR basis file: {}",
            one_line(&message)
        ))
    };
    let (file, _) = crate::io::open_input(path, "basis file", crate::io::BINARY_CAP)?;
    check_declared_size(path)?;
    let chunks = exr::block::read(std::io::BufReader::new(file), false)
        .and_then(|reader| reader.all_chunks(false))
        .map_err(|e| unreadable(e.to_string()))?;
    let meta = exr::block::reader::ChunksReader::meta_data(&chunks).clone();
    let parts = &meta.headers;
    let first = parts
        .first()
        .ok_or_else(|| bad("the EXR file has no layers".into()))?;
    // Image attributes may come back on the image or on every part: look in both.
    let global = |name: &str| {
        first
            .shared_attributes
            .other
            .get(&key(name))
            .or_else(|| first.own_attributes.other.get(&key(name)))
    };
    let supported = [
        MULTIPART_VERSION,
        MULTIPART_COMPRESSED_VERSION,
        SINGLE_PART_VERSION,
    ];
    let header = Header::read(&global, &supported).map_err(bad)?;
    let (width, height) = parts
        .iter()
        .find(|p| !is_map_part(p) && !is_wavelet_part(p))
        .map(|p| (p.layer_size.width(), p.layer_size.height()))
        .ok_or_else(|| bad("the EXR file has no full-resolution part".into()))?;
    let roles = roles(named_layers(parts).map_err(bad)?, (width, height)).map_err(bad)?;
    let mut rig = Rig {
        lights: Vec::new(),
        ambient: None,
        environment: None,
    };
    let mut sh_defaults = Vec::new();
    let part0 = &first.own_attributes.other;
    let weighted = weighted(
        header.version,
        roles.weighted,
        part0,
        &mut rig,
        &mut sh_defaults,
    )
    .map_err(bad)?;
    // The weighted layers go into the basis, in order; every other channel is kept apart.
    let layers: Vec<(usize, [usize; 3])> = weighted
        .images
        .iter()
        .map(|(_, rgb)| (rgb.part, rgb.channels))
        .collect();
    let k = layers.len();
    let mut values = buffer::untouched_zeros(k * height * width * 3);
    let decoded =
        blocks::decode(chunks, &meta, &layers, &mut values, (width, height)).map_err(unreadable)?;
    for ((name, _), value) in weighted.images.iter().zip(&decoded.non_finite) {
        if let Some(v) = value {
            return Err(bad(format!(
                "layer '{name}': holds a non-finite value ({v})"
            )));
        }
    }
    let kept = &decoded.kept;
    let wavelet = read_wavelet(parts, kept, width * height).map_err(bad)?;
    if wavelet.is_some() && roles.map.is_none() {
        return Err(bad("a wavelet basis needs its env.map part".into()));
    }
    let array = |rgb: Option<Rgb>, name: &str| {
        rgb.map(|rgb| rgb.to_array(kept))
            .transpose()
            .map_err(|m| bad(format!("layer '{name}': {m}")))
    };
    let map = array(roles.map, "env.map")?.map(|rgb| LatLong {
        width: rgb.dim().1,
        height: rgb.dim().0,
        data: rgb
            .as_slice()
            .expect("standard layout")
            .chunks_exact(3)
            .map(Vec3::from_slice)
            .collect(),
    });
    if !sh_defaults.is_empty() || wavelet.is_some() {
        let env = read_environment(&global, sh_defaults, map).map_err(bad)?;
        rig.environment = Some(env);
    }
    let background = background(
        array(roles.directions, "env.direction")?,
        array(roles.throughput, "env.throughput")?,
        array(roles.footprint, "env.footprint")?,
    )
    .map_err(bad)?;
    let data = Array4::from_shape_vec((k, height, width, 3), values)
        .expect("k × height × width × 3 values");
    Ok(BasisSet {
        meta: header.meta(width, height),
        rig,
        terms: weighted.terms,
        data,
        background,
        mixing: weighted.mixing,
        wavelet,
    })
}

/// The terms (or components) of the weighted layers, as the format `version` describes them:
/// per-layer attributes (1), a term table on layer `pc.0` (2) or on part 0 (3).
fn weighted(
    version: i32,
    layers: Vec<NamedLayer>,
    part0: &Attributes,
    rig: &mut Rig,
    sh_defaults: &mut Vec<(usize, Vec3)>,
) -> std::result::Result<Weighted, String> {
    if version == MULTIPART_VERSION {
        return per_layer_terms(layers, rig, sh_defaults);
    }
    let table = if version == MULTIPART_COMPRESSED_VERSION {
        let pc0 = layers.iter().find(|l| l.name == "pc.0");
        pc0.ok_or("a compressed basis needs a layer pc.0")?
            .attributes
    } else {
        part0
    };
    let get = |name: &str| table.get(&key(name));
    tabled(&get, layers, rig, sh_defaults)
}

/// The direction term from its two layers, which come together or not at all, and its
/// footprint (absent in files written before it).
fn background(
    directions: Option<Array3<f32>>,
    throughput: Option<Array3<f32>>,
    footprint: Option<Array3<f32>>,
) -> std::result::Result<Option<Background>, String> {
    if let Some(f) = &footprint {
        if let Some(v) = f.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
            return Err(format!(
                "env.footprint holds {v}: half-widths must be finite and non-negative"
            ));
        }
    }
    match (directions, throughput, footprint) {
        (Some(directions), Some(throughput), footprint) => Ok(Some(Background {
            directions,
            throughput,
            footprint,
        })),
        (None, None, None) => Ok(None),
        (None, None, Some(_)) => Err("env.footprint needs env.direction and env.throughput".into()),
        _ => Err("env.direction and env.throughput must come together".into()),
    }
}

/// The memory the basis and the kept channels take, from the sizes the headers declare, with
/// one round of blocks (`blocks::transient_bytes`): within the budget, checked before any
/// pixel is allocated. The headers are read leniently here, so that a size past the budget is
/// named as such even where the stricter reader would refuse the file for another reason
/// first. (A file this reader cannot parse is left to the strict one, which says what is
/// wrong.)
fn check_declared_size(path: &Path) -> Result<()> {
    let Ok(meta) = exr::meta::MetaData::read_from_file(path, false) else {
        return Ok(());
    };
    let parts = &meta.headers;
    let bytes: u128 = parts
        .iter()
        .map(|h| h.layer_size.area() as u128 * h.channels.list.len() as u128 * 4)
        .sum();
    crate::io::check_budget(
        &path.display().to_string(),
        &format!("a basis of {} part(s)", parts.len()),
        bytes + blocks::transient_bytes(parts),
    )
}

/// A part's name (empty for an unnamed part).
fn part_name(part: &Part) -> String {
    part.own_attributes
        .layer_name
        .as_ref()
        .map(Text::to_string)
        .unwrap_or_default()
}

/// The index of the part named `name`.
fn part_named(parts: &[Part], name: &str) -> Option<usize> {
    parts.iter().position(|p| part_name(p) == name)
}

fn is_wavelet_part(part: &Part) -> bool {
    part_name(part).starts_with("wavelet.")
}

/// The wavelet transport from the parts `wavelet.rows` and `wavelet.entries` (see
/// `write.rs`), checked whole ([`WaveletTransport::check`]); `None` without them.
fn read_wavelet(
    parts: &[Part],
    kept: &Kept,
    pixels: usize,
) -> std::result::Result<Option<WaveletTransport>, String> {
    let (rows, entries) = (
        part_named(parts, "wavelet.rows"),
        part_named(parts, "wavelet.entries"),
    );
    let (rows, entries) = match (rows, entries) {
        (None, None) => return Ok(None),
        (Some(r), Some(e)) => (r, e),
        _ => return Err("the parts wavelet.rows and wavelet.entries must come together".into()),
    };
    let attribute = |name: &str| parts[rows].own_attributes.other.get(&key(name));
    let int = |name: &str| match attribute(name) {
        Some(AttributeValue::I32(v)) if *v > 0 => Ok(*v as usize),
        _ => Err(format!(
            "relight.{name} is missing or not a positive integer"
        )),
    };
    let threshold = match attribute("wavelet.threshold") {
        Some(AttributeValue::F32(v)) if (0.0..=1.0).contains(v) => *v,
        _ => return Err("relight.wavelet.threshold is missing or not in [0, 1]".into()),
    };
    let total: usize = match attribute("wavelet.entries") {
        Some(AttributeValue::Text(t)) => t
            .to_string()
            .parse()
            .map_err(|_| format!("relight.wavelet.entries '{t}' is not a count"))?,
        _ => return Err("relight.wavelet.entries is missing".into()),
    };
    let settings = WaveletSettings {
        size: int("wavelet.size")?,
        threshold,
        kept: int("wavelet.kept")?,
        samples: int("wavelet.samples")? as u32,
    };
    let channel = |part: usize, name: &str| {
        parts[part]
            .channels
            .list
            .iter()
            .position(|c| c.name.to_string() == name)
            .and_then(|c| kept[part][c].as_ref())
            .ok_or_else(|| format!("the wavelet parts have no channel '{name}'"))
    };
    let counts = match channel(rows, "count")? {
        FlatSamples::U32(v) if v.len() == pixels => v,
        _ => return Err(format!("wavelet.rows: count must be {pixels} u32 samples")),
    };
    let mut offsets = Vec::with_capacity(pixels + 1);
    offsets.push(0u64);
    for &c in counts {
        offsets.push(offsets.last().expect("starts at 0") + c as u64);
    }
    if *offsets.last().expect("pixels + 1 offsets") != total as u64 {
        return Err(format!(
            "wavelet.rows: the counts do not sum to the {total} entries"
        ));
    }
    let indices = match channel(entries, "index")? {
        FlatSamples::U32(v) if v.len() >= total => &v[..total],
        _ => {
            return Err(format!(
                "wavelet.entries: index must hold {total} u32 samples"
            ))
        }
    };
    // The entries made straight from the kept channels: f32 ones read in place, f16 ones
    // widened (an f16 basis's), so no copy of a channel is made beside them.
    let mut rgb: Vec<std::borrow::Cow<[f32]>> = Vec::with_capacity(3);
    for c in ["R", "G", "B"] {
        rgb.push(match channel(entries, c)? {
            FlatSamples::F32(v) if v.len() >= total => v[..total].into(),
            FlatSamples::F16(v) if v.len() >= total => v[..total]
                .iter()
                .map(|h| h.to_f32())
                .collect::<Vec<_>>()
                .into(),
            _ => {
                return Err(format!(
                    "wavelet.entries: {c} must hold {total} float samples"
                ))
            }
        });
    }
    let entries = (0..total)
        .map(|k| entry(indices[k], [rgb[0][k], rgb[1][k], rgb[2][k]]))
        .collect();
    let w = WaveletTransport {
        settings,
        rows: offsets,
        entries,
    };
    w.check(pixels).map_err(|e| e.to_string())?;
    Ok(Some(w))
}

fn is_map_part(part: &Part) -> bool {
    part_name(part) == "env.map"
}

/// Every RGB layer of the file: a part's bare `R, G, B` channels form the layer named by the
/// part, channels `<name>.R/G/B` the layer `<name>`.
fn named_layers(parts: &[Part]) -> std::result::Result<Vec<NamedLayer<'_>>, String> {
    let mut layers: Vec<NamedLayer> = Vec::new();
    for (index, part) in parts.iter().enumerate() {
        if is_wavelet_part(part) {
            continue;
        }
        let part_name = part_name(part);
        let mut groups: Vec<(String, [Option<usize>; 3])> = Vec::new();
        for (channel_index, channel) in part.channels.list.iter().enumerate() {
            let full = channel.name.to_string();
            let (prefix, suffix) = match full.rsplit_once('.') {
                Some((prefix, suffix)) => (prefix.to_string(), suffix),
                None => (part_name.clone(), full.as_str()),
            };
            let c = ["R", "G", "B"]
                .iter()
                .position(|s| *s == suffix)
                .ok_or_else(|| format!("channel '{full}' is not <layer>.R, .G or .B"))?;
            let group = match groups.iter().position(|(name, _)| *name == prefix) {
                Some(i) => &mut groups[i].1,
                None => {
                    groups.push((prefix.clone(), [None; 3]));
                    &mut groups.last_mut().expect("just pushed").1
                }
            };
            if group[c].replace(channel_index).is_some() {
                return Err(format!("channel '{full}' appears twice"));
            }
        }
        let size = (part.layer_size.width(), part.layer_size.height());
        for (name, channels) in groups {
            if name.is_empty() {
                return Err("an unnamed part has bare R, G, B channels".into());
            }
            if layers.iter().any(|l| l.name == name) {
                return Err(format!("layer '{name}' appears twice"));
            }
            let rgb =
                Rgb::new(index, size, channels).map_err(|m| format!("layer '{name}': {m}"))?;
            layers.push(NamedLayer {
                name,
                rgb,
                attributes: &part.own_attributes.other,
            });
        }
    }
    Ok(layers)
}

impl Rgb {
    /// The channels `channels` (indices into the part at `index`) of a `width × height`
    /// layer, each present. (That each has a sample per pixel, `blocks` checks.)
    fn new(
        index: usize,
        (width, height): (usize, usize),
        channels: [Option<usize>; 3],
    ) -> std::result::Result<Self, String> {
        let mut present = [0; 3];
        for (c, channel) in channels.into_iter().enumerate() {
            let name = ["R", "G", "B"][c];
            present[c] = channel.ok_or_else(|| format!("has no {name} channel"))?;
        }
        Ok(Rgb {
            part: index,
            channels: present,
            width,
            height,
        })
    }

    /// The layer as an array of its own, (height, width, 3), from its kept channels; every
    /// value must be finite.
    fn to_array(self, kept: &Kept) -> std::result::Result<Array3<f32>, String> {
        let channel = |c: usize| {
            let samples = kept[self.part][self.channels[c]]
                .as_ref()
                .expect("a layer out of the basis is kept");
            samples.values_as_f32()
        };
        let mut out = Vec::with_capacity(self.width * self.height * 3);
        out.extend(
            channel(0)
                .zip(channel(1))
                .zip(channel(2))
                .flat_map(|((r, g), b)| [r, g, b]),
        );
        if let Some(v) = out.iter().find(|v| !v.is_finite()) {
            return Err(format!("holds a non-finite value ({v})"));
        }
        Ok(Array3::from_shape_vec((self.height, self.width, 3), out).expect("the layer's size"))
    }
}

/// Sorts the layers by role; every layer but `env.map` must be `width × height`.
fn roles(
    layers: Vec<NamedLayer<'_>>,
    (width, height): (usize, usize),
) -> std::result::Result<Roles<'_>, String> {
    let mut roles = Roles::default();
    for layer in layers {
        let (w, h) = (layer.rgb.width, layer.rgb.height);
        if layer.name == "env.map" {
            roles.map = Some(layer.rgb);
            continue;
        }
        if (w, h) != (width, height) {
            return Err(format!(
                "layer '{}' is {w}×{h}, the basis {width}×{height}",
                layer.name
            ));
        }
        match layer.name.as_str() {
            "env.direction" => roles.directions = Some(layer.rgb),
            "env.throughput" => roles.throughput = Some(layer.rgb),
            "env.footprint" => roles.footprint = Some(layer.rgb),
            _ => roles.weighted.push(layer),
        }
    }
    Ok(roles)
}

/// Version 1: each term layer carries its own default setting, in file order.
fn per_layer_terms(
    layers: Vec<NamedLayer>,
    rig: &mut Rig,
    sh_defaults: &mut Vec<(usize, Vec3)>,
) -> std::result::Result<Weighted, String> {
    let (mut terms, mut images) = (Vec::new(), Vec::new());
    for layer in layers {
        let get = |a: &str| layer.attributes.get(&key(a));
        let at = |m: String| format!("layer '{}': {m}", layer.name);
        let term = read_term(&layer.name, &get, rig, sh_defaults).map_err(at)?;
        if terms.contains(&term) {
            return Err(at("appears twice".into()));
        }
        terms.push(term);
        images.push((layer.name, layer.rgb));
    }
    Ok(Weighted {
        terms,
        images,
        mixing: None,
    })
}

/// A term table: the terms in table order, with either their own layers or, for a compressed
/// basis, the components `pc.0` … `pc.<r−1>` and the mixing.
fn tabled(
    table: &Get,
    mut layers: Vec<NamedLayer>,
    rig: &mut Rig,
    sh_defaults: &mut Vec<(usize, Vec3)>,
) -> std::result::Result<Weighted, String> {
    let terms = read_term_table(table, rig, sh_defaults)?;
    let names = rig.light_names();
    let (order, mixing): (Vec<String>, _) = if is_compressed(table) {
        let mixing = read_mixing(table, terms.len())?;
        (
            (0..mixing.rank).map(|j| format!("pc.{j}")).collect(),
            Some(mixing),
        )
    } else {
        (terms.iter().map(|t| t.layer_name(&names)).collect(), None)
    };
    let mut images = Vec::with_capacity(order.len());
    for name in &order {
        let i = layers
            .iter()
            .position(|l| l.name == *name)
            .ok_or_else(|| format!("the layer '{name}' is missing"))?;
        let layer = layers.swap_remove(i);
        images.push((layer.name, layer.rgb));
    }
    if let Some(extra) = layers.first() {
        return Err(format!(
            "layer '{}' is neither a term of relight.terms nor a component",
            extra.name
        ));
    }
    Ok(Weighted {
        terms,
        images,
        mixing,
    })
}
