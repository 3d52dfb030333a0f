//! Fluorescence (`fluorescent` materials): light absorbed in one channel and re-emitted in
//! another, carried by `cross1.`/`cross2.` terms whose weights are their source's with the
//! channels shifted, so the relight kernel keeps its per-channel weights.

mod common;
use common::*;
use relight::basis::{Layout, Precision};
use relight::basis::{Merger, Shard};
use relight::lighting::Weight;
use relight::render::{render_basis_with, RenderOptions};
use relight::{BasisSet, Plan, Scene, TermId};
use std::f32::consts::PI;

/// A fluorescent material `name` over the Lambertian `base` of `albedo`, re-emitting
/// `matrix[emitted][absorbed]`.
fn fluorescent(name: &str, base: [f32; 3], matrix: [[f32; 3]; 3]) -> String {
    let rows: Vec<String> = matrix.iter().map(|r| v(*r)).collect();
    lambert(&format!("{name}_base"), base)
        + &format!(
            "[[material]]\nname = \"{name}\"\ntype = \"fluorescent\"\nbase = \"{name}_base\"\nreradiation = [{}]\n\n",
            rows.join(", ")
        )
}

const BASE: [f32; 3] = [0.2, 0.1, 0.05];
/// Red re-emitted as 0.5 green and 0.1 blue, green as 0.3 blue (columns ≤ 1 − BASE).
const M: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.1, 0.3, 0.0]];

