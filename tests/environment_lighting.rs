//! Environment lighting through SH basis terms and the exact direction term: the white furnace,
//! the Ramamoorthi–Hanrahan irradiance, convergence in the SH order against `direct`,
//! superposition, rotation, and the basis file.

mod common;
use common::*;
use glam::Vec3;
use relight::environment::LatLong;
use relight::lighting::EnvironmentSetting;
use relight::sh::ShRgb;
use relight::{render_direct, BasisSet, Lighting, NoProgress, Plan, Precision, Scene};
use std::f32::consts::PI;

const W: u32 = 32;
const H: u32 = 24;

/// `[environment]` with inline coefficients.
fn inline_sh(coefficients: &[Vec3], shadows: bool) -> String {
    let list: Vec<String> = coefficients.iter().map(|c| v(c.to_array())).collect();
    format!(
        "[environment]\nsh = [{}]\nshadows = {shadows}\n\n",
        list.join(", ")
    )
}

/// A lone sphere seen from the front: every ray that hits sees a convex, unoccluded surface.
fn sphere_scene(material: &str, env: &str, spp: u32, order: u32) -> Scene {
    let text = header(W, H, spp, "sobol", [0.0, 0.0, 4.0], [0.0; 3])
        .replace("spp =", &format!("sh_order = {order}\nspp ="))
        + material
        + &sphere([0.0; 3], 1.0, "m")
        + env;
    scene(&text)
}

/// The pixels whose samples all hit the sphere (the direction term's throughput is 0).
fn covered(basis: &BasisSet) -> Vec<(usize, usize)> {
    let b = basis
        .background
        .as_ref()
        .expect("an environment scene has a background");
    let mut out = Vec::new();
    for y in 0..H as usize {
        for x in 0..W as usize {
            if b.throughput[[y, x, 0]] == 0.0 {
                out.push((x, y));
            }
        }
    }
    out
}

/// L00 of a constant radiance `a`: a · ∫Y00 dω = a · √(4π).
fn constant(a: f32) -> Vec3 {
    Vec3::splat(a * (4.0 * PI).sqrt())
}

#[test]
fn white_furnace_inline_constant_environment() {
    // Closed form (no occlusion) and sampled (occlusion on; a lone convex sphere never occludes
    // itself) must both give radiance 1 on a white Lambertian sphere under radiance 1.
    for shadows in [false, true] {
        let scene = sphere_scene(
            &lambert("m", [1.0; 3]),
            &inline_sh(&[constant(1.0)], shadows),
            4,
            0,
        );
        let basis = basis(&scene);
        let image = basis.relight_rig(&basis.rig).unwrap();
        let pixels = covered(&basis);
        assert!(pixels.len() > 200);
        for &(x, y) in &pixels {
            let p = image.pixel(x as u32, y as u32);
            // Closed form: albedo/π · A0 · Y00 · √(4π) = 1 up to ~5 f32 roundings (3e-7). Sampled:
            // cosine sampling makes f·cos/pdf = albedo exactly, so band 0 is exact too; 1e-5
            // leaves room for the f64 → f32 rounding of the mean.
            assert!(
                p.iter().all(|c| (c - 1.0).abs() < 1e-5),
                "shadows = {shadows}: pixel ({x}, {y}) = {p:?}"
            );
        }
        // The background is the environment itself: radiance 1.
        let b = basis.background.as_ref().unwrap();
        assert_eq!(
            image.pixel(0, 0),
            [1.0; 3],
            "corner pixel sees only the environment"
        );
        assert_eq!(b.throughput[[0, 0, 0]], 1.0);
    }
}

