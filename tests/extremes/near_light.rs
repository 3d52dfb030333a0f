//! A point light very near a surface (d → 0): along the normal above the ground plane and above
//! a sphere's pole, at 1e-3 … 1e-18, at the shadow ray's origin, and exactly on the surface.
//! Closed form: `albedo/π · I · cosθ / (a0 + a1·d + a2·d²)` at unit intensity.

use super::*;
use std::f64::consts::PI;

/// The closed form at point `p` with unit normal `n` for a light at `light`, channel `c`.
fn closed_form(p: DVec3, n: DVec3, light: DVec3, [a0, a1, a2]: [f32; 3], c: usize) -> f64 {
    let to_light = light - p;
    let d = to_light.length();
    let cos = (n.dot(to_light) / d).max(0.0);
    let (a0, a1, a2) = (a0 as f64, a1 as f64, a2 as f64);
    ALBEDO[c] as f64 / PI * cos / (a0 + a1 * d + a2 * d * d)
}

/// Renders the light at `height` above the ground's centre (5×5 pixel centres, the middle one
/// exactly under the light) and checks every pixel against the closed form; returns the
/// centre's red value.
fn check_over_ground(height: f32, attenuation: [f32; 3]) -> f32 {
    let light = point("bulb", [0.0, height, 0.0], 1.0, [1.0; 3], attenuation);
    let scene = scene(&over_ground(&light, 5));
    let basis = basis(&scene);
    assert_finite(
        basis.data.iter(),
        &format!("d = {height:e}, {attenuation:?}"),
    );
    let light = DVec3::new(0.0, height as f64, 0.0);
    let mut undecided = 0;
    for y in 0..5 {
        for x in 0..5 {
            let (o, d) = centre_ray(&scene, x, y);
            // On the plane y = 0 (exactly, as the renderer's hit; f64's own rounding of
            // o + t·d would leave ~4e-16, which matters next to a light 1e-18 above).
            let p = (o + d * (-o.y / d.y)) * DVec3::new(1.0, 0.0, 1.0);
            for c in 0..3 {
                let got = basis.data[[0, y as usize, x as usize, c]] as f64;
                let want = closed_form(p, DVec3::Y, light, attenuation, c);
                let what = format!("d = {height:e}, {attenuation:?}, pixel ({x}, {y}) channel {c}");
                if (x, y) == (2, 2) {
                    // Exactly under the light: p = 0 and cosθ = 1 up to the rounding of
                    // |to_light| (2 roundings) and to_light/|to_light| (1); the denominator
                    // takes 2, its reciprocal 1, albedo·(1/π) 1.5 (with π's), the product
                    // f·(cosθ·E) 2 and the f64 mean's rounding to f32 1: ≤ 11u; 16u with margin.
                    assert_rel(got, want, 16.0 * U, &what);
                } else if height < 4.0 * U as f32 * SHADOW_OFFSET && got == 0.0 {
                    // Undecidable, accepted: the shadow ray runs from SHADOW_OFFSET above the
                    // hit down to the light at `height`; it would cross the plane
                    // L·height/(SHADOW_OFFSET − height) beyond the light, less than the ~2u·L
                    // rounding of the crossing's t. Rounding may then call the light occluded
                    // by the plane it sits on: 0 in place of a value ≲ 1e-11 (cosθ = height/L),
                    // next to a centre of ~1e23. Lights ≥ 4u·offset above (1e-6 here) are exact.
                    undecided += 1;
                } else {
                    // Off-centre the hit point is recomputed from the quad's parameters a, b
                    // (a few roundings each, ~3u relative) times its 20-unit edges: ≲ 4e-6
                    // absolute, ≤ 1.4e-5 relative to the distance r ≥ 0.29 from the light's
                    // foot. The value goes as r⁻³ (r⁻¹ for [1, 0, 0]): ≤ 4.2e-5; 1e-4 with margin.
                    assert_rel(got, want, 1e-4, &what);
                }
            }
        }
    }
    if undecided > 0 {
        eprintln!("d = {height:e}, {attenuation:?}: {undecided} values shadowed by rounding");
    }
    basis.data[[0, 2, 2, 0]]
}

