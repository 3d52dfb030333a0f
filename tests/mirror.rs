//! The perfect mirror: what it shows is computed in closed form here and compared with the
//! relit basis, per pixel. Every scene uses the `center` sampler (one exact ray per pixel), so
//! the expected value is a function of the pixel's ray alone.

mod common;

use common::*;
use glam::Vec3;
use relight::material::{Brdf, Mirror, Phong};
use relight::{render_direct, NoProgress, Plan, Scene};
use std::f32::consts::FRAC_1_PI;

const W: u32 = 48;
const H: u32 = 36;

fn mirror(name: &str, reflectance: [f32; 3]) -> String {
    format!(
        "[[material]]\nname = \"{name}\"\ntype = \"mirror\"\nreflectance = {}\n\n",
        v(reflectance)
    )
}

/// The camera ray of pixel (x, y)'s centre.
fn ray(scene: &Scene, x: u32, y: u32) -> (Vec3, Vec3) {
    let c = &scene.camera;
    (
        c.position,
        c.direction(x as f32 + 0.5, y as f32 + 0.5, W, H),
    )
}

/// The nearest t > 0 where `o + t·d` meets the sphere, if it does robustly: rays within 1% of
/// the radius of tangency are skipped (their hit depends on f32 rounding), reported as `Err`.
fn hit_sphere(o: Vec3, d: Vec3, center: Vec3, radius: f32) -> Result<Option<f32>, ()> {
    let oc = o - center;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - radius * radius);
    if disc.abs() < 0.02 * radius * radius {
        return Err(());
    }
    if disc < 0.0 {
        return Ok(None);
    }
    let t = -b - disc.sqrt();
    Ok((t > 1e-4).then_some(t))
}

const SPHERE: Vec3 = Vec3::new(0.0, 0.0, 0.0);
const RADIUS: f32 = 0.6;
const FLOOR_Y: f32 = -0.8;
const FLOOR_HALF: f32 = 4.0;
/// How far above the floor the renderer starts a reflected ray: `offset_origin` moves it 2⁻¹⁶ of
/// the quad's coordinate scale (corner 4 + edges 8 + 8 = 20) along the normal, against
/// self-intersection. The closed form is evaluated at both ends of [0, this].
const FLOOR_OFFSET: f32 = 20.0 / 65536.0;
/// Light travelling nearly sideways, so the underside the floor reflects is partly lit.
const LIGHT_TRAVEL: Vec3 = Vec3::new(-0.8, -0.3, 0.0);
const ALBEDO: f32 = 0.7;
const REFLECTANCE: [f32; 3] = [0.9, 0.6, 0.3];

/// A Lambertian sphere above a mirror floor, one directional light of irradiance 1.
fn floor_scene(max_bounces: u32) -> Scene {
    let text = header(W, H, 1, "center", [0.0, 0.6, 4.0], [0.0, -0.4, 0.0])
        .replace("spp =", &format!("max_bounces = {max_bounces}\nspp ="))
        + &lambert("chalk", [ALBEDO; 3])
        + &mirror("silver", REFLECTANCE)
        + &sphere(SPHERE.to_array(), RADIUS, "chalk")
        + &quad(
            [-FLOOR_HALF, FLOOR_Y, FLOOR_HALF],
            [2.0 * FLOOR_HALF, 0.0, 0.0],
            [0.0, 0.0, -2.0 * FLOOR_HALF],
            "silver",
        )
        + &directional("sun", LIGHT_TRAVEL.to_array(), 1.0, [1.0; 3]);
    scene(&text)
}

/// Lambert radiance at sphere point `q` under the unit directional light (unshadowed: the
/// shadow ray from a lit point of a convex sphere goes up, away from the floor).
fn lambert_at(q: Vec3) -> f32 {
    let n = (q - SPHERE).normalize();
    ALBEDO * FRAC_1_PI * n.dot(-LIGHT_TRAVEL.normalize()).max(0.0)
}