#[test]
fn white_furnace_constant_map() {
    let dir = tempfile::tempdir().unwrap();
    let map = LatLong::constant(256, 128, Vec3::ONE);
    relight::environment::save_map(&map, &dir.path().join("white.exr")).unwrap();
    let env = "[environment]\nfile = \"white.exr\"\nshadows = false\n\n";
    let text = header(W, H, 1, "center", [0.0, 0.0, 4.0], [0.0; 3])
        .replace("spp =", "sh_order = 4\nspp =")
        + &lambert("m", [1.0; 3])
        + &sphere([0.0; 3], 1.0, "m")
        + env;
    let basis = basis(&scene_in(&text, dir.path()));
    let sh = &basis.rig.environment.as_ref().unwrap().sh;
    // Exact texel solid angles sum to 4π, so L00 is √(4π) to f64 → f32 rounding; the higher
    // bands of a constant vanish by symmetry except the zonal even ones, which carry only the
    // midpoint rule's error. The sphere's radiance errs by at most Σ_{l>0} A_l/π |Y_l0| |L_l0|.
    let leak: f32 = (1..=4usize)
        .map(|l| {
            (relight::sh::lambert_convolution(l) as f32 / PI)
                * 0.7
                * sh.coefficients[l * l + l].x.abs()
        })
        .sum();
    let image = basis.relight_rig(&basis.rig).unwrap();
    for (x, y) in covered(&basis) {
        let p = image.pixel(x as u32, y as u32);
        assert!(
            p.iter().all(|c| (c - 1.0).abs() <= leak + 1e-5),
            "pixel ({x}, {y}) = {p:?}, bound {leak}"
        );
    }
}

fn lighting_sh() -> Vec<Vec3> {
    // A positive order-2 lighting: strong constant, a gradient towards +x+y, some band 2.
    let mut c = vec![Vec3::ZERO; 9];
    c[0] = Vec3::new(3.0, 2.5, 2.0);
    c[1] = Vec3::new(0.6, 0.5, 0.3);
    c[3] = Vec3::new(0.8, 0.2, 0.4);
    c[4] = Vec3::new(0.2, 0.1, 0.05);
    c[6] = Vec3::new(-0.3, 0.2, 0.1);
    c[8] = Vec3::new(0.15, -0.1, 0.2);
    c
}

#[test]
fn order_two_irradiance_matches_ramamoorthi_hanrahan() {
    let albedo = [0.7, 0.5, 0.3];
    let sh = ShRgb::from_coefficients(lighting_sh()).unwrap();
    let scene = sphere_scene(
        &lambert("m", albedo),
        &inline_sh(&sh.coefficients, false),
        1,
        2,
    );
    let scene = Scene {
        render: relight::scene::RenderSettings {
            sampler: relight::scene::PixelSampler::Center,
            ..scene.render.clone()
        },
        ..scene
    };
    let basis = basis(&scene);
    let image = basis.relight_rig(&basis.rig).unwrap();
    let mut checked = 0;
    for (x, y) in covered(&basis) {
        let d = scene.camera.direction(x as f32 + 0.5, y as f32 + 0.5, W, H);
        let o = scene.camera.position;
        let b = o.dot(d);
        let t = -b - (b * b - o.length_squared() + 1.0).sqrt();
        let n = (o + d * t).normalize();
        let e = sh.irradiance(n);
        let p = image.pixel(x as u32, y as u32);
        for c in 0..3 {
            let want = albedo[c] / PI * e[c];
            // f32 normal (~3e-7) and 9-term f32 sums: 1e-5 relative to the irradiance scale.
            assert!(
                (p[c] - want).abs() <= 1e-5 * (albedo[c] / PI * e.max_element()),
                "({x}, {y}) c{c}: {} vs {want}",
                p[c]
            );
        }
        checked += 1;
    }
    assert!(checked > 200);
}

