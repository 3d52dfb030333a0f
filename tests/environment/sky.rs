//! `Sky`: closed-form radiance, the exact power of its gradient, and the sun's power in the
//! rasterised map against the analytic disk `sun_radiance · 2π(1 − cos r)`.

use super::*;
use relight::environment::Sky;
use std::f64::consts::PI;

/// A sky that is only its sun, of radius `degrees`, towards elevation/azimuth (degrees; azimuth
/// from −z towards +x, as u in the map).
fn sun_only(elevation: f64, azimuth: f64, degrees: f32) -> Sky {
    let (e, a) = (elevation.to_radians(), azimuth.to_radians());
    Sky {
        zenith: Vec3::ZERO,
        horizon: Vec3::ZERO,
        ground: Vec3::ZERO,
        sun_direction: DVec3::new(a.sin() * e.cos(), e.sin(), -a.cos() * e.cos()).as_vec3(),
        sun_angular_radius_degrees: degrees,
        sun_radiance: Vec3::new(1.0, 2.0, 3.0),
    }
}

/// The sun's power in the map relative to the disk's: `Σ L·ΔΩ / (L_sun · 2π(1 − cos r))` − 1.
fn sun_power_error(sky: &Sky, width: usize, height: usize) -> f64 {
    let measured = power(&sky.to_map(width, height));
    let analytic = sky.sun_irradiance().as_dvec3();
    ((measured - analytic) / analytic).abs().max_element()
}

#[test]
fn radiance_closed_forms() {
    let sky = Sky::default();
    let up_away_from_sun = Vec3::Y;
    assert_eq!(sky.radiance(up_away_from_sun), sky.zenith);
    assert_eq!(sky.radiance(Vec3::new(-1.0, 0.0, 0.0)), sky.horizon);
    assert_eq!(sky.radiance(Vec3::new(0.3, -0.2, 0.1)), sky.ground);
    // y = ¼: √y = ½, halfway from horizon to zenith.
    let d = Vec3::new(-(15.0f32).sqrt() / 4.0, 0.25, 0.0);
    assert!(
        (sky.radiance(d) - (sky.horizon + sky.zenith) * 0.5)
            .abs()
            .max_element()
            < 1e-6
    );
    // The disk: constant inside (up to 0.99 r), absent outside (from 1.01 r). On a flat sky of
    // radiance 1 the sum is exact in f32 (integers below 2²⁴).
    let flat = Sky {
        zenith: Vec3::ONE,
        horizon: Vec3::ONE,
        ..sky
    };
    let s = sky.sun_direction;
    let side = s.cross(Vec3::Y).normalize();
    let r = sky.sun_angular_radius_degrees.to_radians();
    for (angle, inside) in [
        (0.0, true),
        (0.5 * r, true),
        (0.99 * r, true),
        (1.01 * r, false),
        (3.0 * r, false),
    ] {
        let d = glam::Quat::from_axis_angle(side, angle) * s;
        let expected = if inside { sky.sun_radiance } else { Vec3::ZERO };
        assert_eq!(flat.radiance(d), Vec3::ONE + expected, "at {angle} rad");
    }
    // Below the horizon the ground hides the sun.
    let low = Sky {
        sun_direction: Vec3::new(0.0, -0.1, -1.0).normalize(),
        ..sky
    };
    assert_eq!(low.radiance(low.sun_direction), low.ground);
}

#[test]
fn defaults_are_as_documented() {
    let sky = Sky::default();
    assert!((sky.sun_direction.length() - 1.0).abs() < 1e-6);
    assert!(
        (sky.sun_direction.y.asin().to_degrees() - 45.0).abs() < 1e-3,
        "45° elevation"
    );
    // Documented to 3 significant figures.
    let irradiance = sky.sun_irradiance();
    for (got, doc) in irradiance.to_array().into_iter().zip([16.0, 15.3, 14.0]) {
        assert!(
            (got / doc - 1.0).abs() < 5e-3,
            "sun irradiance {irradiance}"
        );
    }
    let sky_irradiance = (sky.horizon * 0.2 + sky.zenith * 0.8) * std::f32::consts::PI;
    for (got, doc) in sky_irradiance
        .to_array()
        .into_iter()
        .zip([1.32, 1.85, std::f32::consts::PI])
    {
        assert!(
            (got / doc - 1.0).abs() < 5e-3,
            "sky irradiance {sky_irradiance}"
        );
    }
    // The same horizontal irradiance from the rasterised map (sun off): Σ L·cos θ·ΔΩ with the
    // row's mean cos θ. Texel means of √y paired with row means of y differ from ∫ √y·y by
    // the covariance within a row, O(Δy²) ≈ 4e-5 at 512 rows: 1e-3 is ample.
    let map = Sky {
        sun_radiance: Vec3::ZERO,
        ..sky
    }
    .to_map(1024, 512);
    let mut e = DVec3::ZERO;
    for j in 0..256 {
        let (a, b) = (
            (PI * j as f64 / 512.0).cos(),
            (PI * (j + 1) as f64 / 512.0).cos(),
        );
        let row: DVec3 = map.data[j * 1024..(j + 1) * 1024]
            .iter()
            .map(|v| v.as_dvec3())
            .sum();
        e += row * map.texel_solid_angle(j) * 0.5 * (a + b);
    }
    let analytic = sky_irradiance.as_dvec3();
    assert!(
        ((e - analytic) / analytic).abs().max_element() < 1e-3,
        "{e} vs {analytic}"
    );
}

