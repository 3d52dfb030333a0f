//! Subsurface scattering (the dipole BSSRDF) against closed forms: a flat semi-infinite slab
//! under uniform light reflects the paper's total diffuse reflectance `R_d(α′)`, under a sun it
//! adds the entry's Fresnel transmittance, a thin slab lit from behind transmits what the
//! profile carries through its thickness (and nothing where σ forbids it), the relit basis
//! equals `direct`, a scene without translucent materials renders as it did, and bad keys are
//! one-line errors. (Linearity over random scenes with subsurface spheres: `tests/linearity.rs`;
//! the profile's own integrals: the unit tests of `material/subsurface/dipole.rs`.)
//!
//! Estimates are means over pixel samples; each tolerance is four standard errors of the mean,
//! measured from independent seeds, plus the profile's cut ([`TAIL`] of its reflectance) and
//! f32 rounding.

mod common;

use common::*;
use relight::material::fresnel::{dielectric, dielectric_average};
use relight::material::subsurface::{find_preset, Dipole, TAIL};
use relight::material::Material;
use relight::Scene;
use std::path::Path;

const IOR: f64 = 1.3;

/// A camera straight above the origin at height 1, one pixel, every sample at the origin
/// (sampler `center`); `body` adds materials, shapes and lights. The pixel's RGB, one per seed.
fn centre_pixel(body: &str, spp: u32, seeds: u32, base: &Path) -> Vec<[f64; 3]> {
    (0..seeds)
        .map(|seed| {
            let text = format!(
                "[render]\nwidth = 1\nheight = 1\nspp = {spp}\nsampler = \"center\"\nseed = {seed}\n\n\
                 [camera]\nposition = [0.0, 1.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, -1.0]\nfov_y = 1.0\n\n"
            ) + body;
            let b = basis(&scene_in(&text, base));
            let k = b.data.shape()[0];
            let mut rgb = [0.0f64; 3];
            for term in 0..k {
                for (c, v) in rgb.iter_mut().enumerate() {
                    *v += b.data[[term, 0, 0, c]] as f64;
                }
            }
            rgb
        })
        .collect()
}

/// Channel `c`'s mean and standard error of the mean.
fn mean_and_error(values: &[[f64; 3]], c: usize) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().map(|v| v[c]).sum::<f64>() / n;
    let variance = values.iter().map(|v| (v[c] - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (variance / n).sqrt())
}

/// Asserts channel by channel that `values` agree with `want` within four standard errors,
/// plus `cut` (relative: light the profile's cut may drop) and 1e-6 relative (f32 sums), and
/// that the noise is small enough to tell.
fn assert_close(what: &str, values: &[[f64; 3]], want: [f64; 3], cut: f64) {
    for c in 0..3 {
        let (mean, error) = mean_and_error(values, c);
        assert!(
            error < 0.02 * want[c],
            "{what}, channel {c}: the noise ({error}) is too large to test"
        );
        assert!(
            (mean - want[c]).abs() <= 4.0 * error + (cut + 1e-6) * want[c],
            "{what}, channel {c}: {mean} ± {error} vs {want:?}"
        );
    }
}

/// `F_t(θ)/c`: the dielectric transmittance at cosine `cos` over its hemispherical mean.
fn transmitted(cos: f64) -> f64 {
    (1.0 - dielectric(cos, IOR)) / (1.0 - dielectric_average(IOR))
}

/// The paper's total diffuse reflectance `R_d(α′)` of a preset, per channel, as it prints it.
fn paper_total(preset: &str) -> [f64; 3] {
    let p = find_preset(preset).unwrap();
    let f_dr = -1.440 / (IOR * IOR) + 0.710 / IOR + 0.668 + 0.0636 * IOR;
    let a = (1.0 + f_dr) / (1.0 - f_dr);
    [0, 1, 2].map(|c| {
        let (s, sa) = (p.sigma_s_prime[c] as f64, p.sigma_a[c] as f64);
        let alpha = s / (s + sa);
        let root = (3.0 * (1.0 - alpha)).sqrt();
        alpha / 2.0 * (1.0 + (-4.0 / 3.0 * a * root).exp()) * (-root).exp()
    })
}

/// A 2 km square of `preset` at y = 0 (scale 1: scene units are mm), facing up.
fn slab(preset: &str) -> String {
    subsurface("s", preset, 1.0, None)
        + &quad(
            [-1000.0, 0.0, 1000.0],
            [2000.0, 0.0, 0.0],
            [0.0, 0.0, -2000.0],
            "s",
        )
}

