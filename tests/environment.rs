//! Environment maps: files (OpenEXR, Radiance, errors), the procedural sky, importance sampling.
//!
//! The four CC0 maps live in `scenes/env/` (see its README), with `courtyard_256.exr`, a 4×
//! downsampled courtyard for tests that want a small map.

use glam::{DVec3, Vec3};
use relight::environment::load_map;
use relight::environment::{LatLong, LUMINANCE};
use std::path::{Path, PathBuf};

mod common;
#[path = "environment/errors.rs"]
mod errors;
#[path = "environment/files.rs"]
mod files;
#[path = "environment/sampling.rs"]
mod sampling;
#[path = "environment/sky.rs"]
mod sky;

/// The real maps kept in `scenes/env/` (see its README).
pub const REAL_MAPS: [&str; 4] = ["city", "courtyard", "forest", "studio"];

/// `scenes/env/<name>.exr`, one of [`REAL_MAPS`].
pub fn real_map(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/env")).join(format!("{name}.exr"))
}

/// The 256×128 courtyard kept in the repository.
pub fn repo_courtyard() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/env/courtyard_256.exr"
    ))
}

/// `Σ L·ΔΩ` over the map, per channel: the exact integral of the piecewise-constant map.
pub fn power(map: &LatLong) -> DVec3 {
    let mut sum = DVec3::ZERO;
    for j in 0..map.height {
        let row: DVec3 = map.data[j * map.width..(j + 1) * map.width]
            .iter()
            .map(|v| v.as_dvec3())
            .sum();
        sum += row * map.texel_solid_angle(j);
    }
    sum
}

/// Rec.709 luminance in f64.
pub fn luminance(v: Vec3) -> f64 {
    v.as_dvec3().dot(LUMINANCE.as_dvec3())
}

/// A deterministic iid uniform stream (SplitMix64), for statistical tests where QMC would fit
/// too well to test anything.
pub struct Uniform(pub u64);

impl Uniform {
    pub fn draw(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Writes an RGB f32 EXR with the `exr` crate directly: pixel (x, y), y = 0 the first line.
pub fn write_exr(
    path: &Path,
    width: usize,
    height: usize,
    f: impl Fn(usize, usize) -> [f32; 3] + Sync,
) {
    write_exr_with(path, width, height, exr::prelude::Encoding::UNCOMPRESSED, f);
}

/// [`write_exr`] with a chosen encoding (compression).
pub fn write_exr_with(
    path: &Path,
    width: usize,
    height: usize,
    encoding: exr::prelude::Encoding,
    f: impl Fn(usize, usize) -> [f32; 3] + Sync,
) {
    use exr::prelude::*;
    let pixels = SpecificChannels::rgb(|p: Vec2<usize>| {
        let [r, g, b] = f(p.x(), p.y());
        (r, g, b)
    });
    Image::from_encoded_channels((width, height), encoding, pixels)
        .write()
        .to_file(path)
        .unwrap();
}

/// The error message of loading `path` (printed, for `--nocapture`); panics if it loads, or if
/// the message is not one line naming the file.
pub fn load_error(path: &Path) -> String {
    match load_map(path) {
        Ok(map) => panic!("{} loaded as {}×{}", path.display(), map.width, map.height),
        Err(e) => {
            let message = e.to_string();
            eprintln!("{message}");
            assert!(!message.contains('\n'), "one line: {message}");
            assert!(
                message.contains(&path.display().to_string()),
                "names the file: {message}"
            );
            message
        }
    }
}
