//! Area lights (`quad`, `disk`, `sphere`) against closed forms: the irradiance on a disk's axis
//! and under a rectangle's corner (the classic form factors), a sphere against the point light
//! of the same power (equal wherever the receiver sees the whole sphere), what the camera sees
//! of an emitter's front and back, the penumbra of an occluder against a quadrature, ambient
//! occlusion under a sphere, and the relit basis against `direct`.
//!
//! Estimates are means over pixel samples; the tolerance of each is four standard errors of
//! the mean, measured from independent seeds (so a wrong form factor, off by more than the
//! noise, fails), plus f32 rounding.

mod common;

use common::*;
use relight::Scene;

/// A white Lambertian floor (albedo 0.5) at y = 0 seen from straight above by a narrow camera
/// at height `eye_height`, one pixel at the centre (sampler `center`: every sample looks at
/// the origin), lit by the light table `light`; the centre pixel's radiance, one value per seed.
fn floor_radiance(light: &str, eye_height: f32, spp: u32, seeds: u32) -> Vec<f64> {
    floor_radiance_in(light, eye_height, spp, seeds, std::path::Path::new("."))
}

/// [`floor_radiance`] with the scene's files relative to `base`.
fn floor_radiance_in(
    light: &str,
    eye_height: f32,
    spp: u32,
    seeds: u32,
    base: &std::path::Path,
) -> Vec<f64> {
    (0..seeds)
        .map(|seed| {
            let text = format!(
                "[render]\nwidth = 1\nheight = 1\nspp = {spp}\nsampler = \"center\"\nseed = {seed}\n\n\
                 [camera]\nposition = [0.0, {eye_height:?}, 0.0]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, -1.0]\nfov_y = 1.0\n\n"
            ) + &lambert("floor", [0.5; 3])
                + &quad([-50.0, 0.0, 50.0], [100.0, 0.0, 0.0], [0.0, 0.0, -100.0], "floor")
                + light;
            let image = basis(&scene_in(&text, base)).term_image(0).to_owned();
            image[[0, 0, 0]] as f64
        })
        .collect()
}

/// Mean and standard error of the mean.
fn mean_and_error(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (variance / n).sqrt())
}

/// Asserts `values` (radiances ρ/π·E) agree with `want` within four standard errors plus
/// 1e-6 relative (f32 rounding of the means), and that the noise is small enough to tell.
fn assert_close(what: &str, values: &[f64], want: f64) {
    let (mean, error) = mean_and_error(values);
    assert!(
        error < 0.01 * want,
        "{what}: the noise ({error}) is too large to test"
    );
    assert!(
        (mean - want).abs() <= 4.0 * error + 1e-6 * want,
        "{what}: {mean} ± {error} vs {want}"
    );
}

/// The irradiance at unit radiance under a corner of a parallel a × b rectangle at height c:
/// L/2·[X/√(1+X²)·atan(Y/√(1+X²)) + Y/√(1+Y²)·atan(X/√(1+Y²))], X = a/c, Y = b/c (the
/// form factor of a differential area to a parallel rectangle, times π).
fn corner_irradiance(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    0.5 * (x / (1.0 + x * x).sqrt() * (y / (1.0 + x * x).sqrt()).atan()
        + y / (1.0 + y * y).sqrt() * (x / (1.0 + y * y).sqrt()).atan())
}

/// A disk of radius r at height h, facing down, over the point: E = π L r²/(r² + h²).
#[test]
fn a_disk_lights_its_axis_with_its_form_factor() {
    let (r, h, radiance) = (0.5f64, 2.0f64, 3.0f64);
    let light = format!(
        "[[light]]\nname = \"disk\"\ntype = \"disk\"\nposition = [0.0, {h:?}, 0.0]\ndirection = [0.0, -1.0, 0.0]\nradius = {r:?}\nradiance = {radiance:?}\n\n"
    );
    let values = floor_radiance(&light, 1.0, 256, 8);
    // The basis term is at unit radiance: ρ/π · π r²/(r² + h²).
    let want = 0.5 * r * r / (r * r + h * h);
    assert_close("disk", &values, want);
    // Facing up, it sends nothing down; two-sided, it does.
    let up = light.replace("[0.0, -1.0, 0.0]", "[0.0, 1.0, 0.0]");
    assert!(floor_radiance(&up, 1.0, 16, 1)[0] == 0.0);
    let both = up.replace("radiance =", "two_sided = true\nradiance =");
    assert_close("two-sided disk", &floor_radiance(&both, 1.0, 256, 8), want);
}