#[test]
fn sampled_transfer_is_unbiased_against_the_closed_form() {
    // Same lighting; occlusion on forces the sampled path (BRDF sampling). Its per-pixel error
    // is Monte-Carlo noise with mean zero: the mean error over the sphere must lie within
    // 5 standard errors of 0 (a 1-in-a-million false alarm for Gaussian noise).
    let sh = lighting_sh();
    let closed = basis(&sphere_scene(
        &lambert("m", [0.6; 3]),
        &inline_sh(&sh, false),
        16,
        2,
    ));
    let sampled = basis(&sphere_scene(
        &lambert("m", [0.6; 3]),
        &inline_sh(&sh, true),
        16,
        2,
    ));
    let (a, b) = (
        closed.relight_rig(&closed.rig).unwrap(),
        sampled.relight_rig(&sampled.rig).unwrap(),
    );
    let diffs: Vec<f64> = covered(&closed)
        .iter()
        .map(|&(x, y)| (b.pixel(x as u32, y as u32)[1] - a.pixel(x as u32, y as u32)[1]) as f64)
        .collect();
    let n = diffs.len() as f64;
    let mean = diffs.iter().sum::<f64>() / n;
    let sd = (diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(sd > 0.0, "the sampled path must actually sample");
    assert!(
        mean.abs() <= 5.0 * sd / n.sqrt(),
        "mean error {mean:e} vs standard error {:e}",
        sd / n.sqrt()
    );
}

/// A shadowed scene under a smooth sky (sun of radius 20°): the relit basis approaches `direct`
/// as the order grows.
#[test]
fn error_falls_as_the_order_rises() {
    let env = "[environment]\ntype = \"sky\"\nsun_direction = [0.5, 0.8, 0.3]\nsun_radius = 20.0\nsun_radiance = [4.0, 4.0, 3.5]\nshadows = true\n\n";
    let build = |order: u32, spp: u32| {
        let text = header(24, 18, spp, "sobol", [0.0, 2.5, 4.5], [0.0, 0.0, 0.0])
            .replace("spp =", &format!("sh_order = {order}\nspp ="))
            + &lambert("m", [0.7; 3])
            + &sphere([0.0, 0.0, 0.0], 0.8, "m")
            + &ground(-0.8, "m")
            + env;
        scene(&text)
    };
    let reference_scene = build(0, 1024);
    let reference = direct(&reference_scene);
    let rmse = |order: u32| {
        let scene = build(order, 256);
        let basis = basis(&scene);
        let image = basis.relight_rig(&basis.rig).unwrap();
        let (mut num, mut den) = (0.0f64, 0.0f64);
        for (a, b) in image.as_slice().iter().zip(reference.as_slice()) {
            num += ((a - b) as f64).powi(2);
            den += (*b as f64).powi(2);
        }
        (num / den).sqrt()
    };
    let errors: Vec<f64> = [0, 1, 2, 4, 8].iter().map(|&l| rmse(l)).collect();
    // Truncation dominates at low orders; by L = 8 the error must be well below L = 0..2's.
    assert!(
        errors[1] < errors[0] && errors[2] < errors[1] && errors[4] < errors[2],
        "relative RMSE per order {errors:?}"
    );
}

#[test]
fn environment_weights_superpose_and_scale_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let map_a = LatLong::from_fn(64, 32, |d| {
        Vec3::new(1.0 + d.x, 0.5 + d.y.max(0.0) * 3.0, 0.7)
    });
    let map_b = LatLong::from_fn(64, 32, |d| Vec3::new(0.2, 2.0 * (d.z * d.z), 1.0 + d.y));
    let sum = LatLong {
        data: map_a
            .data
            .iter()
            .zip(&map_b.data)
            .map(|(a, b)| *a + *b)
            .collect(),
        ..map_a.clone()
    };
    for (name, map) in [("a.exr", &map_a), ("b.exr", &map_b), ("ab.exr", &sum)] {
        relight::environment::save_map(map, &dir.path().join(name)).unwrap();
    }
    let text = header(W, H, 4, "sobol", [0.0, 0.5, 4.0], [0.0; 3])
        .replace("spp =", "sh_order = 3\nspp =")
        + &phong("m", [0.4, 0.3, 0.2], [0.3; 3], 20.0)
        + &sphere([0.0; 3], 1.0, "m")
        + "[environment]\nfile = \"a.exr\"\n";
    let basis = basis(&scene_in(&text, dir.path()));
    let with = |map: &LatLong, scale: f32| {
        let mut rig = basis.rig.clone();
        let setting = rig.environment.as_mut().unwrap();
        *setting = EnvironmentSetting {
            scale,
            ..EnvironmentSetting::new(
                &relight::light::EnvironmentSource::Map {
                    map: map.clone().into(),
                    origin: String::new(),
                },
                3,
            )
        };
        basis.relight_rig(&rig).unwrap().as_slice().to_vec()
    };
    // Homogeneity: scale 2^k is bit-exact, SH terms and direction term alike.
    let base = with(&map_a, 1.0);
    for k in [-12, -1, 3, 20] {
        let f = 2f32.powi(k);
        let scaled = with(&map_a, f);
        assert!(
            base.iter()
                .zip(&scaled)
                .all(|(a, b)| (a * f).to_bits() == b.to_bits()),
            "2^{k}"
        );
    }
    // Superposition: L_a + L_b within rounding. The projection sums 2048 texels in f64 and rounds
    // once (u); the relight adds 16 terms (γ_16) and the background one product; the final
    // a + b one more u: ≤ 20u of the magnitude, taken here as the larger image value.
    let (a, b, ab) = (base, with(&map_b, 1.0), with(&sum, 1.0));
    for i in 0..a.len() {
        let bound = 20.0 * U as f32 * (a[i].abs() + b[i].abs()).max(1e-6) * 4.0;
        assert!(
            (ab[i] - (a[i] + b[i])).abs() <= bound,
            "float {i}: {} vs {} + {}",
            ab[i],
            a[i],
            b[i]
        );
    }
    // Disabling the environment equals a basis without its terms and background, bit for bit.
    let mut off = basis.rig.clone();
    off.environment.as_mut().unwrap().enabled = false;
    let disabled = basis.relight_rig(&off).unwrap();
    assert!(
        disabled.as_slice().iter().all(|v| *v == 0.0),
        "no other light in the scene"
    );
}

