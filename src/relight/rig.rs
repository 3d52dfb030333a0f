//! The lighting a basis can be relit with: every light's intensity, colour and on/off state, and
//! the ambient colour. A term's weight is derived from the rig, per channel.

use crate::basis::TermId;
use crate::light::LightKind;
use crate::scene::Scene;
use glam::Vec3;

/// A light's type, as far as relighting is concerned (its geometry is baked into the basis).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightType {
    Point,
    Directional,
}

impl LightType {
    pub fn name(&self) -> &'static str {
        match self {
            LightType::Point => "point",
            LightType::Directional => "directional",
        }
    }

    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "point" => Some(LightType::Point),
            "directional" => Some(LightType::Directional),
            _ => None,
        }
    }

    /// The scalar key that scales the light: `intensity` (W/sr) or `irradiance` (W/m²).
    pub fn scale_key(&self) -> &'static str {
        match self {
            LightType::Point => "intensity",
            LightType::Directional => "irradiance",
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

/// All relightable settings of a scene or basis.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    pub lights: Vec<LightSetting>,
    pub ambient: Option<AmbientSetting>,
}

/// A term's weight per RGB channel.
pub type Weight = [f32; 3];

impl Rig {
    /// The scene's own lighting.
    pub fn from_scene(scene: &Scene) -> Self {
        let lights = scene
            .lights
            .iter()
            .map(|l| LightSetting {
                name: l.name.clone(),
                kind: match l.kind {
                    LightKind::Point { .. } => LightType::Point,
                    LightKind::Directional { .. } => LightType::Directional,
                },
                intensity: l.intensity,
                color: l.color,
                enabled: true,
            })
            .collect();
        let ambient = scene.ambient.map(|a| AmbientSetting {
            color: a.color,
            enabled: true,
        });
        Rig { lights, ambient }
    }

    /// The weight of `term`: intensity × colour per channel, or zero when disabled.
    pub fn weight(&self, term: TermId) -> Weight {
        let (scaled, enabled) = match term {
            TermId::Light(i) => {
                let l = &self.lights[i];
                (l.color * l.intensity, l.enabled)
            }
            TermId::Ambient => self
                .ambient
                .map_or((Vec3::ZERO, false), |a| (a.color, a.enabled)),
        };
        if enabled {
            scaled.to_array()
        } else {
            [0.0; 3]
        }
    }

    /// The weights of `terms`, in order.
    pub fn weights(&self, terms: &[TermId]) -> Vec<Weight> {
        terms.iter().map(|&t| self.weight(t)).collect()
    }

    /// The index of the light called `name`.
    pub fn light_index(&self, name: &str) -> Option<usize> {
        self.lights.iter().position(|l| l.name == name)
    }
}
