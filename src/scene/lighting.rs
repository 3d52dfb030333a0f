//! Lighting files: what `apply` and `direct` change in a rig. Anything not named keeps its
//! value; a name the rig does not know is an error listing the known ones; a change that needs
//! a re-render (position, direction, attenuation, type) is an error that says so.

use super::check::{present, Check};
use super::raw::{RawEnvironment, Vec3Raw};
use super::Source;
use crate::error::{Error, Result};
use crate::io::check_exposure;
use crate::light::{blackbody_rgb, check_kelvin};
use crate::lighting::{EnvironmentSetting, LightSetting, Rig};
use glam::Vec3;
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLighting {
    #[serde(default)]
    light: BTreeMap<String, Spanned<RawLightChange>>,
    ambient: Option<Spanned<RawAmbientChange>>,
    environment: Option<Spanned<RawEnvironment>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLightChange {
    intensity: Option<Spanned<f64>>,
    irradiance: Option<Spanned<f64>>,
    radiance: Option<Spanned<f64>>,
    color: Option<Spanned<Vec3Raw>>,
    temperature: Option<Spanned<f64>>,
    exposure: Option<Spanned<f64>>,
    enabled: Option<Spanned<bool>>,
    position: Option<Spanned<toml::Value>>,
    direction: Option<Spanned<toml::Value>>,
    attenuation: Option<Spanned<toml::Value>>,
    range: Option<Spanned<toml::Value>>,
    inner_cone: Option<Spanned<toml::Value>>,
    outer_cone: Option<Spanned<toml::Value>>,
    corner: Option<Spanned<toml::Value>>,
    u: Option<Spanned<toml::Value>>,
    v: Option<Spanned<toml::Value>>,
    radius: Option<Spanned<toml::Value>>,
    two_sided: Option<Spanned<toml::Value>>,
    #[serde(rename = "type")]
    kind: Option<Spanned<toml::Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAmbientChange {
    color: Option<Spanned<Vec3Raw>>,
    enabled: Option<Spanned<bool>>,
    occlusion: Option<Spanned<toml::Value>>,
    occlusion_distance: Option<Spanned<toml::Value>>,
}

/// A parsed lighting file, ready to [`apply`](Lighting::apply) to a rig.
pub struct Lighting {
    source: Source,
    raw: RawLighting,
    /// The folder relative paths (an environment `file`) start from.
    base: PathBuf,
}

impl Lighting {
    /// Reads a lighting file.
    pub fn load(path: &Path) -> Result<Lighting> {
        let text = crate::io::read_text(path, "lighting file")?;
        let mut lighting = Lighting::from_toml(&text, &path.display().to_string())?;
        lighting.base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(lighting)
    }

    /// Parses lighting TOML `text`, reported as `name`.
    pub fn from_toml(text: &str, name: &str) -> Result<Lighting> {
        let source = Source {
            name: name.to_string(),
            text: text.to_string(),
        };
        let raw = source.parse()?;
        Ok(Lighting {
            source,
            raw,
            base: PathBuf::from("."),
        })
    }

    /// The rig with this file's changes.
    ///
    /// ```
    /// use relight::{lighting::{LightSetting, LightType}, Lighting, Rig};
    /// let rig = Rig {
    ///     lights: vec![LightSetting { name: "key".into(), kind: LightType::Point, intensity: 30.0, color: glam::Vec3::ONE, enabled: true }],
    ///     ambient: None,
    ///     environment: None,
    /// };
    /// let lit = Lighting::from_toml("[light.key]\nintensity = 50.0\n", "l.toml")?.apply(&rig)?;
    /// assert_eq!(lit.lights[0].intensity, 50.0);
    /// assert!(Lighting::from_toml("[light.fill]\nenabled = false\n", "l.toml")?.apply(&rig).is_err());
    /// # Ok::<(), relight::Error>(())
    /// ```
    pub fn apply(&self, rig: &Rig) -> Result<Rig> {
        self.apply_inner(rig, None)
    }

    /// [`apply`](Lighting::apply), taking environment maps from `cache` (loading and projecting
    /// each map once): the same rig, bit for bit, as without the cache.
    pub fn apply_cached(&self, rig: &Rig, cache: &MapCache) -> Result<Rig> {
        self.apply_inner(rig, Some(cache))
    }

    /// The environment map file this lighting names, as written (`[environment] file`).
    pub fn environment_file(&self) -> Option<&str> {
        let file = self.raw.environment.as_ref()?.get_ref().file.as_ref()?;
        Some(file.get_ref().as_str())
    }

    fn apply_inner(&self, rig: &Rig, cache: Option<&MapCache>) -> Result<Rig> {
        let mut out = rig.clone();
        if let Some(change) = &self.raw.environment {
            let setting = out.environment.as_mut().ok_or_else(|| {
                self.error(
                    &change.span(),
                    "environment",
                    "this basis has no environment terms (render a scene with [environment])",
                )
            })?;
            self.apply_environment(change.get_ref(), setting, cache)?;
        }
        for (name, change) in &self.raw.light {
            let index = self.light_index(rig, name, &change.span())?;
            self.apply_light(
                change.get_ref(),
                &format!("light.{name}"),
                &mut out.lights[index],
            )?;
        }
        if let Some(change) = &self.raw.ambient {
            let ambient = out.ambient.as_mut().ok_or_else(|| {
                self.error(&change.span(), "ambient", "the basis has no ambient term")
            })?;
            let change = change.get_ref();
            self.refuse_rerender(
                "ambient",
                "the ambient",
                &[
                    ("occlusion", &change.occlusion),
                    ("occlusion_distance", &change.occlusion_distance),
                ],
            )?;
            if let Some(c) = &change.color {
                ambient.color = self.check().color(c, "ambient.color")?;
            }
            if let Some(e) = &change.enabled {
                ambient.enabled = *e.get_ref();
            }
        }
        Ok(out)
    }
}

impl Lighting {
    /// The value checks every input file shares, reporting in this file.
    fn check(&self) -> Check<'_> {
        Check {
            source: &self.source,
        }
    }

    /// An error at `span` of this file, naming `key`.
    fn error(&self, span: &Range<usize>, key: &str, message: impl Into<String>) -> Error {
        self.source.error(span, key, message)
    }

    /// The index of the light `name` in `rig`; an error listing the known lights.
    fn light_index(&self, rig: &Rig, name: &str, span: &Range<usize>) -> Result<usize> {
        rig.light_index(name).ok_or_else(|| {
            let known: Vec<_> = rig.lights.iter().map(|l| l.name.as_str()).collect();
            let known = if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            };
            self.error(
                span,
                &format!("light.{name}"),
                format!("no light named '{name}' in the basis (known: {known})"),
            )
        })
    }

    /// An error at the first of `keys` (named `prefix.<key>`) the file gives: each is part of
    /// the basis (`whose` it is: "a light's", "the ambient"), so changing it needs a re-render.
    fn refuse_rerender(
        &self,
        prefix: &str,
        whose: &str,
        keys: &[(&str, &Option<Spanned<toml::Value>>)],
    ) -> Result<()> {
        match keys.iter().find_map(|(k, v)| v.as_ref().map(|v| (k, v))) {
            Some((key, v)) => Err(self.error(
                &v.span(),
                &format!("{prefix}.{key}"),
                format!("changing {whose} {key} needs a re-render (`relight render`)"),
            )),
            None => Ok(()),
        }
    }

    /// Applies `[light.<name>]` (keys named `prefix.<key>`) to `light`: its scale key (by
    /// type), colour and switch; keys that need a re-render are errors.
    fn apply_light(
        &self,
        change: &RawLightChange,
        prefix: &str,
        light: &mut LightSetting,
    ) -> Result<()> {
        self.refuse_rerender(
            prefix,
            "a light's",
            &[
                ("position", &change.position),
                ("direction", &change.direction),
                ("attenuation", &change.attenuation),
                ("range", &change.range),
                ("inner_cone", &change.inner_cone),
                ("outer_cone", &change.outer_cone),
                ("corner", &change.corner),
                ("u", &change.u),
                ("v", &change.v),
                ("radius", &change.radius),
                ("two_sided", &change.two_sided),
                ("type", &change.kind),
            ],
        )?;
        let scales = [
            ("intensity", &change.intensity),
            ("irradiance", &change.irradiance),
            ("radiance", &change.radiance),
        ];
        let mut scale = &None;
        for (key, value) in scales {
            if key == light.kind.scale_key() {
                scale = value;
            } else if let Some(v) = value {
                return Err(self.error(
                    &v.span(),
                    &format!("{prefix}.{key}"),
                    format!(
                        "a {} light is scaled by `{}`",
                        light.kind.name(),
                        light.kind.scale_key()
                    ),
                ));
            }
        }
        if let Some(v) = scale {
            let key = format!("{prefix}.{}", light.kind.scale_key());
            light.intensity = self.check().non_negative(v, &key)?;
        }
        if let Some(c) = &change.color {
            light.color = self.check().color(c, &format!("{prefix}.color"))?;
        }
        if let Some(t) = &change.temperature {
            // The blackbody's colour, times `color` when the file gives one too (as USD's
            // colorTemperature); without `color`, the temperature is the whole colour.
            let kelvin = check_kelvin(*t.get_ref())
                .map_err(|m| self.error(&t.span(), &format!("{prefix}.temperature"), m))?;
            let tint = if change.color.is_some() {
                light.color
            } else {
                Vec3::ONE
            };
            light.color = tint * blackbody_rgb(kelvin);
        }
        if let Some(e) = &change.exposure {
            // intensity × 2^exposure: exact in f32 for whole stops (a power of two).
            let stops = check_exposure(*e.get_ref() as f32)
                .map_err(|m| self.error(&e.span(), &format!("{prefix}.exposure"), m))?;
            light.intensity *= stops.exp2();
            if !light.intensity.is_finite() {
                return Err(self.error(
                    &e.span(),
                    &format!("{prefix}.exposure"),
                    "takes the intensity past the largest f32",
                ));
            }
        }
        if let Some(e) = &change.enabled {
            light.enabled = *e.get_ref();
        }
        Ok(())
    }

    /// Applies `[environment]` to `setting`: source, scale, rotation, window and switch;
    /// changing occlusion is an error (it needs a re-render).
    fn apply_environment(
        &self,
        raw: &RawEnvironment,
        setting: &mut EnvironmentSetting,
        cache: Option<&MapCache>,
    ) -> Result<()> {
        let check = self.check();
        if let Some(v) = &raw.shadows {
            return Err(check.error(
                &v.span(),
                "environment.shadows",
                "changing occlusion needs a re-render (`relight render`)",
            ));
        }
        let basis_keys = [
            present("basis", &raw.basis),
            present("cube_size", &raw.cube_size),
            present("wavelet_threshold", &raw.wavelet_threshold),
            present("wavelet_kept", &raw.wavelet_kept),
            present("wavelet_samples", &raw.wavelet_samples),
        ];
        if let Some((key, span)) = basis_keys.into_iter().flatten().next() {
            return Err(check.error(
                &span,
                &format!("environment.{key}"),
                "changing the environment's basis needs a re-render (`relight render`)",
            ));
        }
        let order = setting.sh.order;
        let fresh = match (cache, &raw.file) {
            (Some(cache), Some(file)) => {
                check.check_source_keys(raw)?;
                let key = (self.base.join(file.get_ref()), order);
                let hit = cache.lock().get(&key).cloned();
                match hit {
                    Some(fresh) => Some(fresh),
                    None => {
                        let fresh = self.fresh_setting(raw, order)?;
                        if let Some(f) = &fresh {
                            cache.lock().insert(key, f.clone());
                        }
                        fresh
                    }
                }
            }
            _ => self.fresh_setting(raw, order)?,
        };
        if let Some(fresh) = fresh {
            (setting.map, setting.sh) = (fresh.map, fresh.sh);
        }
        if let Some(scale) = check.environment_scale(raw)? {
            setting.scale = scale;
        }
        if let Some(rotation) = check.rotation(raw)? {
            setting.rotation = rotation;
        }
        if let Some(window) = check.window(raw)? {
            setting.window = window;
        }
        if let Some(e) = &raw.enabled {
            setting.enabled = *e.get_ref();
        }
        Ok(())
    }
}

