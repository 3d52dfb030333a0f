//! Reading a basis file of either layout (see the module docs of `file`): the parts and
//! channels are first gathered into named RGB layers, whatever the layout, then assembled.

use super::attributes::{
    is_compressed, key, read_environment, read_mixing, read_term, read_term_table, Attributes, Get,
    Header,
};
use super::{MULTIPART_COMPRESSED_VERSION, MULTIPART_VERSION, SINGLE_PART_VERSION};
use crate::basis::{entry, Background, BasisSet, Mixing, WaveletSettings, WaveletTransport};
use crate::environment::LatLong;
use crate::error::{one_line, Error, Result};
use crate::image::buffer;
use crate::lighting::{Rig, TermId};
use exr::prelude::*;
use glam::Vec3;
use ndarray::{Array3, Array4};
use std::path::Path;

type Part = Layer<AnyChannels<FlatSamples>>;
type Decoded = Image<Layers<AnyChannels<FlatSamples>>>;

/// One RGB layer of the file, from a part of its own or from the channels `<name>.R/G/B`.
struct NamedLayer<'a> {
    name: String,
    rgb: Rgb,
    /// The attributes of the part it came from.
    attributes: &'a Attributes,
}

/// Where the decoder put the R, G, B channels of one layer (part, and channel in the part),
/// each `width × height` samples (checked). A weighted layer's are moved out of the decoded
/// image into the basis ([`Rgb::move_into`]), freed one layer at a time.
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
    map: Option<LatLong>,
    directions: Option<Array3<f32>>,
    throughput: Option<Array3<f32>>,
    footprint: Option<Array3<f32>>,
}

/// What the weighted layers turn into: the terms (or components) and their layers (name and
/// channels), in order.
struct Weighted {
    terms: Vec<TermId>,
    images: Vec<(String, Rgb)>,
    mixing: Option<Mixing>,
}

/// Reads a basis file written by [`save`](super::save) in either layout, or by an earlier release.
pub fn load(path: &Path) -> Result<BasisSet> {
    let bad = |message: String| Error::file(path, message);
    let mut image = read_exr(path)?;
    let first = image
        .layer_data
        .first()
        .ok_or_else(|| bad("the EXR file has no layers".into()))?;
    // Image attributes may come back on the image or on every part: look in both.
    let global = |name: &str| {
        image
            .attributes
            .other
            .get(&key(name))
            .or_else(|| first.attributes.other.get(&key(name)))
    };
    let supported = [
        MULTIPART_VERSION,
        MULTIPART_COMPRESSED_VERSION,
        SINGLE_PART_VERSION,
    ];
    let header = Header::read(&global, &supported).map_err(bad)?;
    let (width, height) = image
        .layer_data
        .iter()
        .find(|p| !is_map_part(p) && !is_wavelet_part(p))
        .map(|p| (p.size.width(), p.size.height()))
        .ok_or_else(|| bad("the EXR file has no full-resolution part".into()))?;
    let roles = roles(named_layers(&image).map_err(bad)?, &image, (width, height)).map_err(bad)?;
    let mut rig = Rig {
        lights: Vec::new(),
        ambient: None,
        environment: None,
    };
    let mut sh_defaults = Vec::new();
    let wavelet = read_wavelet(&image, width * height).map_err(bad)?;
    let part0 = &first.attributes.other;
    let weighted = weighted(
        header.version,
        roles.weighted,
        part0,
        &mut rig,
        &mut sh_defaults,
    )
    .map_err(bad)?;
    if wavelet.is_some() && roles.map.is_none() {
        return Err(bad("a wavelet basis needs its env.map part".into()));
    }
    if !sh_defaults.is_empty() || wavelet.is_some() {
        let env = read_environment(&global, sh_defaults, roles.map).map_err(bad)?;
        rig.environment = Some(env);
    }
    let background =
        background(roles.directions, roles.throughput, roles.footprint).map_err(bad)?;
    let k = weighted.images.len();
    // Each layer moved out of the decoded image into the basis, in order: the decoded copy
    // shrinks as the basis grows.
    let mut values = buffer::with_capacity(k * height * width * 3);
    for (name, rgb) in &weighted.images {
        rgb.move_into(&mut image, &mut values)
            .map_err(|m| bad(format!("layer '{name}': {m}")))?;
    }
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

fn read_exr(path: &Path) -> Result<Image<Layers<AnyChannels<FlatSamples>>>> {
    let (file, _) = crate::io::open_input(path, "basis file", crate::io::BINARY_CAP)?;
    check_declared_size(path)?;
    read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_buffered(std::io::BufReader::new(file))
        .map_err(|e| {
            Error::file(
                path,
                format!(
                    "not a readable OpenEXR basis file: {}",
                    one_line(&e.to_string())
                ),
            )
        })
}

/// The memory the decoded parts take, from the sizes their headers declare: within the budget,
/// checked before any pixel is allocated. (A file the header reader cannot parse is left to the
/// full reader, which says what is wrong.)
fn check_declared_size(path: &Path) -> Result<()> {
    let Ok(meta) = exr::meta::MetaData::read_from_file(path, false) else {
        return Ok(());
    };
    let bytes: u128 = meta
        .headers
        .iter()
        .map(|h| h.layer_size.area() as u128 * h.channels.list.len() as u128 * 4)
        .sum();
    crate::io::check_budget(
        &path.display().to_string(),
        &format!("a basis of {} part(s)", meta.headers.len()),
        bytes * 2, // decoded samples, then the basis array they are copied into
    )
}

/// A part's name (empty for an unnamed part).
fn part_name(part: &Part) -> String {
    part.attributes
        .layer_name
        .as_ref()
        .map(Text::to_string)
        .unwrap_or_default()
}

/// The part named `name`.
fn part_named<'a>(
    image: &'a Image<Layers<AnyChannels<FlatSamples>>>,
    name: &str,
) -> Option<&'a Part> {
    image.layer_data.iter().find(|p| part_name(p) == name)
}

