//! Reflectance models: one generic suite instantiated for every model (`properties.rs`), closed
//! forms per model (`closed_form.rs`), the MERL table round trip and its errors (`measured.rs`),
//! and scenes that render each new material through every basis term (`scenes.rs`).
//!
//! Statistics: integrals are randomised QMC — `REPLICATIONS` independently Owen-scrambled Sobol
//! sequences (sobol_burley seeds) of `POINTS` points each, 131 072 samples in all. The standard
//! error is the sample standard deviation of the replication means over √R, an unbiased
//! estimate whatever the QMC gain. Comparisons allow `K_SIGMA` = 5 standard errors: under the
//! t distribution with 31 degrees of freedom a false failure has probability < 3e-5 per
//! comparison, and the sequences are deterministic, so a passing test stays passing.

mod common;

#[path = "materials/closed_form.rs"]
mod closed_form;
#[path = "materials/measured.rs"]
mod measured;
#[path = "materials/properties.rs"]
mod properties;
#[path = "materials/scenes.rs"]
mod scenes;

use glam::{DVec3, Vec3};
use relight::material::Brdf;
use std::f64::consts::PI;

/// u = 2⁻²⁴, the f32 unit roundoff.
const U: f32 = 1.0 / 16_777_216.0;
const REPLICATIONS: u32 = 32;
const POINTS: u32 = 4096;
const K_SIGMA: f64 = 5.0;

/// SplitMix64: a seeded, reproducible source of test directions.
struct Rng(u64);

impl Rng {
    fn next_f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A direction uniform on the upper hemisphere (z ∈ (0, 1]).
    fn hemisphere(&mut self) -> Vec3 {
        uniform_hemisphere((self.next_f32(), self.next_f32()))
    }
}

/// `u ↦` a direction with z = 1 − u.0 (uniform on the hemisphere, density 1/2π).
fn uniform_hemisphere(u: (f32, f32)) -> Vec3 {
    let z = 1.0 - u.0;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * std::f32::consts::PI * u.1;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A direction at polar angle cosθ = `cos`, azimuth `phi`.
fn at(cos: f32, phi: f32) -> Vec3 {
    let s = (1.0 - cos * cos).max(0.0).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), cos)
}

/// `n` random pairs on the upper hemisphere, then the special ones: normal incidence, grazing
/// (cosθ = 1e-7) on either side, both grazing, mirror configurations (h = n exactly).
fn direction_pairs(n: usize) -> Vec<(Vec3, Vec3)> {
    let mut rng = Rng(7);
    let mut pairs: Vec<_> = (0..n)
        .map(|_| (rng.hemisphere(), rng.hemisphere()))
        .collect();
    let g = 1e-7;
    pairs.extend([
        (Vec3::Z, Vec3::Z),
        (at(g, 0.3), Vec3::Z),
        (at(0.5, 1.0), at(g, 2.0)),
        (at(g, 0.0), at(g, std::f32::consts::PI)),
        (at(g, 0.0), at(g, 0.1)),
        (at(0.6, 0.0), at(0.6, std::f32::consts::PI)),
        (Vec3::new(0.6, 0.0, 0.8), Vec3::new(-0.6, 0.0, 0.8)),
    ]);
    pairs
}

/// A mean and its standard error, per channel.
#[derive(Clone, Copy, Debug)]
struct Estimate {
    mean: DVec3,
    se: DVec3,
}

/// RQMC estimate of `E[g(u)]` for u uniform on [0, 1)².
fn rqmc(g: impl Fn((f32, f32)) -> DVec3) -> Estimate {
    let means: Vec<DVec3> = (0..REPLICATIONS)
        .map(|r| {
            let mut sum = DVec3::ZERO;
            for i in 0..POINTS {
                let u = (
                    sobol_burley::sample(i, 0, 1000 + r),
                    sobol_burley::sample(i, 1, 1000 + r),
                );
                sum += g(u);
            }
            sum / POINTS as f64
        })
        .collect();
    let n = REPLICATIONS as f64;
    let mean = means.iter().sum::<DVec3>() / n;
    let var = means
        .iter()
        .map(|m| (*m - mean) * (*m - mean))
        .sum::<DVec3>()
        / (n - 1.0);
    Estimate {
        mean,
        se: (var / n).map(f64::sqrt),
    }
}

/// `∫ f(wo, wi) cosθi dωi` by uniform hemisphere sampling.
fn albedo_uniform<M: Brdf>(m: &M, wo: Vec3) -> Estimate {
    rqmc(|u| {
        let wi = uniform_hemisphere(u);
        m.eval(wo, wi).as_dvec3() * (wi.z as f64 * 2.0 * PI)
    })
}

/// The same integral by the model's own sampler (`f·cosθi/pdf`, 0 where it returns `None`).
fn albedo_sampled<M: Brdf>(m: &M, wo: Vec3) -> Estimate {
    rqmc(|u| m.sample(wo, u).map_or(DVec3::ZERO, |(_, w)| w.as_dvec3()))
}

/// Asserts `|a − b| ≤ K_SIGMA·√(se_a² + se_b²)` per channel.
fn assert_agree(a: Estimate, b: Estimate, what: &str) {
    for c in 0..3 {
        let bound = K_SIGMA * (a.se[c].powi(2) + b.se[c].powi(2)).sqrt();
        assert!(
            (a.mean[c] - b.mean[c]).abs() <= bound,
            "{what}, channel {c}: {} ± {} vs {} ± {} (allowed {bound})",
            a.mean[c],
            a.se[c],
            b.mean[c],
            b.se[c]
        );
    }
}