/// A rectangle a × b parallel to the floor at height c with a corner straight above the
/// point: [`corner_irradiance`].
#[test]
fn a_rectangle_lights_the_point_under_its_corner_with_its_form_factor() {
    let (a, b, c) = (1.5f64, 0.8f64, 1.2f64);
    let light = format!(
        "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [0.0, {c:?}, 0.0]\nu = [{a:?}, 0.0, 0.0]\nv = [0.0, 0.0, {b:?}]\nradiance = 1.0\n\n"
    );
    let values = floor_radiance(&light, 0.5, 256, 8);
    let want = 0.5 / std::f64::consts::PI * corner_irradiance(a, b, c);
    assert_close("rectangle", &values, want);
}

/// A uniform sphere of radius r and radiance L that a receiver sees whole lights it as a point
/// light of intensity π r² L at its centre (Nusselt: its projected solid angle is
/// π sin²α·cos θ). Every floor pixel of a sphere light against the point light's image.
#[test]
fn a_sphere_light_equals_the_point_light_of_its_power() {
    let (r, radiance) = (0.3f32, 2.0f32);
    let head = |seed: u32| {
        header(24, 16, 64, "sobol", [0.0, 2.0, 4.0], [0.0, 0.0, 0.0])
            .replace("seed = 3", &format!("seed = {seed}"))
            + &lambert("floor", [0.5; 3])
            + &quad(
                [-50.0, 0.0, 50.0],
                [100.0, 0.0, 0.0],
                [0.0, 0.0, -100.0],
                "floor",
            )
    };
    let sphere = format!(
        "[[light]]\nname = \"ball\"\ntype = \"sphere\"\nposition = [0.5, 1.0, 0.0]\nradius = {r:?}\nradiance = {radiance:?}\n\n"
    );
    let point = point(
        "bulb",
        [0.5, 1.0, 0.0],
        std::f32::consts::PI * r * r * radiance,
        [1.0; 3],
        [0.0, 0.0, 1.0],
    );
    // Per seed the two share their sub-pixel positions (seeded by seed and pixel), so their
    // difference is the sphere's sampling noise alone.
    let spheres: Vec<_> = (0..8)
        .map(|seed| basis(&scene(&(head(seed) + &sphere))))
        .collect();
    let points: Vec<_> = (0..8)
        .map(|seed| basis(&scene(&(head(seed) + &point))))
        .collect();
    let (h, w) = (16, 24);
    let scene0 = scene(&(head(0) + &sphere));
    let power = (std::f32::consts::PI * r * r) as f64;
    let (mut checked, mut total, mut total_want) = (0, [0.0f64; 8], 0.0);
    for y in 0..h {
        for x in 0..w {
            // Leave out the pixels that see the sphere itself (its emission) or the floor
            // behind it: their centre ray passes within 2r of the centre.
            let d = scene0
                .camera
                .direction(x as f32 + 0.5, y as f32 + 0.5, w as u32, h as u32);
            let to_center = glam::Vec3::new(0.5, 1.0, 0.0) - scene0.camera.position;
            if (to_center - d * to_center.dot(d)).length() < 2.0 * r {
                continue;
            }
            // The terms are at unit radiance and unit intensity: the sphere's is π r² times
            // the point light's.
            let differences: Vec<f64> = spheres
                .iter()
                .zip(&points)
                .map(|(s, p)| {
                    s.term_image(0)[[y, x, 0]] as f64 - power * p.term_image(0)[[y, x, 0]] as f64
                })
                .collect();
            let want: f64 = points
                .iter()
                .map(|p| power * p.term_image(0)[[y, x, 0]] as f64)
                .sum::<f64>()
                / 8.0;
            let (mean, error) = mean_and_error(&differences);
            // Per pixel: the noise is small (≤ 0.6% of the value, asserted) so 3% is five
            // standard errors: a misplaced light or a wrong power is off by far more. (Four
            // errors per pixel would fail by chance: with 8 seeds a 4σ excursion has odds of
            // 0.5% under Student's t, and there are ~400 pixels.)
            assert!(
                error <= 0.006 * want + 1e-9,
                "pixel ({x}, {y}): noise {error} of {want}"
            );
            assert!(
                mean.abs() <= 0.03 * want + 1e-9,
                "pixel ({x}, {y}): sphere − point = {mean} ± {error} (of {want})"
            );
            for (seed, d) in differences.iter().enumerate() {
                total[seed] += d;
            }
            total_want += want;
            checked += usize::from(want > 0.0);
        }
    }
    assert!(checked > 200, "{checked}");
    // Over the whole image, one statistic: the summed difference per seed, within four
    // standard errors of zero (and that is 0.03% of the image's light).
    let (mean, error) = mean_and_error(&total);
    assert!(
        mean.abs() <= 4.0 * error && error < 3e-4 * total_want,
        "image: sphere − point = {mean} ± {error} (of {total_want})"
    );
}

