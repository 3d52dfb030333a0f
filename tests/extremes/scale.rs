//! Intensities and weights from 1e-30 to 1e30: the relit image of scaled lights is the scaled
//! ordinary image (bit-exact for powers of two; within one extra rounding per product for
//! powers of ten), also after an EXR round trip; values that overflow f32 become ±Inf (NaN only
//! as Inf − Inf), which `save_image` refuses; f16 output that would overflow is an error.

use super::*;
use relight::io::{read_exr_rgb, save_image};
use relight::{render_direct, NoProgress, Plan, Precision};
use relight::{Lighting, Relighter};
use std::path::Path;

/// The two-sphere scene (Lambert and Phong on a ground plane) with its point light, directional
/// light and ambient all scaled by `s`: K = 3 terms.
fn spheres(s: f32) -> String {
    two_spheres_scaled(24, 16, 2, s) + &ambient([0.2 * s, 0.25 * s, 0.3 * s])
}

/// Per float of the image: `Σ_k |w_k B_k|` and the smallest non-zero `|w_k B_k|` (exact, f64).
fn magnitudes(basis: &BasisSet, weights: &[Weight]) -> Vec<(f64, f64)> {
    let data = basis.data.as_slice().unwrap();
    let n = data.len() / weights.len();
    (0..n)
        .map(|i| {
            let (mut sum, mut min) = (0.0f64, f64::INFINITY);
            for (k, w) in weights.iter().enumerate() {
                let p = (w[i % 3] as f64 * data[k * n + i] as f64).abs();
                sum += p;
                if p > 0.0 {
                    min = min.min(p);
                }
            }
            (sum, min)
        })
        .collect()
}

/// 2ᵏ as f32 (normal range).
fn pow2(k: i32) -> f32 {
    f32::from_bits(((127 + k) as u32) << 23)
}

/// Writes `image` as EXR and reads it back: every value, subnormals included, bit for bit.
fn assert_exr_round_trip(image: &Image, dir: &Path, name: &str) {
    let path = dir.join(format!("{name}.exr"));
    save_image(image, &path, 0.0).unwrap();
    let back = read_exr_rgb(&path).unwrap();
    assert_eq!(
        (back.width(), back.height()),
        (image.width(), image.height())
    );
    for (i, (a, b)) in back.as_slice().iter().zip(image.as_slice()).enumerate() {
        assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "{name}: value {i}: {a:e} read back for {b:e}"
        );
    }
}

#[test]
fn weights_scaled_by_powers_of_two_relight_bit_exactly() {
    let basis = basis(&scene(&spheres(1.0)));
    let weights = basis.default_weights();
    let k = weights.len() as f64;
    let base = relit(&basis, &weights);
    let magnitudes = magnitudes(&basis, &weights);
    let dir = tempfile::tempdir().unwrap();
    // 2^±100 ≈ 7.9e-31 / 1.3e30: the requested 1e-30 … 1e30, and beyond.
    for e in [-100, -99, -64, -1, 1, 64, 99, 100] {
        let s = pow2(e);
        let scaled: Vec<Weight> = weights.iter().map(|w| w.map(|c| c * s)).collect();
        let image = relit(&basis, &scaled);
        let mut exact = 0;
        for (i, (&got, &b)) in image.as_slice().iter().zip(base.as_slice()).enumerate() {
            let (sum, min) = magnitudes[i];
            let s = s as f64;
            // Scaling by 2ᵏ scales every product and partial sum exactly while they stay normal
            // (all terms are ≥ 0 here, so partial sums lie between the smallest product and the
            // total): the smallest product, scaled or not, must be ≥ f32::MIN_POSITIVE (factor 2
            // for the product's own rounding), the scaled total ≤ f32::MAX / 2.
            let normal = min * s.min(1.0) >= 2.0 * f32::MIN_POSITIVE as f64
                && sum * s.max(1.0) <= f32::MAX as f64 / 2.0;
            if normal {
                assert_eq!(
                    got.to_bits(),
                    (b * s as f32).to_bits(),
                    "2^{e}: value {i}: {got:e} vs {:e}",
                    b * s as f32
                );
                exact += 1;
            } else {
                // Where a product is subnormal, both images are within γ_K·Σ|w_k B_k| of the
                // exact sum (scaled) plus 2⁻¹⁵⁰ per rounding that lands in the subnormal range
                // (2K − 1 per image, doubled for the later products' growth, ≤ (1 + u)^K).
                let bound = 2.0 * 1.01 * k * U * s * sum + 4.0 * 2.0 * k * ETA;
                let err = (got as f64 - b as f64 * s).abs();
                assert!(
                    err <= bound,
                    "2^{e}: value {i}: {got:e} vs {:e}",
                    b as f64 * s
                );
            }
        }
        // The terminator's tiny values underflow only at 2⁻¹⁰⁰-ish scales; nearly all are exact.
        let n = image.as_slice().len();
        assert!(
            exact * 10 >= n * 9,
            "2^{e}: only {exact} of {n} values in the normal range"
        );
        assert_exr_round_trip(&image, dir.path(), &format!("pow2_{e}"));
    }
}

