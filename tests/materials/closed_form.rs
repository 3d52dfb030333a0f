//! Exact cases per model: the Phong and Blinn–Phong lobes' normalisation, Fresnel limits,
//! the microfacet distributions' projected area, and Torrance–Sparrow at the mirror peak.

use super::properties::{torrance_sparrow, GLASS, GOLD};
use super::*;
use relight::material::fresnel::{conductor, dielectric, dielectric_average};
use relight::material::{BlinnPhong, Distribution, Fresnel, Masking, Phong};

const EXPONENTS: [f32; 8] = [0.0, 1.0, 5.0, 10.0, 20.0, 100.0, 1000.0, 1e4];

/// The lobe alone (kd = 0, ks = 1) at normal incidence, by the model's sampler, against `want`.
fn check_lobe<M: Brdf>(m: &M, want: f64, what: &str) {
    let a = albedo_sampled(m, Vec3::Z);
    // The sampler draws the lobe itself, so the noise is small; a wrong constant (even 1%)
    // lies many standard errors away.
    assert!(
        a.se.x < 2e-3,
        "{what}: standard error {} too large to test",
        a.se.x
    );
    assert!(
        (a.mean.x - want).abs() <= K_SIGMA * a.se.x + 1e-6,
        "{what}: {} ± {} vs closed form {want}",
        a.mean.x,
        a.se.x
    );
}

#[test]
fn phong_lobe_reflects_exactly_what_it_receives_at_normal_incidence() {
    // ∫ (n+2)/(2π) cosⁿθ cosθ dω = (n+2)/(2π) · 2π/(n+2) = 1.
    for n in EXPONENTS {
        let m = Phong {
            diffuse: Vec3::ZERO,
            specular: Vec3::ONE,
            exponent: n,
        };
        check_lobe(&m, 1.0, &format!("phong n = {n}"));
    }
}

/// `∫ (n+8)/(8π) cosⁿ(θ/2) cosθ dω` in closed form (θh = θ/2 at normal incidence; x = cos(θ/2)).
fn blinn_phong_albedo(n: f64) -> f64 {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let antiderivative = |x: f64| 2.0 * x.powf(n + 4.0) / (n + 4.0) - x.powf(n + 2.0) / (n + 2.0);
    (n + 8.0) * (antiderivative(1.0) - antiderivative(s))
}

#[test]
fn blinn_phong_lobe_matches_its_closed_form_at_normal_incidence() {
    for n in EXPONENTS {
        let m = BlinnPhong {
            diffuse: Vec3::ZERO,
            specular: Vec3::ONE,
            exponent: n,
        };
        check_lobe(
            &m,
            blinn_phong_albedo(n as f64),
            &format!("blinn_phong n = {n}"),
        );
    }
    // The approximate normalisation: exact at n = 0 and n → ∞, at most 7.5% over in between.
    assert!((blinn_phong_albedo(0.0) - 1.0).abs() < 1e-12);
    let worst = (0..2000)
        .map(|i| blinn_phong_albedo(i as f64 * 0.05))
        .fold(0.0, f64::max);
    assert!(worst > 1.07 && worst < 1.076, "worst {worst}");
}

#[test]
fn fresnel_limits_and_the_conductor_without_absorption() {
    for eta in [1.1f64, 1.5, 2.4] {
        // Normal incidence: ((η − 1)/(η + 1))²; grazing: 1. Tolerance: a few f64 roundings.
        let r0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
        assert!((dielectric(1.0, eta) - r0).abs() < 1e-15);
        assert!((dielectric(1e-12, eta) - 1.0).abs() < 1e-10);
        // A conductor with k = 0 is a dielectric.
        for c in [1.0, 0.8, 0.5, 0.2, 0.01] {
            assert!(
                (conductor(c, eta, 0.0) - dielectric(c, eta)).abs() < 1e-14,
                "{eta} {c}"
            );
        }
    }
    // Conductor at normal incidence: ((η − 1)² + k²)/((η + 1)² + k²).
    let (eta, k) = (0.18, 3.42);
    let r0 = ((eta - 1.0f64).powi(2) + k * k) / ((eta + 1.0f64).powi(2) + k * k);
    assert!((conductor(1.0, eta, k) - r0).abs() < 1e-15);
    // Total internal reflection from the optically thinner side (η < 1) beyond the critical angle.
    assert_eq!(dielectric(0.1, 1.0 / 1.5), 1.0);
    // The hemispherical average for η = 1.5: 0.0917780 (1e5-point midpoint rule in f64, Python).
    assert!((dielectric_average(1.5) - 0.091_778).abs() < 1e-6);
}

