//! Rendering: the [`Plan`] (which terms, what work each needs), the per-term estimators, the
//! basis renderer (rayon over tiles) and `direct`, the plain one-configuration renderer.

mod basis_render;
mod camera_rays;
mod checkpoint;
mod direct;
mod estimate;
mod fingerprint;
mod path;
mod plan;
mod point_lanes;
mod progress;
mod sampler;
mod subsurface;
mod wavelet;

pub use crate::basis::{Shard, MAX_SHARDS, TILE};
pub use basis_render::{
    render_basis, render_basis_with, wavelet_bytes, RenderOptions, RenderReport,
};
pub use direct::render_direct;
pub use fingerprint::fingerprint;
pub use plan::{EnvironmentPlan, Estimator, Features, Plan, TermPlan, TransferPath};
pub use progress::{NoProgress, Progress};
pub use sampler::{pixel_offset, stream_sample, Stream, ENTRY_DEPTH};

/// The most worker threads accepted: far more than any machine's cores (each thread is an OS
/// thread with its own stack; 100000 of them exhaust the system before any work starts).
pub const MAX_THREADS: usize = 1024;

/// Checks a worker-thread count: 1 ≤ n ≤ [`MAX_THREADS`].
pub fn check_threads(n: usize) -> std::result::Result<usize, String> {
    if (1..=MAX_THREADS).contains(&n) {
        Ok(n)
    } else {
        Err(format!("must be between 1 and {MAX_THREADS}, not {n}"))
    }
}
