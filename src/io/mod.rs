//! Output: atomic file writes, and images as linear EXR or sRGB PNG. Exposure, clamping and the
//! sRGB curve live only here — never before the weighted sum.

mod atomic;
mod output;

pub use atomic::write_atomic;
pub use output::{read_exr_rgb, save_image, srgb_encode, to_srgb8, OutputFormat};
