//! Lighting in the units a mixer offers: `temperature` (kelvin: the blackbody's colour, unit
//! luminance) and `exposure` (stops: intensity × 2^exposure), in lighting files and sweeps.

mod common;
use common::*;
use relight::light::blackbody_rgb;
use relight::{BasisSet, Lighting};

fn small_basis() -> BasisSet {
    basis(&scene(&two_spheres(17, 11, 1)))
}

fn apply(basis: &BasisSet, text: &str) -> relight::Result<relight::Rig> {
    Lighting::from_toml(text, "l.toml")?.apply(&basis.rig)
}

/// Whole stops are powers of two: the intensity, and so every weight and every pixel of the
/// relit image, scale exactly (the kernel's 2ᵏ property), here with every light of the scene
/// (a point key and a directional sun, no ambient) at +3 and −2 stops.
#[test]
fn whole_stops_of_exposure_scale_the_image_exactly() {
    let basis = small_basis();
    assert!(basis.rig.ambient.is_none() && basis.rig.environment.is_none());
    let base = basis.relight_rig(&basis.rig).unwrap();
    for stops in [3i32, -2] {
        let text = format!("[light.key]\nexposure = {stops}\n[light.sun]\nexposure = {stops}\n");
        let rig = apply(&basis, &text).unwrap();
        for (lit, original) in rig.lights.iter().zip(&basis.rig.lights) {
            assert_eq!(lit.intensity, original.intensity * 2f32.powi(stops));
        }
        let image = basis.relight_rig(&rig).unwrap();
        let scale = 2f32.powi(stops);
        assert!(
            image
                .as_slice()
                .iter()
                .zip(base.as_slice())
                .all(|(a, b)| a.to_bits() == (b * scale).to_bits()),
            "{stops} stops"
        );
    }
    // Exposure applies after a new intensity in the same file.
    let rig = apply(&basis, "[light.key]\nintensity = 3.0\nexposure = 1\n").unwrap();
    assert_eq!(rig.lights[0].intensity, 6.0);
}

/// `temperature` alone is the whole colour; with `color` it tints it (as USD's
/// colorTemperature): the product, exactly.
#[test]
fn temperature_sets_the_blackbody_colour() {
    let basis = small_basis();
    let rig = apply(&basis, "[light.key]\ntemperature = 3200\n").unwrap();
    assert_eq!(rig.lights[0].color, blackbody_rgb(3200.0));
    let rig = apply(
        &basis,
        "[light.key]\ntemperature = 3200\ncolor = [1.0, 0.5, 0.25]\n",
    )
    .unwrap();
    assert_eq!(
        rig.lights[0].color,
        glam::Vec3::new(1.0, 0.5, 0.25) * blackbody_rgb(3200.0)
    );
    // The intensity is untouched: a blackbody colour has unit luminance.
    assert_eq!(rig.lights[0].intensity, basis.rig.lights[0].intensity);
}

#[test]
fn bad_temperatures_and_exposures_name_the_key() {
    let basis = small_basis();
    for (text, key) in [
        ("[light.key]\ntemperature = 500\n", "light.key.temperature"),
        ("[light.key]\ntemperature = 1e9\n", "light.key.temperature"),
        ("[light.key]\ntemperature = nan\n", "light.key.temperature"),
        ("[light.sun]\nexposure = 100\n", "light.sun.exposure"),
        ("[light.sun]\nexposure = inf\n", "light.sun.exposure"),
        (
            "[light.key]\nintensity = 3e38\nexposure = 8\n",
            "light.key.exposure",
        ),
    ] {
        let err = apply(&basis, text).unwrap_err().to_string();
        assert!(
            err.starts_with("l.toml:") && err.contains(&format!("`{key}`")) && !err.contains('\n'),
            "{text}: {err}"
        );
    }
}

/// The sweep parameters: ranges checked like the lighting keys; `exposure` may be negative.
#[test]
fn sweep_files_take_temperature_and_exposure() {
    use relight::scene::SweepFile;
    for (text, ok) in [
        (
            "frames = 3\nparameter = \"light.key.temperature\"\nfrom = 2000.0\nto = 9000.0\n",
            true,
        ),
        (
            "frames = 3\nparameter = \"light.key.exposure\"\nfrom = -3.0\nto = 2.0\n",
            true,
        ),
        (
            "frames = 3\nparameter = \"light.key.temperature\"\nfrom = 0.0\nto = 9000.0\n",
            false,
        ),
        (
            "frames = 3\nparameter = \"light.key.exposure\"\nfrom = 0.0\nto = 90.0\n",
            false,
        ),
    ] {
        let parsed = SweepFile::from_toml(text, "s.toml");
        assert_eq!(parsed.is_ok(), ok, "{text}");
        if let Err(e) = parsed {
            let e = e.to_string();
            assert!(e.contains("`from`") || e.contains("`to`"), "{e}");
        }
    }
}

