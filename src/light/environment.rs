//! Environment lighting (the notes' "Environment Map": light from all directions, still
//! distant): radiance `L(ω)` from a lat-long map (a file or the procedural sky) or given directly
//! as SH coefficients, scaled, rotated (`L'(ω) = scale · L(R⁻¹ω)`), optionally windowed against
//! ringing. Its basis terms are `sh.<l>.<m>` (transfer of `Y_lm`) plus the exact direction term
//! for camera rays that escape.

use crate::environment::{LatLong, WaveletSettings};
use crate::sh::{ShRgb, Window};
use glam::Mat3;
use std::sync::Arc;

/// Where the environment's radiance comes from.
#[derive(Clone, Debug)]
pub enum EnvironmentSource {
    /// A lat-long map (from a file, or the rasterised procedural sky); `origin` names it.
    Map { map: Arc<LatLong>, origin: String },
    /// SH coefficients in the format's order (index l² + l + m), RGB.
    Sh(ShRgb),
}

/// The scene's `[environment]`.
#[derive(Clone, Debug)]
pub struct Environment {
    pub source: EnvironmentSource,
    pub scale: f32,
    /// Whether the SH transfer includes occlusion (cast shadows of the environment).
    pub shadows: bool,
    /// The lighting is rotated by this matrix: light from ω arrives from `rotation · ω`.
    pub rotation: Mat3,
    pub window: Window,
    /// `basis`: which basis carries its transport (SH terms, or the wavelet transport).
    pub basis: BasisChoice,
    /// `cube_size`, `wavelet_threshold`, `wavelet_kept`, `wavelet_samples`: the wavelet
    /// basis's knobs (used when the basis is, or `auto` picks, the wavelet basis).
    pub wavelet: WaveletSettings,
}

/// `[environment] basis`: the basis of the environment's transport.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum BasisChoice {
    /// SH terms `sh.<l>.<m>` (the default).
    #[default]
    Sh,
    /// Haar wavelets on a cube map: all-frequency, for suns and windows.
    Wavelet,
    /// The wavelet basis where the map's power is concentrated (a sun), else SH. `share`: the
    /// share of the map's power in its brightest 0.1% of solid angle
    /// ([`LatLong::power_share`], measured once when the scene is read); `None` for inline SH.
    Auto { share: Option<f64> },
}

/// The names of the SH windows in scene, lighting and basis files.
pub const WINDOW_NAMES: [(&str, Window); 3] = [
    ("none", Window::None),
    ("hanning", Window::Hanning),
    ("lanczos", Window::Lanczos),
];

/// The file name of `window`.
pub fn window_name(window: Window) -> &'static str {
    WINDOW_NAMES
        .iter()
        .find(|(_, w)| *w == window)
        .map_or("none", |(n, _)| n)
}

/// The window called `name`.
pub fn parse_window(name: &str) -> Option<Window> {
    WINDOW_NAMES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, w)| *w)
}
