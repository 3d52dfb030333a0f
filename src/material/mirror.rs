//! A perfect mirror (the notes' "Specular surfaces"): all light arriving from the mirror
//! direction `r(wo) = (−wo.x, −wo.y, wo.z)` leaves along `wo`, scaled by `reflectance`:
//!
//! `f(wo, wi) = reflectance · δ(wi − r(wo)) / cos θi`,
//!
//! so the radiance seen is `reflectance ⊙ L(r(wo))`. Parameter: `reflectance`, RGB in [0, 1]
//! (the colour of the source, not the surface — silver and aluminium are near-white; values
//! above 1 are accepted but create energy).
//!
//! A delta lobe cannot be evaluated or light-sampled: `eval` and `pdf` are zero and only
//! [`Brdf::sample`] returns its direction. The renderer therefore never shades a mirror: camera
//! rays are reflected on (see `render/basis_render.rs`, `for_each_sample`) and the surface or
//! environment they reach is shaded, times the reflectance. Consequences:
//! - the environment seen in a mirror comes through the exact direction term, not through SH;
//! - a point or directional light seen in a perfect mirror is a delta (zero area, zero solid
//!   angle): it adds nothing to the image, as in any renderer without a light-sized source;
//! - the surfaces a mirror shows need `max_bounces ≥ 2` (light → surface → mirror → camera).

use super::Brdf;
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    pub reflectance: Vec3,
}

impl Mirror {
    /// The mirror direction of `wo` about the local normal.
    #[inline]
    pub fn reflect(wo: Vec3) -> Vec3 {
        Vec3::new(-wo.x, -wo.y, wo.z)
    }
}

impl Brdf for Mirror {
    /// Zero: a delta lobe has no finite value (see the module docs).
    fn eval(&self, _wo: Vec3, _wi: Vec3) -> Vec3 {
        Vec3::ZERO
    }
    /// Zero: the ambient term is the diffuse `i = aλ` of the notes, and a mirror has no diffuse
    /// part (what a mirror shows of the ambient term is the ambient of the surface it reflects).
    fn ambient_albedo(&self) -> Vec3 {
        Vec3::ZERO
    }
    fn has_specular(&self) -> bool {
        true
    }
    fn delta_reflectance(&self) -> Option<Vec3> {
        Some(self.reflectance)
    }
    /// The mirror direction, with weight `f·cosθi/pdf = reflectance` exactly.
    fn sample(&self, wo: Vec3, _u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        (wo.z > 0.0).then(|| (Self::reflect(wo), self.reflectance))
    }
    /// Zero: the density of a delta is not a function (no other sampler can hit it).
    fn pdf(&self, _wo: Vec3, _wi: Vec3) -> f32 {
        0.0
    }
}