fn is_wavelet_part(part: &Part) -> bool {
    part_name(part).starts_with("wavelet.")
}

/// The wavelet transport from the parts `wavelet.rows` and `wavelet.entries` (see
/// `write.rs`), checked whole ([`WaveletTransport::check`]); `None` without them.
fn read_wavelet(
    image: &Image<Layers<AnyChannels<FlatSamples>>>,
    pixels: usize,
) -> std::result::Result<Option<WaveletTransport>, String> {
    let (rows, entries) = (
        part_named(image, "wavelet.rows"),
        part_named(image, "wavelet.entries"),
    );
    let (rows, entries) = match (rows, entries) {
        (None, None) => return Ok(None),
        (Some(r), Some(e)) => (r, e),
        _ => return Err("the parts wavelet.rows and wavelet.entries must come together".into()),
    };
    let attribute = |name: &str| rows.attributes.other.get(&key(name));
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
    fn channel<'p>(part: &'p Part, name: &str) -> std::result::Result<&'p FlatSamples, String> {
        part.channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .map(|c| &c.sample_data)
            .ok_or_else(|| format!("the wavelet parts have no channel '{name}'"))
    }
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
        FlatSamples::U32(v) if v.len() >= total => v[..total].to_vec(),
        _ => {
            return Err(format!(
                "wavelet.entries: index must hold {total} u32 samples"
            ))
        }
    };
    let rgb: Vec<Vec<f32>> = ["R", "G", "B"]
        .iter()
        .map(|c| {
            let samples = channel(entries, c)?;
            if samples.len() < total || matches!(samples, FlatSamples::U32(_)) {
                return Err(format!(
                    "wavelet.entries: {c} must hold {total} float samples"
                ));
            }
            Ok(samples.values_as_f32().take(total).collect())
        })
        .collect::<std::result::Result<_, String>>()?;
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
fn named_layers(image: &Decoded) -> std::result::Result<Vec<NamedLayer<'_>>, String> {
    let mut layers: Vec<NamedLayer> = Vec::new();
    for (index, part) in image.layer_data.iter().enumerate() {
        if is_wavelet_part(part) {
            continue;
        }
        let part_name = part_name(part);
        let mut groups: Vec<(String, [Option<usize>; 3])> = Vec::new();
        for (channel_index, channel) in part.channel_data.list.iter().enumerate() {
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
        let size = (part.size.width(), part.size.height());
        for (name, channels) in groups {
            if name.is_empty() {
                return Err("an unnamed part has bare R, G, B channels".into());
            }
            if layers.iter().any(|l| l.name == name) {
                return Err(format!("layer '{name}' appears twice"));
            }
            let rgb = Rgb::new(part, index, size, channels)
                .map_err(|m| format!("layer '{name}': {m}"))?;
            layers.push(NamedLayer {
                name,
                rgb,
                attributes: &part.attributes.other,
            });
        }
    }
    Ok(layers)
}

