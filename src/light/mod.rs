//! Light sources. Every light type answers one question, [`LightKind::incident`]: from where, from
//! how far, and with what unit-intensity irradiance factor light reaches a point. One shared
//! estimator (`render::estimate`) turns that into radiance for every type.
//!
//! - `point` (the notes' point source): radiant intensity `I` W/sr, attenuation
//!   `1/(a0 + a1·d + a2·d²)`; `[0, 0, 1]` is the physical inverse-square law.
//! - `directional` (the notes' distant source): irradiance `E` W/m² on a surface facing it.
//! - `spot` (glTF's `KHR_lights_punctual` spot): a point light limited to a cone, full within
//!   the inner angle, none outside the outer, between them the specification's smooth falloff
//!   (a squared linear ramp in the cosine); a geometric factor, so the term stays linear.
//! - a point or spot light's optional `range` is the specification's window
//!   `clamp(1 − (d/range)⁴, 0, 1)` on top of its attenuation.
//! - `quad`, `disk`, `sphere` (`area.rs`): an emitter of radiance `L` W/m²/sr over its surface,
//!   sampled a point (or a direction) per sample: soft shadows, and seen by the camera.
//! - ambient (see [`Ambient`]): radiance `a` from every direction, no shadows: `i = aλ`.
//!
//! A light's colour may be given as a temperature (`blackbody.rs`: Planck's radiator in linear
//! Rec.709, unit luminance).

mod area;
mod blackbody;
mod environment;

pub use crate::geometry::{EmissiveMesh, Emitter};
pub use area::SHADOW_SHORTENING;

pub use blackbody::{blackbody_rgb, blackbody_xyz, check_kelvin, KELVIN_RANGE, LUMINANCE_709};
pub use environment::{parse_window, window_name, BasisChoice, Environment, EnvironmentSource};

use glam::Vec3;

/// A named light of the scene. Its basis term is rendered at `intensity = 1`, `color = [1,1,1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub name: String,
    pub kind: LightKind,
    /// `intensity` (W/sr) of a point or spot light, `irradiance` (W/m²) of a directional one,
    /// `radiance` (W/m²/sr) of an area light.
    pub intensity: f32,
    pub color: Vec3,
}

/// The geometry of a light: what a change to needs a re-render.
#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    Point {
        position: Vec3,
        attenuation: [f32; 3],
        range: Option<f32>,
    },
    /// `direction` is the unit direction the light travels.
    Directional { direction: Vec3 },
    /// A point light that shines along the unit `direction` within `cone`.
    Spot {
        position: Vec3,
        direction: Vec3,
        attenuation: [f32; 3],
        range: Option<f32>,
        cone: Cone,
    },
    /// An emitter with extent (`area.rs`).
    Area(Emitter),
}

/// A spot light's cone, as the cosines of its inner and outer half-angles (cos_inner ≥ cos_outer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    pub cos_inner: f32,
    pub cos_outer: f32,
}

impl Cone {
    /// The cone of half-angles `inner` ≤ `outer` (degrees, within 0 … 90).
    pub fn from_degrees(inner: f32, outer: f32) -> Cone {
        let cos = |d: f32| (d as f64).to_radians().cos() as f32;
        Cone {
            cos_inner: cos(inner),
            cos_outer: cos(outer),
        }
    }

    /// The fraction of the intensity sent at `cos_angle` from the axis: glTF's
    /// `t = clamp(cos·s + o, 0, 1)`, `t²`, with `s = 1/max(0.001, cos_inner − cos_outer)` and
    /// `o = −cos_outer·s`.
    #[inline]
    pub fn factor(&self, cos_angle: f32) -> f32 {
        let [scale, offset] = self.ramp();
        let t = (cos_angle * scale - offset).clamp(0.0, 1.0);
        t * t
    }

    /// The ramp of [`factor`](Self::factor): `[s, cos_outer·s]`, `t = clamp(cos·s − cos_outer·s, 0, 1)`.
    #[inline]
    pub fn ramp(&self) -> [f32; 2] {
        let scale = 1.0 / (self.cos_inner - self.cos_outer).max(0.001);
        [scale, self.cos_outer * scale]
    }
}

/// The window of a light with `range` at distance `d`: `clamp(1 − (d/range)⁴, 0, 1)`, 1
/// without a range (glTF `KHR_lights_punctual`).
#[inline]
fn range_window(range: Option<f32>, d: f32) -> f32 {
    match range {
        None => 1.0,
        Some(r) => {
            let q = (d / r) * (d / r);
            (1.0 - q * q).clamp(0.0, 1.0)
        }
    }
}

/// The unit direction from `p` to a light at `position` and its distance; `None` at the light.
#[inline]
fn towards(position: Vec3, p: Vec3) -> Option<(Vec3, f32)> {
    let to_light = position - p;
    let distance = length(to_light);
    (distance > 0.0).then(|| (to_light / distance, distance))
}

/// The attenuation `1/(a0 + a1·d + a2·d²)`.
#[inline]
fn falloff([a0, a1, a2]: [f32; 3], d: f32) -> f32 {
    1.0 / (a0 + d * (a1 + d * a2))
}

/// The ambient term: radiance `color` arriving from every direction, unshadowed (the notes'
/// model), or with `occlusion` seen through the scene's geometry (ambient occlusion).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ambient {
    pub color: Vec3,
    pub occlusion: Option<Occlusion>,
}

