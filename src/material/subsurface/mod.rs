//! Subsurface scattering: the dipole BSSRDF of Jensen, Marschner, Levoy and Hanrahan,
//! "A Practical Model for Subsurface Light Transport" (SIGGRAPH 2001), without its
//! single-scattering term, with an optional rough dielectric coat.
//!
//! Light entering at `x_i` from `ω_i` leaves at `x_o` towards `ω_o` with
//!
//! `S(x_i, ω_i; x_o, ω_o) = F_t(ω_i)/c · R_d(|x_i − x_o|) · F_t(ω_o)/(c·π)`,
//!
//! where `F_t = 1 − F` is the dielectric Fresnel transmittance at the relative index η, `R_d`
//! the dipole profile per channel ([`Dipole`]) and `c = 1 − F̄` its cosine-weighted hemispherical
//! mean. The normalisation by `c` at both ends makes `S` reciprocal (symmetric in its two ends)
//! and makes a flat semi-infinite slab under uniform light reflect exactly the paper's total
//! diffuse reflectance `R_d(α′)` (its exitance is `R_d · E`), which is what the paper's
//! measured σs′, σa were fitted to reproduce.
//!
//! How the renderer integrates `S` (points `x_i` drawn from the profile by probe rays, each one
//! shaded for every term by [`SubsurfaceEntry`]) is in `render/subsurface.rs`.
//!
//! Parameters: `sigma_s_prime` and `sigma_a` per RGB channel in mm⁻¹, `ior` (η, 1.3 in the
//! paper's table), `scale` in mm per scene unit, and a coat roughness (GGX α) if the surface
//! has a specular coat. [`PRESETS`] holds the paper's measured media (Figure 5).

mod dipole;

pub use dipole::{internal_diffuse_reflectance, Dipole, TAIL};

use super::fresnel::{dielectric, dielectric_average};
use super::{sample_cosine, Brdf, LobeWidth, TorranceSparrow};
use glam::Vec3;
use std::f32::consts::FRAC_1_PI;

/// A measured medium: name, σs′ and σa (mm⁻¹, RGB).
pub struct Preset {
    pub name: &'static str,
    pub sigma_s_prime: [f32; 3],
    pub sigma_a: [f32; 3],
}

/// The media measured by Jensen et al. 2001 (Figure 5; all at η = 1.3).
pub static PRESETS: [Preset; 12] = [
    preset("apple", [2.29, 2.39, 1.97], [0.0030, 0.0034, 0.046]),
    preset("chicken1", [0.15, 0.21, 0.38], [0.015, 0.077, 0.19]),
    preset("chicken2", [0.19, 0.25, 0.32], [0.018, 0.088, 0.20]),
    preset("cream", [7.38, 5.47, 3.15], [0.0002, 0.0028, 0.0163]),
    preset("ketchup", [0.18, 0.07, 0.03], [0.061, 0.97, 1.45]),
    preset("marble", [2.19, 2.62, 3.00], [0.0021, 0.0041, 0.0071]),
    preset("potato", [0.68, 0.70, 0.55], [0.0024, 0.0090, 0.12]),
    preset("skimmilk", [0.70, 1.22, 1.90], [0.0014, 0.0025, 0.0142]),
    preset("skin1", [0.74, 0.88, 1.01], [0.032, 0.17, 0.48]),
    preset("skin2", [1.09, 1.59, 1.79], [0.013, 0.070, 0.145]),
    preset("spectralon", [11.6, 20.4, 14.9], [0.0, 0.0, 0.0]),
    preset("wholemilk", [2.55, 3.21, 3.77], [0.0011, 0.0024, 0.014]),
];

/// The paper's relative index of refraction for every measured medium.
pub const PRESET_IOR: f32 = 1.3;

const fn preset(name: &'static str, sigma_s_prime: [f32; 3], sigma_a: [f32; 3]) -> Preset {
    Preset {
        name,
        sigma_s_prime,
        sigma_a,
    }
}

/// The preset called `name`, if there is one.
pub fn find_preset(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

/// A translucent surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Subsurface {
    pub sigma_s_prime: Vec3,
    pub sigma_a: Vec3,
    pub ior: f32,
    /// Millimetres per scene unit.
    pub scale: f32,
    /// The rough dielectric coat (reflection only), if any.
    pub coat: Option<TorranceSparrow>,
    dipoles: [Dipole; 3],
    /// `c = 1 − F̄(η)`.
    transmittance: f64,
}

