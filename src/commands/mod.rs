//! Subcommands whose handling is more than a few library calls, one file each.

pub mod compress;
pub mod info;
pub mod render;
pub mod trade;
