//! The generic properties, one function per property instantiated for every model (including
//! lambert and phong): finite and non-negative values, Helmholtz reciprocity, the white furnace,
//! and the sampler's consistency with `pdf` and `eval`; then the extremes.

use super::*;
use relight::material::{
    BlinnPhong, Distribution, Fresnel, Lambert, Masking, Measured, Phong, TorranceSparrow,
    TorranceSparrowParams,
};

/// A visitor over models of different types: the generic suite is written once, as an impl.
pub(crate) trait Visit {
    /// `bound`: the largest directional albedo the model may have (its parameters' energy).
    fn visit<M: Brdf>(&mut self, name: &str, m: &M, bound: f64);
}

pub(crate) fn torrance_sparrow(
    distribution: Distribution,
    alpha: f32,
    masking: Masking,
    fresnel: Fresnel,
    diffuse_reflectance: [f32; 3],
) -> TorranceSparrow {
    TorranceSparrow::new(TorranceSparrowParams {
        distribution,
        alpha,
        masking,
        fresnel,
        specular_reflectance: Vec3::ONE,
        diffuse_reflectance: Vec3::from(diffuse_reflectance),
    })
}

/// Gold (RGB samples of its complex index) and a near-perfect conductor: F ≥ 1 − 4e-6.
pub(crate) const GOLD: Fresnel = Fresnel::Conductor {
    eta: Vec3::new(0.18, 0.42, 1.37),
    k: Vec3::new(3.42, 2.35, 1.77),
};
pub(crate) const PERFECT: Fresnel = Fresnel::Conductor {
    eta: Vec3::splat(0.01),
    k: Vec3::splat(100.0),
};
pub(crate) const GLASS: Fresnel = Fresnel::Dielectric { ior: 1.5 };

/// The models with moderate parameters (both estimators converge) and their albedo bounds.
pub(crate) fn models(v: &mut impl Visit) {
    use Distribution::*;
    use Masking::*;
    v.visit("lambert white", &Lambert { albedo: Vec3::ONE }, 1.0);
    v.visit(
        "phong",
        &Phong {
            diffuse: Vec3::splat(0.3),
            specular: Vec3::splat(0.7),
            exponent: 20.0,
        },
        1.0,
    );
    // The (n + 8)/(8π) normalisation overshoots by ≤ 7.5% (closed_form.rs): 0.2 + 0.7·1.075 < 1.
    v.visit(
        "blinn_phong",
        &BlinnPhong {
            diffuse: Vec3::splat(0.2),
            specular: Vec3::splat(0.7),
            exponent: 20.0,
        },
        1.0,
    );
    for (distribution, masking, fresnel, kd, name) in [
        (Beckmann, Smith, GOLD, [0.0; 3], "beckmann smith gold"),
        (Ggx, Smith, PERFECT, [0.0; 3], "ggx smith perfect conductor"),
        (
            Beckmann,
            VGroove,
            PERFECT,
            [0.0; 3],
            "beckmann v_groove perfect conductor",
        ),
        (Ggx, Smith, GLASS, [1.0, 0.5, 0.2], "ggx smith plastic"),
        (
            Beckmann,
            VGroove,
            GLASS,
            [1.0; 3],
            "beckmann v_groove white plastic",
        ),
    ] {
        for alpha in [0.1, 0.3, 0.7] {
            let m = torrance_sparrow(distribution, alpha, masking, fresnel, kd);
            v.visit(&format!("{name}, alpha {alpha}"), &m, 1.0);
        }
    }
    // glTF's reference model is not energy-conserving by construction: it weighs the diffuse
    // base by 1 − F at the half vector (glTF 2.0 Appendix B's fresnel_mix), not by the
    // complement of the lobe's albedo, so towards grazing angles a white base reflects more
    // than it receives (measured here, roughness 0.3: 1.0013 at cosθo = 0.7, 1.118 at 0.3,
    // 1.311 at 0.05). Its bound follows from the two parts: the diffuse one is at most
    // (1 − F₀)·c ≤ 0.96 (F ≥ F₀ = 0.04 everywhere, ∫cosθ/π = 1) and the specular one at most
    // GGX's single-scattering albedo, ≤ 1 (Smith G ≤ 1): 1.96. The check still catches a
    // sampler that disagrees with eval and any value that is not finite or negative.
    // Roughness 1 (α = 1) is left out: at normal incidence exactly half of its stratified lobe
    // samples fall below the horizon, so the sampler check's noise, and its tolerance, vanish
    // below the pdf's f32 rounding (1e-8).
    for (name, base, metallic) in [
        ("gltf white dielectric", [1.0; 3], 0.0),
        ("gltf gold metal", [1.0, 0.71, 0.29], 1.0),
        ("gltf half-metal", [0.6, 0.5, 0.4], 0.5),
    ] {
        for roughness in [0.3, 0.6, 0.9] {
            let m = relight::material::GltfPbr::new(Vec3::from(base), metallic, roughness);
            v.visit(&format!("{name}, roughness {roughness}"), &m, 1.96);
        }
    }
    // A Phong table (kd 0.2, ks 0.6, n = 5): albedo ≤ 0.8 plus the interpolation error.
    v.visit("measured phong", measured_phong(), 1.0);
}