#[test]
fn gradient_power_is_exact() {
    // ∫ L dω = 2π(horizon + ⅔(zenith − horizon)) above, 2π·ground below. The texel values are
    // exact row means stored in f32 (relative 6e-8 each), so the sum holds to 1e-6.
    let sky = Sky {
        sun_radiance: Vec3::ZERO,
        ..Sky::default()
    };
    for (width, height) in [(1024, 512), (64, 32), (6, 3)] {
        let measured = power(&sky.to_map(width, height));
        let (h, z, g) = (
            sky.horizon.as_dvec3(),
            sky.zenith.as_dvec3(),
            sky.ground.as_dvec3(),
        );
        let analytic = 2.0 * PI * (h + (z - h) * (2.0 / 3.0)) + 2.0 * PI * g;
        assert!(
            ((measured - analytic) / analytic).abs().max_element() < 1e-6,
            "{width}×{height}: {measured} vs {analytic}"
        );
    }
}

#[test]
fn rasterised_sun_power_matches_the_disk() {
    // Every splatted sample carries exactly Ω_disk/N of power into some texel, so the map's sun
    // power is the disk's to the f32 rounding of the texel values (2⁻²⁴ each): 1e-6 relative.
    let cases = [
        (45.0, 30.0, "45° up"),
        (89.7, 10.0, "around the zenith: the disk covers the pole"),
        (19.6875, 0.0, "centred on a texel corner on the u = 0 seam"),
        (0.6, 200.0, "just above the horizon"),
    ];
    for (elevation, azimuth, what) in cases {
        let error = sun_power_error(&sun_only(elevation, azimuth, 0.5), 1024, 512);
        eprintln!("sun r = 0.5° {what}: power error {error:.2e}");
        assert!(error < 1e-6, "{what}: {error}");
    }
    // The default 0.27° sun, at the shipped maps' size and smaller than a texel (1.4° at 256),
    // and a large 10° sun.
    let sun = Sky {
        zenith: Vec3::ZERO,
        horizon: Vec3::ZERO,
        ground: Vec3::ZERO,
        ..Sky::default()
    };
    for (sky, width, height) in [
        (sun, 1024, 512),
        (sun, 256, 128),
        (sun, 8, 4),
        (sun_only(60.0, 0.0, 10.0), 1024, 512),
    ] {
        let error = sun_power_error(&sky, width, height);
        eprintln!(
            "sun r = {}° at {width}×{height}: power error {error:.2e}",
            sky.sun_angular_radius_degrees
        );
        assert!(error < 1e-6, "{width}×{height}: {error}");
    }
    let hidden = sun_only(-60.0, 90.0, 0.5);
    assert_eq!(
        power(&hidden.to_map(1024, 512)),
        DVec3::ZERO,
        "a sun below the horizon is hidden"
    );
}

#[test]
fn sun_texels_hold_the_disk_coverage() {
    // Each texel's sun radiance over L_sun is the fraction of it inside the disk. Brute force:
    // 256×256 midpoint samples per texel, uniform in φ and cos θ, through `radiance`. Both are
    // stratified estimates of the same area; each misjudges the ≈ 4·256 (brute force) or
    // ≈ 4·√(N/6.4) ≈ 800 (splatting) strata the edge cuts by ≤ ½ stratum, with varying sign:
    // spreads of ≈ √1000/(2·65536) ≈ 2.4e-4 and 4e-4 of a texel. 3e-3 is > 6 of them.
    let sky = sun_only(30.0, 100.0, 0.5);
    let map = sky.to_map(1024, 512);
    let (ci, cj) = map.texel_of(sky.sun_direction);
    let n = 256;
    let mut worst = 0.0f64;
    for j in cj - 3..=cj + 3 {
        let (a, b) = (
            (PI * j as f64 / 512.0).cos(),
            (PI * (j + 1) as f64 / 512.0).cos(),
        );
        for i in ci - 3..=ci + 3 {
            let mut inside = 0;
            for s in 0..n {
                let y = a + (b - a) * (s as f64 + 0.5) / n as f64;
                for t in 0..n {
                    let phi = 2.0 * PI * (i as f64 + (t as f64 + 0.5) / n as f64) / 1024.0;
                    let r = (1.0 - y * y).sqrt();
                    let d = DVec3::new(phi.sin() * r, y, -phi.cos() * r).as_vec3();
                    inside += (sky.radiance(d).x > 0.5) as usize;
                }
            }
            let brute = inside as f64 / (n * n) as f64;
            let splat = map.data[j * 1024 + i].x as f64 / sky.sun_radiance.x as f64;
            worst = worst.max((brute - splat).abs());
        }
    }
    eprintln!("sun texel coverage: worst difference {worst:.1e} of a texel");
    assert!(worst < 3e-3, "{worst}");
}

#[test]
fn a_sun_on_the_horizon_is_half_hidden() {
    // Centre on the horizon: the ground hides the lower half. Each ring of 4·rings samples
    // (≥ 1024) loses half of them ± 1 to the horizon, so the power is half ± 1/1024.
    let sky = sun_only(0.0, 50.0, 0.5);
    let measured = power(&sky.to_map(1024, 512));
    let half = sky.sun_irradiance().as_dvec3() * 0.5;
    assert!(
        ((measured - half) / half).abs().max_element() < 1.0 / 1024.0,
        "{measured} vs {half}"
    );
}