/// The range of what pixel (x, y) shows (per channel, for reflected-ray origins 0 and
/// `FLOOR_OFFSET` above the floor), or `None` where the closed form is not robust.
fn expected_floor_pixel(scene: &Scene, x: u32, y: u32, max_bounces: u32) -> Option<(Vec3, Vec3)> {
    let (o, d) = ray(scene, x, y);
    let t_floor = (d.y < 0.0).then(|| (FLOOR_Y - o.y) / d.y).filter(|t| {
        let p = o + *t * d;
        p.x.abs() < FLOOR_HALF && p.z.abs() < FLOOR_HALF
    });
    let exact = |v: Vec3| Some((v, v));
    match hit_sphere(o, d, SPHERE, RADIUS).ok()? {
        Some(t) if t_floor.is_none_or(|f| t < f) => exact(Vec3::splat(lambert_at(o + t * d))),
        _ => {
            let Some(t) = t_floor else {
                return exact(Vec3::ZERO);
            };
            let r = Vec3::new(d.x, -d.y, d.z);
            let mut ends = Vec::new();
            for lift in [0.0, FLOOR_OFFSET] {
                let p = o + t * d + Vec3::Y * lift;
                ends.push(match hit_sphere(p, r, SPHERE, RADIUS).ok()? {
                    // Light → sphere → mirror → camera: two bounces.
                    Some(s) if max_bounces >= 2 => {
                        let value = lambert_at(p + s * r);
                        // Near the terminator the value depends on rounding: skip.
                        if value != 0.0 && value < 0.02 {
                            return None;
                        }
                        Vec3::from(REFLECTANCE) * value
                    }
                    Some(_) => Vec3::ZERO,
                    // The reflected ray escapes: no environment here, so black; and the light
                    // itself, seen in the mirror, is a delta that adds nothing.
                    None => Vec3::ZERO,
                });
            }
            Some((ends[0].min(ends[1]), ends[0].max(ends[1])))
        }
    }
}

#[test]
fn a_mirror_floor_shows_the_sphere_it_reflects() {
    for max_bounces in [1, 2] {
        let scene = floor_scene(max_bounces);
        let basis = basis(&scene);
        let image = basis.relight(&basis.default_weights()).unwrap();
        let (mut reflected, mut checked) = (0, 0);
        for y in 0..H {
            for x in 0..W {
                let got = Vec3::from(image.pixel(x, y));
                assert!(got.is_finite(), "pixel ({x}, {y}) = {got}");
                let Some((low, high)) = expected_floor_pixel(&scene, x, y, max_bounces) else {
                    continue;
                };
                // Beyond the offset range: f32 evaluation of the same expressions along a
                // slightly different route (normalised reflections, the renderer's own hit
                // points): 1e-5 of the value covers a hundred ulps.
                let tolerance = 1e-5 * high.max_element().max(1e-3);
                assert!(
                    (got - (low - Vec3::splat(tolerance))).min_element() >= 0.0
                        && (high + Vec3::splat(tolerance) - got).min_element() >= 0.0,
                    "max_bounces {max_bounces}, pixel ({x}, {y}): got {got}, closed form {low} … {high}"
                );
                let want = high;
                checked += 1;
                let (o, d) = ray(&scene, x, y);
                let through_mirror = hit_sphere(o, d, SPHERE, RADIUS) == Ok(None) && d.y < 0.0;
                if through_mirror && want != Vec3::ZERO {
                    reflected += 1;
                }
            }
        }
        assert!(
            checked > (W * H * 9 / 10) as usize,
            "{checked} pixels checked"
        );
        if max_bounces == 2 {
            assert!(
                reflected > 40,
                "only {reflected} lit reflected pixels: the test checks too little"
            );
        }
    }
}

#[test]
fn direct_agrees_with_the_relit_mirror_basis() {
    let scene = floor_scene(2);
    let basis = basis(&scene);
    let relit = basis.relight(&basis.default_weights()).unwrap();
    let direct = render_direct(&scene, &Plan::new(&scene), &scene.rig(), &NoProgress).unwrap();
    for (a, b) in relit.as_slice().iter().zip(direct.as_slice()) {
        // One term: the basis rounds its mean to f32, the relight multiplies by the weight 1.
        assert!((a - b).abs() <= 4.0 * f32::EPSILON * b.abs(), "{a} vs {b}");
    }
}

/// `[environment]` with inline SH coefficients, unshadowed.
fn environment(coefficients: &[[f32; 3]], order: u32) -> String {
    let list: Vec<String> = coefficients.iter().map(|c| v(*c)).collect();
    format!(
        "[environment]\nsh = [{}]\nshadows = false\n\n",
        list.join(", ")
    )
    .replace("shadows", &format!("# order {order}\nshadows"))
}

