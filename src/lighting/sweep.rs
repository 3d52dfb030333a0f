//! Sweeps: a lazily evaluated sequence of rigs that varies one parameter of a base rig — a
//! light's intensity, colour, temperature or exposure ramp, the environment's scale, or its
//! rotation angle (a turntable). Frame i takes `t = i/(N−1)` (or `i/N` without the end point,
//! so that a 360° turn does not repeat its first frame) and interpolates linearly from `from`
//! to `to`.

use super::Rig;
use crate::error::{Error, Result};
use crate::light::blackbody_rgb;
use crate::sh::rotation_from_axis_angle;
use glam::Vec3;

/// What a sweep varies.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepParameter {
    /// `light.<name>.intensity` (or `.irradiance`): a scalar ramp.
    LightIntensity { light: String },
    /// `light.<name>.color`: an RGB ramp.
    LightColor { light: String },
    /// `light.<name>.temperature`: a ramp in kelvin; the colour becomes the blackbody's
    /// (unit luminance, [`blackbody_rgb`]).
    LightTemperature { light: String },
    /// `light.<name>.exposure`: a ramp in stops; intensity = the base's × 2^stops.
    LightExposure { light: String },
    /// `environment.scale`: a scalar ramp.
    EnvironmentScale,
    /// `environment.rotation`: degrees about `axis`, a turntable.
    EnvironmentRotation { axis: Vec3 },
}

/// A sweep of `frames` rigs from `from` to `to` (scalars use the x component).
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    pub parameter: SweepParameter,
    pub from: Vec3,
    pub to: Vec3,
    pub frames: usize,
    /// Whether the last frame lands on `to` (else the sweep stops one step short).
    pub endpoint: bool,
}

impl Sweep {
    /// The interpolation parameter of frame `i`.
    pub fn t(&self, i: usize) -> f32 {
        let steps = if self.endpoint {
            self.frames.saturating_sub(1)
        } else {
            self.frames
        };
        if steps == 0 {
            0.0
        } else {
            i as f32 / steps as f32
        }
    }

    /// The rig of frame `i`: `base` with the parameter set.
    pub fn rig(&self, base: &Rig, i: usize) -> Result<Rig> {
        let t = self.t(i);
        let value = self.from + (self.to - self.from) * t;
        let mut rig = base.clone();
        let light = |rig: &mut Rig, name: &str| -> Result<usize> {
            rig.light_index(name).ok_or_else(|| {
                Error::Invalid(format!(
                    "sweep: no light named '{name}' (known: {})",
                    base.light_names().join(", ")
                ))
            })
        };
        let no_env = || Error::Invalid("sweep: the basis has no environment".to_string());
        match &self.parameter {
            SweepParameter::LightIntensity { light: name } => {
                let k = light(&mut rig, name)?;
                rig.lights[k].intensity = value.x;
            }
            SweepParameter::LightColor { light: name } => {
                let k = light(&mut rig, name)?;
                rig.lights[k].color = value;
            }
            SweepParameter::LightTemperature { light: name } => {
                let k = light(&mut rig, name)?;
                rig.lights[k].color = blackbody_rgb(value.x as f64);
            }
            SweepParameter::LightExposure { light: name } => {
                let k = light(&mut rig, name)?;
                let intensity = base.lights[k].intensity * value.x.exp2();
                if !intensity.is_finite() {
                    return Err(Error::Invalid(format!(
                        "sweep: {} stops take light '{name}' past the largest f32",
                        value.x
                    )));
                }
                rig.lights[k].intensity = intensity;
            }
            SweepParameter::EnvironmentScale => {
                rig.environment.as_mut().ok_or_else(no_env)?.scale = value.x
            }
            SweepParameter::EnvironmentRotation { axis } => {
                let env = rig.environment.as_mut().ok_or_else(no_env)?;
                env.rotation = rotation_from_axis_angle(*axis, value.x)
                    * base
                        .environment
                        .as_ref()
                        .map_or(glam::Mat3::IDENTITY, |e| e.rotation);
            }
        }
        Ok(rig)
    }

    /// Every frame's rig, computed when asked for.
    pub fn rigs<'a>(&'a self, base: &'a Rig) -> impl Iterator<Item = Result<Rig>> + 'a {
        (0..self.frames).map(move |i| self.rig(base, i))
    }
}
