//! Closed-form checks: a Lambertian sphere under a directional and a point light, and the cast
//! shadow of a sphere on a ground plane, at pixel centres (`sampler = "center"`).

mod common;
use common::*;
use glam::DVec3;
use relight::Scene;
use std::f64::consts::PI;

const ALBEDO: [f32; 3] = [0.8, 0.5, 0.25];
const W: u32 = 48;
const H: u32 = 40;

/// The centre ray of pixel (x, y), exactly as the renderer forms it, widened to f64.
fn centre_ray(scene: &Scene, x: u32, y: u32) -> (DVec3, DVec3) {
    let d = scene.camera.direction(x as f32 + 0.5, y as f32 + 0.5, W, H);
    (scene.camera.position.as_dvec3(), d.as_dvec3())
}

/// Nearest hit of a ray with a sphere, in f64.
fn hit_sphere(o: DVec3, d: DVec3, center: DVec3, r: f64) -> Option<DVec3> {
    let oc = o - center;
    let b = oc.dot(d);
    let h = r * r - (oc - d * b).length_squared();
    (h >= 0.0).then(|| o + d * (-b - h.sqrt()))
}

/// Compares every sphere pixel with `expected(point, normal)` (per unit albedo).
/// Tolerance: the renderer's hit point is f32, a few ulps (~3e-7) off the f64 reference, which
/// moves cosθ by ~3e-7 absolutely; with ~10 further f32 roundings in the estimator the value is
/// within 1e-5 relative wherever cosθ ≥ 0.1 (3e-7 / 0.1 = 3e-6, plus 1e-6), and within 1e-5 of
/// the term's peak everywhere else (the terminator, where the relative error is unbounded).
fn check_sphere(scene: &Scene, expected: impl Fn(DVec3, DVec3) -> (f64, f64)) -> usize {
    let basis = basis(scene);
    let image = basis.term_image(0);
    let peak = image.iter().fold(0.0f32, |a, &b| a.max(b)) as f64;
    let mut checked = 0;
    for y in 0..H {
        for x in 0..W {
            let (o, d) = centre_ray(scene, x, y);
            let Some(p) = hit_sphere(o, d, DVec3::ZERO, 1.0) else {
                continue;
            };
            let (value, cos) = expected(p, p.normalize());
            for c in 0..3 {
                let want = ALBEDO[c] as f64 / PI * value;
                let got = image[[y as usize, x as usize, c]] as f64;
                let err = (got - want).abs();
                let ok = if cos >= 0.1 {
                    err <= 1e-5 * want
                } else {
                    err <= 1e-5 * peak
                };
                assert!(
                    ok,
                    "pixel ({x}, {y}) channel {c}: {got} vs {want} (cos {cos})"
                );
            }
            checked += 1;
        }
    }
    checked
}

fn sphere_scene(light: &str) -> Scene {
    scene(
        &(header(W, H, 1, "center", [0.0, 0.0, 4.0], [0.0, 0.0, 0.0])
            + &lambert("m", ALBEDO)
            + &sphere([0.0; 3], 1.0, "m")
            + light),
    )
}

#[test]
fn lambert_sphere_under_directional_light() {
    let direction = DVec3::new(-1.0, -0.5, -0.7);
    let irradiance = 1.0; // the basis term is rendered at unit irradiance
    let scene = sphere_scene(&directional(
        "sun",
        direction.as_vec3().to_array(),
        3.0,
        [1.0; 3],
    ));
    let l = -direction.normalize();
    let checked = check_sphere(&scene, |_, n| {
        let cos = n.dot(l).max(0.0);
        (irradiance * cos, cos)
    });
    assert!(checked > 500, "only {checked} sphere pixels");
}

/// A spot light whose cone edges cross the sphere, with and without a range window: every
/// pixel against `cosθ/d² · cone(cos α) · window(d)` in f64 (glTF's falloff). Tolerance: the
/// cone factor `t²`, `t = (cos α − cos_outer)/(cos_inner − cos_outer)`, amplifies the ~3e-7
/// error of cos α (the f32 hit point) by 2/(cos_inner − cos_outer) = 2/0.0451 ≈ 44 at most,
/// 1.3e-5 of the full-cone value; so 2e-5 of the peak absolutely, beside the sphere check's
/// 1e-5 relative.
#[test]
fn lambert_sphere_under_a_spot_light_follows_the_gltf_cone() {
    let light = DVec3::new(0.5, 3.0, 1.5);
    let axis = (DVec3::new(0.8, 0.3, 0.6) - light).normalize(); // the cone's edge crosses the sphere
    let (inner, outer) = (10.0f64, 20.0f64);
    let (ci, co) = (inner.to_radians().cos(), outer.to_radians().cos());
    for range in [None, Some(3.5f32)] {
        let scene = sphere_scene(&spot(
            "cone",
            light.as_vec3().to_array(),
            axis.as_vec3().to_array(),
            5.0,
            (inner as f32, outer as f32),
            range,
        ));
        let basis = basis(&scene);
        let image = basis.term_image(0);
        let peak = image.iter().fold(0.0f32, |a, &b| a.max(b)) as f64;
        let (mut lit, mut dark, mut ramp) = (0, 0, 0);
        for y in 0..H {
            for x in 0..W {
                let (o, d) = centre_ray(&scene, x, y);
                let Some(p) = hit_sphere(o, d, DVec3::ZERO, 1.0) else {
                    continue;
                };
                let to_light = light - p;
                let dist = to_light.length();
                let wi = to_light / dist;
                let cos = p.normalize().dot(wi).max(0.0);
                let cos_axis = -wi.dot(axis);
                let t = ((cos_axis - co) / (ci - co)).clamp(0.0, 1.0);
                let window =
                    range.map_or(1.0, |r| (1.0 - (dist / r as f64).powi(4)).clamp(0.0, 1.0));
                let value = cos / (dist * dist) * t * t * window;
                match t {
                    0.0 => dark += 1,
                    1.0 => lit += 1,
                    _ => ramp += 1,
                }
                for c in 0..3 {
                    let want = ALBEDO[c] as f64 / PI * value;
                    let got = image[[y as usize, x as usize, c]] as f64;
                    assert!(
                        (got - want).abs() <= 1e-5 * want + 2e-5 * peak,
                        "range {range:?}, pixel ({x}, {y}) channel {c}: {got} vs {want} (t {t})"
                    );
                }
            }
        }
        assert!(
            lit > 50 && dark > 50 && ramp > 50,
            "{lit} lit, {dark} dark, {ramp} on the ramp"
        );
    }
}

