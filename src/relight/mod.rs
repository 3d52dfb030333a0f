//! Relighting: weights from a rig (`rig.rs`), lighting files that change the rig
//! (`lighting.rs`), and the weighted-sum kernel (`kernel.rs`).

mod kernel;
mod lighting;
mod relighter;
mod rig;
mod sweep;

pub use kernel::relight_into;
pub use lighting::Lighting;
pub use relighter::Relighter;
pub use rig::{AmbientSetting, EnvironmentSetting, LightSetting, LightType, Rig, Weight};
pub use sweep::{Sweep, SweepFile, SweepParameter};
