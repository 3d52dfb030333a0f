//! Sweep files: a [`Sweep`] plus how its frames are written (see `docs/format.md`).

use super::check::Check;
use super::raw::{Vec3Raw, S};
use super::Source;
use crate::error::Result;
use crate::io::check_exposure;
use crate::light::check_kelvin;
use crate::lighting::{Sweep, SweepParameter};
use glam::Vec3;
use serde::Deserialize;
use std::path::Path;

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
    axis: Option<S<Vec3Raw>>,
    endpoint: Option<S<bool>>,
    format: Option<S<String>>,
    exposure: Option<S<f64>>,
}

impl SweepFile {
    /// Reads a sweep file.
    ///
    /// ```toml
    /// frames = 36
    /// parameter = "environment.rotation"   # light.<name>.intensity | .color | .temperature | .exposure | environment.scale
    /// from = 0.0
    /// to = 360.0
    /// axis = [0.0, 1.0, 0.0]               # for environment.rotation
    /// endpoint = false                     # a full turn without repeating frame 0
    /// format = "png"                       # or "exr"
    /// exposure = 0.0
    /// ```
    pub fn load(path: &Path) -> Result<SweepFile> {
        let text = crate::io::read_text(path, "sweep file")?;
        SweepFile::from_toml(&text, &path.display().to_string())
    }

    /// Parses sweep TOML `text`, reported as `name`.
    pub fn from_toml(text: &str, name: &str) -> Result<SweepFile> {
        let source = Source {
            name: name.to_string(),
            text: text.to_string(),
        };
        let raw: RawSweep = source.parse()?;
        let check = Check { source: &source };
        let frames = check.count(&raw.frames, "frames", 1, 1_000_000)? as usize;
        let parameter = check.sweep_parameter(&raw)?;
        let sweep = Sweep {
            from: check.sweep_value(&raw.from, "from", &parameter)?,
            to: check.sweep_value(&raw.to, "to", &parameter)?,
            parameter,
            frames,
            endpoint: raw.endpoint.as_ref().is_none_or(|e| *e.get_ref()),
        };
        let format = check.frame_format(&raw)?;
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

impl Check<'_> {
    /// `parameter` (with `axis` for a rotation): what the sweep changes.
    fn sweep_parameter(&self, raw: &RawSweep) -> Result<SweepParameter> {
        let name = raw.parameter.get_ref().as_str();
        if name == "environment.scale" {
            return Ok(SweepParameter::EnvironmentScale);
        }
        if name == "environment.rotation" {
            let axis = raw.axis.as_ref().ok_or_else(|| {
                self.error(
                    &raw.parameter.span(),
                    "axis",
                    "environment.rotation needs `axis`",
                )
            })?;
            return Ok(SweepParameter::EnvironmentRotation {
                axis: self.nonzero(axis, "axis")?.normalize(),
            });
        }
        let light = name.strip_prefix("light.");
        if let Some(light) = light.and_then(|l| l.strip_suffix(".color")) {
            return Ok(SweepParameter::LightColor {
                light: light.to_string(),
            });
        }
        if let Some(light) = light.and_then(|l| l.strip_suffix(".temperature")) {
            return Ok(SweepParameter::LightTemperature {
                light: light.to_string(),
            });
        }
        if let Some(light) = light.and_then(|l| l.strip_suffix(".exposure")) {
            return Ok(SweepParameter::LightExposure {
                light: light.to_string(),
            });
        }
        if let Some(light) = light.and_then(|l| {
            l.strip_suffix(".intensity")
                .or_else(|| l.strip_suffix(".irradiance"))
        }) {
            return Ok(SweepParameter::LightIntensity {
                light: light.to_string(),
            });
        }
        Err(self.error(&raw.parameter.span(), "parameter", format!("unknown parameter '{name}' (light.<name>.intensity, light.<name>.color, light.<name>.temperature, light.<name>.exposure, environment.scale, environment.rotation)")))
    }

    /// `from` or `to`: an RGB triple for a colour, else a number (splatted); finite and, but
    /// for a rotation angle, non-negative.
    fn sweep_value(
        &self,
        v: &S<toml::Value>,
        key: &str,
        parameter: &SweepParameter,
    ) -> Result<Vec3> {
        let colour = matches!(parameter, SweepParameter::LightColor { .. });
        let bad = || {
            self.error(
                &v.span(),
                key,
                if colour {
                    "must be an RGB triple [r, g, b]"
                } else {
                    "must be a number"
                },
            )
        };
        let number = |x: &toml::Value| x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
        let out = match (v.get_ref(), colour) {
            (toml::Value::Array(a), true) if a.len() == 3 => {
                let c: Option<Vec<f64>> = a.iter().map(number).collect();
                let c = c.ok_or_else(bad)?;
                Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32)
            }
            (x, false) => Vec3::splat(number(x).ok_or_else(bad)? as f32),
            _ => return Err(bad()),
        };
        match parameter {
            SweepParameter::LightTemperature { .. } => {
                check_kelvin(out.x as f64).map_err(|m| self.error(&v.span(), key, m))?;
            }
            SweepParameter::LightExposure { .. } => {
                check_exposure(out.x).map_err(|m| self.error(&v.span(), key, m))?;
            }
            SweepParameter::EnvironmentRotation { .. } if out.is_finite() => {}
            _ if out.is_finite() && out.min_element() >= 0.0 => {}
            _ => {
                return Err(self.error(
                    &v.span(),
                    key,
                    "must be finite and (but for a rotation angle or exposure) non-negative",
                ))
            }
        }
        Ok(out)
    }

    /// `format`: `png` (the default) or `exr`.
    fn frame_format(&self, raw: &RawSweep) -> Result<String> {
        let format = raw
            .format
            .as_ref()
            .map_or("png".to_string(), |f| f.get_ref().clone());
        if format != "png" && format != "exr" {
            let span = raw.format.as_ref().map(|f| f.span()).unwrap_or_default();
            return Err(self.error(
                &span,
                "format",
                format!("unknown format '{format}' (png, exr)"),
            ));
        }
        Ok(format)
    }
}
