//! Environment map files: lat-long OpenEXR (through `exr`) and Radiance `.hdr` (through `image`),
//! chosen by extension, decoded into a [`LatLong`] of linear RGB radiance (W·sr⁻¹·m⁻²).
//!
//! Conventions (docs/format.md): row 0 of the file is the top row of the map (+y), column 0 is
//! u = 0 (−z); the map must be exactly twice as wide as it is tall. OpenEXR: the first layer with
//! R, G and B channels (any of f16, f32, u32; alpha and other channels are ignored), at its
//! largest resolution level, in any compression `exr` 1.74 decodes (NONE, RLE, ZIPS, ZIP, PIZ,
//! PXR24, B44, B44A, DWAA, DWAB); a compression it cannot decode (HTJ2K) is named in the error.
//! Radiance: RGBE, standard orientation (`-Y H +X W`).
//!
//! Every radiance must be finite and non-negative: the first offending texel is named by its
//! column i and row j. Real maps carry tiny negative channels (lossy compression, out-of-gamut
//! colours): those within [`NEGATIVE_TOLERANCE`] × the map's mean radiance are set to 0.
//! Errors are one line, `path: message`.

use super::LatLong;
use crate::error::{Error, Result};
use exr::meta::attribute::EnvironmentMap;
use exr::prelude::traits::*;
use exr::prelude::{Compression, RgbaChannels, Vec2};
use glam::Vec3;
use std::io::Cursor;
use std::path::Path;

/// The compressions `exr` 1.74 decodes, for error messages.
const READABLE: &str = "NONE, RLE, ZIPS, ZIP, PIZ, PXR24, B44, B44A, DWAA, DWAB";

/// Reads a lat-long radiance map: `.exr` (OpenEXR) or `.hdr` (Radiance RGBE), by extension.
///
/// ```no_run
/// let sky = relight::environment::load_map("scenes/env/courtyard_256.exr".as_ref())?;
/// assert_eq!(sky.width, 2 * sky.height);
/// # Ok::<(), relight::Error>(())
/// ```
pub fn load_map(path: &Path) -> Result<LatLong> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let is_exr = match extension.as_deref() {
        Some("exr") => true,
        Some("hdr") => false,
        other => {
            let got = other.map_or("no extension".to_owned(), |e| format!("'.{e}'"));
            return Err(Error::file(
                path,
                format!("an environment map must be a lat-long OpenEXR (.exr) or Radiance (.hdr) file, not {got}"),
            ));
        }
    };
    let bytes = crate::io::read_input(path, "environment map", crate::io::BINARY_CAP)?;
    let (width, height, mut data) = if is_exr {
        decode_exr(path, &bytes)?
    } else {
        decode_hdr(path, &bytes)?
    };
    validate(path, width, height, &mut data)?;
    Ok(LatLong {
        width,
        height,
        data,
    })
}

/// Writes `map` as an f32 RGB OpenEXR (ZIP, lossless, tagged `envmap = latlong`), atomically:
/// on failure no partial file is left. Non-finite radiance is refused.
pub fn save_map(map: &LatLong, path: &Path) -> Result<()> {
    if !path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
    {
        return Err(Error::file(
            path,
            "a map is written as OpenEXR: the output must end in .exr",
        ));
    }
    if map.data.len() != map.width * map.height || map.width == 0 {
        return Err(Error::file(
            path,
            format!(
                "map of {}×{} has {} texels",
                map.width,
                map.height,
                map.data.len()
            ),
        ));
    }
    if let Some(k) = map.data.iter().position(|v| !v.is_finite()) {
        let (i, j) = (k % map.width, k / map.width);
        let v = map.data[k];
        return Err(Error::file(
            path,
            format!("refusing to write non-finite radiance {v} at texel ({i}, {j})"),
        ));
    }
    use exr::prelude::{Encoding, Image, Layer, LayerAttributes, LineOrder, SpecificChannels};
    crate::io::write_atomic(path, |w| {
        let width = map.width;
        let pixels = SpecificChannels::rgb(|p: Vec2<usize>| {
            let v = map.data[p.y() * width + p.x()];
            (v.x, v.y, v.z)
        });
        let attributes = LayerAttributes {
            environment_map: Some(EnvironmentMap::LatitudeLongitude),
            ..LayerAttributes::default()
        };
        let encoding = Encoding {
            line_order: LineOrder::Increasing,
            ..Encoding::SMALL_LOSSLESS
        };
        let layer = Layer::new((map.width, map.height), attributes, encoding, pixels);
        crate::io::write_exr(&Image::from_layer(layer), w)
            .map_err(|e| Error::file(path, format!("cannot write EXR: {e}")))
    })
}

