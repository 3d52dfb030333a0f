//! The dipole diffusion profile of Jensen, Marschner, Levoy and Hanrahan, "A Practical Model for
//! Subsurface Light Transport" (SIGGRAPH 2001), §2.4, for one colour channel, in millimetres.
//!
//! A semi-infinite medium of reduced scattering σs′ and absorption σa (mm⁻¹) under a boundary
//! of relative index η: σt′ = σs′ + σa, α′ = σs′/σt′, σtr = √(3σa·σt′), the real source at
//! depth z_r = 1/σt′ and the virtual one at height z_v = z_r(1 + 4A/3), A = (1 + F_dr)/(1 − F_dr)
//! with the paper's fit F_dr = −1.440/η² + 0.710/η + 0.668 + 0.0636η. The diffuse reflectance
//! at distance r from a unit flux entering the surface, per unit area (mm⁻²), with
//! d = √(r² + z²) for each source:
//!
//! `R_d(r) = α′/(4π) · Σ_{z ∈ {z_r, z_v}} z·(σtr·d + 1)·e^(−σtr·d) / d³`.
//!
//! Since `d/dr [z·e^(−σtr·d)/d] = −r·z(σtr·d + 1)e^(−σtr·d)/d³`, its integral over a disc of
//! radius R has the closed form
//!
//! `C(R) = ∫₀^R R_d(r)·2πr dr = α′/2 · Σ_z (e^(−σtr·z) − z·e^(−σtr·d(R))/d(R))`,
//!
//! whose limit is the paper's total diffuse reflectance
//! `R_d = α′/2 · (1 + e^(−(4/3)A√(3(1−α′)))) · e^(−√(3(1−α′)))`. `C` is what radii are sampled
//! from (inverted by Newton's method): no table, no discretisation.

use std::f64::consts::PI;

/// The share of `C(∞)` that the sampled radii cover: the profile is cut at `r_max`, where
/// `C(r_max) = (1 − TAIL)·C(∞)`, and the light beyond it (at most this fraction) is dropped.
pub const TAIL: f64 = 1e-4;

/// One channel's dipole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dipole {
    alpha_prime: f64,
    sigma_tr: f64,
    z_r: f64,
    z_v: f64,
    /// `C(r_max)`: the reflectance the sampled disc holds.
    covered: f64,
    /// The radius that holds all but [`TAIL`] of the reflectance (mm).
    r_max: f64,
}

/// The paper's fit of the diffuse Fresnel reflectance inside a medium of relative index `eta`
/// (Egan and Hilgeman 1973; Jensen et al. 2001, eq. 5's `F_dr`).
pub fn internal_diffuse_reflectance(eta: f64) -> f64 {
    -1.440 / (eta * eta) + 0.710 / eta + 0.668 + 0.0636 * eta
}

impl Dipole {
    /// The dipole of a medium with reduced scattering `sigma_s_prime` and absorption `sigma_a`
    /// (mm⁻¹; their sum positive) under a boundary of relative index `eta` (> 0).
    pub fn new(sigma_s_prime: f64, sigma_a: f64, eta: f64) -> Self {
        let sigma_t = sigma_s_prime + sigma_a;
        let f_dr = internal_diffuse_reflectance(eta);
        let a = (1.0 + f_dr) / (1.0 - f_dr);
        let z_r = 1.0 / sigma_t;
        let mut d = Dipole {
            alpha_prime: sigma_s_prime / sigma_t,
            sigma_tr: (3.0 * sigma_a * sigma_t).sqrt(),
            z_r,
            z_v: z_r * (1.0 + 4.0 / 3.0 * a),
            covered: 0.0,
            r_max: 0.0,
        };
        d.r_max = d.radius_holding((1.0 - TAIL) * d.total());
        d.covered = d.cdf(d.r_max);
        d
    }

    /// `R_d(r)` (mm⁻²) at distance `r` (mm), cut to 0 past [`Dipole::r_max`] (the
    /// renderer's profile: what lies past the cut is at most [`TAIL`] of the reflectance, and
    /// the far tail of a dense channel would otherwise reach f32's subnormals, where products
    /// stop scaling exactly by powers of two).
    pub fn cut_profile(&self, r: f64) -> f64 {
        if r > self.r_max {
            0.0
        } else {
            self.profile(r)
        }
    }

    /// `R_d(r)` (mm⁻²) at distance `r` (mm).
    pub fn profile(&self, r: f64) -> f64 {
        let term = |z: f64| {
            let d = (r * r + z * z).sqrt();
            z * (self.sigma_tr * d + 1.0) * (-self.sigma_tr * d).exp() / (d * d * d)
        };
        self.alpha_prime / (4.0 * PI) * (term(self.z_r) + term(self.z_v))
    }

    /// `C(r)`: the reflectance within distance `r` (mm), in closed form.
    pub fn cdf(&self, r: f64) -> f64 {
        let term = |z: f64| {
            let d = (r * r + z * z).sqrt();
            (-self.sigma_tr * z).exp() - z * (-self.sigma_tr * d).exp() / d
        };
        self.alpha_prime / 2.0 * (term(self.z_r) + term(self.z_v))
    }

    /// The total diffuse reflectance `R_d(α′)` of the paper (eq. 6's integral, closed form).
    pub fn total(&self) -> f64 {
        let s = self.sigma_tr * self.z_r;
        self.alpha_prime / 2.0 * ((-s).exp() + (-self.sigma_tr * self.z_v).exp())
    }

    /// The reflectance the sampled disc holds, `C(r_max)` ≥ (1 − [`TAIL`]) · [`Dipole::total`].
    pub fn covered(&self) -> f64 {
        self.covered
    }