#[test]
fn weights_scaled_by_powers_of_ten_relight_within_one_extra_rounding() {
    let basis = basis(&scene(&spheres(1.0)));
    let weights = basis.default_weights();
    let k = weights.len() as f64;
    let base = relit(&basis, &weights);
    let magnitudes = magnitudes(&basis, &weights);
    let dir = tempfile::tempdir().unwrap();
    let mut worst = 0.0f64;
    for e in [-30, -20, -10, -1, 1, 10, 20, 30] {
        let s: f32 = format!("1e{e}").parse().unwrap(); // 10ᵉ correctly rounded to f32
        let scaled: Vec<Weight> = weights.iter().map(|w| w.map(|c| c * s)).collect();
        let image = relit(&basis, &scaled);
        for (i, (&got, &b)) in image.as_slice().iter().zip(base.as_slice()).enumerate() {
            let want = s as f64 * b as f64; // exact: two 24-bit significands fit in f64's 53
                                            // Each scaled product carries one more rounding, fl(s·w_k), so the scaled image is
                                            // within γ_{K+1}·s·Σ|w_k B_k| of the exact scaled sum, the base image within γ_K of
                                            // the exact sum: together ≤ 1.01·(2K + 1)·u·s·Σ|w_k B_k|. Roundings into the
                                            // subnormal range (products near 1e-30 × the terminator's 1e-9) add 2⁻¹⁵⁰ each,
                                            // at most 2K + 1 of them, doubled for growth.
            let bound = 1.01 * (2.0 * k + 1.0) * U * s as f64 * magnitudes[i].0
                + 2.0 * (2.0 * k + 1.0) * ETA;
            let err = (got as f64 - want).abs();
            assert!(
                err <= bound,
                "1e{e}: value {i}: {got:e} vs {want:e}, bound {bound:e}"
            );
            if bound > 0.0 {
                worst = worst.max(err / bound);
            }
        }
        assert_finite(image.as_slice(), &format!("weights × 1e{e}"));
        assert_exr_round_trip(&image, dir.path(), &format!("pow10_{e}"));
    }
    assert!(worst <= 1.0, "worst error / bound {worst}");
}

#[test]
fn intensities_scaled_through_the_rig_relight_within_two_extra_roundings() {
    let basis = basis(&scene(&spheres(1.0)));
    let weights = basis.default_weights();
    let k = weights.len() as f64;
    let base = relit(&basis, &weights);
    let magnitudes = magnitudes(&basis, &weights);
    for e in [-30, -10, 10, 30] {
        let s: f32 = format!("1e{e}").parse().unwrap();
        let mut rig = basis.rig.clone();
        for light in &mut rig.lights {
            light.intensity *= s;
        }
        if let Some(a) = &mut rig.ambient {
            a.color *= s;
        }
        let mut image = Image::new(basis.meta.width, basis.meta.height);
        basis.relight_rig_into(&rig, &mut image).unwrap();
        for (i, (&got, &b)) in image.as_slice().iter().zip(base.as_slice()).enumerate() {
            let want = s as f64 * b as f64;
            // A light's weight is fl(colour · fl(intensity · s)) against fl(colour · intensity):
            // two roundings against one, so (γ_{K+2} + γ_{K+1})·s·Σ|w_k B_k| ≤
            // 1.01·(2K + 3)·u·s·Σ (the ambient colour × s takes one), plus the subnormal slack.
            let bound = 1.01 * (2.0 * k + 3.0) * U * s as f64 * magnitudes[i].0
                + 2.0 * (2.0 * k + 3.0) * ETA;
            let err = (got as f64 - want).abs();
            assert!(
                err <= bound,
                "1e{e}: value {i}: {got:e} vs {want:e}, bound {bound:e}"
            );
        }
    }
}

