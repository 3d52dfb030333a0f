//! Progress reporting, a cold edge: the CLI passes a progress bar, the library knows only this trait.

/// Receives the number of pixels finished; called from render threads.
pub trait Progress: Sync {
    /// Rendering of `total` pixels begins.
    fn start(&self, total: u64);
    /// `pixels` more are done.
    fn advance(&self, pixels: u64);
}

/// Reports nothing.
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _total: u64) {}
    fn advance(&self, _pixels: u64) {}
}
