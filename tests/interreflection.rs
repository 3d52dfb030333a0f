//! Interreflection (`max_bounces > 1`) against closed forms.
//!
//! Inside a closed Lambertian sphere of radius R and albedo ρ with a point light of intensity I
//! at its centre, every wall point receives E = I/R² straight on, and the light leaving the
//! wall is uniform; a uniform enclosure of radiance L irradiates each of its points with πL.
//! So bounce k adds ρ/π · ρ^(k−1) · E, and with N bounces the wall's radiance is
//! `L_N = ρE/π · (1 + ρ + … + ρ^(N−1))` — everywhere, for every camera ray.
//! The estimator is exact here, not just unbiased: cosine sampling weights a Lambertian
//! bounce by exactly ρ, and the next vertex's shadow ray meets the light head-on wherever it
//! lands. So the test holds to rounding, at any spp.

mod common;

use common::*;
use relight::{render_direct, NoProgress, Plan, Scene};
use std::f64::consts::PI;

const RHO: f32 = 0.6;
const RADIUS: f32 = 2.0;
const INTENSITY: f32 = 3.0;

fn inside_sphere(max_bounces: u32, ambient_color: Option<f32>) -> Scene {
    let text = header(24, 18, 2, "sobol", [0.3, -0.2, 0.5], [1.0, 0.2, -1.0])
        .replace("spp =", &format!("max_bounces = {max_bounces}\nspp ="))
        + &lambert("wall", [RHO, RHO * 0.5, RHO * 0.25])
        + &sphere([0.0; 3], RADIUS, "wall")
        + &point("bulb", [0.0; 3], INTENSITY, [1.0; 3], [0.0, 0.0, 1.0])
        + &ambient_color.map_or(String::new(), |a| ambient([a; 3]));
    scene(&text)
}

/// `ρE/π · Σ_{k<N} ρ^k` per channel (albedo ρ·[1, ½, ¼]).
fn closed_form(max_bounces: u32) -> [f64; 3] {
    let e = INTENSITY as f64 / (RADIUS as f64).powi(2);
    [1.0, 0.5, 0.25].map(|s| {
        let rho = RHO as f64 * s;
        rho * e / PI * (0..max_bounces).map(|k| rho.powi(k as i32)).sum::<f64>()
    })
}

#[test]
fn a_closed_sphere_sums_the_geometric_series_of_its_bounces() {
    for n in [1, 2, 3, 5] {
        let scene = inside_sphere(n, None);
        let basis = basis(&scene);
        let image = basis.relight(&basis.default_weights()).unwrap();
        let want = closed_form(n);
        for y in 0..18 {
            for x in 0..24 {
                let got = image.pixel(x, y);
                for c in 0..3 {
                    // Each bounce's value is a handful of f32 operations (≤ 16 ulps each) on
                    // its way into an f64 sum: 1e-5 relative covers N ≤ 5 with margin.
                    assert!(
                        (got[c] as f64 - want[c]).abs() <= 1e-5 * want[c],
                        "N = {n}, pixel ({x}, {y}) channel {c}: {} vs closed form {}",
                        got[c],
                        want[c]
                    );
                }
            }
        }
    }
}

/// The ambient term `i = aλ` is the light every surface sends on its own, so it bounces too:
/// with N bounces a wall of albedo ρ shows `a·ρ·Σ_{k<N} ρ^k`.
#[test]
fn ambient_light_interreflects_like_any_other() {
    let a = 0.25;
    let scene = inside_sphere(3, Some(a));
    let basis = basis(&scene);
    let k = basis
        .terms
        .iter()
        .position(|t| *t == relight::TermId::Ambient)
        .unwrap();
    let image = basis.term_image(k);
    let rho = RHO as f64;
    let want = rho * (1.0 + rho + rho * rho);
    // Unit ambient: the term image is ρ(1 + ρ + ρ²) in the red channel; rounding as above.
    for v in image.slice(ndarray::s![.., .., 0]).iter() {
        assert!((*v as f64 - want).abs() <= 1e-5 * want, "{v} vs {want}");
    }
}

/// With interreflection the light terms are Monte Carlo estimates; `direct` draws the same
/// samples (per pixel, sample, stream and depth), so relit and direct agree to rounding.
#[test]
fn direct_and_relit_agree_with_interreflection() {
    let text = two_spheres(32, 24, 4).replace("spp =", "max_bounces = 3\nspp =")
        + &ambient([0.05, 0.04, 0.03]);
    let scene = scene(&text);
    let basis = basis(&scene);
    let weights = basis.default_weights();
    let relit = basis.relight(&weights).unwrap();
    let direct = render_direct(&scene, &Plan::new(&scene), &scene.rig(), &NoProgress).unwrap();
    let k = weights.len();
    for p in 0..(32 * 24) {
        let (x, y) = (p % 32, p / 32);
        for c in 0..3 {
            // The bound of tests/linearity.rs: (K + 3)·u·Σ_k |w_k|·B_k.
            let magnitude: f64 = (0..k)
                .map(|t| (weights[t][c] as f64 * basis.term_image(t)[[y, x, c]] as f64).abs())
                .sum();
            let (a, b) = (
                relit.pixel(x as u32, y as u32)[c],
                direct.pixel(x as u32, y as u32)[c],
            );
            assert!(
                (a as f64 - b as f64).abs() <= (k as f64 + 3.0) * U * magnitude,
                "pixel ({x}, {y}) channel {c}: relit {a}, direct {b}"
            );
        }
    }
    // And the second bounce is there: brighter than direct lighting alone.
    let one = {
        let text = two_spheres(32, 24, 4).replace("spp =", "max_bounces = 1\nspp =")
            + &ambient([0.05, 0.04, 0.03]);
        let s = self::scene(&text);
        let b = basis_of(&s);
        b.relight(&b.default_weights()).unwrap()
    };
    let sum = |im: &relight::Image| im.as_slice().iter().map(|v| *v as f64).sum::<f64>();
    assert!(
        sum(&relit) > 1.02 * sum(&one),
        "{} vs {}",
        sum(&relit),
        sum(&one)
    );
}

fn basis_of(scene: &Scene) -> relight::BasisSet {
    basis(scene)
}