/// Decodes the first RGB layer of an OpenEXR file.
fn decode_exr(path: &Path, bytes: &[u8]) -> Result<(usize, usize, Vec<Vec3>)> {
    if !bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        return Err(Error::file(
            path,
            "not an OpenEXR file (it does not start with the OpenEXR magic number)",
        ));
    }
    if let Ok(meta) = exr::meta::MetaData::read_from_buffered(bytes, false) {
        for header in &meta.headers {
            let size = header.layer_size;
            check_map_budget(path, size.width(), size.height())?;
        }
    }
    // Each texel marked as it is set: `exr` places a block where the block says, so in a file
    // with one block's position written over another's, the other block's texels are never set.
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size: Vec2<usize>, _: &RgbaChannels| Texels {
                width: size.width(),
                data: vec![Vec3::ZERO; size.area()],
                set: vec![false; size.area()],
            },
            |texels: &mut Texels, p: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
                let i = p.y() * texels.width + p.x();
                texels.data[i] = Vec3::new(r, g, b);
                texels.set[i] = true;
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| Error::file(path, explain_exr_error(bytes, e)))?;
    let layer = image.layer_data;
    if layer.attributes.environment_map == Some(EnvironmentMap::Cube) {
        return Err(Error::file(
            path,
            "this OpenEXR is a cube map (envmap = cube); a lat-long map is required",
        ));
    }
    let (width, height) = (layer.size.width(), layer.size.height());
    let texels = layer.channel_data.pixels;
    if let Some(i) = texels.set.iter().position(|set| !set) {
        let (x, y) = (i % width, i / width);
        return Err(Error::file(
            path,
            format!(
                "corrupt OpenEXR ({}): texel ({x}, {y}) is in no block of the file (a block is missing, or another comes twice)",
                compression_of(bytes)
            ),
        ));
    }
    Ok((width, height, texels.data))
}

/// A map's texels as the decoder sets them, row by row, and which of them it has set.
struct Texels {
    width: usize,
    data: Vec<Vec3>,
    set: Vec<bool>,
}

/// The compression of the file's first part, named for an error ("ZIP compression"), or what
/// its raw header says where `exr` cannot read the header.
fn compression_of(bytes: &[u8]) -> String {
    let compression = match exr::meta::MetaData::read_from_buffered(bytes, false) {
        Ok(meta) => meta
            .headers
            .first()
            .map(|h| compression_name(h.compression).to_owned()),
        Err(_) => raw_compression_code(bytes).map(|code| match CODES.get(code as usize) {
            Some(name) => format!("{name} compression"),
            None => format!("unknown compression code {code}"),
        }),
    };
    compression.unwrap_or_else(|| "unknown compression".into())
}

/// Turns an `exr` error into a sentence that names the file's compression where it matters.
fn explain_exr_error(bytes: &[u8], error: exr::error::Error) -> String {
    use exr::error::Error as ExrError;
    let compression = compression_of(bytes);
    match error {
        ExrError::NotSupported(message) => {
            format!("cannot decode this OpenEXR ({compression}; readable: {READABLE}): {message}")
        }
        ExrError::Invalid(message)
            if message.contains("no layer") || message.contains("channel") =>
        {
            format!("no layer with R, G and B channels in this OpenEXR ({message})")
        }
        ExrError::Invalid(message) => {
            format!("truncated or corrupt OpenEXR ({compression}): {message}")
        }
        ExrError::Io(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            format!("truncated OpenEXR ({compression}): the file ends early")
        }
        other => format!("cannot read OpenEXR ({compression}): {other}"),
    }
}

