//! Files: bounded reading of every input (`input.rs`), atomic writes (`atomic.rs`), and images as
//! linear EXR or sRGB PNG (`output.rs`, the display encoding in `srgb.rs`). Exposure, clamping
//! and the sRGB curve live only here — never before the weighted sum.

mod atomic;
mod exr_zip;
mod input;
mod output;
mod srgb;

pub use atomic::{
    remove_temporaries_on_interrupt, stop_on_interrupt, write_atomic, INTERRUPTED_EXIT,
};
pub use exr_zip::write_image as write_exr;
pub use input::{
    check_budget, memory_budget, open_input, read_input, read_text, set_memory_budget, size,
    BINARY_CAP, MEMORY_BUDGET, TEXT_CAP,
};
pub use output::{
    check_exposure, encode_image, read_exr_rgb, save_image, OutputFormat, MAX_EXPOSURE,
};
pub use srgb::{display_byte, display_byte_fast, srgb_encode, to_srgb8, to_srgba8_into};

/// Prints a one-line warning on stderr: the one place the library speaks without being asked
/// (an input it accepted after changing it, such as map noise set to 0).
pub fn warn(message: &str) {
    eprintln!("warning: {}", crate::error::one_line(message));
}