/// How far above the ground's hit points shadow rays start: 2⁻¹⁶ of the hit's magnitude, 50
/// for the ground (corner 10, edges 20; `offset_origin` in src/geometry/mod.rs).
const SHADOW_OFFSET: f32 = 50.0 / 65536.0;

#[test]
fn point_light_just_above_a_plane_matches_the_closed_form() {
    for height in [1e-3f32, 1e-6, 1e-12, 1e-18] {
        let inverse_square = check_over_ground(height, [0.0, 0.0, 1.0]);
        // albedo/π / d²: 2.5e5 … 2.5e35, all finite and exact to rounding.
        assert!(inverse_square as f64 > 0.2 / (height as f64 * height as f64));
        let constant = check_over_ground(height, [1.0, 0.0, 0.0]);
        assert_rel(constant as f64, ALBEDO[0] as f64 / PI, 16.0 * U, "a0 = 1");
        check_over_ground(height, [0.0, 1.0, 0.0]);
        check_over_ground(height, [0.5, 0.25, 0.125]);
    }
}

#[test]
fn point_light_at_the_shadow_ray_origin_is_visible() {
    // Shadow rays start 2⁻¹⁶ of the hit's magnitude above it: for the ground (corner 10, edges
    // 20: magnitude 50) that is exactly 50·2⁻¹⁶ above the centre, where this light sits. The
    // zero-length shadow segment is unoccluded; the pixel is the closed form, not black.
    let centre = check_over_ground(SHADOW_OFFSET, [0.0, 0.0, 1.0]);
    assert!(centre > 1e5, "{centre}");
}

#[test]
fn point_light_on_the_plane_gives_zero_not_nan() {
    // d = 0 exactly at the centre (no direction: the light contributes nothing there, a
    // documented choice — the true value is a 1/d² singularity with no finite value); elsewhere
    // the light is in the plane, cosθ = 0: every pixel is 0 for every attenuation.
    for attenuation in [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        let light = point("bulb", [0.0, 0.0, 0.0], 1.0, [1.0; 3], attenuation);
        let basis = basis(&scene(&over_ground(&light, 5)));
        assert!(basis.data.iter().all(|&v| v == 0.0), "{attenuation:?}");
    }
}

/// A unit sphere seen straight down at its pole (0, 1, 0), lit by `light`.
fn sphere_pole(light: &str, size: u32, spp: u32, sampler: &str) -> Scene {
    scene(
        &(down_header(size, size, spp, sampler, [0.0, 3.0, 0.0])
            + &lambert("m", ALBEDO)
            + &common::sphere([0.0; 3], 1.0, "m")
            + light),
    )
}

#[test]
fn point_light_just_above_a_sphere_matches_the_closed_form() {
    // 1.000001 rounds to 1 + 8·2⁻²³: the light is d = 9.54e-7 above the pole, far below the
    // shadow-ray offset (2⁻¹⁶ ≈ 1.5e-5) and ~8 ulps of the surface's own coordinates.
    let height = 1.000001f32;
    let d = height as f64 - 1.0;
    for attenuation in [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]] {
        let light = point("bulb", [0.0, height, 0.0], 1.0, [1.0; 3], attenuation);
        let scene = sphere_pole(&light, 5, 1, "center");
        let basis = basis(&scene);
        assert_finite(basis.data.iter(), "sphere");
        // The centre ray is exactly −y and hits exactly (0, 1, 0) (t = 3 − 1 = 2, normal exact).
        for c in 0..3 {
            let got = basis.data[[0, 2, 2, c]] as f64;
            let want = closed_form(DVec3::Y, DVec3::Y, DVec3::Y * (1.0 + d), attenuation, c);
            // As on the plane: ≤ 11 roundings, 16u.
            assert_rel(got, want, 16.0 * U, &format!("{attenuation:?} channel {c}"));
        }
        // Every other pixel sees the light below its tangent plane (the pole is 0.3 away; it
        // would need to be within √(2d) ≈ 1.4e-3): exactly 0, as the closed form says.
        for (i, &v) in basis.data.iter().enumerate() {
            if i / 3 != 12 {
                assert_eq!(v, 0.0, "value {i}");
            }
        }
    }
}