/// Bands 0 and 1 of a sky brighter above (a smooth environment, exact at order 1).
const SKY: [[f32; 3]; 4] = [
    [2.0, 2.2, 2.6],
    [0.3, 0.2, 0.1],
    [0.8, 0.9, 1.1],
    [-0.2, 0.1, 0.3],
];

fn radiance(d: Vec3) -> Vec3 {
    let y = relight::sh::eval(1, d);
    (0..4).fold(Vec3::ZERO, |sum, i| sum + Vec3::from(SKY[i]) * y[i])
}

/// The radiance in f64, and the f32 rounding bound of evaluating it: 8 ulps of Σ|c·Y| (four
/// products, three sums and the basis functions' own rounding).
fn radiance_f64(d: glam::DVec3) -> (glam::DVec3, f64) {
    let mut y = [0.0f64; 4];
    relight::sh::eval_into_f64(1, d, &mut y);
    let c = |i: usize| Vec3::from(SKY[i]).as_dvec3();
    let l = (0..4).fold(glam::DVec3::ZERO, |sum, i| sum + c(i) * y[i]);
    let magnitude = (0..4).fold(glam::DVec3::ZERO, |sum, i| sum + (c(i) * y[i]).abs());
    (
        l,
        8.0 * f64::from(f32::EPSILON) * (magnitude / l.abs()).max_element(),
    )
}

fn sphere_in_sky(material: &str, spp: u32) -> Scene {
    let text = header(W, H, spp, "center", [0.0, 0.0, 3.0], [0.0; 3])
        .replace("spp =", "sh_order = 1\nspp =")
        + material
        + &sphere(SPHERE.to_array(), RADIUS, "m")
        + &environment(&SKY, 1);
    scene(&text)
}

#[test]
fn a_mirror_sphere_reflects_the_environment_exactly() {
    let scene = sphere_in_sky(&mirror("m", REFLECTANCE), 1);
    let basis = basis(&scene);
    let image = basis.relight_rig(&basis.rig).unwrap();
    let mut on_sphere = 0;
    for y in 0..H {
        for x in 0..W {
            let (o, d) = ray(&scene, x, y);
            let Ok(hit) = hit_sphere(o, d, SPHERE, RADIUS) else {
                continue;
            };
            let (want, tolerance) = match hit {
                Some(_) => {
                    // The reflection in f64 from the exact hit point of the f32 ray.
                    let (o, d) = (o.as_dvec3(), d.as_dvec3());
                    let b = o.dot(d);
                    let t = -b - (b * b - o.length_squared() + (RADIUS as f64).powi(2)).sqrt();
                    let n = (o + t * d).normalize();
                    let cos = n.dot(-d);
                    on_sphere += 1;
                    // The renderer's f32 intersection rounds b² (u·b²) inside the discriminant
                    // R²cos²θ, so t is off by u·b²/(2R·cosθ), the normal by that over R and the
                    // reflection by twice that: u·b²/(R²cosθ). The radiance changes by at most
                    // |∇L|/L ≤ 1 times it; allow 2× that, plus 16 ulps of the SH lookups.
                    let u = f64::from(f32::EPSILON) / 2.0;
                    let tolerance = 2.0 * u * b * b / ((RADIUS as f64).powi(2) * cos);
                    let (l, rounding) = radiance_f64(d - 2.0 * d.dot(n) * n);
                    (
                        (Vec3::from(REFLECTANCE).as_dvec3() * l).as_vec3(),
                        tolerance + rounding,
                    )
                }
                None => {
                    let (l, rounding) = radiance_f64(d.as_dvec3());
                    (l.as_vec3(), rounding)
                }
            };
            let got = Vec3::from(image.pixel(x, y));
            assert!(
                ((got - want).abs().max_element() as f64)
                    <= tolerance * want.abs().max_element() as f64,
                "pixel ({x}, {y}): got {got}, want {want}, relative tolerance {tolerance}"
            );
        }
    }
    assert!(on_sphere > 200, "{on_sphere} sphere pixels");
    // A mirror is never shaded: its SH terms are zero, all it shows is the direction term.
    let sh = basis
        .terms
        .iter()
        .position(|t| matches!(t, relight::TermId::Sh { .. }))
        .unwrap();
    let (o, d) = ray(&scene, W / 2, H / 2);
    assert!(hit_sphere(o, d, SPHERE, RADIUS).unwrap().is_some());
    assert_eq!(
        basis.term_image(sh)[[(H / 2) as usize, (W / 2) as usize, 0]],
        0.0
    );
}

