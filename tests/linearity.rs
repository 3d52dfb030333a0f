//! Superposition and homogeneity, as properties over random small scenes (proptest, 256 cases
//! each): random spheres of Lambert, Phong, subsurface (dipole, optionally coated) and
//! fluorescent materials on a ground plane, 1–4 point and
//! directional lights with random attenuation, an optional ambient term.

mod common;
use common::*;
use ndarray::Axis;
use proptest::prelude::*;
use relight::lighting::Weight;
use relight::material::shift_channels;
use relight::{render_direct, BasisSet, NoProgress, Plan, Scene};

#[derive(Clone, Debug)]
enum MaterialSpec {
    Lambert([f32; 3]),
    Phong([f32; 3], [f32; 3], f32),
    /// A preset of the paper's table (by index), millimetres per unit, a coat's roughness.
    Subsurface(usize, f32, Option<f32>),
    /// A Lambertian base's albedo and the re-emission shares as fractions of what each
    /// absorbed channel leaves (so every column sums to at most 1).
    Fluorescent([f32; 3], [[f32; 3]; 3]),
}

#[derive(Clone, Debug)]
enum LightSpec {
    Point([f32; 3], f32, [f32; 3], [f32; 3]),
    Directional([f32; 3], f32, [f32; 3]),
}

#[derive(Clone, Debug)]
struct SceneSpec {
    materials: Vec<MaterialSpec>,
    spheres: Vec<([f32; 3], f32, usize)>,
    lights: Vec<LightSpec>,
    ambient: Option<[f32; 3]>,
    /// Inline order-1 SH coefficients (4 RGB triples) and whether the transfer is occluded.
    environment: Option<(Vec<[f32; 3]>, bool)>,
    spp: u32,
}

fn rgb(lo: f32, hi: f32) -> impl Strategy<Value = [f32; 3]> {
    [lo..hi, lo..hi, lo..hi]
}

fn material() -> impl Strategy<Value = MaterialSpec> {
    prop_oneof![
        rgb(0.0, 1.0).prop_map(MaterialSpec::Lambert),
        (rgb(0.0, 0.6), rgb(0.0, 0.4), 1.0f32..200.0)
            .prop_map(|(d, s, n)| MaterialSpec::Phong(d, s, n)),
        (0usize..12, 1.0f32..100.0, prop::option::of(0.05f32..0.5))
            .prop_map(|(p, s, c)| MaterialSpec::Subsurface(p, s, c)),
        (
            rgb(0.0, 0.6),
            [rgb(0.0, 0.33), rgb(0.0, 0.33), rgb(0.0, 0.33)]
        )
            .prop_map(|(a, m)| MaterialSpec::Fluorescent(a, m)),
    ]
}

fn light() -> impl Strategy<Value = LightSpec> {
    let attenuation = prop_oneof![
        Just([0.0, 0.0, 1.0]),
        Just([1.0, 0.0, 0.0]),
        rgb(0.0, 1.0).prop_map(|a| [a[0] + 0.01, a[1], a[2]])
    ];
    prop_oneof![
        (
            [-4.0f32..4.0, 1.0f32..5.0, -4.0f32..4.0],
            0.0f32..100.0,
            rgb(0.0, 1.0),
            attenuation
        )
            .prop_map(|(p, i, c, a)| LightSpec::Point(p, i, c, a)),
        (
            [-1.0f32..1.0, -1.0f32..-0.1, -1.0f32..1.0],
            0.0f32..10.0,
            rgb(0.0, 1.0)
        )
            .prop_map(|(d, e, c)| LightSpec::Directional(d, e, c)),
    ]
}

fn scene_spec() -> impl Strategy<Value = SceneSpec> {
    (
        prop::collection::vec(material(), 1..3),
        prop::collection::vec(
            (
                [-2.0f32..2.0, -0.5f32..1.5, -2.0f32..2.0],
                0.2f32..1.0,
                0usize..3,
            ),
            1..4,
        ),
        prop::collection::vec(light(), 1..5),
        prop::option::of(rgb(0.0, 0.3)),
        prop::option::of((prop::collection::vec(rgb(-1.0, 1.0), 4), any::<bool>())),
        1u32..4,
    )
        .prop_map(
            |(materials, spheres, lights, ambient, environment, spp)| SceneSpec {
                materials,
                spheres,
                lights,
                ambient,
                environment,
                spp,
            },
        )
}