/// The OpenEXR names of compression codes 0..=11.
const CODES: [&str; 12] = [
    "NONE", "RLE", "ZIPS", "ZIP", "PIZ", "PXR24", "B44", "B44A", "DWAA", "DWAB", "HTJ2K256",
    "HTJ2K32",
];

/// The OpenEXR name of a compression.
fn compression_name(compression: Compression) -> &'static str {
    match compression {
        Compression::Uncompressed => "NONE compression",
        Compression::RLE => "RLE compression",
        Compression::ZIP1 => "ZIPS compression",
        Compression::ZIP16 => "ZIP compression",
        Compression::PIZ => "PIZ compression",
        Compression::PXR24 => "PXR24 compression",
        Compression::B44 => "B44 compression",
        Compression::B44A => "B44A compression",
        Compression::DWAA(_) => "DWAA compression",
        Compression::DWAB(_) => "DWAB compression",
        Compression::HTJ2K256 => "HTJ2K256 compression",
        Compression::HTJ2K32 => "HTJ2K32 compression",
    }
}

/// The byte of the first header's `compression` attribute, found by its name and type, for
/// files whose header `exr` refuses (an unknown compression code).
fn raw_compression_code(bytes: &[u8]) -> Option<u8> {
    let key = b"compression\0compression\0";
    let at = bytes.windows(key.len()).position(|w| w == key)?;
    bytes.get(at + key.len() + 4).copied() // after the u32 attribute size
}

/// Decodes a Radiance RGBE file.
fn decode_hdr(path: &Path, bytes: &[u8]) -> Result<(usize, usize, Vec<Vec3>)> {
    use image::ImageDecoder;
    let decoder = image::codecs::hdr::HdrDecoder::new(Cursor::new(bytes))
        .map_err(|e| Error::file(path, format!("not a Radiance HDR file ({e})")))?;
    let (width, height) = decoder.dimensions();
    let (width, height) = (width as usize, height as usize);
    check_map_budget(path, width, height)?;
    let mut raw = vec![0u8; decoder.total_bytes() as usize];
    decoder.read_image(&mut raw).map_err(|e| {
        Error::file(
            path,
            format!("truncated or corrupt Radiance HDR file ({e})"),
        )
    })?;
    let data = raw
        .chunks_exact(12)
        .map(|p| {
            let f = |k: usize| f32::from_ne_bytes([p[k], p[k + 1], p[k + 2], p[k + 3]]);
            Vec3::new(f(0), f(4), f(8))
        })
        .collect();
    Ok((width, height, data))
}

/// The memory a decoded map of `width × height` takes (RGB f32 texels, twice: decoded and kept)
/// must fit the budget; checked from the declared size, before anything is allocated.
fn check_map_budget(path: &Path, width: usize, height: usize) -> Result<()> {
    let bytes = width as u128 * height as u128 * 12 * 2;
    crate::io::check_budget(
        &path.display().to_string(),
        &format!("a {width}×{height} environment map"),
        bytes,
    )?;
    // The shape too, before decoding: a header declaring 9000000 × 30 is refused at once.
    check_shape(path, width, height)
}

/// Negative channels down to `−NEGATIVE_TOLERANCE ×` the larger of the map's mean radiance and
/// the texel's own brightest channel are noise (lossy compression, out-of-gamut colours
/// converted to Rec.709: a camera-made night sky has texels like (0.31, 0.23, −0.0016) in a map
/// of mean 0.02) and are set to 0, with a warning that counts them and the energy removed; the
/// shipped maps reach −2.7·10⁻³ × their mean (forest.exr: −0.0022). Anything more negative is an
/// error. Clamping rather than keeping them: `direct` importance-samples the map by luminance,
/// which needs non-negative texels, and the energy removed is stated.
pub const NEGATIVE_TOLERANCE: f32 = 1e-2;