/// A grey Lambertian wall (albedo 0.5) across z = −1, facing the camera at z = 3.
fn grey_wall() -> String {
    lambert("wall", [0.5; 3])
        + &quad(
            [-5.0, -5.0, -1.0],
            [10.0, 0.0, 0.0],
            [0.0, 10.0, 0.0],
            "wall",
        )
}

/// The camera sees an emitter's front at its radiance (the basis term at unit radiance: 1), its
/// back as black, both sides of a two-sided one; and the emitter blocks what is behind it.
#[test]
fn the_camera_sees_an_emitters_front_not_its_back() {
    let quad_light = |two_sided: bool, facing: f32| {
        format!(
            "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-0.5, -0.5, 0.0]\nu = [{facing:?}, 0.0, 0.0]\nv = [0.0, 1.0, 0.0]\ntwo_sided = {two_sided}\nradiance = 4.0\n\n"
        )
    };
    let text = |light: String| {
        header(8, 8, 4, "sobol", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
            + &grey_wall()
            + &ambient([1.0; 3])
            + &light
    };
    // u × v = +z with u along +x: facing the camera.
    let front = basis(&scene(&text(quad_light(false, 1.0))));
    let turned = |light: String| light.replace("corner = [-0.5", "corner = [0.5");
    let back = basis(&scene(&text(turned(quad_light(false, -1.0)))));
    let both = basis(&scene(&text(turned(quad_light(true, -1.0)))));
    for (x, y) in [(3, 3), (4, 4), (3, 4)] {
        assert_eq!(front.term_image(0)[[y, x, 1]], 1.0, "front");
        assert_eq!(back.term_image(0)[[y, x, 1]], 0.0, "back");
        assert_eq!(both.term_image(0)[[y, x, 1]], 1.0, "two-sided");
        // The wall behind it is hidden: no ambient there.
        assert_eq!(front.term_image(1)[[y, x, 1]], 0.0, "occluded wall");
    }
    // Around it, the wall under ambient light: albedo 0.5.
    assert_eq!(front.term_image(1)[[0, 0, 1]], 0.5);
}

/// Relit with other radiances and colours, the basis equals `direct` rendering that lighting
/// the ordinary way, within the rounding bound of `tests/linearity.rs`.
#[test]
fn area_lights_relight_as_direct_renders_them() {
    let text = header(20, 14, 16, "sobol", [0.0, 1.5, 4.0], [0.0, 0.5, 0.0])
        + &lambert("floor", [0.6; 3])
        + &phong("ball", [0.3, 0.1, 0.1], [0.4; 3], 40.0)
        + &quad([-5.0, 0.0, 5.0], [10.0, 0.0, 0.0], [0.0, 0.0, -10.0], "floor")
        + &sphere([0.0, 0.5, 0.0], 0.5, "ball")
        + "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-0.5, 2.0, -0.5]\nu = [1.0, 0.0, 0.0]\nv = [0.0, 0.0, 1.0]\nradiance = 3.0\n\n"
        + "[[light]]\nname = \"bulb\"\ntype = \"sphere\"\nposition = [1.2, 0.8, 0.6]\nradius = 0.2\nradiance = 10.0\n\n"
        + "[[light]]\nname = \"spot\"\ntype = \"disk\"\nposition = [-1.2, 1.0, 0.6]\ndirection = [1.0, -1.0, -0.3]\nradius = 0.25\nradiance = 6.0\n\n";
    let scene = scene(&text);
    let basis = basis(&scene);
    let lit = assert_relit_equals_direct(
        &scene,
        &basis,
        "[light.panel]\nradiance = 7.5\ncolor = [1.0, 0.5, 0.25]\n\n[light.bulb]\nenabled = false\n\n[light.spot]\nexposure = 1.0\n",
    );
    assert!(lit > 500, "{lit}");
    // A lighting file's `intensity` on an area light is refused: it is scaled by radiance.
    let e = relight::Lighting::from_toml("[light.panel]\nintensity = 2.0\n", "l.toml")
        .unwrap()
        .apply(&basis.rig)
        .unwrap_err()
        .to_string();
    assert!(e.contains("a quad light is scaled by `radiance`"), "{e}");
}

/// Bad area light tables: one clear error each.
#[test]
fn bad_area_lights_are_clear_errors() {
    let head = header(4, 4, 1, "sobol", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0]);
    for (light, needle) in [
        (
            "type = \"quad\"\ncorner = [0.0, 0.0, 0.0]\nu = [1.0, 0.0, 0.0]\nv = [2.0, 0.0, 0.0]\nradiance = 1.0",
            "`light[0].v`: u and v are parallel",
        ),
        (
            "type = \"disk\"\nposition = [0.0, 0.0, 0.0]\ndirection = [0.0, 1.0, 0.0]\nradius = -1.0\nradiance = 1.0",
            "`light[0].radius`: must be positive, got -1",
        ),
        (
            "type = \"sphere\"\nposition = [0.0, 0.0, 0.0]\nradius = 1.0\nintensity = 1.0",
            "intensity",
        ),
        (
            "type = \"sphere\"\nposition = [0.0, 0.0, 0.0]\nradius = 1.0",
            "`light[0].radiance`",
        ),
    ] {
        let text = format!("{head}[[light]]\nname = \"l\"\n{light}\n");
        let e = Scene::from_toml(&text, "s.toml", ".").unwrap_err().to_string();
        assert!(e.contains(needle) && !e.contains('\n'), "{light}: {e}");
    }
}