impl Subsurface {
    /// The medium with these coefficients (mm⁻¹; per channel σs′ + σa > 0, both ≥ 0), index
    /// `ior` in [1, 3] (the range of the paper's `F_dr` fit), `scale` mm per scene unit (> 0)
    /// and an optional coat.
    ///
    /// # Panics
    /// On coefficients or indices outside those ranges (the scene loader reports them first).
    pub fn new(
        sigma_s_prime: Vec3,
        sigma_a: Vec3,
        ior: f32,
        scale: f32,
        coat: Option<TorranceSparrow>,
    ) -> Self {
        assert!(sigma_s_prime.min_element() >= 0.0 && sigma_a.min_element() >= 0.0);
        assert!((sigma_s_prime + sigma_a).min_element() > 0.0 && scale > 0.0);
        assert!((1.0..=3.0).contains(&ior), "ior {ior} outside [1, 3]");
        let dipoles =
            [0, 1, 2].map(|c| Dipole::new(sigma_s_prime[c] as f64, sigma_a[c] as f64, ior as f64));
        Subsurface {
            sigma_s_prime,
            sigma_a,
            ior,
            scale,
            coat,
            dipoles,
            transmittance: 1.0 - dielectric_average(ior as f64),
        }
    }

    /// Channel `c`'s dipole (in millimetres).
    pub fn dipole(&self, c: usize) -> &Dipole {
        &self.dipoles[c]
    }

    /// The total diffuse reflectance `R_d(α′)` per channel.
    pub fn total_reflectance(&self) -> Vec3 {
        Vec3::from_array(self.dipoles.map(|d| d.total() as f32))
    }

    /// `R_d` of channel `c` at distance `r` in scene units, per unit scene area, cut to 0
    /// past the channel's sampled radius ([`Dipole::cut_profile`]).
    #[inline]
    pub fn profile(&self, c: usize, r: f32) -> f32 {
        let s = self.scale as f64;
        (self.dipoles[c].cut_profile(r as f64 * s) * s * s) as f32
    }

    /// Channel `c`'s sampling density at distance `r` (scene units), per unit scene area.
    #[inline]
    pub fn density(&self, c: usize, r: f32) -> f32 {
        let s = self.scale as f64;
        (self.dipoles[c].density(r as f64 * s) * s * s) as f32
    }

    /// A radius (scene units) for channel `c` distributed as its profile, from `u` in [0, 1).
    #[inline]
    pub fn sample_radius(&self, c: usize, u: f32) -> f32 {
        (self.dipoles[c].sample_radius(u as f64) / self.scale as f64) as f32
    }

    /// The diffusion length `1/σtr` per channel, in scene units (infinite without absorption):
    /// how far light travels inside before it is mostly absorbed.
    pub fn diffusion_length(&self) -> [f32; 3] {
        self.dipoles
            .map(|d| (1.0 / (d.sigma_tr() * self.scale as f64)) as f32)
    }

    /// The largest radius any channel samples, in scene units.
    pub fn r_max(&self) -> f32 {
        let r = self.dipoles.iter().map(|d| d.r_max()).fold(0.0, f64::max);
        (r / self.scale as f64) as f32
    }

    /// The exit factor `F_t(ω_o)/c` at the cosine `cos_o` of the view direction.
    #[inline]
    pub fn exit(&self, cos_o: f32) -> f32 {
        ((1.0 - dielectric(cos_o as f64, self.ior as f64)) / self.transmittance) as f32
    }

    /// The BSSRDF between two ends (distance `r` in scene units, the cosines of the incident and
    /// the outgoing direction), per channel.
    pub fn bssrdf(&self, r: f32, cos_i: f32, cos_o: f32) -> Vec3 {
        let profile = Vec3::new(self.profile(0, r), self.profile(1, r), self.profile(2, r));
        profile * (self.exit(cos_i) * self.exit(cos_o) * FRAC_1_PI)
    }

    /// The pseudo-surface that shades the points where light enters.
    pub fn entry(&self) -> SubsurfaceEntry {
        SubsurfaceEntry {
            ior: self.ior,
            transmittance: self.transmittance,
        }
    }
}

/// What the surface itself reflects at the point it is seen: its coat only. The light that
/// enters and leaves again is the renderer's subsurface step.
impl Brdf for Subsurface {
    #[inline]
    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        self.coat.map_or(Vec3::ZERO, |c| c.eval(wo, wi))
    }
    fn ambient_albedo(&self) -> Vec3 {
        Vec3::ZERO
    }
    fn has_specular(&self) -> bool {
        self.coat.is_some()
    }
    fn sample(&self, wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        self.coat.and_then(|c| c.sample(wo, u))
    }
    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.coat.map_or(0.0, |c| c.pdf(wo, wi))
    }
    fn lobe_width(&self) -> LobeWidth {
        self.coat.map_or(LobeWidth::Diffuse, |c| c.lobe_width())
    }
}

