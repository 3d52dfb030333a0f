//! Microfacet normal distributions and their masking–shadowing, shared by
//! [`TorranceSparrow`](super::TorranceSparrow). Computed in f64 from the f32 directions, so
//! that `alpha` = 1e-6 (D up to 1/(π·1e-12)) and grazing angles (tanθ = 1e7) stay finite.
//!
//! - Beckmann (Beckmann & Spizzichino 1963): `D(h) = exp(−tan²θh/α²) / (π α² cos⁴θh)`; Smith
//!   `G1` by Walter et al.'s rational approximation (2007, eq. 27: `a = 1/(α tanθ)`,
//!   `G1 = (3.535a + 2.181a²)/(1 + 2.276a + 2.577a²)` for a < 1.6, else 1), as Mitsuba 3 does.
//! - GGX (Walter, Marschner, Li, Torrance 2007, "Microfacet models for refraction through rough
//!   surfaces"): `D(h) = α² / (π cos⁴θh (α² + tan²θh)²)`, Smith `G1 = 2/(1 + √(1 + α² tan²θ))`
//!   (exact).
//! - V-groove (Torrance & Sparrow 1967; Cook & Torrance 1982):
//!   `G = min(1, 2 cosθh cosθo/(wo·h), 2 cosθh cosθi/(wo·h))`.
//!
//! Sampling draws `h` with density `D(h)·cosθh` (the distribution's projected area, which
//! integrates to 1), not the distribution of visible normals.

use glam::DVec3;
use std::f64::consts::PI;

/// The microfacet normal distribution `D(h)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Distribution {
    Beckmann,
    Ggx,
}

/// The masking–shadowing term `G(wo, wi)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Masking {
    /// The separable Smith product `G1(wo)·G1(wi)` for the chosen distribution.
    Smith,
    /// Torrance–Sparrow / Cook–Torrance V-cavities.
    VGroove,
}

impl Distribution {
    /// The scene-file name (`"beckmann"`, `"ggx"`).
    pub fn name(self) -> &'static str {
        match self {
            Distribution::Beckmann => "beckmann",
            Distribution::Ggx => "ggx",
        }
    }

    /// `D(h)` for a unit `h`; zero for `h` at or below the horizon.
    #[inline]
    pub fn d(self, alpha: f64, h: DVec3) -> f64 {
        let cos2 = h.z * h.z;
        if h.z <= 0.0 {
            return 0.0;
        }
        let sin2 = h.x * h.x + h.y * h.y;
        let alpha2 = alpha * alpha;
        match self {
            Distribution::Beckmann => {
                // exp underflows to 0 (not NaN) far from the peak; cos2² ≥ 1e-60 for f32 input.
                (-sin2 / (cos2 * alpha2)).exp() / (PI * alpha2 * cos2 * cos2)
            }
            Distribution::Ggx => {
                // α²/(π (α² cos²θ + sin²θ)²), the same as above times cos⁴θ/cos⁴θ.
                let t = alpha2 * cos2 + sin2;
                alpha2 / (PI * t * t)
            }
        }
    }

    /// Smith's `G1(v)` for a direction `v` above the surface (`v.z > 0`).
    #[inline]
    pub fn smith_g1(self, alpha: f64, v: DVec3) -> f64 {
        let sin2 = v.x * v.x + v.y * v.y;
        if sin2 <= 0.0 {
            return 1.0;
        }
        let cos = v.z.max(0.0);
        match self {
            Distribution::Beckmann => {
                let a = cos / (alpha * sin2.sqrt());
                if a >= 1.6 {
                    1.0
                } else {
                    (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
                }
            }
            Distribution::Ggx => {
                let tan2 = sin2 / (cos * cos);
                2.0 / (1.0 + (1.0 + alpha * alpha * tan2).sqrt())
            }
        }
    }

    /// A microfacet normal with density `D(h)·cosθh` from the uniform pair `u` (each in [0, 1];
    /// `u.0` is kept below 1 so that the slope stays finite).
    #[inline]
    pub fn sample_h(self, alpha: f64, u: (f64, f64)) -> DVec3 {
        let (u0, u1) = (u.0.min(1.0 - f64::EPSILON), u.1);
        let alpha2 = alpha * alpha;
        let tan2 = match self {
            Distribution::Beckmann => -alpha2 * (-u0).ln_1p(),
            Distribution::Ggx => alpha2 * u0 / (1.0 - u0),
        };
        let cos = 1.0 / (1.0 + tan2).sqrt();
        let sin = (tan2 / (1.0 + tan2)).sqrt();
        let phi = 2.0 * PI * u1;
        DVec3::new(sin * phi.cos(), sin * phi.sin(), cos)
    }
}

impl Masking {
    /// The scene-file name (`"smith"`, `"v_groove"`).
    pub fn name(self) -> &'static str {
        match self {
            Masking::Smith => "smith",
            Masking::VGroove => "v_groove",
        }
    }

    /// `G(wo, wi)` for the half vector `h`, with `wo_dot_h = wo·h = wi·h` (> 0).
    #[inline]
    pub fn g(
        self,
        distribution: Distribution,
        alpha: f64,
        wo: DVec3,
        wi: DVec3,
        h: DVec3,
        wo_dot_h: f64,
    ) -> f64 {
        match self {
            Masking::Smith => distribution.smith_g1(alpha, wo) * distribution.smith_g1(alpha, wi),
            Masking::VGroove => {
                let k = 2.0 * h.z / wo_dot_h;
                (k * wo.z).min(k * wi.z).min(1.0)
            }
        }
    }
}

/// A direction for `wo` (local frame, f64) from the mixture both microfacet models sample:
/// with probability `p` the lobe (`h ∝ D(h) cosθh` of `distribution` at `alpha`, `wo`
/// reflected about it), otherwise a cosine direction; `None` for a facet facing away from `wo`
/// or a direction below the surface.
pub(super) fn sample_lobe_or_cosine(
    distribution: Distribution,
    alpha: f64,
    p: f64,
    wo: DVec3,
    u: (f32, f32),
) -> Option<glam::Vec3> {
    let u0 = u.0 as f64;
    let wi = if u0 < p {
        let h = distribution.sample_h(alpha, (u0 / p, u.1 as f64));
        let wo_dot_h = wo.dot(h);
        // A facet facing away from wo would reflect through it: not a sample of the lobe.
        if wo_dot_h <= 0.0 {
            return None;
        }
        (2.0 * wo_dot_h * h - wo).as_vec3()
    } else {
        super::sample_cosine((((u0 - p) / (1.0 - p)) as f32, u.1))
    };
    (wi.z > 0.0).then_some(wi)
}
