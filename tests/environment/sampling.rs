//! `MapSampler`: a normalised density, sample/pdf agreement, texel frequencies (χ²), uniformity
//! within a texel, and the importance-sampled integral of a map with a sun 35000× its sky.

use super::*;
use relight::environment::{load_map, MapSampler, Sky};
use std::f64::consts::PI;

/// `Σ pdf(texel centre)·ΔΩ`: the density integrated over the sphere.
fn pdf_integral(sampler: &MapSampler) -> f64 {
    let map = sampler.map();
    let mut sum = 0.0;
    for j in 0..map.height {
        for i in 0..map.width {
            let d = LatLong::texel_direction(map.width, map.height, i, j);
            sum += sampler.pdf(d) as f64 * map.texel_solid_angle(j);
        }
    }
    sum
}

/// A 1024×512 sky of radiance 1 with one texel `sun`× brighter.
fn synthetic_sun(sun: f32) -> LatLong {
    let mut map = LatLong::constant(1024, 512, Vec3::new(0.5, 1.0, 2.0));
    map.data[100 * 1024 + 700] = Vec3::new(1.0, 0.9, 0.8) * sun;
    map
}

/// Maps that exercise the sampler: real, procedural, with black rows, with a 10⁶ sun.
fn maps() -> Vec<(&'static str, LatLong)> {
    let mut half_black = LatLong::constant(64, 32, Vec3::ONE);
    half_black.data[..64 * 16].fill(Vec3::ZERO); // the upper hemisphere black: zero rows
    half_black.data[64 * 20..64 * 20 + 7].fill(Vec3::ZERO); // zero texels within a row
    vec![
        ("city", load_map(&real_map("city")).unwrap()),
        ("courtyard_256", load_map(&repo_courtyard()).unwrap()),
        ("sky", Sky::default().to_map(256, 128)),
        ("half_black", half_black),
        ("sun_1e6", synthetic_sun(1e6)),
    ]
}

#[test]
fn pdf_integrates_to_one() {
    for (name, map) in maps() {
        let sampler = MapSampler::new(&map);
        let integral = pdf_integral(&sampler);
        // Each pdf is Y/ΣYΔΩ computed in f64 and rounded to f32 (relative error ≤ 2⁻²⁴ ≈ 6e-8);
        // a sum of positive terms keeps that relative bound, plus f64 rounding (≪ 1e-12).
        assert!((integral - 1.0).abs() < 1e-7, "{name}: {integral}");
    }
}

#[test]
fn sample_agrees_with_pdf_and_lookup() {
    for (name, map) in maps() {
        let sampler = MapSampler::new(&map);
        for k in 0..1 << 15 {
            let (u1, u2) = (sobol_burley::sample(k, 0, 7), sobol_burley::sample(k, 1, 7));
            let (d, pdf, radiance) = sampler.sample(u1, u2);
            assert_eq!(pdf, sampler.pdf(d), "{name}: sample {k} at {d}");
            assert_eq!(radiance, map.lookup(d), "{name}: sample {k} at {d}");
            assert!(
                pdf > 0.0 && luminance(radiance) > 0.0,
                "{name}: a texel of zero luminance drawn at {d}"
            );
            assert!((d.length() - 1.0).abs() < 1e-6, "{name}: {d}");
        }
    }
}

#[test]
fn texel_frequencies_follow_luminance_times_solid_angle() {
    // 8×4 texels of varied colour, one black (never drawn), one 1000× brighter.
    let mut map = LatLong::from_fn(8, 4, |d| Vec3::new(1.0 + d.x, 1.5 + d.y, 1.0 + d.z * d.z));
    map.data[13] = Vec3::ZERO;
    map.data[22] = Vec3::splat(1000.0);
    let sampler = MapSampler::new(&map);
    let weights: Vec<f64> = (0..32)
        .map(|k| luminance(map.data[k]) * map.texel_solid_angle(k / 8))
        .collect();
    let total: f64 = weights.iter().sum();
    let n = 400_000;
    let mut counts = [0u32; 32];
    let mut uniform = Uniform(11);
    for _ in 0..n {
        let (d, _, _) = sampler.sample(uniform.draw(), uniform.draw());
        let (i, j) = map.texel_of(d);
        counts[j * 8 + i] += 1;
    }
    assert_eq!(counts[13], 0, "the black texel is never drawn");
    let chi2: f64 = (0..32)
        .filter(|&k| k != 13)
        .map(|k| {
            let expected = n as f64 * weights[k] / total;
            (counts[k] as f64 - expected).powi(2) / expected
        })
        .sum();
    // 30 degrees of freedom. Wilson–Hilferty: χ²₃₀ exceeds
    // 30·(1 − 2/270 + 4.75·√(2/270))³ ≈ 82.6 with probability 10⁻⁶ (z = 4.75). The stream is
    // seeded, so the test is deterministic; the bound says a correct sampler passes it.
    let df: f64 = 30.0;
    let critical = df * (1.0 - 2.0 / (9.0 * df) + 4.75 * (2.0 / (9.0 * df)).sqrt()).powi(3);
    eprintln!("χ² = {chi2:.1} (critical {critical:.1} at p = 1e-6)");
    assert!(
        chi2 < critical,
        "χ² = {chi2} over {critical}: counts {counts:?}"
    );
}