impl Lighting {
    /// The setting of the source `raw` names, if any, projected at SH order `order`.
    fn fresh_setting(
        &self,
        raw: &RawEnvironment,
        order: usize,
    ) -> Result<Option<EnvironmentSetting>> {
        let source = self.check().environment_source(raw, &self.base)?;
        Ok(source.map(|s| EnvironmentSetting::new(&s, order)))
    }
}

/// Environment maps already loaded and projected, by path and SH order, for a caller that
/// applies many lighting files naming the same few maps (the viewer, once per frame).
#[derive(Default)]
pub struct MapCache {
    entries: Mutex<HashMap<(PathBuf, usize), EnvironmentSetting>>,
}

impl MapCache {
    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<(PathBuf, usize), EnvironmentSetting>> {
        // A panic while holding the lock leaves only whole entries behind.
        self.entries.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// SH coefficients as the `[environment]` table of a lighting file (`sh = [[r, g, b], …]`, in
/// the index order l² + l + m), after a `#` comment line per line of `comment`; every value is
/// printed in Rust's shortest round-trip form, so [`Lighting`] reads back the same f32s.
pub fn sh_lighting_toml(sh: &crate::sh::ShRgb, comment: &str) -> String {
    let mut out = String::new();
    for line in comment.lines() {
        out.push_str(&format!("# {line}\n"));
    }
    out.push_str("[environment]\nsh = [\n");
    for c in &sh.coefficients {
        out.push_str(&format!("  [{:?}, {:?}, {:?}],\n", c.x, c.y, c.z));
    }
    out.push_str("]\n");
    out
}
