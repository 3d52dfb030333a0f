//! The lighting a basis can be relit with: every light's intensity, colour and on/off state, and
//! the ambient colour. A term's weight is derived from the rig, per channel.

use super::TermId;
use crate::environment::LatLong;
use crate::light::EnvironmentSource;
use crate::material::shift_channels;
use crate::sh::{ShRgb, Window};
use glam::{Mat3, Vec3};
use std::sync::Arc;

/// A light's type, as far as relighting is concerned (its geometry is baked into the basis).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightType {
    Point,
    Directional,
    Spot,
    /// An area light, by its shape's name: `quad`, `disk` or `sphere`.
    Area(&'static str),
}

/// The area light shapes, by name.
pub const AREA_LIGHT_TYPES: [&str; 4] = ["quad", "disk", "sphere", "mesh"];

impl LightType {
    pub fn name(&self) -> &'static str {
        match self {
            LightType::Point => "point",
            LightType::Directional => "directional",
            LightType::Spot => "spot",
            LightType::Area(shape) => shape,
        }
    }

    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "point" => Some(LightType::Point),
            "directional" => Some(LightType::Directional),
            "spot" => Some(LightType::Spot),
            _ => AREA_LIGHT_TYPES
                .iter()
                .find(|&&t| t == name)
                .map(|&t| LightType::Area(t)),
        }
    }

    /// The scalar key that scales the light: `intensity` (W/sr: point, spot), `irradiance`
    /// (W/m²: directional) or `radiance` (W/m²/sr: area lights).
    pub fn scale_key(&self) -> &'static str {
        match self {
            LightType::Point | LightType::Spot => "intensity",
            LightType::Directional => "irradiance",
            LightType::Area(_) => "radiance",
        }
    }
}

/// One light's relightable settings.
#[derive(Clone, Debug, PartialEq)]
pub struct LightSetting {
    pub name: String,
    pub kind: LightType,
    pub intensity: f32,
    pub color: Vec3,
    pub enabled: bool,
}

/// The ambient term's setting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmbientSetting {
    pub color: Vec3,
    pub enabled: bool,
}

/// The environment's relightable settings. Radiance arriving from world direction ω is
/// `scale · L(rotationᵀ ω)`, where `L` is the map (or, without one, the SH function `sh`).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentSetting {
    /// The full-resolution map, for the exact direction term; `None` for inline SH lighting.
    pub map: Option<Arc<LatLong>>,
    /// The unrotated, unscaled radiance as SH coefficients at the basis' order.
    pub sh: ShRgb,
    pub scale: f32,
    pub rotation: Mat3,
    pub window: Window,
    pub enabled: bool,
}

impl EnvironmentSetting {
    /// The setting of `source` at SH order `order` (a map is projected; inline coefficients
    /// are truncated or zero-padded to the order).
    pub fn new(source: &EnvironmentSource, order: usize) -> Self {
        let (map, sh) = match source {
            EnvironmentSource::Map { map, .. } => (Some(map.clone()), ShRgb::project(map, order)),
            EnvironmentSource::Sh(sh) => (None, resize(sh, order)),
        };
        EnvironmentSetting {
            map,
            sh,
            scale: 1.0,
            rotation: Mat3::IDENTITY,
            window: Window::None,
            enabled: true,
        }
    }

    /// The weights of the `sh.<l>.<m>` terms, in coefficient order: rotated, windowed, scaled;
    /// zero when disabled.
    pub fn coefficients(&self) -> Vec<Vec3> {
        if !self.enabled {
            return vec![Vec3::ZERO; self.sh.coefficients.len()];
        }
        self.sh
            .rotated(self.rotation)
            .windowed(self.window)
            .scaled(self.scale)
            .coefficients
    }