#[test]
fn directions_are_uniform_in_phi_and_cos_theta_within_the_texel() {
    let (width, height, i0, j0) = (16, 8, 5, 2);
    let mut map = LatLong::constant(width, height, Vec3::ZERO);
    map.data[j0 * width + i0] = Vec3::ONE;
    let sampler = MapSampler::new(&map);
    let (cos_top, cos_bottom) = (
        (PI * j0 as f64 / 8.0).cos(),
        (PI * (j0 + 1) as f64 / 8.0).cos(),
    );
    let mut bins = [[0u32; 4]; 4];
    let n = 1 << 12;
    for k in 0..n {
        let (d, pdf, _) =
            sampler.sample(sobol_burley::sample(k, 0, 3), sobol_burley::sample(k, 1, 3));
        assert_eq!(map.texel_of(d), (i0, j0));
        // All the mass in one texel: pdf = 1/ΔΩ, to f32 rounding.
        assert!(
            (pdf as f64 * map.texel_solid_angle(j0) - 1.0).abs() < 1e-6,
            "{pdf}"
        );
        let (u, _) = relight::environment::uv_of(d);
        let a = ((u * width as f64 - i0 as f64) * 4.0) as usize;
        let b = ((cos_top - d.y as f64) / (cos_top - cos_bottom) * 4.0) as usize;
        bins[b.min(3)][a.min(3)] += 1;
    }
    // Within the texel the map (u1, u2) → (φ, cos θ) is affine, and the first 2¹² points of the
    // Owen-scrambled Sobol (0, 2)-sequence put exactly one point in each elementary interval of
    // area 2⁻¹²: each of the 4×4 bins holds exactly 256. ±2 allows f32 rounding of a point
    // within ~1e-7 of a bin edge.
    for row in bins {
        for count in row {
            assert!((254..=258).contains(&count), "{bins:?}");
        }
    }
}

#[test]
fn importance_sampled_integral_of_city_matches_the_texel_sum() {
    let map = load_map(&real_map("city")).unwrap();
    let sampler = MapSampler::new(&map);
    let exact = power(&map);
    let total = sampler.luminance_integral();
    assert!(
        (exact.dot(LUMINANCE.as_dvec3()) / total - 1.0).abs() < 1e-12,
        "ΣYΔΩ"
    );
    // Per texel, L/pdf = ΣYΔΩ · L/Y: constant up to the texel's chromaticity. Its exact variance
    // under the sampling distribution, σ² = Σ p·(L/pdf)² − (ΣLΔΩ)², from the map itself:
    let (mut second, mut uniform_second) = (DVec3::ZERO, DVec3::ZERO);
    for j in 0..map.height {
        let omega = map.texel_solid_angle(j);
        for v in &map.data[j * map.width..(j + 1) * map.width] {
            let (l, y) = (v.as_dvec3(), luminance(*v));
            if y > 0.0 {
                second += (y * omega / total) * (l * total / y) * (l * total / y);
            }
            uniform_second += omega / (4.0 * PI) * (l * 4.0 * PI) * (l * 4.0 * PI);
        }
    }
    let sigma = (second - exact * exact).max(DVec3::ZERO);
    let sigma = DVec3::new(sigma.x.sqrt(), sigma.y.sqrt(), sigma.z.sqrt());
    let sigma_uniform = uniform_second - exact * exact;
    let sigma_uniform = DVec3::new(
        sigma_uniform.x.sqrt(),
        sigma_uniform.y.sqrt(),
        sigma_uniform.z.sqrt(),
    );
    let n = 1u32 << 17;
    let mut sum = DVec3::ZERO;
    for k in 0..n {
        let (_, pdf, radiance) =
            sampler.sample(sobol_burley::sample(k, 0, 1), sobol_burley::sample(k, 1, 1));
        sum += radiance.as_dvec3() / pdf as f64;
    }
    let estimate = sum / n as f64;
    let error = ((estimate - exact) / exact).abs();
    eprintln!(
        "city: ∫L dω = {exact:.4}; estimate {estimate:.4}, relative error {:.2e}; σ/mean per sample {:.3e} \
         (uniform sphere sampling: {:.1})",
        error.max_element(),
        (sigma / exact).max_element(),
        (sigma_uniform / exact).max_element()
    );
    // Bound: 6 Monte Carlo standard errors σ/√N (QMC does better; 6σ makes a false failure
    // impossible in practice), plus 1e-6 relative for the f32 pdf and the f64 sum.
    let bound = 6.0 * sigma / (n as f64).sqrt() + exact * 1e-6;
    let off = (estimate - exact).abs();
    assert!(
        off.cmple(bound).all(),
        "estimate {estimate} vs exact {exact}: off by {off}, bound {bound}"
    );
    // Luminance: every sample's Y(L)/pdf is ΣYΔΩ up to the f32 rounding of pdf (6e-8).
    let y = estimate.dot(LUMINANCE.as_dvec3());
    assert!((y / total - 1.0).abs() < 1e-6, "{y} vs {total}");
}