/// The normalised Phong lobe `ks(n+2)/(2π)cosⁿα` integrates against cosθi to `ks·cosθo` as
/// n → ∞ (its mass (n+2)/(n+1) → 1 concentrates at the mirror direction, where θi = θo): a
/// Phong surface of exponent 1e6 is a mirror of reflectance `ks·cosθo`.
#[test]
fn phong_of_exponent_1e6_is_a_mirror_of_reflectance_ks_cos_theta() {
    let ks = 0.8;
    let material = phong("m", [0.0; 3], [ks; 3], 1e6);
    let scene = sphere_in_sky(&material, 16);
    let basis = basis(&scene);
    let image = basis.relight_rig(&basis.rig).unwrap();
    let mut checked = 0;
    for y in 0..H {
        for x in 0..W {
            let got = Vec3::from(image.pixel(x, y));
            assert!(got.is_finite(), "pixel ({x}, {y}) = {got}");
            let (o, d) = ray(&scene, x, y);
            let Ok(Some(t)) = hit_sphere(o, d, SPHERE, RADIUS) else {
                continue;
            };
            let n = (o + t * d - SPHERE).normalize();
            let cos_o = n.dot(-d);
            if cos_o < 0.2 {
                continue;
            }
            let want = ks * cos_o * radiance(d - 2.0 * d.dot(n) * n);
            // Sampled directions lie within α ≲ 3/√n = 3e-3 of the mirror direction, so cosθi
            // differs from cosθo by ≤ 3e-3·sinθo, relative 3e-3·tanθo ≤ 1.5e-2 for cosθo ≥ 0.2;
            // the environment changes by less than that over 3e-3 rad.
            let tolerance = 3e-3 * (1.0 - cos_o * cos_o).sqrt() / cos_o + 1e-4;
            assert!(
                ((got - want).abs() / want.abs()).max_element() <= tolerance,
                "pixel ({x}, {y}), cosθo {cos_o}: got {got}, limit {want}"
            );
            checked += 1;
        }
    }
    assert!(checked > 200, "{checked} pixels checked");
    // The model itself at the extreme: finite everywhere, even at grazing cosθ = 1e-7.
    let p = Phong {
        diffuse: Vec3::ZERO,
        specular: Vec3::splat(ks),
        exponent: 1e6,
    };
    let grazing = Vec3::new((1.0f32 - 1e-14).sqrt(), 0.0, 1e-7);
    for (wo, wi) in [
        (grazing, Mirror::reflect(grazing)),
        (Vec3::Z, Vec3::Z),
        (grazing, Vec3::Z),
    ] {
        assert!(p.eval(wo, wi).is_finite() && p.pdf(wo, wi).is_finite());
    }
}

#[test]
fn mirror_brdf_is_a_delta() {
    let m = Mirror {
        reflectance: Vec3::from(REFLECTANCE),
    };
    let wo = Vec3::new(0.3, -0.4, 0.866).normalize();
    let (wi, weight) = m.sample(wo, (0.3, 0.7)).unwrap();
    assert_eq!(wi, Vec3::new(-wo.x, -wo.y, wo.z));
    // White furnace: the sampled albedo is the reflectance, exactly, for any incidence.
    assert_eq!(weight, Vec3::from(REFLECTANCE));
    assert_eq!((m.eval(wo, wi), m.pdf(wo, wi)), (Vec3::ZERO, 0.0));
    assert!(
        m.sample(Vec3::new(0.0, 0.6, -0.8), (0.5, 0.5)).is_none(),
        "below the surface"
    );
    let white = Mirror {
        reflectance: Vec3::ONE,
    };
    let grazing = Vec3::new((1.0f32 - 1e-14).sqrt(), 0.0, 1e-7);
    assert_eq!(white.sample(grazing, (0.1, 0.2)).unwrap().1, Vec3::ONE);
}

#[test]
fn max_bounces_is_bounded() {
    let text = two_spheres(8, 6, 1).replace("spp =", "max_bounces = 17\nspp =");
    let e = Scene::from_toml(&text, "s.toml", ".")
        .unwrap_err()
        .to_string();
    assert!(e.contains("render.max_bounces") && e.contains("16"), "{e}");
}
