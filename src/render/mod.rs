//! Rendering: the [`Plan`] (which terms, what work each needs), the per-term estimators, the
//! basis renderer (rayon over tiles) and `direct`, the plain one-configuration renderer.

mod basis_render;
mod direct;
mod estimate;
mod path;
mod plan;
mod progress;
mod sampler;

pub use basis_render::render_basis;
pub use direct::render_direct;
pub use plan::{EnvironmentPlan, Estimator, Features, Plan, TermPlan, TransferPath};
pub use progress::{NoProgress, Progress};
pub use sampler::{pixel_offset, stream_sample, Stream};

/// Side of the square tiles the image is split into for rayon.
pub const TILE: u32 = 16;