#[test]
fn rotating_the_environment_by_360_degrees_reproduces_the_image() {
    let text = header(W, H, 4, "sobol", [0.0, 3.0, 0.5], [0.0, -1.0, 0.0])
        .replace("spp =", "sh_order = 6\nspp =")
        + &phong("m", [0.4, 0.3, 0.2], [0.3; 3], 20.0)
        + &sphere([0.0, -0.2, 0.0], 0.6, "m")
        + &ground(-1.0, "m")
        + "[environment]\ntype = \"sky\"\nsun_radius = 10.0\nsun_radiance = [50.0, 40.0, 30.0]\n";
    let basis = basis(&scene(&text));
    let reference = basis.relight_rig(&basis.rig).unwrap();
    for axis in ["[0.0, 1.0, 0.0]", "[1.0, 0.0, 0.0]", "[0.3, -0.5, 0.8]"] {
        let lighting = Lighting::from_toml(
            &format!("[environment]\nrotation = {{ axis = {axis}, degrees = 360.0 }}\n"),
            "l.toml",
        )
        .unwrap();
        let image = basis
            .relight_rig(&lighting.apply(&basis.rig).unwrap())
            .unwrap();
        let peak = reference
            .as_slice()
            .iter()
            .fold(0f32, |a, b| a.max(b.abs()));
        for (a, b) in image.as_slice().iter().zip(reference.as_slice()) {
            // cos 2π and sin 2π in f32 leave the matrix within ~2e-7 of I; each of the 49
            // coefficients moves by ~l·2e-7 of the largest, so pixels by ≤ 1e-4 of the peak.
            assert!((a - b).abs() <= 1e-4 * peak, "axis {axis}: {a} vs {b}");
        }
        let ninety = Lighting::from_toml(
            &format!("[environment]\nrotation = {{ axis = {axis}, degrees = 90.0 }}\n"),
            "l.toml",
        )
        .unwrap();
        let turned = basis
            .relight_rig(&ninety.apply(&basis.rig).unwrap())
            .unwrap();
        assert!(
            turned
                .as_slice()
                .iter()
                .zip(reference.as_slice())
                .any(|(a, b)| (a - b).abs() > 1e-2 * peak),
            "90° must change the image"
        );
    }
}

/// `rotation = { yaw, pitch, roll }` in a lighting file: a yaw alone relights exactly as the
/// same turn about +y given as axis and angle; the two forms cannot be mixed, and half of the
/// axis form is an error.
#[test]
fn yaw_pitch_roll_rotations_in_lighting_files() {
    let text = header(16, 12, 1, "sobol", [0.0, 3.0, 0.5], [0.0, -1.0, 0.0])
        .replace("spp =", "sh_order = 3\nspp =")
        + &lambert("m", [0.6; 3])
        + &sphere([0.0, -0.2, 0.0], 0.6, "m")
        + "[environment]\ntype = \"sky\"\n";
    let basis = basis(&scene(&text));
    let relit = |rotation: &str| {
        let lighting =
            Lighting::from_toml(&format!("[environment]\nrotation = {rotation}\n"), "l.toml")?;
        basis.relight_rig(&lighting.apply(&basis.rig)?)
    };
    let yaw = relit("{ yaw = 40.0 }").unwrap();
    assert_eq!(
        yaw,
        relit("{ axis = [0.0, 1.0, 0.0], degrees = 40.0 }").unwrap()
    );
    assert_ne!(
        yaw,
        relit("{ yaw = 40.0, pitch = 10.0 }").unwrap(),
        "pitch is not ignored"
    );
    for (rotation, message) in [
        (
            "{ yaw = 1.0, axis = [0.0, 1.0, 0.0], degrees = 2.0 }",
            "not both (`yaw`)",
        ),
        (
            "{ axis = [0.0, 1.0, 0.0] }",
            "`axis` and `degrees` go together",
        ),
        (
            "{}",
            "needs `axis` and `degrees`, or any of `yaw`, `pitch`, `roll`",
        ),
        (
            "{ roll = nan }",
            "`environment.rotation.roll`: must be a finite number",
        ),
    ] {
        let e = relit(rotation).unwrap_err().to_string();
        assert!(
            e.contains(message) && e.starts_with("l.toml:2:"),
            "{rotation}: {e}"
        );
    }
}