/// `[ambient] occlusion = true`: the ambient albedo times the cosine-weighted share of the sky
/// the point sees. Under a sphere of radius r whose centre is d above it that share is
/// 1 − r²/d² (Nusselt: the sphere's projected solid angle is π r²/d²); with an
/// `occlusion_distance` short of the sphere nothing is occluded; without occlusion the term is
/// the albedo, as before.
#[test]
fn ambient_occlusion_sees_the_sky_through_the_geometry() {
    let (r, d) = (0.5f64, 1.5f64);
    let text = |ambient: &str, seed: u32| {
        format!(
            "[render]\nwidth = 1\nheight = 1\nspp = 256\nsampler = \"center\"\nseed = {seed}\n\n\
             [camera]\nposition = [3.0, 0.5, 0.0]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 1.0\n\n"
        ) + &lambert("floor", [0.5; 3])
            + &quad(
                [-50.0, 0.0, 50.0],
                [100.0, 0.0, 0.0],
                [0.0, 0.0, -100.0],
                "floor",
            )
            + &sphere([0.0, d as f32, 0.0], r as f32, "floor")
            + ambient
    };
    let radiance = |ambient: &str, seeds: u32| -> Vec<f64> {
        (0..seeds)
            .map(|seed| basis(&scene(&text(ambient, seed))).term_image(0)[[0, 0, 0]] as f64)
            .collect()
    };
    let occluded = "[ambient]\ncolor = [1.0, 1.0, 1.0]\nocclusion = true\n\n";
    assert_close(
        "under a sphere",
        &radiance(occluded, 8),
        0.5 * (1.0 - r * r / (d * d)),
    );
    let near = occluded.replace(
        "occlusion = true",
        "occlusion = true\nocclusion_distance = 0.9",
    );
    assert_eq!(radiance(&near, 1), [0.5], "nothing within 0.9 of the point");
    assert_eq!(
        radiance(&ambient([1.0; 3]), 1),
        [0.5],
        "the notes' ambient: no shadows"
    );
    let plan = relight::Plan::new(&scene(&text(occluded, 0))).to_string();
    assert!(plan.contains("ambient occlusion"), "{plan}");
    // Occlusion is part of the basis: a lighting file cannot change it.
    let e = relight::Lighting::from_toml("[ambient]\nocclusion = false\n", "l.toml")
        .unwrap()
        .apply(&scene(&text(occluded, 0)).rig())
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs a re-render"), "{e}");
    let e = Scene::from_toml(
        &text(
            "[ambient]\ncolor = [1.0, 1.0, 1.0]\nocclusion_distance = 2.0\n\n",
            0,
        ),
        "s.toml",
        ".",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("needs `occlusion = true`"), "{e}");
}