/// The tabulated `Phong { kd 0.2, ks 0.6, n 5 }`, written and read once per test binary.
pub(crate) fn measured_phong() -> &'static Measured {
    static TABLE: std::sync::OnceLock<Measured> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("phong.binary");
        let phong = measured::phong5();
        relight::material::write_merl(&path, |wo, wi| {
            phong.diffuse * std::f32::consts::FRAC_1_PI + phong.specular * phong.lobe(wo, wi)
        })
        .unwrap();
        Measured::load(&path).unwrap()
    })
}

struct Pointwise;

impl Visit for Pointwise {
    fn visit<M: Brdf>(&mut self, name: &str, m: &M, _bound: f64) {
        for (wo, wi) in direction_pairs(4096) {
            let (f, g) = (m.eval(wo, wi), m.eval(wi, wo));
            // A model that says it is one constant above the surface is that constant, bit for
            // bit (shading skips its `eval`).
            if let Some(c) = m.constant() {
                let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                assert_eq!(bits(f), bits(c), "{name}: constant {c} against {f}");
            }
            assert!(
                f.is_finite() && f.min_element() >= 0.0,
                "{name}: f = {f} at wo={wo} wi={wi}"
            );
            let p = m.pdf(wo, wi);
            assert!(
                p.is_finite() && p >= 0.0,
                "{name}: pdf = {p} at wo={wo} wi={wi}"
            );
            // The analytic models form every term from wo + wi, products and min of the two
            // directions' terms, all commutative in IEEE arithmetic: bitwise symmetric. The
            // table computes (θh, θd, φd) in f64 from either side (φd differing by π ± 1e-15):
            // the f64 interpolations agree to ~1e-14, so their f32 roundings differ by ≤ 1 ulp
            // (2u relative); 4u allows for the subnormal/edge cases.
            let tolerance = if name.starts_with("measured") {
                4.0 * U * f.max_element() + f32::MIN_POSITIVE
            } else {
                0.0
            };
            assert!(
                (f - g).abs().max_element() <= tolerance,
                "{name}: reciprocity {f} vs {g} at wo={wo} wi={wi}"
            );
        }
    }
}

#[test]
fn every_model_is_finite_non_negative_and_reciprocal() {
    models(&mut Pointwise);
    extreme_models(&mut Pointwise);
}

/// Incident directions of the furnace (cosθo), down to grazing.
const FURNACE_COSINES: [f32; 5] = [1.0, 0.7, 0.3, 0.05, 1e-7];

struct Furnace;

