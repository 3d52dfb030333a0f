//! The lighting state a basis is relit with, beside nothing that renders: the [`Rig`] (every
//! light's intensity, colour and on/off state, the ambient colour, the environment's
//! coefficients, rotation and scale), the [`TermId`] of each basis image and its [`Weight`], and
//! [`Sweep`]s (lazy sequences of rigs). The renderer, the basis file and the relighter all use
//! these types; none of them is needed to define them.

mod cube_light;
mod rig;
mod sweep;
mod term;

pub use cube_light::CubeLight;
pub use rig::{AmbientSetting, EnvironmentSetting, LightSetting, LightType, Rig, Weight};
pub use sweep::{Sweep, SweepParameter};
pub use term::{Source, TermId};