#[test]
fn lambert_sphere_under_point_light_with_attenuation() {
    let light = DVec3::new(1.5, 2.0, 2.5);
    for att in [
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.5, 0.25, 0.125],
    ] {
        let scene = sphere_scene(&point(
            "bulb",
            light.as_vec3().to_array(),
            7.0,
            [1.0; 3],
            att,
        ));
        let checked = check_sphere(&scene, |p, n| {
            let to_light = light - p;
            let d = to_light.length();
            let cos = n.dot(to_light / d).max(0.0);
            let falloff = 1.0 / (att[0] as f64 + att[1] as f64 * d + att[2] as f64 * d * d);
            (cos * falloff, cos)
        });
        assert!(
            checked > 500,
            "attenuation {att:?}: only {checked} sphere pixels"
        );
    }
}

/// The ground under a sphere lit from straight above: inside the shadow disk the light term is
/// exactly 0; outside it is the unshadowed closed form.
fn check_shadow(light: &str, shadow_radius: f64, lit: impl Fn(DVec3) -> f64) {
    let text = header(W, H, 1, "center", [0.0, 4.0, 5.0], [0.0, -1.0, 0.0])
        + &lambert("m", ALBEDO)
        + &sphere([0.0, 0.5, 0.0], 1.0, "m")
        + &ground(-1.0, "m")
        + light;
    let scene = scene(&text);
    let basis = basis(&scene);
    let image = basis.term_image(0);
    let (mut inside, mut outside) = (0, 0);
    for y in 0..H {
        for x in 0..W {
            let (o, d) = centre_ray(&scene, x, y);
            if hit_sphere(o, d, DVec3::new(0.0, 0.5, 0.0), 1.0).is_some() || d.y >= 0.0 {
                continue;
            }
            let p = o + d * ((-1.0 - o.y) / d.y);
            let r = (p.x * p.x + p.z * p.z).sqrt();
            let got = image[[y as usize, x as usize, 0]] as f64;
            // 1% margins keep pixel centres that are within f32 error of the shadow edge out.
            if r < shadow_radius * 0.99 {
                assert_eq!(got, 0.0, "shadowed ground pixel ({x}, {y}) at r = {r}");
                inside += 1;
            } else if r > shadow_radius * 1.01 {
                let want = ALBEDO[0] as f64 / PI * lit(p);
                // Flat ground: cosθ is exact up to f32 rounding of the light vector, ~1e-6.
                assert!(
                    (got - want).abs() <= 1e-5 * want,
                    "lit ground pixel ({x}, {y}): {got} vs {want}"
                );
                outside += 1;
            }
        }
    }
    assert!(
        inside > 20 && outside > 200,
        "{inside} shadowed and {outside} lit pixels checked"
    );
}

#[test]
fn sphere_casts_exact_shadow_of_directional_light() {
    // Straight down: the shadow is the sphere's disk, radius 1. `-0.0` components on purpose
    // (obvhs 0.4 CwBvh misses such rays; the wrapper must not).
    check_shadow(
        &directional("sun", [-0.0, -1.0, -0.0], 1.0, [1.0; 3]),
        1.0,
        |_| 1.0,
    );
}

#[test]
fn sphere_casts_exact_shadow_of_point_light() {
    let (h, c, r, g) = (4.0f64, 0.5, 1.0, -1.0);
    // Tangent cone from the light: sin α = r / (h − c); the disk on the ground has radius (h − g)·tan α.
    let alpha = (r / (h - c)).asin();
    let radius = (h - g) * alpha.tan();
    check_shadow(
        &point("bulb", [0.0, h as f32, 0.0], 1.0, [1.0; 3], [0.0, 0.0, 1.0]),
        radius,
        |p| {
            let to_light = DVec3::new(0.0, h, 0.0) - p;
            let d = to_light.length();
            (to_light.y / d) / (d * d)
        },
    );
}

#[test]
fn ambient_term_is_the_albedo_without_shadows() {
    let text = header(W, H, 1, "center", [0.0, 4.0, 5.0], [0.0, -1.0, 0.0])
        + &lambert("m", ALBEDO)
        + &sphere([0.0, 0.5, 0.0], 1.0, "m")
        + &ground(-1.0, "m")
        + &ambient([0.1, 0.2, 0.3]);
    let basis = basis(&scene(&text));
    let image = basis.term_image(0);
    for y in 0..H as usize {
        for x in 0..W as usize {
            let px: Vec<f32> = (0..3).map(|c| image[[y, x, c]]).collect();
            // Every pixel sees either a surface (albedo, even in the sphere's shadow) or nothing.
            assert!(px == ALBEDO || px == [0.0; 3], "pixel ({x}, {y}) = {px:?}");
        }
    }
}