impl Visit for Furnace {
    fn visit<M: Brdf>(&mut self, name: &str, m: &M, bound: f64) {
        for cos in FURNACE_COSINES {
            let wo = at(cos, 0.4);
            let (sampled, uniform) = (albedo_sampled(m, wo), albedo_uniform(m, wo));
            for c in 0..3 {
                // Energy: the albedo may exceed its bound only by noise.
                let e = sampled.mean[c] - K_SIGMA * sampled.se[c];
                assert!(
                    e <= bound,
                    "{name}: albedo {} ± {} > {bound} at cosθo = {cos}",
                    sampled.mean[c],
                    sampled.se[c]
                );
            }
            // The sampler's estimator is unbiased: it agrees with uniform sampling.
            assert_agree(
                sampled,
                uniform,
                &format!("{name}: albedo at cosθo = {cos}"),
            );
        }
    }
}

#[test]
fn every_model_passes_the_white_furnace_and_its_sampler_is_unbiased() {
    models(&mut Furnace);
}

#[test]
fn white_lambert_reflects_everything_it_receives() {
    for cos in FURNACE_COSINES {
        let m = Lambert { albedo: Vec3::ONE };
        let wo = at(cos, 0.0);
        let uniform = albedo_uniform(&m, wo);
        let sampled = albedo_sampled(&m, wo);
        for c in 0..3 {
            // Cosine sampling weighs every sample by the albedo exactly: 1 to rounding.
            assert!((sampled.mean[c] - 1.0).abs() <= 1e-12, "{sampled:?}");
            // Uniform sampling: 1 within noise (and the noise is small: the test can fail).
            assert!(
                (uniform.mean[c] - 1.0).abs() <= K_SIGMA * uniform.se[c] && uniform.se[c] < 1e-3
            );
        }
    }
}

#[test]
fn a_near_perfect_conductor_loses_only_the_masked_energy() {
    // F ≥ 1 − 4e-6 and ks = 1: the albedo is the single-scattering microfacet albedo, ≤ 1. It
    // loses what masking blocks and what reflects below the horizon (the missing multiple
    // scattering). At α = 0.1 the loss is ≤ 7% down to cosθo = 0.3 (the same reference gives GGX 0.9814 at 0.7 and 0.9355 at 0.3: its long tail reflects below the horizon); rough surfaces lose more,
    // and not monotonically in θo: an independent f64 reference (Python, 150 × 300 midpoint rule
    // over wi, Smith G1 with Beckmann's exact erf form and GGX's exact form; converged to 1e-5
    // by doubling the grid) gives, for α = 0.5 at cosθo = 1, 0.7, 0.3:
    let reference = [
        (Distribution::Beckmann, [0.942_997, 0.873_812, 0.892_307]),
        (Distribution::Ggx, [0.687_846, 0.678_455, 0.714_154]),
    ];
    for (distribution, want) in reference {
        // GGX is exact here: the noise and the reference's 1e-5. Beckmann uses Walter's rational
        // G1 (relative error < 0.35% per factor, two factors): 0.7%.
        let tolerance = match distribution {
            Distribution::Beckmann => 0.007,
            Distribution::Ggx => 2e-5,
        };
        let m = torrance_sparrow(distribution, 0.5, Masking::Smith, PERFECT, [0.0; 3]);
        for (cos, want) in [1.0f32, 0.7, 0.3].into_iter().zip(want) {
            let a = albedo_sampled(&m, at(cos, 0.0));
            assert!(
                (a.mean.x - want).abs() <= K_SIGMA * a.se.x + tolerance * want,
                "{distribution:?} at cosθo = {cos}: {a:?} vs reference {want}"
            );
        }
        let smooth = torrance_sparrow(distribution, 0.1, Masking::Smith, PERFECT, [0.0; 3]);
        for cos in [1.0, 0.7, 0.3] {
            let a = albedo_sampled(&smooth, at(cos, 0.0));
            assert!(
                a.mean.x - K_SIGMA * a.se.x <= 1.0 && a.mean.x >= 0.93,
                "{distribution:?} {cos}: {a:?}"
            );
        }
    }
}

struct Sampling;