/// An exposure ramp that would overflow a light's intensity is an error, not an infinite pixel.
#[test]
fn an_exposure_sweep_past_f32_is_refused() {
    use relight::scene::SweepFile;
    let basis = small_basis();
    let bright = apply(&basis, "[light.key]\nintensity = 1e30\n").unwrap();
    let sweep = SweepFile::from_toml(
        "frames = 2\nparameter = \"light.key.exposure\"\nfrom = 0.0\nto = 64.0\n",
        "s.toml",
    )
    .unwrap()
    .sweep;
    assert_eq!(sweep.rig(&bright, 0).unwrap().lights[0].intensity, 1e30);
    let err = sweep.rig(&bright, 1).unwrap_err().to_string();
    assert!(
        err.contains("past the largest f32") && err.contains("key"),
        "{err}"
    );
}

/// A spot light relights as a point light does (by `intensity`, W/sr), survives the basis
/// file, and its geometry (cone, range, direction) needs a re-render.
#[test]
fn spot_lights_relight_by_intensity_and_keep_their_cone_in_the_file() {
    let text = two_spheres(17, 11, 1)
        + &spot(
            "cone",
            [0.0, 3.0, 1.0],
            [0.0, -1.0, -0.3],
            8.0,
            (15.0, 30.0),
            Some(6.0),
        );
    let basis = basis(&scene(&text));
    let k = basis.rig.light_index("cone").unwrap();
    assert_eq!(basis.rig.lights[k].kind, relight::lighting::LightType::Spot);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("spot.exr");
    basis.save(&path, relight::Precision::F32).unwrap();
    let back = BasisSet::load(&path).unwrap();
    assert_eq!(back.rig, basis.rig);
    // Doubling the intensity doubles the spot's share of the image exactly.
    let off = apply(
        &back,
        "[light.key]\nenabled = false\n[light.sun]\nenabled = false\n",
    )
    .unwrap();
    let one = back.relight_rig(&off).unwrap();
    let mut doubled = off.clone();
    doubled.lights[k].intensity *= 2.0;
    let two = back.relight_rig(&doubled).unwrap();
    assert!(
        one.as_slice().iter().any(|v| *v > 0.0),
        "the spot lights something"
    );
    assert!(one
        .as_slice()
        .iter()
        .zip(two.as_slice())
        .all(|(a, b)| 2.0 * a == *b));
    for key in [
        "inner_cone = 5.0",
        "outer_cone = 40.0",
        "range = 2.0",
        "direction = [0.0, -1.0, 0.0]",
    ] {
        let e = apply(&back, &format!("[light.cone]\n{key}\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("needs a re-render"), "{key}: {e}");
    }
    let e = apply(&back, "[light.cone]\nirradiance = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("a spot light is scaled by `intensity`"), "{e}");
}

#[test]
fn bad_spot_lights_name_the_key() {
    let base = two_spheres(8, 6, 1);
    for (light, message) in [
        (
            spot(
                "s",
                [0.0, 2.0, 0.0],
                [0.0, -1.0, 0.0],
                1.0,
                (30.0, 20.0),
                None,
            ),
            "`light[2].inner_cone`: must be at most outer_cone (20°), got 30°",
        ),
        (
            spot(
                "s",
                [0.0, 2.0, 0.0],
                [0.0, -1.0, 0.0],
                1.0,
                (0.0, 0.0),
                None,
            ),
            "`light[2].outer_cone`: must be above 0 degrees",
        ),
        (
            spot(
                "s",
                [0.0, 2.0, 0.0],
                [0.0, -1.0, 0.0],
                1.0,
                (10.0, 95.0),
                None,
            ),
            "`light[2].outer_cone`: must be at most 90 degrees",
        ),
        (
            spot(
                "s",
                [0.0, 2.0, 0.0],
                [0.0, 0.0, 0.0],
                1.0,
                (10.0, 20.0),
                None,
            ),
            "`light[2].direction`: must be a non-zero vector",
        ),
        (
            spot(
                "s",
                [0.0, 2.0, 0.0],
                [0.0, -1.0, 0.0],
                1.0,
                (10.0, 20.0),
                Some(0.0),
            ),
            "`light[2].range`: must be above 0",
        ),
        (
            point("p", [0.0, 2.0, 0.0], 1.0, [1.0; 3], [0.0, 0.0, 1.0])
                .replace("attenuation", "inner_cone = 3.0\nattenuation"),
            "inner_cone",
        ),
    ] {
        let e = relight::Scene::from_toml(&(base.clone() + &light), "s.toml", ".")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains(message), "{e}");
    }
}
