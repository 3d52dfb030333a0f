//! Image files: linear f32 OpenEXR, or 8-bit sRGB PNG after an exposure of `2^EV`.

use super::srgb::to_srgb8;
use super::write_atomic;
use crate::error::{Error, Result};
use crate::image::Image;
use std::path::Path;

/// The output format, chosen by the file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// Linear f32 RGB OpenEXR.
    Exr,
    /// sRGB-encoded 8-bit PNG, values clamped to [0, 1] after exposure.
    Png,
}

impl OutputFormat {
    pub fn from_path(path: &Path) -> Result<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("exr") => Ok(OutputFormat::Exr),
            Some("png") => Ok(OutputFormat::Png),
            _ => Err(Error::file(
                path,
                "output must end in .exr (linear float) or .png (sRGB)",
            )),
        }
    }
}

/// The largest exposure magnitude, in stops: `2^±64` keeps every f32 radiance a PNG can show
/// finite and non-zero after scaling, and is far past any useful exposure.
pub const MAX_EXPOSURE: f32 = 64.0;

/// Checks an exposure (EV): finite and at most [`MAX_EXPOSURE`] stops either way (NaN would
/// make every pixel black, ±inf every pixel black or white).
pub fn check_exposure(ev: f32) -> std::result::Result<f32, String> {
    if ev.is_finite() && ev.abs() <= MAX_EXPOSURE {
        Ok(ev)
    } else {
        Err(format!(
            "must be a finite number of stops between -{MAX_EXPOSURE} and {MAX_EXPOSURE}, not {ev}"
        ))
    }
}

/// Writes `image` to `path` (format from the extension), atomically. `exposure` (EV) applies to
/// PNG only: EXR output is the linear radiance itself.
pub fn save_image(image: &Image, path: &Path, exposure: f32) -> Result<()> {
    let format = OutputFormat::from_path(path)?;
    check_exposure(exposure).map_err(|m| Error::file(path, format!("exposure {m}")))?;
    if let Some(v) = image.as_slice().iter().find(|v| !v.is_finite()) {
        return Err(Error::file(
            path,
            format!("refusing to write an image with a non-finite value ({v})"),
        ));
    }
    write_atomic(path, |w| encode_image(image, format, exposure, w, path))
}

/// Encodes `image` as `format` into `w` (`exposure` for PNG only, as [`save_image`]); errors
/// name `path`. The caller checks that every value is finite.
pub fn encode_image<W: std::io::Write + std::io::Seek>(
    image: &Image,
    format: OutputFormat,
    exposure: f32,
    w: &mut W,
    path: &Path,
) -> Result<()> {
    match format {
        OutputFormat::Exr => {
            let (width, height) = (image.width() as usize, image.height() as usize);
            let data = image.as_slice();
            let pixels = exr::prelude::SpecificChannels::rgb(|p: exr::prelude::Vec2<usize>| {
                let i = 3 * (p.y() * width + p.x());
                (data[i], data[i + 1], data[i + 2])
            });
            use exr::prelude::WritableImage;
            exr::prelude::Image::from_channels((width, height), pixels)
                .write()
                .to_buffered(w)
                .map_err(|e| Error::file(path, format!("cannot write EXR: {e}")))
        }
        OutputFormat::Png => to_srgb8(image, exposure)
            .write_to(w, image::ImageFormat::Png)
            .map_err(|e| Error::file(path, format!("cannot write PNG: {e}"))),
    }
}

/// Reads the R, G, B channels of the first layer of an EXR file (for tests and tools).
pub fn read_exr_rgb(path: &Path) -> Result<Image> {
    use exr::prelude::{read_first_rgba_layer_from_file, Vec2};
    let image = read_first_rgba_layer_from_file(
        path,
        |resolution, _| Image::new(resolution.width() as u32, resolution.height() as u32),
        |img: &mut Image, p: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = img.width() as usize;
            let s = img.as_mut_slice();
            let i = 3 * (p.y() * w + p.x());
            s[i..i + 3].copy_from_slice(&[r, g, b]);
        },
    )
    .map_err(|e| Error::file(path, format!("cannot read EXR: {e}")))?;
    Ok(image.layer_data.channel_data.pixels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trip_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.exr");
        let mut img = Image::new(5, 3);
        for (i, v) in img.as_mut_slice().iter_mut().enumerate() {
            *v = (i as f32 * 0.37).sin() * 1e3;
        }
        save_image(&img, &path, 0.0).unwrap();
        assert_eq!(read_exr_rgb(&path).unwrap(), img);
    }
}
