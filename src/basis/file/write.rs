//! Writing a basis file in either layout (see the module docs of `file`).

use super::attributes::{
    check_storable, image_attributes, key, term_attributes, term_table, text, Attributes,
};
use super::{
    Layout, Precision, MULTIPART_COMPRESSED_VERSION, MULTIPART_VERSION, SINGLE_PART_VERSION,
};
use crate::basis::{index, BasisSet, WaveletTransport};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use exr::prelude::*;
use glam::Vec3;
use ndarray::ArrayView3;
use std::path::Path;

type Part = Layer<AnyChannels<FlatSamples>>;

/// One full-resolution layer to store: its name, its image and its precision on disk.
struct Plane<'a> {
    name: Text,
    image: ArrayView3<'a, f32>,
    precision: Precision,
}

/// Writes `basis` to `path` (atomically: a failure leaves no file).
pub fn save(basis: &BasisSet, path: &Path, precision: Precision, layout: Layout) -> Result<()> {
    check_storable(basis, path, precision)?;
    if basis.data.dim().0 == 0 && basis.wavelet.is_none() {
        return Err(Error::file(path, "a basis with no terms cannot be written (the scene has no lights, ambient or environment)"));
    }
    if let Some(mixing) = &basis.mixing {
        mixing
            .check(basis.terms.len(), basis.data.dim().0)
            .map_err(|e| Error::file(path, e))?;
    }
    let planes = planes(basis, path, precision)?;
    let (mut parts, version) = match layout {
        Layout::Single => (vec![single_part(basis, path, planes)?], SINGLE_PART_VERSION),
        Layout::Multipart => multipart(basis, path, planes)?,
    };
    if let Some(map) = basis.rig.environment.as_ref().and_then(|e| e.map.as_ref()) {
        let view = ArrayView3::from_shape((map.height, map.width, 3), flat(&map.data))
            .expect("a map holds width × height texels");
        let plane = Plane {
            name: Text::from(""),
            image: view,
            precision: Precision::F32,
        };
        parts.push(part(
            Some(Text::from("env.map")),
            &[plane],
            Attributes::new(),
        ));
    }
    if let Some(w) = &basis.wavelet {
        parts.extend(wavelet_parts(w, basis, precision));
    }
    let (width, height) = (basis.meta.width as usize, basis.meta.height as usize);
    let mut attributes = ImageAttributes::new(IntegerBounds::from_dimensions((width, height)));
    attributes.other = image_attributes(basis, version);
    let image = Image::from_layers(attributes, parts);
    write_atomic(path, |w| {
        crate::io::write_exr(&image, w)
            .map_err(|e| Error::file(path, format!("cannot write basis EXR: {e}")))
    })
}

/// The full-resolution layers in file order: the weighted images (terms or components), then
/// the direction term's two layers.
fn planes<'a>(basis: &'a BasisSet, path: &Path, precision: Precision) -> Result<Vec<Plane<'a>>> {
    let light_names = basis.rig.light_names();
    let mut planes = Vec::with_capacity(basis.data.dim().0 + 2);
    for j in 0..basis.data.dim().0 {
        let name = match basis.mixing {
            None => basis.terms[j].layer_name(&light_names),
            Some(_) => format!("pc.{j}"),
        };
        planes.push(Plane {
            name: text(&name, path)?,
            image: basis.stored_image(j),
            precision,
        });
    }
    if let Some(b) = &basis.background {
        planes.push(Plane {
            name: Text::from("env.direction"),
            image: b.directions.view(),
            precision: Precision::F32,
        });
        planes.push(Plane {
            name: Text::from("env.throughput"),
            image: b.throughput.view(),
            precision,
        });
        if let Some(footprint) = &b.footprint {
            planes.push(Plane {
                name: Text::from("env.footprint"),
                image: footprint.view(),
                precision: Precision::F32,
            });
        }
    }
    Ok(planes)
}

/// Entries per scan line of the `wavelet.entries` part.
const ENTRY_ROW: usize = 4096;