#[test]
fn black_map_has_no_distribution() {
    let mut map = LatLong::constant(16, 8, Vec3::ZERO);
    map.data[4] = Vec3::new(f32::NAN, 0.0, 0.0); // a non-finite texel counts as 0
    let sampler = MapSampler::new(&map);
    assert!(sampler.is_black());
    for (u1, u2) in [(0.0, 0.0), (0.5, 0.5), (0.999, 0.3), (1.0, 1.0)] {
        let (d, pdf, radiance) = sampler.sample(u1, u2);
        assert_eq!((pdf, radiance), (0.0, Vec3::ZERO));
        assert!(d.is_finite());
        assert_eq!(sampler.pdf(d), 0.0);
    }
    assert_eq!(pdf_integral(&sampler), 0.0);
}

#[test]
fn signed_maps_are_sampled_by_the_magnitude() {
    // An SH-like map with negative lobes and a texel of zero luminance but non-zero colour:
    // every non-zero texel must have a positive density, or L/pdf would miss it.
    let mut map = LatLong::from_fn(64, 32, |d| Vec3::new(0.3 + d.x, 0.2 - d.y, d.z));
    map.data[100] = Vec3::new(0.7152, -0.2126, 0.0); // Y = 0
    let sampler = MapSampler::new(&map);
    assert!(sampler.pdf(LatLong::texel_direction(64, 32, 100 % 64, 100 / 64)) > 0.0);
    assert!((pdf_integral(&sampler) - 1.0).abs() < 1e-7);
    let exact = power(&map);
    let (n, mut sum, mut second) = (1u32 << 16, DVec3::ZERO, DVec3::ZERO);
    for k in 0..n {
        let (_, pdf, radiance) =
            sampler.sample(sobol_burley::sample(k, 0, 5), sobol_burley::sample(k, 1, 5));
        assert!(pdf > 0.0 || radiance == Vec3::ZERO);
        let x = radiance.as_dvec3() / pdf as f64;
        sum += x;
        second += x * x;
    }
    let mean = sum / n as f64;
    // 6 standard errors of the sample (estimated from the samples themselves), as above.
    let sigma = (second / n as f64 - mean * mean).max(DVec3::ZERO);
    let bound =
        6.0 * DVec3::new(sigma.x.sqrt(), sigma.y.sqrt(), sigma.z.sqrt()) / (n as f64).sqrt();
    assert!(
        (mean - exact).abs().cmple(bound + 1e-9).all(),
        "{mean} vs {exact} (bound {bound})"
    );
}

#[test]
fn extreme_inputs_stay_inside_the_map() {
    let sampler = MapSampler::new(&synthetic_sun(1e6));
    for (u1, u2) in [
        (0.0, 0.0),
        (1.0, 1.0),
        (1.0 - f32::EPSILON, 0.0),
        (0.0, 1.0 - f32::EPSILON),
    ] {
        let (d, pdf, radiance) = sampler.sample(u1, u2);
        assert!(
            d.is_finite() && pdf > 0.0 && radiance.min_element() > 0.0,
            "{u1}, {u2}: {d} {pdf}"
        );
    }
    // f64 CDFs keep the sky: a sky texel next to the sun has its exact density.
    let map = sampler.map();
    let sky = LatLong::texel_direction(1024, 512, 701, 100);
    let expected = luminance(map.lookup(sky)) / sampler.luminance_integral();
    assert!((sampler.pdf(sky) as f64 / expected - 1.0).abs() < 1e-7);
}
