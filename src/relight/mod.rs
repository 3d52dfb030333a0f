//! Relighting: weights from a rig (`rig.rs`), lighting files that change the rig
//! (`lighting.rs`), and the weighted-sum kernel (`kernel.rs`).

mod kernel;
mod lighting;
mod rig;

pub use kernel::relight_into;
pub use lighting::Lighting;
pub use rig::{AmbientSetting, EnvironmentSetting, LightSetting, LightType, Rig, Weight};