impl Visit for Sampling {
    fn visit<M: Brdf>(&mut self, name: &str, m: &M, _bound: f64) {
        for cos in FURNACE_COSINES {
            let wo = at(cos, 1.1);
            // ∫ pdf over the upper hemisphere = the probability that a sample lands there (the
            // samplers drop directions below the surface, so both are ≤ 1).
            let integral =
                rqmc(|u| DVec3::splat(m.pdf(wo, uniform_hemisphere(u)) as f64 * 2.0 * PI));
            let kept = rqmc(|u| DVec3::splat(m.sample(wo, u).is_some() as u8 as f64));
            assert_agree(
                integral,
                kept,
                &format!("{name}: ∫pdf vs P(sample) at cosθo = {cos}"),
            );
            assert!(
                integral.mean.x - K_SIGMA * integral.se.x <= 1.0,
                "{name}: ∫pdf = {integral:?}"
            );
            // Each returned weight is f·cosθi/pdf at its direction: f32 roundings of eval, pdf
            // and the product (the models compute in f32 or round f64 results once): ≤ 16u.
            for i in 0..1024 {
                let u = (sobol_burley::sample(i, 0, 5), sobol_burley::sample(i, 1, 5));
                if let Some((wi, w)) = m.sample(wo, u) {
                    assert!(
                        wi.z > 0.0 && (wi.length() - 1.0).abs() < 1e-5,
                        "{name}: wi = {wi}"
                    );
                    let want = m.eval(wo, wi) * (wi.z / m.pdf(wo, wi));
                    assert!(
                        (w - want).abs().max_element() <= 16.0 * U * want.max_element(),
                        "{name}: weight {w} vs f·cos/pdf {want} at wo={wo} wi={wi}"
                    );
                }
            }
        }
    }
}

#[test]
fn every_sampler_matches_its_pdf_and_eval() {
    models(&mut Sampling);
}

/// Roughness 1e-6 and 1, exponents 0 and 1e6, with every option.
pub(crate) fn extreme_models(v: &mut impl Visit) {
    for n in [0.0f32, 1e6] {
        let (diffuse, specular) = (Vec3::splat(0.2), Vec3::splat(0.5));
        v.visit(
            "phong extreme",
            &Phong {
                diffuse,
                specular,
                exponent: n,
            },
            1.0,
        );
        v.visit(
            "blinn_phong extreme",
            &BlinnPhong {
                diffuse,
                specular,
                exponent: n,
            },
            1.0,
        );
    }
    for distribution in [Distribution::Beckmann, Distribution::Ggx] {
        for masking in [Masking::Smith, Masking::VGroove] {
            for alpha in [1e-6f32, 1.0] {
                for (fresnel, kd) in [(GOLD, [0.0; 3]), (PERFECT, [0.0; 3]), (GLASS, [0.5; 3])] {
                    let m = torrance_sparrow(distribution, alpha, masking, fresnel, kd);
                    v.visit("torrance_sparrow extreme", &m, 1.0);
                }
            }
        }
    }
}

struct Extremes;

impl Visit for Extremes {
    fn visit<M: Brdf>(&mut self, name: &str, m: &M, _bound: f64) {
        let us = [0.0, 1e-7, 0.25, 0.5, 0.999_999, 1.0 - U];
        for (wo, wi) in direction_pairs(256) {
            let f = m.eval(wo, wi);
            assert!(
                f.is_finite() && f.min_element() >= 0.0,
                "{name}: {f} at {wo} {wi}"
            );
            for &a in &us {
                for &b in &us {
                    if let Some((wi, w)) = m.sample(wo, (a, b)) {
                        assert!(
                            wi.is_finite() && w.is_finite() && w.min_element() >= 0.0,
                            "{name}: sample {wi} weight {w} at wo={wo} u=({a}, {b})"
                        );
                        let p = m.pdf(wo, wi);
                        assert!(p.is_finite() && p > 0.0, "{name}: pdf {p}");
                    }
                }
            }
        }
        assert!(m.ambient_albedo().is_finite());
    }
}

#[test]
fn extremes_stay_finite() {
    extreme_models(&mut Extremes);
}