/// The penumbra of an opaque quad's edge under a square light: at floor points across it, the
/// relit radiance against a 1024² midpoint quadrature of `∫ L cosθ cosθ'/d² V dA` over the
/// light, with the occluder's visibility computed here. The light (1 × 1, facing down at
/// y = 2) and the occluder (y = 1, x ≥ 0) put the penumbra at −0.5 < x < 0.5 on the floor.
/// Tolerance: four standard errors of the 8-seed mean, plus the quadrature's error, at most
/// the share of cells the shadow edge crosses (≤ 2·1024 of 1024²: 0.2% of the unshadowed
/// irradiance).
#[test]
fn a_quads_penumbra_matches_a_quadrature() {
    let light = "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-0.5, 2.0, -0.5]\nu = [1.0, 0.0, 0.0]\nv = [0.0, 0.0, 1.0]\nradiance = 1.0\n\n";
    let occluder = quad([0.0, 1.0, -1.0], [1.0, 0.0, 0.0], [0.0, 0.0, 2.0], "floor");
    let n = 1024;
    // The irradiance at (px, 0, 0) by the midpoint rule over the light, with or without the
    // occluder.
    let quadrature = |px: f64, occluded: bool| -> f64 {
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let q = glam::DVec3::new(
                    -0.5 + (i as f64 + 0.5) / n as f64,
                    2.0,
                    -0.5 + (j as f64 + 0.5) / n as f64,
                );
                let d = q - glam::DVec3::new(px, 0.0, 0.0);
                // The segment crosses y = 1 halfway: is it on the occluder there?
                let mid = glam::DVec3::new(px, 0.0, 0.0) + d * 0.5;
                if occluded && (0.0..=1.0).contains(&mid.x) && (-1.0..=1.0).contains(&mid.z) {
                    continue;
                }
                let d2 = d.length_squared();
                sum += d.y * d.y / (d2 * d2);
            }
        }
        sum / (n * n) as f64 // the light's area is 1
    };
    // The unshadowed irradiance under the light's centre bounds the quadrature error.
    let full = quadrature(0.0, false);
    let lit = 0.5 / std::f64::consts::PI * full;
    for px in [-0.6f64, -0.3, 0.0, 0.3, 0.6] {
        let values: Vec<f64> = (0..8)
            .map(|seed| {
                let text = format!(
                    "[render]\nwidth = 1\nheight = 1\nspp = 256\nsampler = \"center\"\nseed = {seed}\n\n\
                     [camera]\nposition = [{px:?}, 0.3, 3.0]\nlook_at = [{px:?}, 0.0, 0.0]\nfov_y = 1.0\n\n"
                ) + &lambert("floor", [0.5; 3])
                    + &quad([-50.0, 0.0, 50.0], [100.0, 0.0, 0.0], [0.0, 0.0, -100.0], "floor")
                    + &occluder
                    + light;
                basis(&scene(&text)).term_image(0)[[0, 0, 0]] as f64
            })
            .collect();
        let want = 0.5 / std::f64::consts::PI * quadrature(px, true);
        let (mean, error) = mean_and_error(&values);
        let quadrature_error = lit * 2e-3;
        assert!(
            (mean - want).abs() <= 4.0 * error + quadrature_error + 1e-6 * want,
            "x = {px}: {mean} ± {error} vs {want}"
        );
        if px == 0.6 {
            assert_eq!(mean, 0.0, "the umbra");
        }
        if px.abs() < 0.5 {
            // Inside the penumbra: strictly between the umbra and the lit floor.
            assert!(
                want > 0.02 * lit && want < 0.98 * lit,
                "{px}: {want} of {lit}"
            );
        }
    }
}