#[test]
fn scene_intensities_of_1e30_and_1e_minus_30_render_and_match_direct() {
    let ordinary = basis(&scene(&spheres(1.0)));
    for s in [1e-30f32, 1e30] {
        let scene = scene(&spheres(s));
        assert_eq!(scene.lights[0].intensity, 30.0 * s);
        let plan = Plan::new(&scene);
        let basis = basis(&scene);
        // The renderer never reads a weight: the basis is the same whatever the intensities.
        assert_eq!(basis.data, ordinary.data, "basis of the scene × {s:e}");
        let weights = basis.default_weights();
        let image = relit(&basis, &weights);
        let direct = render_direct(&scene, &plan, &basis.rig, &NoProgress).unwrap();
        assert_finite(image.as_slice(), &format!("relit × {s:e}"));
        assert_finite(direct.as_slice(), &format!("direct × {s:e}"));
        let k = weights.len() as f64;
        let magnitudes = magnitudes(&basis, &weights);
        for (i, (&a, &b)) in image.as_slice().iter().zip(direct.as_slice()).enumerate() {
            // `direct` vs the relit basis: (K + 3)·u·Σ_k |w_k| B_k (src/render/direct.rs; both
            // use the same samples), plus 2⁻¹⁵⁰ per relight rounding that lands in the
            // subnormal range at 1e-30 (direct sums in f64 and rounds once), doubled.
            let bound = (k + 3.0) * U * magnitudes[i].0 + 2.0 * (2.0 * k + 1.0) * ETA;
            let err = (a as f64 - b as f64).abs();
            assert!(
                err <= bound,
                "× {s:e}: value {i}: relit {a:e}, direct {b:e}"
            );
        }
        assert!(image.as_slice().iter().any(|&v| v as f64 > 1e-3 * s as f64));
    }
}

#[test]
fn intensities_beyond_f32_are_one_line_errors() {
    let text = spheres(1.0).replace("intensity = 30.0", "intensity = 1e39");
    let err = Scene::from_toml(&text, "big.toml", ".")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("light[0].intensity") && err.contains("out of the f32 range"),
        "{err}"
    );
    assert!(!err.contains('\n'), "{err}");
    let basis = basis(&scene(&spheres(1.0)));
    let lighting = Lighting::from_toml("[light.key]\nintensity = 1e39\n", "l.toml").unwrap();
    let err = lighting.apply(&basis.rig).unwrap_err().to_string();
    assert!(
        // The same check, and message, as for the scene's own intensity.
        err.contains("l.toml:2") && err.contains("1e39 is out of the f32 range"),
        "{err}"
    );
    let lighting = Lighting::from_toml("[light.key]\nintensity = 1e30\n", "l.toml").unwrap();
    assert_eq!(
        lighting.apply(&basis.rig).unwrap().lights[0].intensity,
        1e30
    );
}