/// Ambient occlusion: the ambient albedo times the cosine-weighted share of directions whose
/// ray meets nothing within `distance` (infinite without a limit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Occlusion {
    pub distance: f32,
}

/// How light from a source at unit intensity arrives at a point.
#[derive(Clone, Copy, Debug)]
pub struct Incident {
    /// Unit direction from the point towards the light.
    pub wi: Vec3,
    /// Distance to the light (infinite for a distant light): a shadow ray's extent.
    pub distance: f32,
    /// Irradiance on a surface facing the light, per unit intensity.
    pub irradiance: f32,
}

impl LightKind {
    /// The type name used in scene and lighting files.
    pub fn type_name(&self) -> &'static str {
        match self {
            LightKind::Point { .. } => "point",
            LightKind::Directional { .. } => "directional",
            LightKind::Spot { .. } => "spot",
            LightKind::Area(e) => e.type_name(),
        }
    }

    /// The name of the scalar key that scales this light (`intensity`, `irradiance` or
    /// `radiance`).
    pub fn scale_key(&self) -> &'static str {
        match self {
            LightKind::Point { .. } | LightKind::Spot { .. } => "intensity",
            LightKind::Directional { .. } => "irradiance",
            LightKind::Area(_) => "radiance",
        }
    }

    /// Light arriving at `p` for the sample pair `u`: an area light's sample ([`Emitter::sample`]),
    /// every other light's [`incident`](Self::incident) (which needs no sample).
    #[inline]
    pub fn sample(&self, p: Vec3, u: (f32, f32)) -> Option<Incident> {
        match self {
            LightKind::Area(e) => e.sample(p, u),
            _ => self.incident(p),
        }
    }

    /// Light arriving at `p`, or `None` where it cannot (a point light exactly at `p`; an area
    /// light, which needs a sample: [`sample`](Self::sample)).
    #[inline]
    pub fn incident(&self, p: Vec3) -> Option<Incident> {
        match *self {
            LightKind::Point {
                position,
                attenuation,
                range,
            } => {
                let (wi, distance) = towards(position, p)?;
                let irradiance = match range {
                    None => falloff(attenuation, distance),
                    Some(_) => falloff(attenuation, distance) * range_window(range, distance),
                };
                Some(Incident {
                    wi,
                    distance,
                    irradiance,
                })
            }
            LightKind::Spot {
                position,
                direction,
                attenuation,
                range,
                cone,
            } => {
                let (wi, distance) = towards(position, p)?;
                let share = cone.factor(-wi.dot(direction)) * range_window(range, distance);
                if share <= 0.0 {
                    return None;
                }
                Some(Incident {
                    wi,
                    distance,
                    irradiance: falloff(attenuation, distance) * share,
                })
            }
            LightKind::Directional { direction } => Some(Incident {
                wi: -direction,
                distance: f32::INFINITY,
                irradiance: 1.0,
            }),
            LightKind::Area(_) => None,
        }
    }
}

/// `|v|`, also where `|v|²` leaves f32's normal range (components below ~1e-19 or above ~1e19):
/// there `v` is divided by its largest component first, so a light 1e-24 from a point is
/// 1e-24 away, not 0. Equal to `v.length()` wherever `|v|²` is a normal f32.
#[inline]
pub(crate) fn length(v: Vec3) -> f32 {
    let squared = v.length_squared();
    if squared.is_normal() {
        return squared.sqrt();
    }
    let largest = v.abs().max_element();
    if largest == 0.0 || !largest.is_finite() {
        return largest;
    }
    (v / largest).length() * largest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_light_distance_does_not_underflow() {
        let light = LightKind::Point {
            position: Vec3::new(0.0, 1e-24, 0.0),
            attenuation: [1.0, 0.0, 0.0],
            range: None,
        };
        let incident = light.incident(Vec3::ZERO).unwrap();
        assert_eq!(incident.distance, 1e-24);
        assert_eq!(incident.wi, Vec3::Y);
        assert_eq!(incident.irradiance, 1.0);
        assert!(light.incident(Vec3::new(0.0, 1e-24, 0.0)).is_none());
        // A few roundings (the division, the length, the product): 1e-6 relative.
        assert!((length(Vec3::new(3e30, 4e30, 0.0)) / 5e30 - 1.0).abs() < 1e-6);
        assert_eq!(length(Vec3::new(3.0, 4.0, 0.0)), 5.0);
    }

    /// inner = outer is a hard edge: glTF's ramp is Δcos = 0.001 wide, so full intensity from
    /// 0.2° inside the edge at 30° (Δcos = sin 30° · 0.2° = 0.0017), none at and past it.
    #[test]
    fn an_equal_inner_and_outer_cone_is_a_hard_edge() {
        let cone = Cone::from_degrees(30.0, 30.0);
        let cos = |d: f64| d.to_radians().cos() as f32;
        assert_eq!(cone.factor(cos(0.0)), 1.0);
        assert_eq!(cone.factor(cos(29.8)), 1.0);
        assert_eq!(cone.factor(cos(30.0)), 0.0);
        assert_eq!(cone.factor(cos(30.01)), 0.0);
        let between = cone.factor(cos(29.95));
        assert!(between > 0.0 && between < 1.0, "{between}");
    }
}