/// The largest radiance a map texel may have: 1e30, the top of the intensity range the engine
/// is built for. Beyond about 1e37 the SH coefficients (`Σ L·Y·ΔΩ`, |Y| up to 0.9 at order 30
/// times 4π) and scaled weights would overflow f32 to infinity.
pub const MAX_RADIANCE: f32 = 1e30;

/// Checks the 2:1 shape and that every radiance is finite, at most [`MAX_RADIANCE`] and
/// non-negative (up to [`NEGATIVE_TOLERANCE`], whose noise is set to 0 with a warning).
fn validate(path: &Path, width: usize, height: usize, data: &mut [Vec3]) -> Result<()> {
    check_shape(path, width, height)?;
    let bad = |what: &str, k: usize, v: Vec3| texel_error(path, width, what, k, v);
    if let Some(k) = data.iter().position(|v| !v.is_finite()) {
        return Err(bad("non-finite", k, data[k]));
    }
    if let Some(k) = data
        .iter()
        .position(|v| v.abs().max_element() > MAX_RADIANCE)
    {
        return Err(bad(
            &format!("above the largest supported ({MAX_RADIANCE:e})"),
            k,
            data[k],
        ));
    }
    clamp_negative_noise(path, width, data)
}

/// Sets small negative channels (noise, [`NEGATIVE_TOLERANCE`]) to 0 with one warning that
/// counts them and the share of radiance removed; a larger negative is an error.
fn clamp_negative_noise(path: &Path, width: usize, data: &mut [Vec3]) -> Result<()> {
    let mean =
        data.iter().map(|v| v.as_dvec3().element_sum()).sum::<f64>() / (3 * data.len()) as f64;
    let (mut clamped, mut removed, mut total) = (0usize, 0f64, 0f64);
    for (k, v) in data.iter_mut().enumerate() {
        let scale = (mean as f32).max(v.max_element()).max(0.0);
        if v.min_element() < -NEGATIVE_TOLERANCE * scale {
            return Err(texel_error(path, width, "negative", k, *v));
        }
        total += v.abs().as_dvec3().element_sum();
        if v.min_element() < 0.0 {
            clamped += 1;
            removed += v.min(Vec3::ZERO).as_dvec3().element_sum();
            *v = v.max(Vec3::ZERO);
        }
    }
    if clamped > 0 {
        crate::io::warn(&format!(
            "{}: {clamped} texel(s) had small negative channels (noise); set to 0, which changes the map's summed radiance by {:.1e} of its total",
            path.display(),
            -removed / total.max(f64::MIN_POSITIVE)
        ));
    }
    Ok(())
}

/// The error for texel `k` of a map `width` wide holding `what` radiance `v`.
fn texel_error(path: &Path, width: usize, what: &str, k: usize, v: Vec3) -> Error {
    let (i, j) = (k % width, k / width);
    Error::file(
        path,
        format!(
            "{what} radiance ({}, {}, {}) at texel i = {i}, j = {j} (column, row from the top)",
            v.x, v.y, v.z
        ),
    )
}

/// A lat-long map is twice as wide as it is tall.
fn check_shape(path: &Path, width: usize, height: usize) -> Result<()> {
    if width == 0 || height == 0 || width != 2 * height {
        let ratio = if width == 0 || height == 0 {
            "empty".to_owned()
        } else {
            let g = gcd(width, height);
            format!("{}:{}", width / g, height / g)
        };
        return Err(Error::file(
            path,
            format!(
                "a lat-long environment map must be twice as wide as it is tall (2:1); \
                 this one is {width}×{height} ({ratio})"
            ),
        ));
    }
    Ok(())
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}