#[test]
fn environment_basis_file_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let text = header(W, H, 2, "sobol", [0.0, 0.5, 4.0], [0.0; 3]).replace("spp =", "sh_order = 2\nspp =")
        + &lambert("m", [0.6; 3])
        + &sphere([0.0; 3], 1.0, "m")
        + "[environment]\ntype = \"sky\"\nscale = 0.5\nrotation = { axis = [0.0, 1.0, 0.0], degrees = 30.0 }\nwindow = \"hanning\"\n";
    let basis = basis(&scene(&text));
    let path = dir.path().join("env.exr");
    basis.save(&path, Precision::F32).unwrap();
    let back = BasisSet::load(&path).unwrap();
    assert_eq!(
        back, basis,
        "layers, defaults, map and background all survive"
    );
    assert_eq!(back.layer_names()[..3], ["sh.0.0", "sh.1.-1", "sh.1.0"]);
    assert_eq!(
        back.relight_rig(&back.rig).unwrap(),
        basis.relight_rig(&basis.rig).unwrap()
    );
}

#[test]
fn lighting_file_changes_the_environment() {
    let text = header(W, H, 2, "sobol", [0.0, 0.5, 4.0], [0.0; 3])
        .replace("spp =", "sh_order = 2\nspp =")
        + &lambert("m", [0.6; 3])
        + &sphere([0.0; 3], 1.0, "m")
        + &inline_sh(&[constant(1.0)], false);
    let basis = basis(&scene(&text));
    let apply = |toml: &str| Lighting::from_toml(toml, "l.toml").and_then(|l| l.apply(&basis.rig));
    let doubled = basis
        .relight_rig(&apply("[environment]\nscale = 2.0\n").unwrap())
        .unwrap();
    let plain = basis.relight_rig(&basis.rig).unwrap();
    assert!(doubled
        .as_slice()
        .iter()
        .zip(plain.as_slice())
        .all(|(d, p)| *d == 2.0 * p));
    let green = apply(&format!(
        "[environment]\nsh = [{}]\n",
        v([0.0, 3.5449077, 0.0])
    ))
    .unwrap();
    let g = basis.relight_rig(&green).unwrap();
    assert!(g.pixel(16, 12)[0] == 0.0 && (g.pixel(16, 12)[1] - 0.6).abs() < 1e-5);
    let err = apply("[environment]\nshadows = true\n")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("re-render") && err.contains("environment.shadows"),
        "{err}"
    );
    let err = apply("[environment]\nfile = \"missing.exr\"\n")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("environment.file") && err.contains("missing.exr"),
        "{err}"
    );
    assert!(apply("[environment]\nenabled = false\n")
        .unwrap()
        .environment
        .unwrap()
        .coefficients()
        .iter()
        .all(|c| *c == Vec3::ZERO));
}