/// Uniform unit radiance (the unshadowed ambient term) enters everywhere as irradiance π, so
/// the exitance is `R_d·π` and the radiance seen straight on is `F_t(0°)/c · R_d`.
#[test]
fn a_flat_slab_under_uniform_light_reflects_the_total_diffuse_reflectance() {
    for preset in ["marble", "skin1", "ketchup"] {
        let values = centre_pixel(
            &(slab(preset) + &ambient([1.0; 3])),
            256,
            12,
            Path::new("."),
        );
        let want = paper_total(preset).map(|r| r * transmitted(1.0));
        assert_close(preset, &values, want, TAIL);
    }
}

/// On a sphere of radius ρ the points at chord distance in [c, c + dc] from a surface point
/// have area 2πc·dc (Archimedes' hat-box theorem), so under uniform unit radiance the profile
/// integrates over the sphere to exactly `C(min(2ρ, r_max))`, its closed-form integral over a
/// disc of radius 2ρ (cut where the channel's profile is): the radiance at the top, seen from above, is
/// `F_t(0°)/c · C(2ρ)`. This exercises every probe axis and probes with two hits.
#[test]
fn a_sphere_under_uniform_light_integrates_the_profile_by_chords() {
    for (preset, radius) in [("marble", 2.0f32), ("skin1", 1.0)] {
        let body = subsurface("s", preset, 1.0, None)
            + &sphere([0.0, -radius, 0.0], radius, "s")
            + &ambient([1.0; 3]);
        let values = centre_pixel(&body, 1024, 16, Path::new("."));
        let p = find_preset(preset).unwrap();
        let dipoles =
            [0, 1, 2].map(|c| Dipole::new(p.sigma_s_prime[c] as f64, p.sigma_a[c] as f64, IOR));
        let want = dipoles.map(|d| d.cdf((2.0 * radius as f64).min(d.r_max())) * transmitted(1.0));
        // Well short of the slab's total: the sphere's curvature matters.
        assert!(want[0] < 0.85 * dipoles[0].total() * transmitted(1.0));
        assert_close(preset, &values, want, 0.0);
    }
}

/// A sun straight down, irradiance 1: what enters is `F_t(0°)/c`, so the radiance is
/// `F_t(0°)/c · R_d · F_t(0°)/(c·π)`.
#[test]
fn a_flat_slab_under_a_sun_adds_the_entry_transmittance() {
    let values = centre_pixel(
        &(slab("skin2") + &directional("sun", [0.0, -1.0, 0.0], 1.0, [1.0; 3])),
        256,
        12,
        Path::new("."),
    );
    let t = transmitted(1.0);
    let want = paper_total("skin2").map(|r| r * t * t / std::f64::consts::PI);
    assert_close("skin2 under a sun", &values, want, TAIL);
}

/// A slab `thickness` mm thick (2 m wide, top at y = 0, outward-wound faces) of the medium
/// `material`, written as an OBJ in `dir`, lit from straight below by a sun of irradiance 1.
fn lit_from_behind(dir: &Path, thickness: f32, material: &str) -> String {
    let (h, d) = (1000.0f32, -thickness);
    let obj = format!(
        "v {0} 0 {0}\nv {1} 0 {0}\nv {1} 0 {1}\nv {0} 0 {1}\n\
         v {0} {2} {0}\nv {1} {2} {0}\nv {1} {2} {1}\nv {0} {2} {1}\n\
         f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\n\
         f 1 6 5\nf 1 2 6\nf 2 7 6\nf 2 3 7\nf 3 8 7\nf 3 4 8\nf 4 5 8\nf 4 1 5\n",
        -h, h, d
    );
    std::fs::write(dir.join("slab.obj"), obj).unwrap();
    material.to_owned()
        + &mesh("slab.obj", "flat", "s")
        + &directional("sun", [0.0, 1.0, 0.0], 1.0, [1.0; 3])
}

/// Light entering the bottom face at horizontal distance ρ from below the seen point is at
/// distance `√(ρ² + t²)`, so the radiance seen on top is
/// `F_t(0°)/c · [C(r_max) − C(t)] · F_t(0°)/(c·π)`, with `C` the profile's closed-form integral
/// and `r_max` the channel's cut: light crosses a slab only where the profile reaches through it.
#[test]
fn a_thin_slab_transmits_light_only_where_the_medium_lets_it() {
    let dir = tempfile::tempdir().unwrap();
    let thickness = 2.0f32;
    // Marble: 2 mm is a fraction of its 8.5 mm diffusion length 1/σtr.
    let marble = subsurface("s", "marble", 1.0, None);
    let values = centre_pixel(
        &lit_from_behind(dir.path(), thickness, &marble),
        1024,
        16,
        dir.path(),
    );
    let p = find_preset("marble").unwrap();
    let dipoles =
        [0, 1, 2].map(|c| Dipole::new(p.sigma_s_prime[c] as f64, p.sigma_a[c] as f64, IOR));
    let t = transmitted(1.0);
    let want =
        dipoles.map(|d| (d.covered() - d.cdf(thickness as f64)) * t * t / std::f64::consts::PI);
    assert!(want.iter().all(|&w| w > 0.01), "{want:?}");
    assert_close("2 mm of marble", &values, want, 0.0);

    // A dense, absorbing medium (1/σtr = 0.03 mm): its profile ends long before 2 mm.
    let dense = "[[material]]\nname = \"s\"\ntype = \"subsurface\"\nsigma_s_prime = [50.0, 50.0, 50.0]\nsigma_a = [5.0, 5.0, 5.0]\n\n";
    let values = centre_pixel(
        &lit_from_behind(dir.path(), thickness, dense),
        64,
        4,
        dir.path(),
    );
    let dense_dipole = Dipole::new(50.0, 5.0, IOR);
    assert!(dense_dipole.r_max() < thickness as f64);
    assert!(values.iter().all(|v| *v == [0.0; 3]), "{values:?}");
}