/// 19×13: not a multiple of the 16-pixel tile, nor of the kernel's 8-pixel vector step.
fn build(spec: &SceneSpec) -> Scene {
    let mut text = header(19, 13, spec.spp, "sobol", [0.0, 2.0, 6.0], [0.0, 0.0, 0.0]);
    for (i, m) in spec.materials.iter().enumerate() {
        text += &match *m {
            MaterialSpec::Lambert(a) => lambert(&format!("m{i}"), a),
            MaterialSpec::Phong(d, s, n) => phong(&format!("m{i}"), d, s, n),
            MaterialSpec::Subsurface(p, scale, coat) => subsurface(
                &format!("m{i}"),
                relight::material::subsurface::PRESETS[p].name,
                scale,
                coat,
            ),
            MaterialSpec::Fluorescent(a, m) => {
                let rows: Vec<String> = (0..3)
                    .map(|j| v([0, 1, 2].map(|i| m[j][i] * (1.0 - a[i]))))
                    .collect();
                lambert(&format!("m{i}_base"), a)
                    + &format!(
                        "[[material]]\nname = \"m{i}\"\ntype = \"fluorescent\"\nbase = \"m{i}_base\"\nreradiation = [{}]\n\n",
                        rows.join(", ")
                    )
            }
        };
    }
    text += &ground(-1.0, "m0");
    for &(c, r, m) in &spec.spheres {
        text += &sphere(c, r, &format!("m{}", m % spec.materials.len()));
    }
    for (i, l) in spec.lights.iter().enumerate() {
        text += &match *l {
            LightSpec::Point(p, intensity, c, a) => point(&format!("l{i}"), p, intensity, c, a),
            LightSpec::Directional(d, e, c) => directional(&format!("l{i}"), d, e, c),
        };
    }
    if let Some(a) = spec.ambient {
        text += &ambient(a);
    }
    if let Some((sh, shadows)) = &spec.environment {
        let list: Vec<String> = sh.iter().map(|c| v(*c)).collect();
        text = text.replace("spp =", "sh_order = 1\nspp =");
        text += &format!(
            "[environment]\nsh = [{}]\nshadows = {shadows}\n",
            list.join(", ")
        );
    }
    scene(&text)
}

fn relit(basis: &BasisSet, weights: &[Weight]) -> Vec<f32> {
    basis.relight(weights).unwrap().as_slice().to_vec()
}

/// Σ_k |w_k| · |B_k| per float of the image, in f64: the scale of every rounding bound below.
fn magnitude(basis: &BasisSet, weight_sets: &[&[Weight]]) -> Vec<f64> {
    let n = basis.data.len() / basis.terms.len();
    let data = basis.data.as_slice().unwrap();
    (0..n)
        .map(|i| {
            let mut s = 0.0;
            for weights in weight_sets {
                for (k, w) in weights.iter().enumerate() {
                    s += (w[i % 3] as f64).abs() * (data[k * n + i] as f64).abs();
                }
            }
            s
        })
        .collect()
}

fn weights_strategy(k: usize) -> impl Strategy<Value = Vec<Weight>> {
    prop::collection::vec(rgb(-10.0, 10.0), k)
}

