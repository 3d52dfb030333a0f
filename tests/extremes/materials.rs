//! Phong exponents 0 and 1e6, grazing incidence cosθ = 1e-7 and microfacet roughness 1e-6 and 1,
//! against the closed form.

use super::*;
use std::f64::consts::PI;

const KD: [f32; 3] = [0.2, 0.1, 0.05];
const KS: [f32; 3] = [0.5, 0.4, 0.3];

/// `lights` over a ground of material `material` (named "g"), seen straight down at 9×9 pixel
/// centres with a vertical field of view of `fov` degrees.
fn ground_scene(material: &str, lights: &str, fov: f32) -> Scene {
    let text = down_header(9, 9, 1, "center", [0.0, 2.0, 0.0])
        .replace("fov_y = 40.0", &format!("fov_y = {fov:?}"))
        + material
        + &ground(0.0, "g")
        + lights;
    scene(&text)
}

/// `kd/π + ks·(n + 2)/(2π)·max(0, cos α)ⁿ`, channel c.
fn phong_closed_form(exponent: f64, cos_alpha: f64, c: usize) -> f64 {
    let lobe = if cos_alpha > 0.0 {
        (exponent + 2.0) / (2.0 * PI) * cos_alpha.min(1.0).powf(exponent)
    } else {
        0.0
    };
    KD[c] as f64 / PI + KS[c] as f64 * lobe
}

#[test]
fn phong_exponents_0_and_1e6_match_the_closed_form() {
    // The light straight down (cosθ = 1, E = 1) mirrors to +y, so cos α = wo·y: exactly the
    // f32 y component of the (negated) camera ray, since the ground's frame is exact
    // (n = (0, 1, 0), tangent (1, 0, 0), bitangent (0, 0, −1): every dot product has one
    // non-zero term). The closed form is evaluated at that f32 value; a narrow field of view
    // (0.5°) spreads the 1e6 lobe (width ~1.4e-3 rad) over the pixels.
    let sun = directional("sun", [0.0, -1.0, 0.0], 1.0, [1.0; 3]);
    for (exponent, fov) in [(0.0f32, 40.0), (1.0, 40.0), (1e6, 40.0), (1e6, 0.5)] {
        let scene = ground_scene(&phong("g", KD, KS, exponent), &sun, fov);
        let basis = basis(&scene);
        assert_finite(basis.data.iter(), &format!("n = {exponent}"));
        let mut lobe_seen = 0;
        for y in 0..9 {
            for x in 0..9 {
                let (_, d) = centre_ray(&scene, x, y);
                let cos_alpha = -d.y; // d is the f32 ray widened: −d.y is the f32 wo·y
                for c in 0..3 {
                    let got = basis.data[[0, y as usize, x as usize, c]] as f64;
                    let want = phong_closed_form(exponent as f64, cos_alpha, c);
                    // All terms ≥ 0, so relative bounds add: (n + 2)/(2π) 2 roundings plus π's
                    // 0.5, powf ≤ 1 ulp (≤ 2u), ks·lobe 1, kd·(1/π) 1.5, the sum 1, × cosθ·E
                    // (= 1) exact, the f64 mean of one sample exact: ≤ 8u; 12u with margin.
                    // (x ↦ xⁿ has condition number n, but x is the same f32 value in both.)
                    assert_rel(
                        got,
                        want,
                        12.0 * U,
                        &format!("n = {exponent}, ({x}, {y}), {c}"),
                    );
                }
                let diffuse = KD[0] as f64 / PI;
                if basis.data[[0, y as usize, x as usize, 0]] as f64 > 1.01 * diffuse {
                    lobe_seen += 1;
                }
            }
        }
        if exponent == 1e6 && fov == 0.5 {
            // The centre is the lobe's peak, (1e6 + 2)/(2π)·ks ≈ 8e4, and its flank is resolved.
            assert_rel(
                basis.data[[0, 4, 4, 0]] as f64,
                phong_closed_form(1e6, 1.0, 0),
                12.0 * U,
                "peak",
            );
            assert!(lobe_seen > 5, "only {lobe_seen} pixels in the lobe");
        }
    }
}

