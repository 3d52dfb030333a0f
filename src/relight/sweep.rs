//! Sweeps: a lazily evaluated sequence of rigs that varies one parameter of a base rig — a
//! light's intensity or colour ramp, the environment's scale, or its rotation angle (a
//! turntable). Frame i takes `t = i/(N−1)` (or `i/N` without the end point, so that a 360° turn
//! does not repeat its first frame) and interpolates linearly from `from` to `to`.

use super::Rig;
use crate::error::{Error, Result};
use crate::scene::check::Check;
use crate::scene::raw::S;
use crate::scene::Source;
use crate::sh::rotation_from_axis_angle;
use glam::Vec3;
use serde::Deserialize;
use std::path::Path;

/// What a sweep varies.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepParameter {
    /// `light.<name>.intensity` (or `.irradiance`): a scalar ramp.
    LightIntensity { light: String },
    /// `light.<name>.color`: an RGB ramp.
    LightColor { light: String },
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

/// A sweep file: the sweep plus how frames are written.
#[derive(Clone, Debug)]
pub struct SweepFile {
    pub sweep: Sweep,
    /// `png` or `exr`.
    pub format: String,
    pub exposure: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    frames: S<i64>,
    parameter: S<String>,
    from: S<toml::Value>,
    to: S<toml::Value>,
    axis: Option<S<[f64; 3]>>,
    endpoint: Option<S<bool>>,
    format: Option<S<String>>,
    exposure: Option<S<f64>>,
}

impl SweepFile {
    /// Reads a sweep file.
    ///
    /// ```toml
    /// frames = 36
    /// parameter = "environment.rotation"   # light.<name>.intensity | light.<name>.color | environment.scale
    /// from = 0.0
    /// to = 360.0
    /// axis = [0.0, 1.0, 0.0]               # for environment.rotation
    /// endpoint = false                     # a full turn without repeating frame 0
    /// format = "png"                       # or "exr"
    /// exposure = 0.0
    /// ```
    pub fn load(path: &Path) -> Result<SweepFile> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::file(path, format!("cannot read sweep file: {e}")))?;
        SweepFile::from_toml(&text, &path.display().to_string())
    }

    pub fn from_toml(text: &str, name: &str) -> Result<SweepFile> {
        let source = Source {
            name: name.to_string(),
            text: text.to_string(),
        };
        let raw: RawSweep = source.parse()?;
        let check = Check { source: &source };
        let frames = check.count(&raw.frames, "frames", 1, 1_000_000)? as usize;
        let name = raw.parameter.get_ref().as_str();
        let parameter = if name == "environment.scale" {
            SweepParameter::EnvironmentScale
        } else if name == "environment.rotation" {
            let axis = raw.axis.as_ref().ok_or_else(|| {
                check.error(
                    &raw.parameter.span(),
                    "axis",
                    "environment.rotation needs `axis`",
                )
            })?;
            SweepParameter::EnvironmentRotation {
                axis: check.nonzero(axis, "axis")?.normalize(),
            }
        } else if let Some(light) = name
            .strip_prefix("light.")
            .and_then(|l| l.strip_suffix(".color"))
        {
            SweepParameter::LightColor {
                light: light.to_string(),
            }
        } else if let Some(light) = name.strip_prefix("light.").and_then(|l| {
            l.strip_suffix(".intensity")
                .or_else(|| l.strip_suffix(".irradiance"))
        }) {
            SweepParameter::LightIntensity {
                light: light.to_string(),
            }
        } else {
            return Err(check.error(&raw.parameter.span(), "parameter", format!("unknown parameter '{name}' (light.<name>.intensity, light.<name>.color, environment.scale, environment.rotation)")));
        };
        let colour = matches!(parameter, SweepParameter::LightColor { .. });
        let value = |v: &S<toml::Value>, key: &str| -> Result<Vec3> {
            let bad = || {
                check.error(
                    &v.span(),
                    key,
                    if colour {
                        "must be an RGB triple [r, g, b]"
                    } else {
                        "must be a number"
                    },
                )
            };
            let number =
                |x: &toml::Value| x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
            let out = match (v.get_ref(), colour) {
                (toml::Value::Array(a), true) if a.len() == 3 => {
                    let c: Option<Vec<f64>> = a.iter().map(number).collect();
                    let c = c.ok_or_else(bad)?;
                    Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32)
                }
                (x, false) => Vec3::splat(number(x).ok_or_else(bad)? as f32),
                _ => return Err(bad()),
            };
            if !out.is_finite() || (name != "environment.rotation" && out.min_element() < 0.0) {
                return Err(check.error(
                    &v.span(),
                    key,
                    "must be finite and (but for a rotation angle) non-negative",
                ));
            }
            Ok(out)
        };
        let sweep = Sweep {
            parameter,
            from: value(&raw.from, "from")?,
            to: value(&raw.to, "to")?,
            frames,
            endpoint: raw.endpoint.as_ref().is_none_or(|e| *e.get_ref()),
        };
        let format = raw
            .format
            .as_ref()
            .map_or("png".to_string(), |f| f.get_ref().clone());
        if format != "png" && format != "exr" {
            let span = raw.format.as_ref().map(|f| f.span()).unwrap_or_default();
            return Err(check.error(
                &span,
                "format",
                format!("unknown format '{format}' (png, exr)"),
            ));
        }
        let exposure = raw
            .exposure
            .as_ref()
            .map(|e| check.finite(e, "exposure"))
            .transpose()?
            .unwrap_or(0.0);
        Ok(SweepFile {
            sweep,
            format,
            exposure,
        })
    }
}