#[test]
fn finite_weights_without_overflow_give_finite_images() {
    let basis = basis(&scene(&spheres(1.0)));
    let peak = basis.data.iter().fold(0.0f32, |a, &b| a.max(b.abs())) as f64;
    let mut state = 0x1234_5678_u64;
    let mut next = || {
        // SplitMix64 → [0, 1)
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    for draw in 0..64 {
        // Each weight ±10^x, x uniform in [−30, 30], signs mixed (as SH coefficients are).
        let weights: Vec<Weight> = (0..basis.terms.len())
            .map(|_| {
                std::array::from_fn(|_| {
                    let sign = if next() < 0.5 { -1.0 } else { 1.0 };
                    (sign * 10f64.powf(60.0 * next() - 30.0)) as f32
                })
            })
            .collect();
        // No partial sum can exceed Σ_k |w_k|·max|B|, far below f32::MAX here: finite.
        let total: f64 = weights
            .iter()
            .flatten()
            .map(|w| w.abs() as f64)
            .sum::<f64>()
            * peak;
        assert!(total < f32::MAX as f64 / 2.0);
        assert_finite(relit(&basis, &weights).as_slice(), &format!("draw {draw}"));
    }
}

#[test]
fn a_relit_value_over_f32_max_is_inf_and_saving_it_is_an_error() {
    // Two coincident lights 1e-5 above the ground: the centre pixel's basis value is
    // albedo/π · 1/d² ≈ 2.5e9; with a weight of 1e30 it is 2.5e39 > f32::MAX.
    let lights = point("a", [0.0, 1e-5, 0.0], 1.0, [1.0; 3], [0.0, 0.0, 1.0])
        + &point("b", [0.0, 1e-5, 0.0], 1.0, [1.0; 3], [0.0, 0.0, 1.0]);
    let basis = basis(&scene(&over_ground(&lights, 3)));
    assert_finite(basis.data.iter(), "basis");
    assert!(
        basis.data[[0, 1, 1, 0]] > 2e9,
        "{}",
        basis.data[[0, 1, 1, 0]]
    );
    let dir = tempfile::tempdir().unwrap();

    // All products ≥ 0: overflow gives +Inf, never NaN; the other pixels stay finite.
    let image = relit(&basis, &[[1e30; 3], [0.0; 3]]);
    for (i, &v) in image.as_slice().iter().enumerate() {
        if i / 3 == 4 {
            assert_eq!(v, f32::INFINITY, "centre channel {}", i % 3);
        } else {
            assert!(v.is_finite() && v > 0.0, "value {i}: {v}");
        }
    }
    for name in ["over.exr", "over.png"] {
        let path = dir.path().join(name);
        let err = save_image(&image, &path, 0.0).unwrap_err().to_string();
        assert!(err.contains("non-finite value (inf)"), "{err}");
        assert!(!path.exists(), "{name} must not be written");
    }

    // Opposite signs overflow to +Inf and −Inf and their sum is NaN: the only way the kernel
    // (f32 mul and add of finite weights and a finite basis) makes a NaN, since products of
    // finite values are finite or ±Inf and 0·Inf needs an infinite input.
    let image = relit(&basis, &[[1e30; 3], [-1e30; 3]]);
    for (i, &v) in image.as_slice().iter().enumerate() {
        if i / 3 == 4 {
            assert!(v.is_nan(), "centre channel {}: {v}", i % 3);
        } else {
            assert_eq!(v, 0.0, "value {i}: x·w − x·w is exactly 0");
        }
    }
    let path = dir.path().join("nan.exr");
    let err = save_image(&image, &path, 0.0).unwrap_err().to_string();
    assert!(err.contains("non-finite value (NaN)"), "{err}");
    assert!(!path.exists());
}

#[test]
fn f16_output_that_would_overflow_is_an_error() {
    // 1e-3 above the ground: the centre is albedo/π · 1e6 ≈ 2.5e5 > 65504.
    let light = point("bulb", [0.0, 1e-3, 0.0], 1.0, [1.0; 3], [0.0, 0.0, 1.0]);
    let basis = basis(&scene(&over_ground(&light, 3)));
    assert!(basis.data.iter().any(|&v| v > 65504.0));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("half.exr");
    let err = basis.save(&path, Precision::F16).unwrap_err().to_string();
    assert!(err.contains("overflows f16 (max 65504)"), "{err}");
    assert!(!path.exists(), "a refused basis leaves no file");
    let err = Relighter::new(&basis, Precision::F16)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("overflows f16 (max 65504)"), "{err}");
    // f32 takes it, bit for bit.
    basis.save(&path, Precision::F32).unwrap();
    assert_eq!(BasisSet::load(&path).unwrap().data, basis.data);
    Relighter::new(&basis, Precision::F32).unwrap();

    // The boundary: 65504 (f16's largest finite value) is accepted and read back exactly; the
    // next f32 above it is refused (it would round down to 65504, but "over 65504" is the
    // documented rule), and so is +Inf.
    let mut edge = basis.clone();
    edge.data.mapv_inplace(|v| v.min(65504.0));
    let path = dir.path().join("edge.exr");
    edge.save(&path, Precision::F16).unwrap();
    let back = BasisSet::load(&path).unwrap();
    assert_eq!(back.data[[0, 1, 1, 0]], 65504.0);
    Relighter::new(&edge, Precision::F16).unwrap();
    for v in [f32::from_bits(65504f32.to_bits() + 1), f32::INFINITY] {
        edge.data[[0, 1, 1, 0]] = v;
        let err = edge
            .save(&dir.path().join("over.exr"), Precision::F16)
            .unwrap_err();
        let err = err.to_string();
        assert!(
            err.contains("overflows f16") || err.contains("non-finite"),
            "{v}: {err}"
        );
        assert!(Relighter::new(&edge, Precision::F16).is_err(), "{v}");
    }
}

#[test]
fn f16_basis_values_round_within_2e_minus_11_relative_or_2e_minus_25_absolute() {
    // A near term (values ~0.1) and a distant one (a light 1e4 away: values ~2.5e-9, below f16's
    // smallest normal 2⁻¹⁴ ≈ 6.1e-5). Round to nearest with 11 significant bits: relative error
    // ≤ 2⁻¹¹ for |v| ≥ 2⁻¹⁴; below, the spacing is 2⁻²⁴, so the error is ≤ 2⁻²⁵ absolute — the
    // distant term keeps no significant bits (see the report: f16 needs a per-term scale).
    let lights = point("near", [0.0, 1.0, 0.0], 1.0, [1.0; 3], [0.0, 0.0, 1.0])
        + &point("far", [0.0, 1e4, 0.0], 1.0, [1.0; 3], [0.0, 0.0, 1.0]);
    let basis = basis(&scene(&over_ground(&lights, 3)));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("half.exr");
    basis.save(&path, Precision::F16).unwrap();
    let back = BasisSet::load(&path).unwrap();
    for (h, v) in back.data.iter().zip(basis.data.iter()) {
        let (h, v) = (*h as f64, *v as f64);
        let bound = if v.abs() >= (-14f64).exp2() {
            (-11f64).exp2() * v.abs()
        } else {
            (-25f64).exp2()
        };
        assert!((h - v).abs() <= bound, "{v:e} stored as {h:e}");
    }
    let far = basis.data[[1, 1, 1, 0]];
    assert!(far > 0.0 && far < 1e-8, "{far:e}");
}