/// `type = "mesh"`: an OBJ's triangles as one emitter, sampled by area. Two triangles making the
/// rectangle of the corner test light the point under its corner with the same form factor;
/// the camera sees the front of the mesh at its radiance.
#[test]
fn a_mesh_light_is_its_triangles() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (1.5f64, 0.8f64, 1.2f64);
    // Wound to face down (−y): (v1 − v0) × (v2 − v0) = (a, 0, 0) × (a, 0, b) = (0, −ab, 0).
    let obj = format!("v 0 {c} 0\nv {a} {c} 0\nv {a} {c} {b}\nv 0 {c} {b}\nf 1 2 3\nf 1 3 4\n");
    std::fs::write(dir.path().join("panel.obj"), obj).unwrap();
    let light =
        "[[light]]\nname = \"panel\"\ntype = \"mesh\"\nfile = \"panel.obj\"\nradiance = 1.0\n\n";
    let values = floor_radiance_in(light, 0.5, 256, 8, dir.path());
    let want = 0.5 / std::f64::consts::PI * corner_irradiance(a, b, c);
    assert_close("mesh rectangle", &values, want);
    // Seen from below, its front: radiance 1 in its term.
    let text = "[render]\nwidth = 4\nheight = 4\nspp = 4\n\n[camera]\nposition = [0.75, 0.0, 0.4]\nlook_at = [0.75, 1.2, 0.4]\nup = [0.0, 0.0, -1.0]\nfov_y = 20.0\n\n"
        .to_string()
        + light;
    let seen = basis(&scene_in(&text, dir.path()));
    assert_eq!(seen.term_image(0)[[1, 1, 0]], 1.0);
    let info = relight::Plan::new(&scene_in(&text, dir.path())).to_string();
    assert!(info.contains("area light"), "{info}");
}

/// On a glossy surface an area light is estimated from a point on it and a BRDF direction,
/// combined by MIS: unbiased, so a Blinn–Phong floor under a quad light equals the 512²
/// midpoint quadrature of `∫ f(wo, wi) cosθ cosθ'/d² dA` over the light (f from the
/// material itself; the quadrature is independent of any sampling). Tolerance: four standard
/// errors of 8 seeds (the midpoint rule on this smooth integrand is far more accurate).
#[test]
fn a_glossy_surface_sees_an_area_light_without_bias() {
    use relight::material::{Brdf, Frame};
    let light = "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-0.2, 1.0, -0.7]\nu = [0.4, 0.0, 0.0]\nv = [0.0, 0.0, 0.4]\nradiance = 1.0\n\n";
    let eye = glam::DVec3::new(0.0, 0.5, 1.0);
    let text = |seed: u32| {
        format!(
            "[render]\nwidth = 1\nheight = 1\nspp = 256\nsampler = \"center\"\nseed = {seed}\n\n\
             [camera]\nposition = [{:?}, {:?}, {:?}]\nlook_at = [0.0, 0.0, 0.0]\nfov_y = 1.0\n\n",
            eye.x, eye.y, eye.z
        ) + "[[material]]\nname = \"gloss\"\ntype = \"blinn_phong\"\ndiffuse = [0.1, 0.1, 0.1]\nspecular = [0.6, 0.6, 0.6]\nexponent = 60.0\n\n"
            + &quad([-50.0, 0.0, 50.0], [100.0, 0.0, 0.0], [0.0, 0.0, -100.0], "gloss")
            + light
    };
    let values: Vec<f64> = (0..8)
        .map(|seed| basis(&scene(&text(seed))).term_image(0)[[0, 0, 0]] as f64)
        .collect();
    let scene0 = scene(&text(0));
    let material = &scene0.materials[0].model;
    let frame = Frame::from_normal(glam::Vec3::Y);
    let wo = frame.local_from_world(eye.normalize().as_vec3());
    let n = 512;
    let mut sum = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let q = glam::DVec3::new(
                -0.2 + 0.4 * (i as f64 + 0.5) / n as f64,
                1.0,
                -0.7 + 0.4 * (j as f64 + 0.5) / n as f64,
            );
            let d2 = q.length_squared();
            let wi = q / d2.sqrt();
            let f = material.eval(wo, frame.local_from_world(wi.as_vec3()))[0] as f64;
            sum += f * wi.y * wi.y / d2; // cosθ = cosθ' = wi.y (both planes horizontal)
        }
    }
    let want = sum * 0.16 / (n * n) as f64; // the light's area
    assert_close("glossy floor", &values, want);
}