    /// `σtr = √(3σa·σt′)` (mm⁻¹): the profile's decay rate.
    pub fn sigma_tr(&self) -> f64 {
        self.sigma_tr
    }

    /// The radius beyond which radii are not sampled (mm).
    pub fn r_max(&self) -> f64 {
        self.r_max
    }

    /// The profile at `r` as a density over the sampled disc (mm⁻²): `R_d(r)/C(r_max)`, 0 past
    /// `r_max`.
    pub fn density(&self, r: f64) -> f64 {
        if r > self.r_max || self.covered <= 0.0 {
            0.0
        } else {
            self.profile(r) / self.covered
        }
    }

    /// The radius with `C(r) = u·C(r_max)` for `u` in [0, 1): a radius distributed as the
    /// profile over the disc.
    pub fn sample_radius(&self, u: f64) -> f64 {
        self.radius_holding(u * self.covered).min(self.r_max)
    }

    /// The radius `r` with `C(r) = target` (0 ≤ target < C(∞)): Newton's method on the
    /// monotone `C`, kept inside a bisection bracket, to a relative 1e-9 of the radius.
    fn radius_holding(&self, target: f64) -> f64 {
        if target <= 0.0 {
            return 0.0;
        }
        // A bracket: grow until C(hi) ≥ target.
        let (mut lo, mut hi) = (0.0f64, self.z_r.max(1e-12));
        while self.cdf(hi) < target {
            lo = hi;
            hi *= 2.0;
            if !hi.is_finite() {
                return lo;
            }
        }
        let mut r = 0.5 * (lo + hi);
        for _ in 0..100 {
            let c = self.cdf(r) - target;
            if c > 0.0 {
                hi = r;
            } else {
                lo = r;
            }
            let slope = 2.0 * PI * r * self.profile(r);
            let mut next = if slope > 0.0 { r - c / slope } else { lo };
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - r).abs() <= 1e-9 * r.max(1e-300) {
                return next;
            }
            r = next;
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `∫₀^∞ R_d(r)·2πr dr` by the midpoint rule in `t = ln r`, from 1e-8 mm to 1e8 mm at
    /// 200,000 steps (the integrand `2πr²·R_d(r)` in `t` is smooth and its quadrature error at
    /// this step is below 1e-10 of the total; what lies outside the range is below 1e-8).
    fn numerical_total(d: &Dipole) -> f64 {
        const N: usize = 200_000;
        let (a, b) = ((1e-8f64).ln(), (1e8f64).ln());
        let h = (b - a) / N as f64;
        (0..N)
            .map(|i| {
                let r = (a + (i as f64 + 0.5) * h).exp();
                d.profile(r) * 2.0 * PI * r * r * h
            })
            .sum()
    }

    #[test]
    fn the_profile_integrates_to_the_total_diffuse_reflectance() {
        for (s, a) in [
            (2.19, 0.0021),
            (0.74, 0.032),
            (0.18, 1.45),
            (7.38, 0.0002),
            (1.0, 0.0),
        ] {
            let d = Dipole::new(s, a, 1.3);
            let numerical = numerical_total(&d);
            // The paper's total, written out as it prints it (not through `total`).
            let alpha = s / (s + a);
            let f = internal_diffuse_reflectance(1.3);
            let big_a = (1.0 + f) / (1.0 - f);
            let root = (3.0 * (1.0 - alpha)).sqrt();
            let paper = alpha / 2.0 * (1.0 + (-4.0 / 3.0 * big_a * root).exp()) * (-root).exp();
            assert!(
                ((numerical - paper) / paper).abs() < 1e-4,
                "σs′ {s}, σa {a}: ∫ = {numerical}, R_d(α′) = {paper}"
            );
            assert!(((d.total() - paper) / paper).abs() < 1e-12);
        }
    }

    #[test]
    fn the_cdf_is_the_integral_of_the_profile_and_sampling_inverts_it() {
        let d = Dipole::new(2.19, 0.0021, 1.3);
        // C(R) by the midpoint rule on [0, R] (error O(h²) ≪ 1e-6 at 100,000 steps).
        let r_end = 5.0;
        let n = 100_000;
        let h = r_end / n as f64;
        let integral: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * h;
                d.profile(r) * 2.0 * PI * r * h
            })
            .sum();
        assert!((integral - d.cdf(r_end)).abs() < 1e-6 * d.cdf(r_end));
        for u in [0.0, 1e-6, 0.1, 0.5, 0.9, 0.999_999] {
            let r = d.sample_radius(u);
            assert!(
                (d.cdf(r) - u * d.covered()).abs() <= 1e-8 * d.covered(),
                "u = {u}"
            );
        }
        assert!(d.covered() >= (1.0 - TAIL) * d.total() * (1.0 - 1e-12));
        assert!(d.covered() <= d.total());
    }

    #[test]
    fn the_density_integrates_to_one_over_the_disc() {
        let d = Dipole::new(0.74, 0.032, 1.3);
        assert!((d.cdf(d.r_max()) / d.covered() - 1.0).abs() < 1e-15);
        assert_eq!(d.density(d.r_max() * 1.000_001), 0.0);
    }

    /// A white, non-absorbing medium (Spectralon) reflects everything that enters:
    /// `R_d(α′ = 1) = 1`.
    #[test]
    fn a_medium_without_absorption_reflects_all_light() {
        let d = Dipole::new(11.6, 0.0, 1.3);
        assert!((d.total() - 1.0).abs() < 1e-15);
        assert!(d.r_max().is_finite() && d.covered() > 0.999);
    }
}
