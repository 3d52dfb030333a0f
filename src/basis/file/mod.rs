//! The basis file: an OpenEXR image that every compositor opens with one named layer per term.
//!
//! **Single-part layout** (the default, format version 3). Part 0 holds every full-resolution
//! layer as channels `<layer>.R`, `<layer>.G`, `<layer>.B`, as the OpenEXR convention has it
//! (the layer is the channel-name prefix): the terms `light.<name>`, `ambient`, `sh.<l>.<m>` — or,
//! for a compressed basis, its components `pc.0` … `pc.<r−1>` — and, with an environment,
//! `env.direction` (x, y, z of the mean escaping camera direction) and `env.throughput` (the
//! escaping fraction times the reflectance of any mirrors on the way). Part 0's header carries
//! the term table (below). When the scene's environment is a map, a second part named `env.map`
//! holds it at its own size (bare channels R, G, B); part 0's `relight.env.map_size` (v2i) states
//! that size too. A reader that sees only the first part (older Blender) sees every term; a scene
//! without a map gives a file of one part.
//!
//! **Multi-part layout** (`Layout::Multipart`, versions 1 and 2, the layout of earlier releases
//! and still read): one part per layer, named by the layer, with bare channels R, G, B; each
//! term part carries its own default setting (`relight.term`, `light_type`, `intensity`,
//! `color`, `enabled`); a compressed basis (version 2) has parts `pc.<j>` and the term table on
//! part `pc.0`. Each part is decoded on its own, so a reader that wants a few terms reads less.
//!
//! **Attributes** (all prefixed `relight.`): on the image, `version` (i32), `spp` (i32), `seed`
//! (text, decimal u64) and, with an environment, `env.scale` (f32), `env.rotation` (3×3),
//! `env.window` (text), `env.enabled` (i32). The **term table**:
//! - `terms` (string vector): the K term names (`light.<name>`, `ambient`, `sh.<l>.<m>`), in
//!   weight order;
//! - `term.<k>.term` (`light`, `ambient` or `sh`), `term.<k>.light_type` (text),
//!   `term.<k>.intensity` (f32), `term.<k>.color` (3 × f32; for SH terms the scene's unrotated
//!   coefficient), `term.<k>.enabled` (i32): term k's default setting, keyed by index so that no
//!   light name can make an attribute name exceed EXR's 255 characters;
//! - compressed only (a basis is compressed exactly when `rank` is present):
//!   `term.<k>.mixing` (OpenEXR's `floatvector`: r little-endian f32), row k of the mixing
//!   matrix M, so term k = Σ_j M[k][j] · `pc.<j>`; `rank` (i32); `singular_values` (string
//!   vector): all K singular values of the lighting-scaled basis (`compress.rs`), descending, as
//!   shortest round-trip decimals (exact f64).
//!
//! Pixels are f32 or f16 (`env.direction` and `env.map` always f32), ZIP-compressed per 16
//! scanlines: lossless, the file reads back bit-exactly. Every value read is checked: finite
//! pixels, finite and non-negative intensities, finite colours, scales and rotations.

mod attributes;
mod blocks;
mod read;
mod write;

pub use read::load;
pub use write::save;

/// Storage precision of basis pixels on disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Precision {
    #[default]
    F32,
    /// IEEE half: 11 significant bits (relative rounding error ≤ 2⁻¹¹), max 65504.
    F16,
}

/// How the layers are laid out in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Layout {
    /// One part, channels `<layer>.R/G/B` (plus a part `env.map` for a map environment).
    #[default]
    Single,
    /// One part per layer with bare R, G, B channels (the earlier layout).
    Multipart,
}

/// The format version of a multi-part basis with one part per term.
pub const MULTIPART_VERSION: i32 = 1;
/// The format version of a multi-part compressed (low-rank) basis: components and a term table.
pub const MULTIPART_COMPRESSED_VERSION: i32 = 2;
/// The format version of a single-part basis (compressed or not).
pub const SINGLE_PART_VERSION: i32 = 3;

/// Checks that `path` can name a basis file: it must end in `.exr` (a basis is an OpenEXR file;
/// writing one under another extension would mislead every reader).
pub fn check_basis_path(path: &std::path::Path) -> crate::Result<()> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
    {
        Ok(())
    } else {
        Err(crate::Error::file(
            path,
            "a basis is an OpenEXR file: the output must end in .exr",
        ))
    }
}