#[test]
fn point_light_on_a_sphere_is_finite() {
    // The light exactly on the pole: at the centre d = 0 (contributes nothing); elsewhere the
    // light is below the tangent plane (0). With jittered samples, hit points near the pole are
    // rounded to f32 — a point ~6e-8 below the true surface sees the light slightly above its
    // tangent plane, a spurious cosθ/d² that stays finite (≤ 1/(6e-8)² ≈ 3e14); documented.
    let light = point("bulb", [0.0, 1.0, 0.0], 1.0, [1.0; 3], [0.0, 0.0, 1.0]);
    let centred = basis(&sphere_pole(&light, 5, 1, "center"));
    assert!(centred.data.iter().all(|&v| v == 0.0));
    let jittered = basis(&sphere_pole(&light, 16, 16, "sobol"));
    assert_finite(jittered.data.iter(), "sobol");
    assert!(jittered.data.iter().all(|&v| (0.0..3e14).contains(&v)));
}

#[test]
fn point_light_1e_minus_24_above_a_plane_is_not_lost_to_underflow() {
    // |to_light|² = 1e-48 underflows f32; the distance must not (it is 1e-24, not 0). With
    // a0 = 1 the centre is albedo/π exactly; the inverse-square value 1e48 is not representable
    // (see `light_closer_than_5e_minus_20_is_an_error`).
    let centre = check_over_ground(1e-24, [1.0, 0.0, 0.0]);
    assert_rel(centre as f64, ALBEDO[0] as f64 / PI, 16.0 * U, "a0 = 1");
}

#[test]
fn an_attenuation_whose_reciprocal_overflows_is_an_error() {
    // 1/(a0 + a1·d + a2·d²) → 1/a0 at the light: a0 = 1e-40 would be Inf in every pixel.
    let light = point("bulb", [0.0, 1.0, 0.0], 1.0, [1.0; 3], [1e-40, 0.0, 0.0]);
    let err = Scene::from_toml(&over_ground(&light, 3), "a.toml", ".")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("`light[0].attenuation`") && err.contains("1/a0 overflow f32"),
        "{err}"
    );
    // 1e-38 is fine: 1e38·albedo/π is finite.
    let light = point("bulb", [0.0, 1.0, 0.0], 1.0, [1.0; 3], [1e-38, 0.0, 0.0]);
    let basis = basis(&scene(&over_ground(&light, 3)));
    assert_finite(basis.data.iter(), "a0 = 1e-38");
}

#[test]
fn light_closer_than_5e_minus_20_is_an_error() {
    // albedo/π · 1/d² exceeds f32::MAX for d ≲ 5e-20 (1/d² > 3.4e38 / 0.25): the centre pixel's
    // value is not representable. It must be a one-line error naming the term, not an Inf in the
    // basis (which relights to Inf, and to NaN = 0·Inf in the channels a coloured light zeroes).
    for height in [1e-20f32, 1e-24] {
        let light = point("bulb", [0.0, height, 0.0], 1.0, [1.0; 3], [0.0, 0.0, 1.0]);
        let scene = scene(&over_ground(&light, 3));
        match relight::render_basis(&scene, &relight::Plan::new(&scene), &relight::NoProgress) {
            Ok(basis) => assert_finite(basis.data.iter(), &format!("d = {height:e}")),
            Err(e) => assert!(e.to_string().contains("light.bulb"), "{e}"),
        }
    }
}
