//! `[environment]` validation, shared by scene and lighting files: where the radiance comes from
//! (a map file, inline SH coefficients or the procedural sky), scale, rotation and window.

use super::check::{present, Check};
use super::raw::{RawEnvironment, RawRotation, Vec3Raw, S};
use super::rig::AUTO_SOLID_ANGLE;
use crate::environment::{load_map, Sky};
use crate::environment::{WaveletSettings, MAX_CUBE_SIZE};
use crate::error::Result;
use crate::light::{parse_window, BasisChoice, Environment, EnvironmentSource};
use crate::sh::{rotation_from_axis_angle, rotation_from_yaw_pitch_roll, ShRgb, Window};
use glam::{Mat3, Vec3};
use std::path::Path;
use std::sync::Arc;

/// The resolution the procedural sky is rasterised at (0.35° texels).
pub const SKY_RESOLUTION: (usize, usize) = (1024, 512);

impl Check<'_> {
    /// A scene's `[environment]`.
    pub(crate) fn environment(&self, e: &S<RawEnvironment>, base: &Path) -> Result<Environment> {
        let span = e.span();
        let raw = e.get_ref();
        if let Some(v) = &raw.enabled {
            return Err(self.error(
                &v.span(),
                "environment.enabled",
                "a scene's environment is always on; disable it in a lighting file",
            ));
        }
        let source = self.environment_source(raw, base)?.ok_or_else(|| {
            self.error(
                &span,
                "environment",
                "needs one of `file`, `sh` or `type = \"sky\"`",
            )
        })?;
        let basis = self.basis_choice(raw, &source)?;
        Ok(Environment {
            source,
            scale: self.environment_scale(raw)?.unwrap_or(1.0),
            shadows: raw.shadows.as_ref().is_none_or(|s| *s.get_ref()),
            rotation: self.rotation(raw)?.unwrap_or(Mat3::IDENTITY),
            window: self.window(raw)?.unwrap_or(Window::None),
            basis,
            wavelet: self.wavelet_settings(raw)?,
        })
    }

    /// `basis = "sh" | "wavelet" | "auto"` (default SH); the wavelet basis needs a map.
    fn basis_choice(
        &self,
        raw: &RawEnvironment,
        source: &EnvironmentSource,
    ) -> Result<BasisChoice> {
        let Some(b) = &raw.basis else {
            return Ok(BasisChoice::Sh);
        };
        let choice = match b.get_ref().as_str() {
            "sh" => BasisChoice::Sh,
            "wavelet" => BasisChoice::Wavelet,
            "auto" => BasisChoice::Auto {
                share: match source {
                    EnvironmentSource::Map { map, .. } => Some(map.power_share(AUTO_SOLID_ANGLE)),
                    EnvironmentSource::Sh(_) => None,
                },
            },
            other => {
                return Err(self.error(
                    &b.span(),
                    "environment.basis",
                    format!("unknown basis '{other}' (sh, wavelet, auto)"),
                ))
            }
        };
        if choice == BasisChoice::Wavelet && matches!(source, EnvironmentSource::Sh(_)) {
            return Err(self.error(
                &b.span(),
                "environment.basis",
                "the wavelet basis needs a map (`file` or `type = \"sky\"`): inline `sh` is SH already",
            ));
        }
        Ok(choice)
    }

    /// `cube_size` (a power of two, 2…128), `wavelet_threshold` (in [0, 1]), `wavelet_kept`
    /// (1…6N²) and `wavelet_samples` (≥ 1; the render uses at most its spp), each defaulting
    /// to [`WaveletSettings::DEFAULT`].
    fn wavelet_settings(&self, raw: &RawEnvironment) -> Result<WaveletSettings> {
        let mut w = WaveletSettings::DEFAULT;
        if let Some(n) = &raw.cube_size {
            let size = self.count(n, "environment.cube_size", 2, MAX_CUBE_SIZE as i64)? as usize;
            if !size.is_power_of_two() {
                return Err(self.error(
                    &n.span(),
                    "environment.cube_size",
                    format!("must be a power of two (2, 4, … 128), got {size}"),
                ));
            }
            w.size = size;
        }
        if let Some(t) = &raw.wavelet_threshold {
            w.threshold = self.non_negative_at_most(t, "environment.wavelet_threshold", 1.0, "")?;
        }
        let texels = 6 * w.size * w.size;
        w.kept = match &raw.wavelet_kept {
            Some(k) => self.count(k, "environment.wavelet_kept", 1, texels as i64)? as usize,
            None => w.kept.min(texels),
        };
        if let Some(n) = &raw.wavelet_samples {
            w.samples = self.count(n, "environment.wavelet_samples", 1, 1 << 20)?;
        }
        Ok(w)
    }

    /// The radiance source of an `[environment]` table, if it names one; paths are relative to `base`.
    pub(crate) fn environment_source(
        &self,
        raw: &RawEnvironment,
        base: &Path,
    ) -> Result<Option<EnvironmentSource>> {
        self.check_source_keys(raw)?;
        if let Some(file) = &raw.file {
            return self.map_source(file, base).map(Some);
        }
        if let Some(sh) = &raw.sh {
            return self.sh_source(sh).map(Some);
        }
        if let Some(kind) = &raw.kind {
            return self.sky_source(kind, raw).map(Some);
        }
        Ok(None)
    }

    /// At most one of `file`, `sh` and `type`, and the sky's keys only with `type`.
    pub(crate) fn check_source_keys(&self, raw: &RawEnvironment) -> Result<()> {
        let sky_keys = [
            present("zenith", &raw.zenith),
            present("horizon", &raw.horizon),
            present("ground", &raw.ground),
            present("sun_direction", &raw.sun_direction),
            present("sun_radius", &raw.sun_radius),
            present("sun_radiance", &raw.sun_radiance),
        ];
        let sources = [
            present("file", &raw.file),
            present("sh", &raw.sh),
            present("type", &raw.kind),
        ];
        let given: Vec<_> = sources.iter().flatten().collect();
        if given.len() > 1 {
            return Err(self.error(
                &given[1].1,
                &format!("environment.{}", given[1].0),
                "give only one of `file`, `sh` or `type`",
            ));
        }
        if raw.kind.is_none() {
            if let Some((key, span)) = sky_keys.iter().flatten().next() {
                return Err(self.error(
                    span,
                    &format!("environment.{key}"),
                    "is a key of `type = \"sky\"`",
                ));
            }
        }
        Ok(())
    }

    /// `file`: an environment map read from `base`/`file`.
    fn map_source(&self, file: &S<String>, base: &Path) -> Result<EnvironmentSource> {
        let path = base.join(file.get_ref());
        let map = load_map(&path)
            .map_err(|e| self.error(&file.span(), "environment.file", e.to_string()))?;
        Ok(EnvironmentSource::Map {
            map: Arc::new(map),
            origin: file.get_ref().clone(),
        })
    }

    /// `sh`: (L+1)² inline RGB coefficients.
    fn sh_source(&self, sh: &S<Vec<Vec3Raw>>) -> Result<EnvironmentSource> {
        let coefficients = sh
            .get_ref()
            .iter()
            .map(|c| self.vec3(&S::new(sh.span(), *c), "environment.sh"))
            .collect::<Result<Vec<_>>>()?;
        let count = coefficients.len();
        let sh = ShRgb::from_coefficients(coefficients).ok_or_else(|| {
            self.error(
                &sh.span(),
                "environment.sh",
                format!("needs (L+1)² coefficients, got {count}"),
            )
        })?;
        Ok(EnvironmentSource::Sh(sh))
    }

    /// `type = "sky"`: the procedural sky, rasterised at [`SKY_RESOLUTION`].
    fn sky_source(&self, kind: &S<String>, raw: &RawEnvironment) -> Result<EnvironmentSource> {
        if kind.get_ref() != "sky" {
            return Err(self.error(
                &kind.span(),
                "environment.type",
                format!("unknown environment type '{}' (sky)", kind.get_ref()),
            ));
        }
        let sky = self.sky(raw)?;
        let map = sky.to_map(SKY_RESOLUTION.0, SKY_RESOLUTION.1);
        Ok(EnvironmentSource::Map {
            map: Arc::new(map),
            origin: "sky".to_string(),
        })
    }

    /// The sky's colours, sun direction and sun radius, each defaulting to [`Sky::default`].
    fn sky(&self, raw: &RawEnvironment) -> Result<Sky> {
        let mut sky = Sky::default();
        let colour = |v: &Option<S<Vec3Raw>>, key: &str, into: &mut Vec3| -> Result<()> {
            if let Some(v) = v {
                *into = self.color(v, &format!("environment.{key}"))?;
            }
            Ok(())
        };
        colour(&raw.zenith, "zenith", &mut sky.zenith)?;
        colour(&raw.horizon, "horizon", &mut sky.horizon)?;
        colour(&raw.ground, "ground", &mut sky.ground)?;
        colour(&raw.sun_radiance, "sun_radiance", &mut sky.sun_radiance)?;
        if let Some(d) = &raw.sun_direction {
            sky.sun_direction = self.nonzero(d, "environment.sun_direction")?.normalize();
        }
        if let Some(r) = &raw.sun_radius {
            let degrees = self.non_negative(r, "environment.sun_radius")?;
            if degrees >= 90.0 {
                return Err(self.error(
                    &r.span(),
                    "environment.sun_radius",
                    format!("must be below 90 degrees, got {degrees}"),
                ));
            }
            sky.sun_angular_radius_degrees = degrees;
        }
        Ok(sky)
    }

    pub(crate) fn environment_scale(&self, raw: &RawEnvironment) -> Result<Option<f32>> {
        raw.scale
            .as_ref()
            .map(|s| self.non_negative(s, "environment.scale"))
            .transpose()
    }

    pub(crate) fn rotation(&self, raw: &RawEnvironment) -> Result<Option<Mat3>> {
        let Some(rotation) = &raw.rotation else {
            return Ok(None);
        };
        let span = rotation.span();
        let key = "environment.rotation";
        let RawRotation {
            axis,
            degrees,
            yaw,
            pitch,
            roll,
        } = rotation.get_ref();
        let euler = [("yaw", yaw), ("pitch", pitch), ("roll", roll)];
        let angle = |name: &str, v: &Option<S<f64>>| -> Result<f32> {
            v.as_ref()
                .map_or(Ok(0.0), |v| self.finite(v, &format!("{key}.{name}")))
        };
        match (axis, degrees) {
            (Some(axis), Some(degrees)) => {
                if let Some((name, _)) = euler.iter().find(|(_, v)| v.is_some()) {
                    return Err(self.error(
                        &span,
                        key,
                        format!(
                            "give `axis` and `degrees`, or yaw/pitch/roll, not both (`{name}`)"
                        ),
                    ));
                }
                let axis = self.nonzero(axis, &format!("{key}.axis"))?;
                let degrees = self.finite(degrees, &format!("{key}.degrees"))?;
                Ok(Some(rotation_from_axis_angle(axis.normalize(), degrees)))
            }
            (None, None) if euler.iter().any(|(_, v)| v.is_some()) => {
                Ok(Some(rotation_from_yaw_pitch_roll(
                    angle("yaw", yaw)?,
                    angle("pitch", pitch)?,
                    angle("roll", roll)?,
                )))
            }
            (None, None) => Err(self.error(
                &span,
                key,
                "needs `axis` and `degrees`, or any of `yaw`, `pitch`, `roll`",
            )),
            (Some(_), None) | (None, Some(_)) => {
                let missing = if axis.is_none() { "axis" } else { "degrees" };
                Err(self.error(
                    &span,
                    &format!("{key}.{missing}"),
                    format!("missing field `{missing}`: `axis` and `degrees` go together"),
                ))
            }
        }
    }

    pub(crate) fn window(&self, raw: &RawEnvironment) -> Result<Option<Window>> {
        let Some(w) = &raw.window else {
            return Ok(None);
        };
        match parse_window(w.get_ref()) {
            Some(window) => Ok(Some(window)),
            None => Err(self.error(
                &w.span(),
                "environment.window",
                format!("unknown window '{}' (none, hanning, lanczos)", w.get_ref()),
            )),
        }
    }
}
