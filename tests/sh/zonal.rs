//! Zonal (per-band) factors: the Lambert kernel and irradiance, ringing windows.

use super::*;

#[test]
fn lambert_coefficients_match_the_closed_forms() {
    // Each A_l is at most l/2 + 3 f64 roundings of the exact value: relative 1e-15.
    let closed = [
        PI,
        2.0 * PI / 3.0,
        PI / 4.0,
        0.0,
        -PI / 24.0,
        0.0,
        PI / 64.0,
    ];
    for (l, want) in closed.iter().enumerate() {
        let got = lambert_convolution(l);
        assert!(
            (got - want).abs() <= 1e-15 * want.abs(),
            "A_{l} = {got}, want {want}"
        );
    }
    // Finite to l = 64, zero for odd l > 1, alternating in sign and falling like l^(−5/2).
    for l in (2..=64).step_by(2) {
        let (a, next) = (lambert_convolution(l), lambert_convolution(l + 2));
        assert!(
            a.is_finite() && a != 0.0 && a * next < 0.0 && next.abs() < a.abs(),
            "A_{l} = {a}"
        );
        assert_eq!(lambert_convolution(l + 1), 0.0);
    }
}

#[test]
fn irradiance_of_a_constant_map_is_pi_times_radiance() {
    // Σ ΔΩ = 4π to 1e-12 (map.rs), so c00 = a·√(4π) up to f32 rounding of the map, the
    // coefficient and the result: relative ≤ 4U; assert 1e-6.
    let a = Vec3::new(0.7, 1.0, 2.5);
    let sh = ShRgb::project(&LatLong::constant(64, 32, a), 0);
    let mut rng = Rng(2);
    for _ in 0..20 {
        let e = sh.irradiance(rng.unit().as_vec3()).as_dvec3();
        let want = a.as_dvec3() * PI;
        assert!(
            ((e - want) / want).abs().max_element() < 1e-6,
            "{e} vs {want}"
        );
    }
}

#[test]
fn irradiance_of_a_linear_sky_is_the_cosine_closed_form() {
    // L(ω) = a + b z: E(n) = ∫ L max(0, n·ω) dω = π a + (2π/3) b n_z. c00 = a√(4π),
    // c10 = b√(4π/3); the result has a few f32 roundings: ≤ 1e-6 relative to π a + 2π/3 |b|.
    let (a, b) = (1.5f64, -0.8f64);
    let mut sh = ShRgb::zero(4);
    sh.coefficients[0] = Vec3::splat((a * (4.0 * PI).sqrt()) as f32);
    sh.coefficients[index(1, 0)] = Vec3::splat((b * (4.0 * PI / 3.0).sqrt()) as f32);
    let mut rng = Rng(12);
    for _ in 0..20 {
        let n = rng.unit();
        let want = PI * a + 2.0 * PI / 3.0 * b * n.z;
        let got = sh.irradiance(n.as_vec3()).x as f64;
        assert!(
            (got - want).abs() < 1e-6 * (PI * a + 2.0 * PI / 3.0 * b.abs()),
            "E({n}) = {got}, want {want}"
        );
    }
}

#[test]
fn window_factors_start_at_one_fall_monotonically_and_vanish_past_the_order() {
    for order in 0..=20 {
        for window in [Window::None, Window::Hanning, Window::Lanczos] {
            let s = window_factors(window, order);
            assert_eq!(
                (s.len(), s[0]),
                (order + 1, 1.0),
                "{window:?} order {order}"
            );
            assert!(
                s.windows(2).all(|p| p[1] <= p[0]) && s.iter().all(|v| *v > 0.0 && *v <= 1.0),
                "{window:?} {s:?}"
            );
            let past = window.factor(order + 1, order);
            assert_eq!(past, if window == Window::None { 1.0 } else { 0.0 });
        }
        assert!(window_factors(Window::None, order)
            .iter()
            .all(|v| *v == 1.0));
    }
    // Hanning at order 3: σ = (1 + cos(π l/4))/2 = 1, 0.853553, 0.5, 0.146447 (f32 rounding).
    for (got, want) in
        window_factors(Window::Hanning, 3)
            .iter()
            .zip([1.0, 0.853_553_4, 0.5, 0.146_446_6])
    {
        assert!((got - want).abs() < 1e-7, "{got} vs {want}");
    }
}

#[test]
fn windowing_scales_each_band_and_tames_ringing() {
    // The order-8 truncated delta at +z rings: negative lobes around the peak. Windows make
    // its most negative value (relative to the peak) shallower.
    let delta = ShRgb {
        order: 8,
        coefficients: eval(8, Vec3::Z).into_iter().map(Vec3::splat).collect(),
    };
    let soft = delta.windowed(Window::Hanning);
    // Band l is c·σ_l computed in f64 and rounded once: ≤ U·|c σ_l|.
    for l in 0..=8 {
        let sigma = Window::Hanning.factor(l, 8);
        for k in l * l..(l + 1) * (l + 1) {
            let want = delta.coefficients[k].x as f64 * sigma;
            assert!(
                (soft.coefficients[k].x as f64 - want).abs() <= U * want.abs(),
                "{k}"
            );
        }
    }
    let dip = |f: &ShRgb| {
        let peak = f.eval(Vec3::Z).x;
        (0..=180)
            .map(|t| {
                f.eval(Vec3::new(
                    (t as f32).to_radians().sin(),
                    0.0,
                    (t as f32).to_radians().cos(),
                ))
                .x
            })
            .fold(f32::MAX, f32::min)
            / peak
    };
    // Measured: plain −0.138 of the peak, Hanning −0.028, Lanczos −0.043.
    let (hard, gentle) = (dip(&delta), dip(&soft));
    let lanczos = dip(&delta.windowed(Window::Lanczos));
    assert!(
        hard < -0.1 && gentle > hard / 4.0 && lanczos > hard / 2.0,
        "relative dips: plain {hard}, Hanning {gentle}, Lanczos {lanczos}"
    );
}