/// Where light enters a translucent surface: `f(ω_i) = F_t(ω_i)/(c·π)`, whatever `ω_o`, so that
/// an estimator's `∫ f·L·cosθ dω` is the entering irradiance over π (a uniform unit radiance
/// gives exactly 1: `∫ F_t cosθ dω = π·c`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubsurfaceEntry {
    ior: f32,
    transmittance: f64,
}

impl SubsurfaceEntry {
    #[inline]
    fn transmitted(&self, cos: f32) -> f32 {
        ((1.0 - dielectric(cos as f64, self.ior as f64)) / self.transmittance) as f32
    }
}

impl Brdf for SubsurfaceEntry {
    #[inline]
    fn eval(&self, _wo: Vec3, wi: Vec3) -> Vec3 {
        if wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        Vec3::splat(self.transmitted(wi.z) * FRAC_1_PI)
    }
    /// Unit ambient radiance enters as exactly 1 (the normalisation by `c`).
    fn ambient_albedo(&self) -> Vec3 {
        Vec3::ONE
    }
    fn has_specular(&self) -> bool {
        false
    }
    /// Cosine sampling: `f·cosθ/pdf = F_t(θ)/c`.
    #[inline]
    fn sample(&self, _wo: Vec3, u: (f32, f32)) -> Option<(Vec3, Vec3)> {
        let wi = sample_cosine(u);
        (wi.z > 0.0).then(|| (wi, Vec3::splat(self.transmitted(wi.z))))
    }
    fn pdf(&self, _wo: Vec3, wi: Vec3) -> f32 {
        wi.z.max(0.0) * FRAC_1_PI
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bssrdf_is_reciprocal() {
        let s = Subsurface::new(
            Vec3::new(0.74, 0.88, 1.01),
            Vec3::new(0.032, 0.17, 0.48),
            1.3,
            10.0,
            None,
        );
        for (r, ci, co) in [(0.01, 0.9, 0.2), (0.3, 0.05, 1.0), (2.0, 0.5, 0.7)] {
            assert_eq!(s.bssrdf(r, ci, co), s.bssrdf(r, co, ci));
        }
    }

    /// `∫ F_t(θ)/c · cosθ/π dω = 1` (midpoint rule over cosθ, 10⁵ steps: error ≪ 1e-6).
    #[test]
    fn uniform_light_enters_as_one() {
        let entry = Subsurface::new(Vec3::ONE, Vec3::splat(0.1), 1.3, 1.0, None).entry();
        let n = 100_000;
        let sum: f64 = (0..n)
            .map(|i| {
                let c = (i as f32 + 0.5) / n as f32;
                let f = entry
                    .eval(Vec3::Z, Vec3::new((1.0 - c * c).sqrt(), 0.0, c))
                    .x;
                // dω = 2π sinθ dθ = 2π d(cosθ)
                (f * c) as f64 * 2.0 * std::f64::consts::PI / n as f64
            })
            .sum();
        assert!((sum - 1.0).abs() < 1e-5, "{sum}");
        assert_eq!(entry.ambient_albedo(), Vec3::ONE);
    }

    #[test]
    fn scale_changes_units_not_the_total() {
        let a = Subsurface::new(Vec3::splat(2.0), Vec3::splat(0.01), 1.3, 1.0, None);
        let b = Subsurface::new(Vec3::splat(2.0), Vec3::splat(0.01), 1.3, 10.0, None);
        // 1 scene unit of b is 10 mm: the profile at 0.1 units is a's at 1 mm, per 0.01 units².
        assert!((b.profile(0, 0.1) / (a.profile(0, 1.0) * 100.0) - 1.0).abs() < 1e-6);
        assert!((a.r_max() / b.r_max() - 10.0).abs() < 1e-4);
    }

    /// The table is usable as the loader uses it: twelve distinct names, each found by
    /// name, each a medium `Subsurface::new` accepts (σ ≥ 0, σs′ + σa > 0 per channel).
    #[test]
    fn every_preset_is_found_by_name_and_is_a_valid_medium() {
        assert_eq!(PRESETS.len(), 12);
        for p in &PRESETS {
            assert!(std::ptr::eq(find_preset(p.name).unwrap(), p), "{}", p.name);
            let (s, a) = (Vec3::from(p.sigma_s_prime), Vec3::from(p.sigma_a));
            assert!(
                s.min_element() >= 0.0 && a.min_element() >= 0.0,
                "{}",
                p.name
            );
            assert!((s + a).min_element() > 0.0, "{}", p.name);
            let medium = Subsurface::new(s, a, PRESET_IOR, 1.0, None);
            assert!(medium.r_max().is_finite(), "{}", p.name);
        }
        assert!(find_preset("jade").is_none());
    }
}