/// A fluorescent square filling the view, lit head-on by a sun of irradiance 2.
fn patch_scene() -> Scene {
    let text = header(8, 6, 1, "center", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
        + &fluorescent("glow", BASE, M)
        + &quad([-2.0, -2.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0], "glow")
        + &directional("sun", [0.0, 0.0, -1.0], 2.0, [1.0, 1.0, 1.0]);
    scene(&text)
}

/// Under a pure red sun the patch returns `(BASE_r + M[c][r])·E/π` in channel c: green and
/// blue where the source has none ("more light of a colour than the source has"); under pure
/// green, `M[c][g]`. Checked on the relit basis and on `direct`. Tolerance: a few f32
/// roundings of values near 0.3 (products, a cosine of 1, the sum of 5 terms): 1e-6.
#[test]
fn a_patch_under_pure_red_re_emits_by_the_matrix() {
    let scene = patch_scene();
    let basis = basis(&scene);
    let plan = Plan::new(&scene);
    for (input, color) in [(0, "[1.0, 0.0, 0.0]"), (1, "[0.0, 1.0, 0.0]")] {
        let lighting =
            relight::Lighting::from_toml(&format!("[light.sun]\ncolor = {color}\n"), "l.toml")
                .unwrap();
        let rig = lighting.apply(&basis.rig).unwrap();
        let relit = basis.relight_rig(&rig).unwrap();
        let direct = relight::render_direct(&scene, &plan, &rig, &relight::NoProgress).unwrap();
        for c in 0..3 {
            let own = if c == input { BASE[c] } else { 0.0 };
            let expected = (own + M[c][input]) * 2.0 / PI;
            for image in [&relit, &direct] {
                let got = image.data[[3, 4, c]];
                assert!(
                    (got - expected).abs() <= 1e-6,
                    "input {input}, channel {c}: {got} vs {expected}"
                );
            }
        }
    }
}

/// Fluorescent spheres (the `black_light` preset over a Phong base, and a matrix that moves
/// every channel) beside a plain one, lit by a point light, a quad area light and occluded
/// ambient, with 3 bounces: under any light colours the relit basis equals `direct` within the
/// rounding bound of `tests/linearity.rs`, and the cross terms carry light.
#[test]
fn relit_equals_direct_under_any_light_colour() {
    let text = header(24, 16, 4, "sobol", [0.0, 1.0, 5.0], [0.0, 0.3, 0.0])
        .replace("spp =", "max_bounces = 3\nspp =")
        + &phong("paper", [0.6, 0.6, 0.1], [0.04, 0.04, 0.04], 30.0)
        + "[[material]]\nname = \"marker\"\ntype = \"fluorescent\"\nbase = \"paper\"\npreset = \"black_light\"\n\n"
        + &fluorescent("mix", [0.3, 0.3, 0.3], [[0.1, 0.2, 0.3], [0.3, 0.1, 0.2], [0.2, 0.3, 0.1]])
        + &lambert("white", [0.8, 0.8, 0.8])
        + &ground(-1.0, "white")
        + &sphere([-1.1, 0.0, 0.0], 0.8, "marker")
        + &sphere([0.9, 0.0, 0.0], 0.8, "mix")
        + &sphere([0.0, 0.3, -1.5], 0.6, "white")
        + &point("key", [2.0, 3.0, 3.0], 30.0, [1.0, 1.0, 1.0], [0.0, 0.0, 1.0])
        + "[[light]]\nname = \"panel\"\ntype = \"quad\"\ncorner = [-1.0, 3.0, -0.5]\nu = [2.0, 0.0, 0.0]\nv = [0.0, 0.0, 1.0]\nradiance = 2.0\n\n"
        + "[ambient]\ncolor = [0.1, 0.1, 0.1]\nocclusion = true\n";
    let scene = scene(&text);
    let basis = basis(&scene);
    let crosses = basis
        .terms
        .iter()
        .filter(|t| matches!(t, TermId::Cross { .. }))
        .count();
    assert_eq!(
        crosses, 6,
        "every term's light reaches a fluorescent sphere"
    );
    for k in 0..basis.terms.len() {
        assert!(
            basis.term_image(k).iter().any(|&v| v > 0.0),
            "{:?}",
            basis.terms[k]
        );
    }
    for lighting in [
        "[light.key]\ncolor = [0.0, 0.0, 1.0]\n[light.panel]\ncolor = [1.0, 0.0, 0.0]\n",
        "[light.key]\ncolor = [0.9, 0.2, 0.5]\nintensity = 7.0\n[ambient]\ncolor = [0.0, 0.3, 0.0]\n",
        "[light.panel]\nenabled = false\n[light.key]\ncolor = [0.1, 1.0, 0.3]\n",
    ] {
        let lit = assert_relit_equals_direct(&scene, &basis, lighting);
        assert!(lit > 24 * 16, "{lit} values lit");
    }
}

/// Under a uniform environment of radiance L in red only (inline SH of order 0, unoccluded),
/// a fluorescent sphere returns `(BASE + M)[c][r]·L` in channel c: the white furnace with
/// channels crossed. The sampled transfer is exact here (cosine sampling of a Lambertian base:
/// every sample weighs the albedo), so the tolerance is rounding: 1e-5 relative of the SH
/// coefficient 2√π·L times Y₀₀ and the kernel's sums. `direct`, which samples the map, agrees
/// within its noise.
#[test]
fn a_red_furnace_lights_green_by_the_matrix() {
    let l = 3.0f32;
    let c00 = 2.0 * PI.sqrt() * l;
    let text = header(9, 9, 2, "sobol", [0.0, 0.0, 4.0], [0.0, 0.0, 0.0])
        .replace("spp =", "sh_order = 0\nspp =")
        + &fluorescent("glow", BASE, M)
        + &sphere([0.0, 0.0, 0.0], 1.0, "glow")
        + &format!("[environment]\nsh = [[{c00:?}, 0.0, 0.0]]\nshadows = false\n");
    let mut scene = scene(&text);
    let basis = basis(&scene);
    let image = basis.relight_rig(&basis.rig).unwrap();
    let expected = |c: usize| (if c == 0 { BASE[0] } else { 0.0 } + M[c][0]) * l;
    for c in 0..3 {
        let got = image.data[[4, 4, c]];
        assert!(
            (got - expected(c)).abs() <= 1e-5 * l,
            "channel {c}: {got} vs {}",
            expected(c)
        );
    }
    // `direct` samples the map and the BRDF (MIS), a Monte-Carlo estimate: over 8 seeds its
    // mean is within 4 standard errors of the closed form (plus the f32 rounding above).
    let plan = Plan::new(&scene);
    scene.render.spp = 16;
    let samples: Vec<[f32; 3]> = (0..8)
        .map(|seed| {
            scene.render.seed = seed;
            let image =
                relight::render_direct(&scene, &plan, &basis.rig, &relight::NoProgress).unwrap();
            [0, 1, 2].map(|c| image.data[[4, 4, c]])
        })
        .collect();
    for c in 0..3 {
        let n = samples.len() as f32;
        let mean = samples.iter().map(|s| s[c]).sum::<f32>() / n;
        let var = samples.iter().map(|s| (s[c] - mean).powi(2)).sum::<f32>() / (n - 1.0);
        let bound = 4.0 * (var / n).sqrt() + 1e-5 * l;
        assert!(
            (mean - expected(c)).abs() <= bound,
            "direct, channel {c}: {mean} vs {} (bound {bound})",
            expected(c)
        );
    }
}

/// The scene of [`patch_scene`] with a second sun from behind the patch (it reaches no
/// fluorescent surface the camera sees): after the render it has no cross terms, and `info`'s
/// source, the plan, still listed them.
#[test]
fn a_light_that_reaches_no_fluorescent_surface_gets_no_cross_terms() {
    let text = header(8, 6, 1, "center", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
        + &fluorescent("glow", BASE, M)
        + &quad([-2.0, -2.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0], "glow")
        + &directional("sun", [0.0, 0.0, -1.0], 2.0, [1.0, 1.0, 1.0])
        + &directional("behind", [0.0, 0.0, 1.0], 2.0, [1.0, 1.0, 1.0]);
    let scene = scene(&text);
    assert_eq!(Plan::new(&scene).terms.len(), 6);
    let basis = basis(&scene);
    let names = basis.layer_names();
    assert_eq!(
        names,
        [
            "light.sun",
            "light.behind",
            "cross1.light.sun",
            "cross2.light.sun"
        ]
    );
}

/// Without a fluorescent material (or with one that keeps every channel to itself) a scene
/// has exactly the terms it had before, and its basis the same bits as the plain material's.
#[test]
fn a_scene_without_crossing_fluorescence_has_its_plain_terms() {
    let with = |material: String| {
        scene(
            &(header(12, 8, 2, "sobol", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
                + &material
                + &sphere([0.0, 0.0, 0.0], 1.0, "glow")
                + &point(
                    "key",
                    [1.0, 2.0, 3.0],
                    10.0,
                    [1.0, 0.5, 0.2],
                    [0.0, 0.0, 1.0],
                )
                + &ambient([0.1, 0.1, 0.1])),
        )
    };
    let plain = with(lambert("glow", [0.3, 0.2, 0.1]));
    let diagonal = with(fluorescent(
        "glow",
        [0.1, 0.1, 0.1],
        [[0.2, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.0]],
    ));
    let (a, b) = (Plan::new(&plain), Plan::new(&diagonal));
    assert_eq!(a.shifts, 1);
    assert_eq!(a.terms, b.terms);
    assert!(a.terms.iter().all(|t| t.id.source().is_some()));
    let (ba, bb) = (basis(&plain), basis(&diagonal));
    assert_eq!(ba.terms, bb.terms);
    // The same albedo (0.1 + 0.2, 0.1 + 0.1, 0.1) = (0.3, 0.2, 0.1) both ways, but reached by
    // different f32 operations: the ambient term's base + diag sum (one rounding, u), the
    // light's `base/π + diag/π` against `albedo/π` (two products and a sum against one
    // product: 3u), each then times the same cosine and falloff (same roundings both ways).
    // So at most 4u relative apart from the rounding of the inputs 0.1, 0.2, 0.3 themselves,
    // which `0.1 + 0.2 = 0.3` in f32 misses by one ulp (2u): 8u = 4ε covers both.
    for (x, y) in ba.data.iter().zip(bb.data.iter()) {
        assert!((x - y).abs() <= 4.0 * f32::EPSILON * x.abs(), "{x} vs {y}");
    }
}

/// Shards of a fluorescent scene merge into the whole render bit for bit (the cross terms
/// are dropped only once the basis is whole), and a basis file keeps the cross terms.
#[test]
fn shards_merge_and_files_keep_cross_terms() {
    let text = header(40, 20, 2, "sobol", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
        + &fluorescent("glow", BASE, M)
        + &lambert("grey", [0.5, 0.5, 0.5])
        + &sphere([-0.6, 0.0, 0.0], 0.5, "glow")
        + &sphere([0.6, 0.0, 0.0], 0.5, "grey")
        + &point(
            "left",
            [-2.0, 0.0, 1.0],
            5.0,
            [1.0, 1.0, 1.0],
            [0.0, 0.0, 1.0],
        )
        + &point(
            "right",
            [2.0, 0.0, -0.2],
            5.0,
            [1.0, 1.0, 1.0],
            [0.0, 0.0, 1.0],
        );
    let scene = scene(&text);
    let plan = Plan::new(&scene);
    let whole = basis(&scene);
    let mut merger = None::<Merger>;
    for i in 0..3 {
        let options = RenderOptions {
            shard: Some(Shard { index: i, count: 3 }),
            checkpoints: None,
        };
        let (part, _) = render_basis_with(&scene, &plan, &options, &relight::NoProgress).unwrap();
        assert_eq!(
            part.terms.len(),
            plan.terms.len(),
            "a shard keeps every term"
        );
        let name = format!("part{i}");
        match &mut merger {
            None => merger = Some(Merger::new(&name, part).unwrap()),
            Some(m) => m.add(&name, part).unwrap(),
        }
    }
    let merged = merger.unwrap().finish().unwrap();
    assert_eq!(merged.terms, whole.terms);
    let bits = |b: &BasisSet| b.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&merged), bits(&whole));
    assert!(
        whole.terms.len() < plan.terms.len(),
        "the right light's crosses are zero"
    );

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.exr");
    for layout in [Layout::Multipart, Layout::Single] {
        whole.save_as(&path, Precision::F32, layout).unwrap();
        let loaded = BasisSet::load(&path).unwrap();
        assert_eq!(loaded.terms, whole.terms, "{layout:?}");
        let weights: Vec<Weight> = loaded.default_weights();
        assert_eq!(weights, whole.default_weights());
        assert_eq!(bits(&loaded), bits(&whole));
    }
}

/// Bad fluorescent materials are one-line errors naming the key.
#[test]
fn bad_fluorescent_materials_are_refused_by_key() {
    let head = header(4, 4, 1, "center", [0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
        + &lambert("paper", [0.7, 0.7, 0.7])
        + "[[material]]\nname = \"mirror\"\ntype = \"mirror\"\nreflectance = [0.9, 0.9, 0.9]\n\n";
    let tail =
        "[[shape]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"f\"\n";
    for (material, key, says) in [
        (
            "base = \"nothing\"\npreset = \"black_light\"",
            "material[2].base",
            "no material is called 'nothing'",
        ),
        (
            "base = \"mirror\"\npreset = \"black_light\"",
            "material[2].base",
            "is a mirror",
        ),
        (
            "base = \"f\"\npreset = \"black_light\"",
            "material[2].base",
            "fluorescent itself",
        ),
        (
            "preset = \"black_light\"",
            "material[2].base",
            "missing required key",
        ),
        (
            "base = \"paper\"\npreset = \"uv\"",
            "material[2].preset",
            "unknown preset 'uv'",
        ),
        (
            "base = \"paper\"",
            "material[2].reradiation",
            "missing required key",
        ),
        (
            "base = \"paper\"\nreradiation = [[0.0, 0.0, 0.0]]",
            "material[2].reradiation",
            "3 rows",
        ),
        (
            "base = \"paper\"\nreradiation = [[0.0, 0.0, 0.0], [0.0, -0.1, 0.0], [0.0, 0.0, 0.0]]",
            "material[2].reradiation",
            "must not be negative",
        ),
        // Of absorbed blue, 0.7 reflected + 0.6 re-emitted: light from nothing.
        (
            "base = \"paper\"\npreset = \"black_light\"",
            "material[2].reradiation",
            "past 1",
        ),
        (
            "base = \"paper\"\nalbedo = [0.1, 0.1, 0.1]\npreset = \"black_light\"",
            "material[2].albedo",
            "not a key of a fluorescent material",
        ),
    ] {
        let text = format!(
            "{head}[[material]]\nname = \"f\"\ntype = \"fluorescent\"\n{material}\n\n{tail}"
        );
        let e = Scene::from_toml(&text, "s.toml", ".")
            .unwrap_err()
            .to_string();
        assert!(e.contains(key) && e.contains(says), "{material}: {e}");
        assert!(!e.contains('\n'), "one line: {e}");
    }
}