#[test]
fn the_plan_takes_the_closed_form_only_where_it_holds() {
    let env = |shadows: bool| inline_sh(&[constant(1.0)], shadows);
    let text = |shadows| {
        header(8, 6, 1, "sobol", [0.0, 0.0, 4.0], [0.0; 3])
            .replace("spp =", "sh_order = \"auto\"\nspp =")
            + &lambert("m", [0.5; 3])
            + &phong("p", [0.3; 3], [0.2; 3], 20.0)
            + &sphere([0.0; 3], 1.0, "m")
            + &env(shadows)
    };
    let plan = Plan::new(&scene(&text(false)));
    let env_plan = plan.environment.as_ref().unwrap();
    use relight::render::TransferPath::*;
    assert_eq!(env_plan.paths, [ClosedForm, Sampled]);
    assert_eq!(
        env_plan.order, 11,
        "auto for phong n = 20: ⌈√(2·20·ln 20)⌉ = 11 ({})",
        env_plan.order_reason
    );
    assert_eq!(
        Plan::new(&scene(&text(true))).environment.unwrap().paths,
        [Sampled, Sampled]
    );
    let lambert_only = header(8, 6, 1, "sobol", [0.0, 0.0, 4.0], [0.0; 3])
        .replace("spp =", "sh_order = \"auto\"\nspp =")
        + &lambert("m", [0.5; 3])
        + &sphere([0.0; 3], 1.0, "m")
        + &env(false);
    assert_eq!(
        Plan::new(&scene(&lambert_only)).environment.unwrap().order,
        2
    );
    assert!(Plan::new(&scene(&lambert_only))
        .to_string()
        .contains("closed form"));
}

/// `direct` combines map and BRDF sampling (MIS), so a sharp lobe under a broad sky converges:
/// a Phong sphere of exponent 2000 under a band-limited sky (bands ≤ 2, so the SH basis at
/// order 2 is exact up to its own sampling noise). Per-pixel noise σ of each renderer is
/// measured from two seeds; the two must agree within the combined noise (unbiased), and
/// `direct`'s noise must be small. The bound on it: the BRDF sample lands within ~1/√n = 0.02 rad
/// of the mirror direction, over which this sky changes by ≲ 2% relative, averaged over 16
/// samples → ≲ 0.5%; allow 2%. Sampling the map alone would hit the lobe's ~1/(2n) of the
/// sphere with probability ~1/4000 per sample: relative noise ~ √(4000/16) ≈ 16.
#[test]
fn direct_converges_on_sharp_lobes_by_multiple_importance_sampling() {
    let sky = [
        Vec3::new(1.5, 1.6, 1.9),
        Vec3::new(0.2, 0.1, 0.0),
        Vec3::new(0.6, 0.7, 0.9),
        Vec3::new(-0.1, 0.1, 0.2),
        Vec3::new(0.1, 0.0, -0.1),
        Vec3::new(0.0, 0.05, 0.1),
        Vec3::new(0.2, 0.2, 0.1),
        Vec3::new(-0.05, 0.0, 0.05),
        Vec3::new(0.1, -0.1, 0.0),
    ];
    let material = phong("m", [0.0; 3], [0.8; 3], 2000.0);
    let render = |seed: u32| {
        let mut s = sphere_scene(&material, &inline_sh(&sky, false), 16, 2);
        s.render.seed = seed as u64;
        let basis = basis(&s);
        let relit = basis.relight_rig(&basis.rig).unwrap();
        let direct = render_direct(&s, &Plan::new(&s), &s.rig(), &NoProgress).unwrap();
        (relit, direct, covered(&basis))
    };
    let ((relit_a, direct_a, pixels), (relit_b, direct_b, _)) = (render(1), render(2));
    let rms = |a: &relight::Image, b: &relight::Image| {
        let (mut num, mut den) = (0.0f64, 0.0f64);
        for &(x, y) in &pixels {
            for c in 0..3 {
                let (p, q) = (
                    a.pixel(x as u32, y as u32)[c] as f64,
                    b.pixel(x as u32, y as u32)[c] as f64,
                );
                num += (p - q).powi(2);
                den += q * q;
            }
        }
        (num / den).sqrt()
    };
    // Relative noise of one render of each kind: the two seeds differ by √2 σ.
    let sigma_direct = rms(&direct_a, &direct_b) / 2f64.sqrt();
    let sigma_relit = rms(&relit_a, &relit_b) / 2f64.sqrt();
    assert!(
        sigma_direct < 0.02,
        "direct's relative noise {sigma_direct}"
    );
    // Independent unbiased estimates differ by √(σd² + σr²) in RMS; 3× that for the spread of
    // an RMS over a few hundred pixels.
    let difference = rms(&direct_a, &relit_a);
    let bound = 3.0 * (sigma_direct.powi(2) + sigma_relit.powi(2)).sqrt();
    assert!(
        difference <= bound,
        "direct vs relit {difference}, noise bound {bound} (σ {sigma_direct}, {sigma_relit})"
    );
}
