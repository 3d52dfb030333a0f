//! Relighting a rendered basis over and over: a [`Relighter`] holds the basis in the precision
//! chosen for relighting and renders rigs, weights and whole sweeps into caller-owned images
//! (`relighter.rs`); `frames.rs` writes a sweep's frames into a folder.

mod frames;
mod relighter;

pub use frames::{frame_path, write_frames, FramesWritten};
pub use relighter::Relighter;