#[test]
fn grazing_incidence_of_1e_minus_7_matches_the_closed_form() {
    // Travelling along (1, −1e-7, 0): normalised it stays exactly that (|d|² = 1 + 1e-14
    // rounds to 1), so light arrives from wi = (−1, 1e-7, 0): cosθ = 1e-7 (as f32) on the
    // ground. Its shadow ray climbs away from the plane: nothing occludes it.
    let sun = directional("sun", [1.0, -1e-7, 0.0], 1.0, [1.0; 3]);
    let scene = ground_scene(&lambert("g", ALBEDO), &sun, 40.0);
    let cos = 1e-7f32 as f64;
    let basis = basis(&scene);
    for (i, &v) in basis.data.iter().enumerate() {
        // albedo·(1/π) 1.5 roundings (with π's), cosθ·E exact (E = 1), f·(cosθ·E) 1: 4u.
        let want = ALBEDO[i % 3] as f64 / PI * cos;
        assert_rel(v as f64, want, 4.0 * U, &format!("value {i}"));
    }

    // From just below the plane (cosθ = −1e-7): nothing, exactly.
    let below = directional("sun", [1.0, 1e-7, 0.0], 1.0, [1.0; 3]);
    let basis_below = common::basis(&ground_scene(&lambert("g", ALBEDO), &below, 40.0));
    assert!(basis_below.data.iter().all(|&v| v == 0.0));

    // Phong at grazing incidence: the mirror direction is grazing too, cos α = wo·(1, 1e-7, 0)
    // in world terms (local: wi = (−1, 0, 1e-7), wo = (wo.x, −wo.z, wo.y)).
    for exponent in [40.0f32, 1e6] {
        let scene = ground_scene(&phong("g", KD, KS, exponent), &sun, 40.0);
        let basis = common::basis(&scene);
        assert_finite(basis.data.iter(), &format!("phong {exponent}, grazing"));
        for y in 0..9 {
            for x in 0..9 {
                let (_, d) = centre_ray(&scene, x, y);
                let wo = -d;
                let cos_alpha = wo.x + cos * wo.y;
                for c in 0..3 {
                    let got = basis.data[[0, y as usize, x as usize, c]] as f64;
                    let want = phong_closed_form(exponent as f64, cos_alpha, c) * cos;
                    if exponent == 40.0 {
                        // cos α carries ~3 roundings of its terms (≤ 3u relative, both terms
                        // ≥ 0 where it matters), amplified n-fold by the power: 3n·u, plus the
                        // 12u of the evaluation and 2u for cosθ·E and the product.
                        assert_rel(got, want, (3.0 * 40.0 + 14.0) * U, &format!("({x}, {y})"));
                    } else {
                        // n = 1e6 amplifies cos α's rounding a million-fold: only bounds hold.
                        let lo = KD[c] as f64 / PI * cos;
                        let hi = lo + KS[c] as f64 * (1e6 + 2.0) / (2.0 * PI) * cos;
                        assert!(got >= lo * (1.0 - 4.0 * U) && got <= hi * (1.0 + 16.0 * U));
                    }
                }
            }
        }
    }
}

/// `ks·F(1)/(4πα²) + kd/π·(1 − F(1))²`: a microfacet surface seen and lit straight down along
/// its normal, where h = n, D = 1/(πα²) for Beckmann and GGX alike and Smith's G = 1.
fn microfacet_peak(alpha: f64, fresnel_at_normal: f64, kd: f64) -> f64 {
    fresnel_at_normal / (4.0 * PI * alpha * alpha) + kd / PI * (1.0 - fresnel_at_normal).powi(2)
}

#[test]
fn microfacet_roughness_1e_minus_6_and_1_match_the_peak_closed_form() {
    let sun = directional("sun", [0.0, -1.0, 0.0], 1.0, [1.0; 3]);
    // Dielectric ior 1.5: F(1) = (0.5/2.5)² = 0.04 exactly in f64.
    let f_plastic = 0.04;
    for distribution in ["beckmann", "ggx"] {
        for alpha in [1e-6f64, 1.0] {
            let material = format!(
                "[[material]]\nname = \"g\"\ntype = \"torrance_sparrow\"\ndistribution = \"{distribution}\"\nalpha = {alpha:?}\nior = 1.5\ndiffuse_reflectance = [0.5, 0.5, 0.5]\n\n"
            );
            let scene = ground_scene(&material, &sun, 0.5);
            let basis = basis(&scene);
            let what = format!("{distribution}, α = {alpha}");
            assert_finite(basis.data.iter(), &what);
            assert!(
                basis.data.iter().all(|v| *v >= 0.0),
                "{what}: negative values"
            );
            // The centre pixel's ray is exactly −y (pixel 4.5 of 9 maps to the image centre),
            // so h = n exactly. The model is evaluated in f64 and rounded once to f32, times
            // cosθ·E = 1: 2u relative, 4u with margin.
            assert_rel(
                basis.data[[0, 4, 4, 0]] as f64,
                microfacet_peak(alpha, f_plastic, 0.5),
                4.0 * U,
                &what,
            );
        }
    }
}