    /// The radiance arriving from unit world direction `d` (zero when disabled): the map at full
    /// resolution, or the SH function where there is no map.
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        if !self.enabled {
            return Vec3::ZERO;
        }
        let local = self.rotation.transpose() * d;
        let l = match &self.map {
            Some(map) => map.lookup(local),
            None => self.sh.eval(local),
        };
        l * self.scale
    }

    /// The radiance arriving from the square of directions of half-width `half_width` about
    /// unit world direction `d`, averaged: the map's
    /// [`box_average`](crate::environment::LatLong::box_average) (rotated, scaled; zero when
    /// disabled), or the SH function at `d` where there is no map (SH is smooth already).
    pub fn radiance_box(&self, d: Vec3, half_width: f32) -> Vec3 {
        if !self.enabled {
            return Vec3::ZERO;
        }
        let local = self.rotation.transpose() * d;
        let l = match &self.map {
            Some(map) => map.box_average(local, half_width),
            None => self.sh.eval(local),
        };
        l * self.scale
    }

    /// `out[k] = self.radiance_box(dirs[k], half_widths[k])` for many directions at once, the
    /// map's squares centred by the polynomial angles
    /// ([`LatLong::box_average_many`](crate::environment::LatLong::box_average_many)).
    ///
    /// # Panics
    /// If the slices differ in length.
    pub fn radiance_box_many(&self, dirs: &[Vec3], half_widths: &[f32], out: &mut [Vec3]) {
        assert!(
            dirs.len() == out.len() && dirs.len() == half_widths.len(),
            "radiance_box_many: slice lengths differ"
        );
        let Some(map) = self.map.as_ref().filter(|_| self.enabled) else {
            for (o, (d, h)) in out.iter_mut().zip(dirs.iter().zip(half_widths)) {
                *o = self.radiance_box(*d, *h);
            }
            return;
        };
        let inverse = self.rotation.transpose();
        let mut local = [Vec3::ZERO; RADIANCE_BATCH];
        for ((o, d), h) in out
            .chunks_mut(RADIANCE_BATCH)
            .zip(dirs.chunks(RADIANCE_BATCH))
            .zip(half_widths.chunks(RADIANCE_BATCH))
        {
            let local = &mut local[..d.len()];
            local.iter_mut().zip(d).for_each(|(l, d)| *l = inverse * *d);
            map.box_average_many(local, h, o);
        }
        out.iter_mut().for_each(|o| *o *= self.scale);
    }

    /// `out[k] = self.radiance(dirs[k])`, bit for bit, for many directions at once (a map's
    /// texels are found in batches:
    /// [`LatLong::lookup_many`](crate::environment::LatLong::lookup_many)).
    ///
    /// # Panics
    /// If the slices differ in length.
    pub fn radiance_many(&self, dirs: &[Vec3], out: &mut [Vec3]) {
        assert_eq!(dirs.len(), out.len(), "radiance_many: slice lengths differ");
        if !self.enabled {
            out.fill(Vec3::ZERO);
            return;
        }
        let inverse = self.rotation.transpose();
        match &self.map {
            Some(map) => {
                // Rotate a batch onto the stack, then look it up straight into `out`.
                let mut local = [Vec3::ZERO; RADIANCE_BATCH];
                for (o, d) in out
                    .chunks_mut(RADIANCE_BATCH)
                    .zip(dirs.chunks(RADIANCE_BATCH))
                {
                    let local = &mut local[..d.len()];
                    local.iter_mut().zip(d).for_each(|(l, d)| *l = inverse * *d);
                    map.lookup_many(local, o);
                }
            }
            None => {
                for (o, d) in out.iter_mut().zip(dirs) {
                    *o = self.sh.eval(inverse * *d);
                }
            }
        }
        out.iter_mut().for_each(|o| *o *= self.scale);
    }
}

/// Directions per batch in [`EnvironmentSetting::radiance_many`] (a stack copy of the rotated
/// directions).
const RADIANCE_BATCH: usize = 64;

/// All relightable settings of a scene or basis.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    pub lights: Vec<LightSetting>,
    pub ambient: Option<AmbientSetting>,
    pub environment: Option<EnvironmentSetting>,
}

/// A term's weight per RGB channel.
pub type Weight = [f32; 3];

impl Rig {
    /// The weight of `term`: intensity × colour per channel, or zero when disabled. For SH
    /// terms prefer [`Rig::weights`], which rotates the coefficients once for all of them.
    pub fn weight(&self, term: TermId) -> Weight {
        self.weight_with(term, &self.sh_weights(&[term]))
    }

