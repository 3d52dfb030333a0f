//! Relighting a rendered basis over and over: a [`Relighter`] holds the basis in the precision
//! chosen for relighting and renders rigs, weights and whole sweeps into caller-owned images
//! (`relighter.rs`); `frames.rs` writes a sweep's frames into a folder.

mod relighter;

pub use relighter::Relighter;