/// The wavelet transport as two parts: `wavelet.rows` at the basis's size, channel `count`
/// (u32: each pixel's number of entries), and `wavelet.entries`, the entries of every pixel in
/// pixel order, [`ENTRY_ROW`] per scan line (the last padded with zeros), channels `index`
/// (u32) and `R`, `G`, `B` (at the basis precision). The settings are attributes of
/// `wavelet.rows`: `relight.wavelet.size` (i32), `.threshold` (f32), `.kept` (i32), `.samples` (i32),
/// `.entries` (text, decimal u64).
fn wavelet_parts(w: &WaveletTransport, basis: &BasisSet, precision: Precision) -> [Part; 2] {
    let (width, height) = (basis.meta.width as usize, basis.meta.height as usize);
    let counts: Vec<u32> = w.rows.windows(2).map(|r| (r[1] - r[0]) as u32).collect();
    let mut rows_attributes = Attributes::new();
    rows_attributes.insert(
        key("wavelet.size"),
        AttributeValue::I32(w.settings.size as i32),
    );
    rows_attributes.insert(
        key("wavelet.threshold"),
        AttributeValue::F32(w.settings.threshold),
    );
    rows_attributes.insert(
        key("wavelet.kept"),
        AttributeValue::I32(w.settings.kept as i32),
    );
    rows_attributes.insert(
        key("wavelet.samples"),
        AttributeValue::I32(w.settings.samples as i32),
    );
    rows_attributes.insert(
        key("wavelet.entries"),
        AttributeValue::Text(Text::from(w.len().to_string().as_str())),
    );
    let encoding = Encoding {
        compression: Compression::ZIP16,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    let named = |name: &str, other: Attributes| {
        let mut a = LayerAttributes::named(Text::from(name));
        a.other = other;
        a
    };
    let rows_channels = AnyChannels::sort(SmallVec::from_vec(vec![AnyChannel::new(
        Text::from("count"),
        FlatSamples::U32(counts),
    )]));
    let rows = Layer::new(
        (width, height),
        named("wavelet.rows", rows_attributes),
        encoding,
        rows_channels,
    );
    let lines = w.len().div_ceil(ENTRY_ROW).max(1);
    let padded = lines * ENTRY_ROW;
    let mut indices: Vec<u32> = w.entries.iter().map(index).collect();
    indices.resize(padded, 0);
    let channel = |c: usize| {
        let mut v: Vec<f32> = w.entries.iter().map(|e| e[c]).collect();
        v.resize(padded, 0.0);
        match precision {
            Precision::F32 => FlatSamples::F32(v),
            Precision::F16 => FlatSamples::F16(v.into_iter().map(f16::from_f32).collect()),
        }
    };
    let entries_channels = AnyChannels::sort(SmallVec::from_vec(vec![
        AnyChannel::new(Text::from("index"), FlatSamples::U32(indices)),
        AnyChannel::new(Text::from("R"), channel(0)),
        AnyChannel::new(Text::from("G"), channel(1)),
        AnyChannel::new(Text::from("B"), channel(2)),
    ]));
    let entries = Layer::new(
        (ENTRY_ROW, lines),
        named("wavelet.entries", Attributes::new()),
        encoding,
        entries_channels,
    );
    [rows, entries]
}

/// Every plane as channels `<name>.R/G/B` of one part, which carries the term table.
fn single_part(basis: &BasisSet, path: &Path, planes: Vec<Plane>) -> Result<Part> {
    let mut table = term_table(basis, path)?;
    if let Some(map) = basis.rig.environment.as_ref().and_then(|e| e.map.as_ref()) {
        table.insert(
            key("env.map_size"),
            AttributeValue::IntVec2(Vec2(map.width as i32, map.height as i32)),
        );
    }
    // Parts of a multi-part file must be named; a lone part keeps no name, so that no reader
    // prefixes one to the layers.
    let has_map = basis
        .rig
        .environment
        .as_ref()
        .is_some_and(|e| e.map.is_some());
    let name = has_map.then(|| Text::from("basis"));
    Ok(part(name, &planes, table))
}

/// One part per plane with bare R, G, B channels: per-term attributes (version 1) or, for a
/// compressed basis, the term table on part `pc.0` (version 2).
fn multipart(basis: &BasisSet, path: &Path, planes: Vec<Plane>) -> Result<(Vec<Part>, i32)> {
    let mut table = match basis.mixing {
        Some(_) => Some(term_table(basis, path)?),
        None => None,
    };
    let mut parts = Vec::with_capacity(planes.len() + 1);
    for (j, plane) in planes.into_iter().enumerate() {
        let attributes = if j >= basis.data.dim().0 {
            Attributes::new()
        } else if let Some(table) = table.as_mut() {
            std::mem::take(table) // on pc.0 only: empty for the parts after it
        } else {
            term_attributes(basis, basis.terms[j], &key)?
        };
        let name = plane.name.clone();
        let bare = Plane {
            name: Text::from(""),
            ..plane
        };
        parts.push(part(Some(name), &[bare], attributes));
    }
    let version = match basis.mixing {
        None => MULTIPART_VERSION,
        Some(_) => MULTIPART_COMPRESSED_VERSION,
    };
    Ok((parts, version))
}

/// The channels of `planes`: `<name>.R/G/B`, or bare `R, G, B` for an empty name.
fn channels(planes: &[Plane]) -> AnyChannels<FlatSamples> {
    let mut list = SmallVec::with_capacity(3 * planes.len());
    for plane in planes {
        let prefix = plane.name.to_string();
        for (c, suffix) in ["R", "G", "B"].into_iter().enumerate() {
            let values = plane
                .image
                .slice(ndarray::s![.., .., c])
                .iter()
                .copied()
                .collect::<Vec<f32>>();
            let samples = match plane.precision {
                Precision::F32 => FlatSamples::F32(values),
                Precision::F16 => FlatSamples::F16(values.into_iter().map(f16::from_f32).collect()),
            };
            let name = if prefix.is_empty() {
                suffix.to_string()
            } else {
                format!("{prefix}.{suffix}")
            };
            list.push(AnyChannel::new(Text::from(name.as_str()), samples));
        }
    }
    AnyChannels::sort(list)
}

/// A part holding `planes` (all of one size), named or not, with attributes `other`.
fn part(name: Option<Text>, planes: &[Plane], other: Attributes) -> Part {
    let (height, width, _) = planes[0].image.dim();
    let mut attributes = match name {
        Some(name) => LayerAttributes::named(name),
        None => LayerAttributes::default(),
    };
    attributes.other = other;
    let encoding = Encoding {
        compression: Compression::ZIP16,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    Layer::new((width, height), attributes, encoding, channels(planes))
}

fn flat(data: &[Vec3]) -> &[f32] {
    // Vec3 is three f32 with no padding (glam's scalar-math Vec3 is #[repr(C)]).
    bytemuck::cast_slice(data)
}