/// What the camera sees of an emitter, straight or in a mirror, is its radiance times the
/// share of the pixel it covers, resolved by `view_rays` rays per sample. The n·spp view points
/// of a pixel are the first n·spp points of one Owen-scrambled Sobol sequence, a (0, m, 2)-net
/// in base 2 (n·spp = 2^m): every strip [k/2^m, (k+1)/2^m) × [0, 1) of the pixel holds exactly
/// one point, and so does every such row. An edge parallel to a pixel side therefore miscounts
/// at most the one point of the strip it crosses: |value − coverage| ≤ 1/(n·spp), exactly,
/// plus the f32 rounding of the mean (6e-8). Pixels an edge crosses within 5% of a strip
/// boundary (where the f32 ray's rounding could move a point across it) and corner pixels
/// (two edges) are left out. With one ray per sample (`view_rays = 1`) the bound is only
/// 1/spp, and the same pixels are shown to miss 1/(n·spp): the view rays are what resolve it.
#[test]
fn view_rays_resolve_what_the_camera_sees_of_an_emitter() {
    const SPP: u32 = 16;
    let (w, h) = (16u32, 12u32);
    // Seen directly: a quad light at z = 0 facing the camera. In a mirror: the same light
    // behind the camera at z = 4, facing a mirror at z = −1, is seen as its virtual image at
    // z = −6 (reflectance 0.5).
    let direct_light = "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-0.43, -0.31, 0.0]\nu = [1.23, 0.0, 0.0]\nv = [0.0, 0.87, 0.0]\nradiance = 2.0\n\n";
    let mirrored_light = "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-1.33, -0.97, 4.0]\nu = [0.0, 1.9, 0.0]\nv = [2.51, 0.0, 0.0]\nradiance = 2.0\n\n";
    let mirror =
        "[[material]]\nname = \"glass\"\ntype = \"mirror\"\nreflectance = [0.5, 0.5, 0.5]\n\n"
            .to_string()
            + &quad(
                [-20.0, -20.0, -1.0],
                [40.0, 0.0, 0.0],
                [0.0, 40.0, 0.0],
                "glass",
            );
    let cases = [
        (
            direct_light.to_string(),
            [-0.43, -0.31, 0.8, 0.56],
            0.0,
            1.0,
        ),
        (
            mirror + mirrored_light,
            [-1.33, -0.97, 1.18, 0.93],
            -6.0,
            0.5,
        ),
    ];
    for (light, [x0, y0, x1, y1], z, reflectance) in cases {
        let text = |n: u32| {
            header(w, h, SPP, "sobol", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
                .replace("seed = 3\n", &format!("seed = 3\nview_rays = {n}\n"))
                + &light
        };
        let scene = scene(&text(8));
        assert_eq!(scene.view_rays(), 8);
        // The light's rectangle (its virtual image) in pixel coordinates.
        let project = |x: f32, y: f32| {
            scene
                .camera
                .project(glam::Vec3::new(x, y, z), w, h)
                .unwrap()
        };
        let ((ax, ay), (bx, by)) = (project(x0, y1), project(x1, y0));
        let overlap = |lo: f32, hi: f32, p: f32| (hi.min(p + 1.0) - lo.max(p)).max(0.0);
        let crossing = |edge: f32, p: f32| edge > p && edge < p + 1.0;
        let near_strip_boundary = |edge: f32, n: f32| {
            let f = (edge - edge.floor()) * n;
            (f - f.round()).abs() < 0.05
        };
        let measured = |n: u32| {
            let basis = basis(&scene_in(&text(n), std::path::Path::new(".")));
            let image = basis.term_image(0).to_owned();
            let (mut inside, mut edges, mut worst) = (0, 0, 0.0f64);
            for py in 0..h {
                for px in 0..w {
                    let (fx, fy) = (px as f32, py as f32);
                    let coverage = (overlap(ax, bx, fx) * overlap(ay, by, fy)) as f64;
                    let value = image[[py as usize, px as usize, 1]] as f64 / reflectance;
                    let (cx, cy) = (
                        crossing(ax, fx) || crossing(bx, fx),
                        crossing(ay, fy) || crossing(by, fy),
                    );
                    match (cx, cy) {
                        (false, false) => {
                            assert_eq!(value, coverage, "pixel ({px}, {py}), {n} view rays");
                            inside += usize::from(coverage == 1.0);
                        }
                        (true, true) => {}
                        _ => {
                            let k = (n * SPP) as f32;
                            let edge = if cx { [ax, bx] } else { [ay, by] };
                            if edge.iter().any(|&e| {
                                crossing(e, if cx { fx } else { fy }) && near_strip_boundary(e, k)
                            }) {
                                continue;
                            }
                            edges += 1;
                            worst = worst.max((value - coverage).abs());
                        }
                    }
                }
            }
            (inside, edges, worst)
        };
        let (inside, edges, worst) = measured(8);
        assert!(
            inside >= 4 && edges >= 8,
            "{inside} inside, {edges} edge pixels"
        );
        assert!(
            worst <= 1.0 / (8 * SPP) as f64 + 6e-8,
            "edge error {worst} with 8 view rays"
        );
        let (_, _, worst_one) = measured(1);
        assert!(worst_one <= 1.0 / SPP as f64 + 6e-8, "{worst_one}");
        assert!(
            worst_one > 1.0 / (8 * SPP) as f64,
            "one ray per sample: {worst_one}"
        );
    }
}

/// `view_rays` takes a power of two up to 64 or "auto" (4 where the scene has an area light
/// and direct lighting only, else 1), and is lowered where spp · n would pass the 2¹⁶ points of a pixel's sequence.
#[test]
fn view_rays_are_read_resolved_and_checked() {
    let head = |extra: &str, spp: u32| {
        header(4, 4, spp, "sobol", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
            .replace("seed = 3\n", &format!("seed = 3\n{extra}"))
            + &grey_wall()
    };
    let panel = "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-0.5, -0.5, 0.0]\nu = [1.0, 0.0, 0.0]\nv = [0.0, 1.0, 0.0]\nradiance = 1.0\n\n";
    let sun = directional("sun", [0.0, 0.0, -1.0], 1.0, [1.0; 3]);
    assert_eq!(scene(&(head("", 16) + panel)).view_rays(), 4);
    assert_eq!(scene(&(head("", 16) + &sun)).view_rays(), 1);
    let bounces = head("", 16).replace("[camera]", "max_bounces = 3\n\n[camera]");
    assert_eq!(scene(&(bounces.clone() + panel)).view_rays(), 1);
    let fixed = bounces.replace("max_bounces = 3", "max_bounces = 3\nview_rays = 8");
    assert_eq!(scene(&(fixed + panel)).view_rays(), 8);
    assert_eq!(
        scene(&(head("view_rays = \"auto\"\n", 16) + panel)).view_rays(),
        4
    );
    assert_eq!(
        scene(&(head("view_rays = 16\n", 16) + &sun)).view_rays(),
        16
    );
    assert_eq!(scene(&(head("view_rays = 1\n", 16) + panel)).view_rays(), 1);
    // 2¹⁶ / 20000 = 3.3: lowered to 2, a power of two; at 65536 spp to 1.
    assert_eq!(
        scene(&(head("view_rays = 64\n", 20000) + panel)).view_rays(),
        2
    );
    assert_eq!(scene(&(head("", 65536) + panel)).view_rays(), 1);
    for bad in ["0", "3", "128", "-4", "\"many\"", "2.0"] {
        let text = head(&format!("view_rays = {bad}\n"), 16) + panel;
        let e = Scene::from_toml(&text, "s.toml", ".")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("render.view_rays") && e.contains("power of two") && !e.contains('\n'),
            "{bad}: {e}"
        );
    }
}
