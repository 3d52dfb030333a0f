//! SH orders 20 and 30 under a sky whose sun is 1e6 times its radiance: finite bases and
//! images; the truncated series rings (negative radiance on the sphere's night side), and the
//! Hanning window reduces the ringing.

use super::*;
use glam::{Mat3, Vec3};

use relight::sh::Window;

/// A uniform sky of radiance 1 with a 3° sun of radiance 1e6 from the right and behind.
const SKY: &str = "[environment]\ntype = \"sky\"\nzenith = [1.0, 1.0, 1.0]\n\
    horizon = [1.0, 1.0, 1.0]\nground = [1.0, 1.0, 1.0]\nsun_direction = [1.0, 0.2, -0.3]\n\
    sun_radius = 3.0\nsun_radiance = [1e6, 1e6, 1e6]\nshadows = false\n";

/// A unit sphere of `material` (named "m") under `environment`, at SH order `order`.
fn sky_scene(order: u32, material: &str, size: u32, spp: u32, environment: &str) -> Scene {
    let text = with_render(
        &header(size, size, spp, "center", [0.0, 0.0, 3.2], [0.0; 3]),
        &format!("sh_order = {order}"),
    ) + material
        + &common::sphere([0.0; 3], 1.0, "m")
        + environment;
    scene(&text)
}

/// The most negative relit value over the sphere's pixels divided by their mean (red channel),
/// clamped at 0: the truncated series' ringing, under `window`.
fn ringing(basis: &BasisSet, window: Window) -> f64 {
    let mut rig = basis.rig.clone();
    rig.environment.as_mut().unwrap().window = window;
    let image = relit(basis, &rig.weights(&basis.terms));
    let mut full = Image::new(basis.meta.width, basis.meta.height);
    basis.relight_rig_into(&rig, &mut full).unwrap();
    assert_finite(
        full.as_slice(),
        &format!("{window:?}, with the direction term"),
    );
    let throughput = &basis.background.as_ref().unwrap().throughput;
    let (mut min, mut sum, mut n) = (f64::INFINITY, 0.0, 0);
    for y in 0..basis.meta.height as usize {
        for x in 0..basis.meta.width as usize {
            if throughput[[y, x, 0]] == 0.0 {
                let v = image.data[[y, x, 0]] as f64;
                (min, sum, n) = (min.min(v), sum + v, n + 1);
            }
        }
    }
    assert!(n > 100, "{n} sphere pixels");
    (-min).max(0.0) / (sum / n as f64)
}

#[test]
fn orders_20_and_30_under_a_sun_1e6_times_the_sky_are_finite_and_hanning_reduces_ringing() {
    for order in [20, 30] {
        // Lambert without shadows: the closed-form transfer albedo/π·A_l·Y_lm(n), no noise.
        let scene = sky_scene(order, &lambert("m", ALBEDO), 24, 1, SKY);
        let basis = basis(&scene);
        assert_eq!(basis.terms.len(), ((order + 1) * (order + 1)) as usize);
        assert_finite(basis.data.iter(), &format!("L = {order}: basis"));
        let env = basis.rig.environment.as_ref().unwrap();
        for c in &env.sh.coefficients {
            assert!(c.is_finite(), "L = {order}: coefficient {c}");
        }
        let none = ringing(&basis, Window::None);
        let hanning = ringing(&basis, Window::Hanning);
        let lanczos = ringing(&basis, Window::Lanczos);
        // The sun's irradiance (1e6 × 2π(1 − cos 3°) ≈ 8.6e3) dwarfs the sky's (π): the night
        // side's truncation ripples reach below zero. The windows taper the high bands, which
        // trades sharpness for less ringing.
        assert!(none > 0.0, "L = {order}: no ringing to measure");
        assert!(
            hanning < none,
            "L = {order}: Hanning {hanning:e} vs none {none:e}"
        );
        assert!(
            lanczos < none,
            "L = {order}: Lanczos {lanczos:e} vs none {none:e}"
        );
        // Rotating the order-30 coefficients (Ivanic–Ruedenberg) stays finite.
        let mut rig = basis.rig.clone();
        rig.environment.as_mut().unwrap().rotation =
            Mat3::from_axis_angle(Vec3::new(0.3, 0.9, -0.2).normalize(), 2.0);
        let weights = rig.weights(&basis.terms);
        assert!(weights.iter().flatten().all(|w| w.is_finite()));
        assert_finite(relit(&basis, &weights).as_slice(), "rotated");
        eprintln!(
            "L = {order}: ringing none {none:.3e}, hanning {hanning:.3e}, lanczos {lanczos:.3e}"
        );
    }
}

#[test]
fn phong_1e6_with_the_sampled_transfer_at_order_20_is_finite() {
    // Shadows on: the sampled transfer (one lobe/cosine mixture direction per sample, all 441
    // bands at once); n = 1e6 samples directions within ~1e-3 rad of the mirror.
    let env = SKY.replace("shadows = false", "shadows = true");
    let scene = sky_scene(20, &phong("m", KD, KS, 1e6), 12, 4, &env);
    let basis = basis(&scene);
    assert_finite(basis.data.iter(), "phong 1e6, L = 20");
    let mut image = Image::new(basis.meta.width, basis.meta.height);
    basis.relight_rig_into(&basis.rig, &mut image).unwrap();
    assert_finite(image.as_slice(), "relit");
}

const KD: [f32; 3] = [0.2, 0.1, 0.05];
const KS: [f32; 3] = [0.5, 0.4, 0.3];

#[test]
fn order_limits() {
    // "auto" for a 1e6 lobe would ask for l ≈ 2448; it is capped at 16, and says so.
    let scene = sky_scene(2, &phong("m", KD, KS, 1e6), 4, 1, SKY);
    let mut auto = scene.clone();
    auto.render.sh_order = relight::scene::ShOrder::Auto;
    let (order, reason) = auto.sh_order();
    assert_eq!(order, 16);
    assert!(reason.contains("capped at 16"), "{reason}");
    // Beyond 30: a one-line error naming the key.
    let text = with_render(
        &header(4, 4, 1, "center", [0.0, 0.0, 3.2], [0.0; 3]),
        "sh_order = 31",
    ) + &lambert("m", ALBEDO)
        + &common::sphere([0.0; 3], 1.0, "m")
        + SKY;
    let err = Scene::from_toml(&text, "s.toml", ".")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("render.sh_order") && err.contains("0..=30"),
        "{err}"
    );
}