impl Rgb {
    /// The channels `channels` (indices into the `part` at `index`) of a `width × height`
    /// layer, each present and of that many samples.
    fn new(
        part: &Part,
        index: usize,
        (width, height): (usize, usize),
        channels: [Option<usize>; 3],
    ) -> std::result::Result<Self, String> {
        let mut present = [0; 3];
        for (c, channel) in channels.into_iter().enumerate() {
            let name = ["R", "G", "B"][c];
            let channel = channel.ok_or_else(|| format!("has no {name} channel"))?;
            let samples = &part.channel_data.list[channel].sample_data;
            if samples.len() != width * height {
                return Err(format!(
                    "channel {name} has {} samples, expected {}",
                    samples.len(),
                    width * height
                ));
            }
            present[c] = channel;
        }
        Ok(Rgb {
            part: index,
            channels: present,
            width,
            height,
        })
    }

    /// Appends the layer to `out` as (height, width, 3) values, moving its channels out of
    /// `image` (which keeps empty channels in their places); every value must be finite.
    fn move_into(
        &self,
        image: &mut Decoded,
        out: &mut Vec<f32>,
    ) -> std::result::Result<(), String> {
        let list = &mut image.layer_data[self.part].channel_data.list;
        let channels = self.channels.map(|c| {
            into_f32(std::mem::replace(
                &mut list[c].sample_data,
                FlatSamples::F32(Vec::new()),
            ))
        });
        append_rgb(channels, out)
    }

    /// The layer as an array of its own, (height, width, 3), copied from `image`.
    fn to_array(self, image: &Decoded) -> std::result::Result<Array3<f32>, String> {
        let list = &image.layer_data[self.part].channel_data.list;
        let channels = self.channels.map(|c| into_f32(list[c].sample_data.clone()));
        let mut out = Vec::with_capacity(self.width * self.height * 3);
        append_rgb(channels, &mut out)?;
        Ok(Array3::from_shape_vec((self.height, self.width, 3), out).expect("the layer's size"))
    }
}

/// Samples as f32: f32 ones moved, f16 and u32 ones converted.
fn into_f32(samples: FlatSamples) -> Vec<f32> {
    match samples {
        FlatSamples::F32(v) => v,
        FlatSamples::F16(v) => v.iter().map(|h| h.to_f32()).collect(),
        FlatSamples::U32(v) => v.iter().map(|&u| u as f32).collect(),
    }
}

/// Appends the channels `[r, g, b]` to `out` pixel by pixel; every value must be finite.
fn append_rgb([r, g, b]: [Vec<f32>; 3], out: &mut Vec<f32>) -> std::result::Result<(), String> {
    let start = out.len();
    out.extend(
        r.iter()
            .zip(&g)
            .zip(&b)
            .flat_map(|((&r, &g), &b)| [r, g, b]),
    );
    match out[start..].iter().find(|v| !v.is_finite()) {
        Some(v) => Err(format!("holds a non-finite value ({v})")),
        None => Ok(()),
    }
}

/// Sorts the layers by role; every layer but `env.map` must be `width × height`.
fn roles<'a>(
    layers: Vec<NamedLayer<'a>>,
    image: &Decoded,
    (width, height): (usize, usize),
) -> std::result::Result<Roles<'a>, String> {
    let mut roles = Roles::default();
    for layer in layers {
        let (w, h) = (layer.rgb.width, layer.rgb.height);
        let array = || {
            layer
                .rgb
                .to_array(image)
                .map_err(|m| format!("layer '{}': {m}", layer.name))
        };
        if layer.name == "env.map" {
            let rgb = array()?;
            let data = rgb.as_slice().expect("standard layout");
            let data = data.chunks_exact(3).map(Vec3::from_slice).collect();
            roles.map = Some(LatLong {
                width: w,
                height: h,
                data,
            });
            continue;
        }
        if (w, h) != (width, height) {
            return Err(format!(
                "layer '{}' is {w}×{h}, the basis {width}×{height}",
                layer.name
            ));
        }
        match layer.name.as_str() {
            "env.direction" => roles.directions = Some(array()?),
            "env.throughput" => roles.throughput = Some(array()?),
            "env.footprint" => roles.footprint = Some(array()?),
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