#[test]
fn microfacet_distributions_have_unit_projected_area() {
    // ∫ D(h) cosθh dωh = 1, by uniform sampling of h (α ≥ 0.2 keeps the peak 1/(πα²) ≤ 8).
    for distribution in [Distribution::Beckmann, Distribution::Ggx] {
        for alpha in [0.2, 0.5, 1.0] {
            let a = rqmc(|u| {
                let h = uniform_hemisphere(u).as_dvec3();
                DVec3::splat(distribution.d(alpha, h) * h.z * 2.0 * PI)
            });
            assert!(
                (a.mean.x - 1.0).abs() <= K_SIGMA * a.se.x && a.se.x < 1e-2,
                "{distribution:?} α = {alpha}: {a:?}"
            );
        }
    }
}

#[test]
fn torrance_sparrow_at_the_mirror_peak() {
    // wo = wi = n: h = n, D = 1/(πα²), G = 1 (Smith: tanθ = 0; V-groove: min(1, 2, 2)), so
    // f = F(1)/(4πα²) + kd/π (1 − F(1))². Tolerance: the f64 evaluation rounded to f32 once,
    // against an f64 reference: u, doubled.
    for masking in [Masking::Smith, Masking::VGroove] {
        for distribution in [Distribution::Beckmann, Distribution::Ggx] {
            for alpha in [1e-6f32, 0.1, 1.0] {
                for (fresnel, kd) in [(GOLD, 0.0f32), (GLASS, 0.6)] {
                    let m = torrance_sparrow(distribution, alpha, masking, fresnel, [kd; 3]);
                    let f = m.eval(Vec3::Z, Vec3::Z);
                    let a = alpha as f64;
                    let fr = fresnel.eval(1.0);
                    let base = match fresnel {
                        Fresnel::Dielectric { ior } => {
                            kd as f64 / PI * (1.0 - dielectric(1.0, ior as f64)).powi(2)
                        }
                        _ => 0.0,
                    };
                    for c in 0..3 {
                        let want = fr[c] / (4.0 * PI * a * a) + base;
                        assert!(
                            (f[c] as f64 - want).abs() <= 2.0 * U as f64 * want,
                            "{masking:?} {distribution:?} α {alpha}: {} vs {want}",
                            f[c]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn the_diffuse_base_ambient_albedo_is_its_albedo_at_normal_incidence() {
    // ks = 0 leaves the base alone: its albedo seen from the normal, kd (1 − F(1))(1 − F̄).
    let mut m = torrance_sparrow(
        Distribution::Ggx,
        0.3,
        Masking::Smith,
        GLASS,
        [0.9, 0.5, 0.1],
    );
    m.params.specular_reflectance = Vec3::ZERO;
    let m = relight::material::TorranceSparrow::new(m.params);
    let a = albedo_uniform(&m, Vec3::Z);
    let ambient = m.ambient_albedo();
    for c in 0..3 {
        assert!(
            (a.mean[c] - ambient[c] as f64).abs() <= K_SIGMA * a.se[c] + 1e-6,
            "channel {c}: ∫ = {a:?}, ambient_albedo = {ambient}"
        );
    }
    // And the closed form (F(1) = 0.04, F̄ = 0.091778): 0.9 · 0.96 · 0.908222.
    assert!((ambient.x as f64 - 0.9 * 0.96 * (1.0 - 0.091_778)).abs() < 1e-6);
}
