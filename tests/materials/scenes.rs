//! Scenes: a sphere of each new material under a directional light, an ambient term and an
//! SH environment renders finite values, and its relit basis equals `direct`; the scene loader's
//! errors for the new keys; `sh_order = "auto"` for the new lobes.

use super::common::*;
use relight::lighting::Weight;
use relight::{render_direct, BasisSet, NoProgress, Plan, Scene, TermId};
use std::path::Path;

const BLINN: &str = "[[material]]\nname = \"s\"\ntype = \"blinn_phong\"\ndiffuse = [0.3, 0.2, 0.1]\nspecular = [0.5, 0.5, 0.5]\nexponent = 60.0\n\n";
const GOLD: &str = "[[material]]\nname = \"s\"\ntype = \"torrance_sparrow\"\ndistribution = \"ggx\"\nalpha = 0.2\neta = [0.18, 0.42, 1.37]\nk = [3.42, 2.35, 1.77]\n\n";
const PLASTIC: &str = "[[material]]\nname = \"s\"\ntype = \"torrance_sparrow\"\nmasking = \"v_groove\"\nalpha = 0.05\nior = 1.5\ndiffuse_reflectance = [0.6, 0.1, 0.1]\n\n";
const SMOOTH: &str = "[[material]]\nname = \"s\"\ntype = \"torrance_sparrow\"\nalpha = 1e-6\nior = 1.5\nspecular_reflectance = [0.5, 1.0, 1.0]\ndiffuse_reflectance = [0.2, 0.2, 0.2]\n\n";
const MEASURED: &str =
    "[[material]]\nname = \"s\"\ntype = \"measured\"\nfile = \"phong.binary\"\n\n";

/// A sphere of material `s` on a Lambertian ground, a sun, ambient light and an order-2 SH
/// environment with occlusion.
fn sphere_scene(material: &str) -> String {
    let sh: Vec<String> = (0..9)
        .map(|i| v([0.5 / (1 + i) as f32, 0.3, -0.1 * (i % 3) as f32]))
        .collect();
    header(20, 16, 3, "sobol", [0.0, 1.0, 4.0], [0.0, 0.0, 0.0])
        + material
        + &lambert("g", [0.5, 0.5, 0.5])
        + &sphere([0.0, 0.0, 0.0], 1.0, "s")
        + &ground(-1.0, "g")
        + &directional("sun", [-1.0, -1.5, -0.5], 2.0, [1.0, 0.9, 0.8])
        + &ambient([0.1, 0.1, 0.1])
        + &format!("[environment]\nsh = [{}]\nshadows = true\n", sh.join(", "))
}

/// Σ_k |w_k|·|B_k| per float, in f64.
fn magnitude(basis: &BasisSet, weights: &[Weight]) -> Vec<f64> {
    let n = basis.data.len() / basis.terms.len();
    let data = basis.data.as_slice().unwrap();
    (0..n)
        .map(|i| {
            weights
                .iter()
                .enumerate()
                .map(|(k, w)| (w[i % 3] as f64).abs() * (data[k * n + i] as f64).abs())
                .sum()
        })
        .collect()
}

fn check_scene(scene: &Scene, what: &str) {
    let plan = Plan::new(scene);
    assert!(plan.features.specular, "{what}: specular work planned");
    let basis = basis(scene);
    let per_term = basis.data.len() / basis.terms.len();
    for (k, term) in basis.terms.iter().enumerate() {
        let values = &basis.data.as_slice().unwrap()[k * per_term..(k + 1) * per_term];
        assert!(
            values.iter().all(|v| v.is_finite()),
            "{what}: {term:?} not finite"
        );
        if !matches!(term, TermId::Sh { .. }) {
            // Light and ambient terms are non-negative (SH lobes may be negative).
            assert!(
                values.iter().all(|&v| v >= 0.0),
                "{what}: {term:?} negative"
            );
        }
    }
    // The sun lights the sphere: some pixel above the ground's flat value.
    let sun = basis.term_image(0);
    assert!(sun.iter().any(|&v| v > 0.0), "{what}: sun term all zero");
    let sh00 = basis
        .terms
        .iter()
        .position(|t| *t == TermId::Sh { l: 0, m: 0 })
        .unwrap();
    assert!(
        basis.term_image(sh00).iter().any(|&v| v > 0.0),
        "{what}: sh.0.0 all zero"
    );

    // `direct` = relit basis within (K + 3)·u·Σ|w|B (tests/linearity.rs), the environment off
    // (the basis projects it to SH, `direct` samples the full map).
    let mut rig = basis.rig.clone();
    rig.environment.iter_mut().for_each(|e| e.enabled = false);
    let weights = rig.weights(&basis.terms);
    let relit = basis.relight(&weights).unwrap();
    let direct = render_direct(scene, &plan, &rig, &NoProgress).unwrap();
    let k = basis.terms.len() as f64;
    let scale = magnitude(&basis, &weights);
    for (i, (r, d)) in relit.as_slice().iter().zip(direct.as_slice()).enumerate() {
        let bound = (k + 3.0) * U * scale[i] + f32::MIN_POSITIVE as f64;
        assert!(
            (*r as f64 - *d as f64).abs() <= bound,
            "{what}: float {i}: relit {r} vs direct {d} (bound {bound:e})"
        );
    }
}