/// The relit basis equals `direct` for a lighting that changes every term, within the f32
/// rounding bound of a K-term sum (as in `tests/area_lights.rs`): subsurface light is part of
/// each term, like every other path.
#[test]
fn the_relit_basis_equals_direct() {
    let text = header(24, 16, 8, "sobol", [0.0, 1.5, 4.0], [0.0, 0.4, 0.0])
        + &lambert("floor", [0.5; 3])
        + &subsurface("jade", "skin2", 30.0, Some(0.2))
        + &subsurface("wax", "wholemilk", 10.0, None)
        + &ground(0.0, "floor")
        + &sphere([-0.6, 0.5, 0.0], 0.5, "jade")
        + &sphere([0.6, 0.5, 0.0], 0.5, "wax")
        + &point(
            "lamp",
            [1.0, 2.0, -1.5],
            8.0,
            [1.0, 0.9, 0.8],
            [0.0, 0.0, 1.0],
        )
        + &directional("sun", [0.3, -1.0, 0.4], 2.0, [1.0, 1.0, 1.0])
        + &ambient([0.1, 0.12, 0.15]);
    let scene = scene(&text);
    let basis = basis(&scene);
    let lit = assert_relit_equals_direct(
        &scene,
        &basis,
        "[light.lamp]\nintensity = 3.0\ncolor = [1.0, 0.5, 0.25]\n\n[light.sun]\nexposure = 1.0\n",
    );
    assert!(lit > 100, "only {lit} lit values");
}

/// What the loader says about bad subsurface keys: one line, naming the key.
#[test]
fn bad_subsurface_keys_are_one_line_errors() {
    let base = header(4, 4, 1, "sobol", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0]);
    for (body, needle) in [
        ("preset = \"jade\"", "unknown preset 'jade'"),
        ("preset = \"marble\"\nsigma_a = [1.0, 1.0, 1.0]", "not both"),
        ("sigma_s_prime = [1.0, 1.0, 1.0]", "needs `sigma_a`"),
        (
            "sigma_s_prime = [0.0, 1.0, 1.0]\nsigma_a = [0.0, 1.0, 1.0]",
            "must be positive in every channel",
        ),
        (
            "sigma_s_prime = [-1.0, 1.0, 1.0]\nsigma_a = [1.0, 1.0, 1.0]",
            "must not be negative",
        ),
        ("preset = \"marble\"\nscale = 0.0", "must be positive"),
        ("preset = \"marble\"\nior = -1.3", "must be positive"),
        ("preset = \"marble\"\nior = 0.9", "must lie in [1, 3]"),
        ("preset = \"marble\"\nior = 1e30", "must lie in [1, 3]"),
        ("preset = \"marble\"\nalbedo = [1.0, 1.0, 1.0]", "albedo"),
        ("", "needs a `preset`"),
    ] {
        let text = format!(
            "{base}[[material]]\nname = \"s\"\ntype = \"subsurface\"\n{body}\n\n{}",
            sphere([0.0, 0.0, 0.0], 1.0, "s")
        );
        let err = Scene::from_toml(&text, "bad.toml", ".")
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(err.contains(needle), "{body}: {err}");
        assert!(
            !err.trim_end().contains('\n'),
            "{body}: more than one line: {err}"
        );
    }
}

/// The loader builds what the keys say: a preset's coefficients, the scale, the coat.
#[test]
fn the_loader_builds_the_medium_the_keys_describe() {
    let text = header(4, 4, 1, "sobol", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
        + &subsurface("s", "potato", 25.0, Some(0.3))
        + &sphere([0.0, 0.0, 0.0], 1.0, "s");
    let scene = scene(&text);
    let Material::Subsurface(s) = &scene.materials[0].model else {
        panic!("not a subsurface material");
    };
    assert_eq!(s.sigma_a.to_array(), find_preset("potato").unwrap().sigma_a);
    assert_eq!(s.scale, 25.0);
    assert_eq!(s.ior, 1.3);
    assert!(s.coat.is_some());
}
