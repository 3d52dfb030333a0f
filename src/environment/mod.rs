//! Environment lighting: lat-long radiance maps (`map.rs`), their files (`file.rs`: OpenEXR and
//! Radiance `.hdr`), a procedural clear sky (`sky.rs`), power-preserving downsampling
//! (`resample.rs`), importance sampling ∝ luminance × solid angle (`sampling.rs`) and the
//! texel of a direction by polynomial angles with an exact fallback (`texel.rs`) and the
//! footprint average of four directions at once (`box_lanes.rs`); the cube map
//! of the wavelet basis (`cube.rs`: exact texel solid angles, resampling onto it) and the 2D Haar
//! transform of its faces (`haar.rs`).
//!
//! ```
//! use relight::environment::{MapSampler, Sky};
//! let map = Sky::default().to_map(64, 32);
//! let sampler = MapSampler::new(&map);
//! let (direction, pdf, radiance) = sampler.sample(0.5, 0.25);
//! assert!(pdf > 0.0 && radiance == map.lookup(direction));
//! ```

mod box_lanes;
mod cube;
mod file;
pub mod haar;
mod map;
mod resample;
mod sampling;
mod sky;
mod texel;

pub use cube::{Cube, MapSplat, Texel, WaveletSettings, MAX_CUBE_SIZE};
pub use file::{load_map, save_map, NEGATIVE_TOLERANCE};
pub use map::{direction_of, uv_of, LatLong};
pub use sampling::{MapSampler, LUMINANCE};
pub use sky::Sky;