#[test]
fn spheres_of_every_new_material_render_and_relight_to_direct() {
    for (material, what) in [
        (BLINN, "blinn_phong"),
        (GOLD, "ggx gold"),
        (PLASTIC, "v_groove plastic"),
        (SMOOTH, "alpha 1e-6 coat"),
    ] {
        check_scene(&scene(&sphere_scene(material)), what);
    }
    let dir = tempfile::tempdir().unwrap();
    write_phong(dir.path());
    check_scene(&scene_in(&sphere_scene(MEASURED), dir.path()), "measured");
}

/// Writes the tabulated `phong5` into `dir` as `phong.binary`.
fn write_phong(dir: &Path) {
    let phong = super::measured::phong5();
    relight::material::write_merl(&dir.join("phong.binary"), |wo, wi| {
        phong.diffuse * std::f32::consts::FRAC_1_PI + phong.specular * phong.lobe(wo, wi)
    })
    .unwrap();
}

/// The loader's message for `material` (in a valid scene), which must name `key` on `line`.
fn load_error(material: &str, base: &Path) -> String {
    let text = sphere_scene(material);
    let e = Scene::from_toml(&text, "test.toml", base)
        .unwrap_err()
        .to_string();
    assert!(!e.contains('\n'), "{e}");
    e
}

/// The 1-based line of the first occurrence of `needle` in the scene built from `material`.
fn line_of(material: &str, needle: &str) -> usize {
    let text = sphere_scene(material);
    text[..text.find(needle).unwrap()].matches('\n').count() + 1
}

#[test]
fn bad_material_keys_are_located_errors() {
    let here = Path::new(".");
    let cases: [(String, &str, &str, &str); 9] = [
        (
            GOLD.replace("alpha = 0.2", "alpha = -0.5"),
            "alpha = -0.5",
            "material[0].alpha",
            "must be positive",
        ),
        (
            GOLD.replace("alpha = 0.2", "alpha = 1e-9"),
            "alpha = 1e-9",
            "material[0].alpha",
            "below the smallest roughness",
        ),
        (
            GOLD.replace("\"ggx\"", "\"phong\""),
            "distribution",
            "material[0].distribution",
            "unknown distribution 'phong' (beckmann, ggx)",
        ),
        (
            GOLD.replace("alpha = 0.2", "masking = \"smooth\""),
            "masking",
            "material[0].masking",
            "unknown masking 'smooth' (smith, v_groove)",
        ),
        (
            GOLD.replace("eta = [0.18, 0.42, 1.37]\n", ""),
            "[[material]]",
            "material[0].eta",
            "a conductor needs both `eta` and `k`",
        ),
        (
            PLASTIC.replace("ior = 1.5\n", ""),
            "[[material]]",
            "material[0].eta",
            "`eta` and `k` (a conductor) or `ior` (a dielectric)",
        ),
        (
            GOLD.replace("alpha = 0.2", "diffuse_reflectance = [0.5, 0.5, 0.5]"),
            "diffuse_reflectance",
            "material[0].diffuse_reflectance",
            "needs a dielectric coat",
        ),
        (
            GOLD.replace("alpha = 0.2", "exponent = 3.0"),
            "exponent",
            "material[0].exponent",
            "not a key of a torrance_sparrow material",
        ),
        (
            BLINN.replace("blinn_phong", "velvet"),
            "type = \"velvet\"",
            "material[0].type",
            "lambert, phong, blinn_phong, torrance_sparrow, gltf_pbr, measured",
        ),
    ];
    for (material, needle, key, message) in &cases {
        let e = load_error(material, here);
        let want = format!("test.toml:{}: `{key}`: ", line_of(material, needle));
        assert!(
            e.starts_with(&want) && e.contains(message),
            "{e}\nwanted {want}… {message}"
        );
    }
    // Both a conductor and a dielectric: the error is at `ior`.
    let both = GOLD.replace("alpha = 0.2", "ior = 1.5");
    let e = load_error(&both, here);
    assert!(
        e.contains("`material[0].ior`") && e.contains("not both"),
        "{e}"
    );
    // A measured file that is not there: named, located at `file`.
    let e = load_error(MEASURED, Path::new("/nonexistent"));
    let want = format!(
        "test.toml:{}: `material[0].file`: ",
        line_of(MEASURED, "file =")
    );
    assert!(e.starts_with(&want) && e.contains("phong.binary"), "{e}");
}

#[test]
fn auto_sh_order_follows_the_new_lobes() {
    let order = |material: &str, base: &Path| {
        let text =
            sphere_scene(material).replacen("[render]\n", "[render]\nsh_order = \"auto\"\n", 1);
        let scene = scene_in(&text, base);
        scene.sh_order()
    };
    let here = Path::new(".");
    // Blinn–Phong n = 60 ≈ Phong 15: ⌈√(2·15·ln 20)⌉ = ⌈9.48⌉ = 10.
    assert_eq!(order(BLINN, here).0, 10);
    // GGX α = 0.2: (2/0.04 − 2)/4 = 12: ⌈√(24 ln 20)⌉ = ⌈8.48⌉ = 9.
    assert_eq!(order(GOLD, here).0, 9);
    // α = 1e-6 would need thousands of bands: capped at 16.
    let (l, reason) = order(SMOOTH, here);
    assert!(l == 16 && reason.contains("capped"), "{l} {reason}");
    let dir = tempfile::tempdir().unwrap();
    write_phong(dir.path());
    let (l, reason) = order(MEASURED, dir.path());
    assert!(l == 8 && reason.contains("measured"), "{l} {reason}");
}
