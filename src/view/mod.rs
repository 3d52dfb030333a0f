//! `relight view`: a browser mixer for a basis. A local server holds the basis and relights it
//! with the library's kernel for every change of the page's controls; the page sends its state
//! as lighting TOML (what "Save lighting" writes) and draws the RGBA bytes it gets back, which
//! are the bytes of the PNG `relight apply` writes for that TOML.
//!
//! Why the sum runs on the server: the page then shows `apply`'s bytes by construction, and
//! the SH rotation, the map's direction term and the sRGB encoding are the library's own code
//! (docs/viewer.md has the frame-time measurements).

mod page;
mod server;
mod viewer;

pub use server::{Reply, Request, Server, MAX_BODY};
pub use viewer::{FrameTiming, OfferedMap, Viewer};