    /// The weights of `terms`, in order.
    pub fn weights(&self, terms: &[TermId]) -> Vec<Weight> {
        let sh = self.sh_weights(terms);
        terms.iter().map(|&t| self.weight_with(t, &sh)).collect()
    }

    /// The environment's coefficients, if any of `terms` needs them.
    fn sh_weights(&self, terms: &[TermId]) -> Vec<Vec3> {
        match &self.environment {
            Some(env) if terms.iter().any(|t| matches!(t.of().0, TermId::Sh { .. })) => {
                env.coefficients()
            }
            _ => Vec::new(),
        }
    }

    fn weight_with(&self, term: TermId, sh: &[Vec3]) -> Weight {
        if let (of, shift @ 1..) = term.of() {
            let w = Vec3::from(self.weight_with(of, sh));
            return shift_channels(w, shift).to_array();
        }
        let (scaled, enabled) = match term {
            TermId::Sh { .. } => (
                term.sh_index()
                    .and_then(|k| sh.get(k))
                    .copied()
                    .unwrap_or(Vec3::ZERO),
                true,
            ),
            TermId::Light(i) => {
                let l = &self.lights[i];
                (l.color * l.intensity, l.enabled)
            }
            TermId::Ambient => self
                .ambient
                .map_or((Vec3::ZERO, false), |a| (a.color, a.enabled)),
            TermId::Cross { .. } => unreachable!("cross terms take their source's weight"),
        };
        if enabled {
            scaled.to_array()
        } else {
            [0.0; 3]
        }
    }

    /// The lights' names, in index order (as [`TermId::layer_name`] takes them).
    pub fn light_names(&self) -> Vec<&str> {
        self.lights.iter().map(|l| l.name.as_str()).collect()
    }

    /// The index of the light called `name`.
    pub fn light_index(&self, name: &str) -> Option<usize> {
        self.lights.iter().position(|l| l.name == name)
    }
}

/// `sh` at `order`: higher bands dropped (SH truncation), missing ones zero.
fn resize(sh: &ShRgb, order: usize) -> ShRgb {
    let mut out = ShRgb::zero(order);
    for (o, c) in out.coefficients.iter_mut().zip(&sh.coefficients) {
        *o = *c;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The batched radiance is the per-direction radiance, bit for bit: a map with texels of
    /// distinct values (so a texel off by one shows), rotated and scaled, for directions that
    /// include exact texel edges, the poles and the seam; disabled; and SH without a map.
    #[test]
    fn radiance_many_is_radiance_bit_for_bit() {
        let (w, h) = (96, 48);
        let map = LatLong {
            width: w,
            height: h,
            data: (0..w * h)
                .map(|k| Vec3::new(k as f32, 1.0 + (k % 7) as f32, 0.5))
                .collect(),
        };
        let source = EnvironmentSource::Map {
            map: Arc::new(map),
            origin: "test".into(),
        };
        let mut env = EnvironmentSetting::new(&source, 2);
        env.rotation = Mat3::from_rotation_y(0.7) * Mat3::from_rotation_x(-0.2);
        env.scale = 1.37;
        let mut dirs: Vec<Vec3> = (0..2000)
            .map(|k| {
                let (a, b) = (k as f32 * 0.0731, k as f32 * 0.0113);
                Vec3::new(a.sin() * b.cos(), b.sin(), a.cos() * b.cos()).normalize()
            })
            .collect();
        for j in 0..=h {
            for i in (0..=w).step_by(5) {
                let edge =
                    crate::environment::direction_of(i as f64 / w as f64, j as f64 / h as f64);
                dirs.push(env.rotation * edge);
            }
        }
        dirs.extend([Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z, Vec3::X]);
        let same = |env: &EnvironmentSetting| {
            let mut many = vec![Vec3::NAN; dirs.len()];
            env.radiance_many(&dirs, &mut many);
            dirs.iter().zip(&many).all(|(d, m)| {
                env.radiance(*d).to_array().map(f32::to_bits) == m.to_array().map(f32::to_bits)
            })
        };
        assert!(same(&env), "map, rotated and scaled");
        env.enabled = false;
        assert!(same(&env), "disabled");
        env.enabled = true;
        env.map = None;
        assert!(same(&env), "SH only");
    }
}