/// Weights of the basis's terms from weights of its sources (the terms of a light of their
/// own, first in the basis): a cross term takes its source's, channels shifted.
fn expand(basis: &BasisSet, sources: &[Weight]) -> Vec<Weight> {
    basis
        .terms
        .iter()
        .map(|t| {
            let (of, shift) = t.of();
            let k = basis.terms.iter().position(|s| *s == of).unwrap();
            shift_channels(sources[k].into(), shift).to_array()
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Scaling every weight by 2^k scales every product and partial sum exactly.
    #[test]
    fn scaling_weights_by_a_power_of_two_is_bit_exact(spec in scene_spec(), k in -30i32..=30) {
        let basis = basis(&build(&spec));
        let weights = basis.default_weights();
        let factor = 2f32.powi(k);
        let scaled: Vec<Weight> = weights.iter().map(|w| w.map(|c| c * factor)).collect();
        let (a, b) = (relit(&basis, &weights), relit(&basis, &scaled));
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            prop_assert_eq!((x * factor).to_bits(), y.to_bits(), "float {} : {} · 2^{} vs {}", i, x, k, y);
        }
        // The same through the rig, direction term included: every intensity, the ambient
        // colour and the environment scale times 2^k.
        let mut rig = basis.rig.clone();
        rig.lights.iter_mut().for_each(|l| l.intensity *= factor);
        rig.ambient.iter_mut().for_each(|a| a.color *= factor);
        rig.environment.iter_mut().for_each(|e| e.scale *= factor);
        let (a, b) = (basis.relight_rig(&basis.rig).unwrap(), basis.relight_rig(&rig).unwrap());
        for (x, y) in a.as_slice().iter().zip(b.as_slice()) {
            prop_assert_eq!((x * factor).to_bits(), y.to_bits());
        }
    }

    /// Disabling the environment gives, bit for bit, the image of a basis without its SH terms
    /// and direction term.
    #[test]
    fn disabling_the_environment_equals_omitting_its_terms(spec in scene_spec()) {
        let basis = basis(&build(&spec));
        let mut rig = basis.rig.clone();
        rig.environment.iter_mut().for_each(|e| e.enabled = false);
        let keep: Vec<usize> = (0..basis.terms.len()).filter(|&k| !matches!(basis.terms[k].of().0, relight::TermId::Sh { .. })).collect();
        let without = BasisSet {
            terms: keep.iter().map(|&k| basis.terms[k]).collect(),
            data: basis.data.select(Axis(0), &keep),
            background: None,
            ..basis.clone()
        };
        let bits = |b: &BasisSet, r: &relight::Rig| b.relight_rig(r).unwrap().as_slice().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&basis, &rig), bits(&without, &without.rig));
    }

    /// relight(w1 + w2) = relight(w1) + relight(w2) within the rounding bound.
    /// Bound: each relight of K terms errs by at most γ_K · Σ|w B| (γ_K = K·u/(1 − K·u) ≤ 1.01·K·u
    /// here), forming w1 + w2 in f32 adds u · Σ|w1 + w2||B|, and the final sum R1 + R2 one more
    /// u · |R1 + R2|. All are ≤ (2K + 3)·1.01·u · Σ_k (|w1_k| + |w2_k|)|B_k|. A product that
    /// lands among the subnormals errs absolutely instead, by at most 2⁻¹⁵⁰ (half the smallest
    /// subnormal; sums of subnormals are exact): 3K products, so 3K·2⁻¹⁵⁰ more. (Subsurface
    /// light far along the dipole's tail is that small.)
    #[test]
    fn superposition_of_weights_within_rounding_bound(
        (spec, w1, w2) in scene_spec().prop_flat_map(|s| {
            let k = s.lights.len() + s.ambient.is_some() as usize + 4 * s.environment.is_some() as usize;
            (Just(s), weights_strategy(k), weights_strategy(k))
        })
    ) {
        let basis = basis(&build(&spec));
        let (w1, w2) = (expand(&basis, &w1), expand(&basis, &w2));
        let sum: Vec<Weight> = w1.iter().zip(&w2).map(|(a, b)| [a[0] + b[0], a[1] + b[1], a[2] + b[2]]).collect();
        let (r12, r1, r2) = (relit(&basis, &sum), relit(&basis, &w1), relit(&basis, &w2));
        let k = basis.terms.len() as f64;
        let scale = magnitude(&basis, &[&w1, &w2]);
        for i in 0..r12.len() {
            let bound = (2.0 * k + 3.0) * 1.01 * U * scale[i] + 3.0 * k * 2f64.powi(-150);
            let err = (r12[i] as f64 - (r1[i] + r2[i]) as f64).abs();
            prop_assert!(err <= bound, "float {}: {} vs {} + {} (err {:e} > bound {:e})", i, r12[i], r1[i], r2[i], err, bound);
        }
    }

    /// `direct` equals the relit basis within the rounding bound, not Monte-Carlo noise.
    /// Both sum the same f32 estimates e_{k,s} (same samples, same code). The basis stores
    /// B_k = fl32(mean_s e_{k,s}) (one rounding: u·B_k; the f64 sum adds < 2⁻⁴⁰ relative); the
    /// kernel adds γ_K·Σ|w_k|B_k; direct rounds its f64 result once: u·|D| ≤ u·Σ|w_k|B_k·(1 + u).
    /// Total ≤ (K + 3)·u·Σ_k |w_k| B_k, with margin for the O(u²) terms.
    #[test]
    fn direct_equals_relit_basis_within_rounding_bound(spec in scene_spec(), enabled in prop::collection::vec(any::<bool>(), 5)) {
        let scene = build(&spec);
        let basis = basis(&scene);
        let mut rig = basis.rig.clone();
        for (light, &on) in rig.lights.iter_mut().zip(&enabled) {
            light.enabled = on;
        }
        // The environment is SH in the basis but the full map in `direct`: compare without it.
        rig.environment.iter_mut().for_each(|e| e.enabled = false);
        let weights = rig.weights(&basis.terms);
        let relit = relit(&basis, &weights);
        let direct = render_direct(&scene, &Plan::new(&scene), &rig, &NoProgress).unwrap();
        let k = basis.terms.len() as f64;
        let scale = magnitude(&basis, &[&weights]);
        for (i, (r, d)) in relit.iter().zip(direct.as_slice()).enumerate() {
            let bound = (k + 3.0) * U * scale[i] + f32::MIN_POSITIVE as f64;
            let err = (*r as f64 - *d as f64).abs();
            prop_assert!(err <= bound, "float {}: relit {} vs direct {} (err {:e} > bound {:e})", i, r, d, err, bound);
        }
    }

    /// Disabling a light gives, bit for bit, the image of a basis without that light's term.
    #[test]
    fn disabling_a_light_equals_omitting_its_term(spec in scene_spec(), pick in any::<prop::sample::Index>()) {
        let basis = basis(&build(&spec));
        let j = pick.index(basis.rig.lights.len());
        let mut rig = basis.rig.clone();
        rig.lights[j].enabled = false;
        let with_disabled = relit(&basis, &rig.weights(&basis.terms));
        let keep: Vec<usize> = (0..basis.terms.len()).filter(|&k| basis.terms[k].of().0 != relight::TermId::Light(j)).collect();
        let without = BasisSet {
            terms: keep.iter().map(|&k| basis.terms[k]).collect(),
            data: basis.data.select(Axis(0), &keep),
            ..basis.clone()
        };
        let omitted = relit(&without, &without.default_weights());
        prop_assert_eq!(
            with_disabled.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            omitted.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
}
