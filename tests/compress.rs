//! Low-rank bases (`relight::basis::compress`): exact at full rank, error falling with the rank
//! and matching the singular-value prediction, linear in the weights, a file that reads back bit
//! for bit, and the CLI's one-line errors. Three real rendered bases: the demo scene at 64×48
//! (K = 4), a scene with an inline order-3 SH environment, two lights and ambient (K = 19), and
//! the fluorescence scene (K = 6: two lights and their cross-channel terms).
//!
//! Notation for the rounding bounds (u = 2⁻²⁴; per float i of channel c). The decomposition
//! scales the terms by powers of two D; the stored mixing is M = D⁻¹·Ṽ_r and the components are
//! C = fl32(A·P) with P = D·Ṽ_r = D²·M (Ṽ = fl32(V), V the f64 eigenvectors); B_k are the
//! uncompressed terms.
//! - `S_r(w)[i] = Σ_{j<r} (Σ_k |B_k[i]||P_kj|)(Σ_l |w_l[c]||M_lj|)`, the magnitude of the mixed sum;
//! - `T_r(w)[i] = Σ_{j<r} (Σ_l |w_l[c]||M_lj|)|C_j[i]|`, the magnitude the kernel sees.
//!
//! A compressed relight `O = kernel(ṽ, C)` with `ṽ = fl32(Mᵀw)` (f64 sum) differs from
//! `A·D·V_r V_rᵀ·D⁻¹·w` (exact arithmetic, f64 V) by at most: the kernel's γ_r·T_r
//! (γ_r ≤ 1.01·r·u), ṽ's rounding u·T_r, C's rounding u·S_r, and Ṽ ≠ V: each entry is V rounded
//! (relative u), so `|P_r M_rᵀ − D V_r V_rᵀ D⁻¹|_kl ≤ 2.01·u·Σ_j|P_kj||M_lj|`, i.e. 2.01·u·S_r.
//! With T_r ≤ (1 + u)·S_r: **|O − A·D·V_r V_rᵀ·D⁻¹·w| ≤ (r + 4)·1.02·u·S_r(w)**. At r = K,
//! V V ᵀ = I up to the checked orthonormality 10⁻¹⁰: add 10⁻¹⁰·(Σ_k|B_k[i]|d_k)(Σ_l|w_l[c]|/d_l).

mod common;
use common::*;
use proptest::prelude::*;
use relight::basis::{relative_rmse, Decomposition, Rank};
use relight::lighting::Weight;
use relight::{BasisSet, Precision, Scene};
use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_relight");
/// f64's unit roundoff.
const U64: f64 = 1.0 / 9_007_199_254_740_992.0;

fn demo_basis() -> &'static BasisSet {
    static BASIS: OnceLock<BasisSet> = OnceLock::new();
    BASIS.get_or_init(|| {
        let mut scene = Scene::from_toml(relight::demo::SCENE, "demo.toml", ".").unwrap();
        (scene.render.width, scene.render.height, scene.render.spp) = (64, 48, 4);
        basis(&scene)
    })
}

fn sh_basis() -> &'static BasisSet {
    static BASIS: OnceLock<BasisSet> = OnceLock::new();
    BASIS.get_or_init(|| {
        let basis = basis(&scene(&sh_scene_text(3, true)));
        assert_eq!(basis.terms.len(), 19);
        basis
    })
}

/// `scenes/fluorescence.toml` at 48×24, 4 spp: 2 lights and their 4 cross terms, whose weights
/// are the lights' with channels rotated.
fn fluorescent_basis() -> &'static BasisSet {
    static BASIS: OnceLock<BasisSet> = OnceLock::new();
    BASIS.get_or_init(|| {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
        let mut scene = Scene::load(&Path::new(dir).join("fluorescence.toml")).unwrap();
        (scene.render.width, scene.render.height, scene.render.spp) = (48, 24, 4);
        let basis = basis(&scene);
        assert_eq!(basis.terms.len(), 6);
        basis
    })
}

fn bases() -> [(&'static str, &'static BasisSet); 3] {
    [
        ("demo", demo_basis()),
        ("sh", sh_basis()),
        ("fluorescent", fluorescent_basis()),
    ]
}

fn data(basis: &BasisSet) -> &[f32] {
    basis.data.as_slice().unwrap()
}

/// The exact term sum `Σ_k w_k[c]·B_k[i]` in f64 (error ≤ K·2⁻⁵³ relative: negligible here).
fn exact(basis: &BasisSet, w: &[Weight]) -> Vec<f64> {
    let n = data(basis).len() / w.len();
    (0..n)
        .map(|i| {
            (0..w.len())
                .map(|k| w[k][i % 3] as f64 * data(basis)[k * n + i] as f64)
                .sum()
        })
        .collect()
}

/// The scales D of the decomposition (powers of two): the components are `C = fl32(A·P)` with
/// `P = D²·M`, exactly.
fn scales(full: &BasisSet) -> Vec<f64> {
    Decomposition::new(full).unwrap().scales
}

/// `S_r(w)` per float (see the module docs), from the uncompressed basis and the mixing.
fn s_bound(full: &BasisSet, low: &BasisSet, w: &[Weight]) -> Vec<f64> {
    let m = low.mixing.as_ref().unwrap();
    let (k, r) = (w.len(), m.rank);
    let n = data(full).len() / k;
    let d = scales(full);
    let p = |t: usize, j: usize| d[t] * d[t] * m.matrix[t * r + j] as f64;
    let mw = mixed_weight_magnitudes(m, w);
    (0..n)
        .map(|i| {
            (0..r)
                .map(|j| {
                    let mb: f64 = (0..k)
                        .map(|t| (data(full)[t * n + i] as f64 * p(t, j)).abs())
                        .sum();
                    mb * mw[j][i % 3]
                })
                .sum()
        })
        .collect()
}

/// `Σ_l |w_l[c] · M[l][j]|` per component j and channel c: the magnitude of the component weights.
fn mixed_weight_magnitudes(m: &relight::basis::Mixing, w: &[Weight]) -> Vec<[f64; 3]> {
    let (k, r) = (w.len(), m.rank);
    (0..r)
        .map(|j| {
            std::array::from_fn(|c| {
                (0..k)
                    .map(|l| (w[l][c] as f64 * m.matrix[l * r + j] as f64).abs())
                    .sum()
            })
        })
        .collect()
}

/// `T_r(w)` per float (see the module docs), from the compressed basis alone.
fn t_bound(low: &BasisSet, w: &[Weight]) -> Vec<f64> {
    let m = low.mixing.as_ref().unwrap();
    let r = m.rank;
    let n = data(low).len() / r;
    let mw = mixed_weight_magnitudes(m, w);
    (0..n)
        .map(|i| {
            (0..r)
                .map(|j| mw[j][i % 3] * (data(low)[j * n + i] as f64).abs())
                .sum()
        })
        .collect()
}

/// `Σ_k |w_k[c]||B_k[i]|` per float.
fn magnitude(basis: &BasisSet, w: &[Weight]) -> Vec<f64> {
    let n = data(basis).len() / w.len();
    (0..n)
        .map(|i| {
            (0..w.len())
                .map(|k| (w[k][i % 3] as f64 * data(basis)[k * n + i] as f64).abs())
                .sum()
        })
        .collect()
}

/// The rounding of reconstructed term t at float i against its exact-arithmetic value: one
/// rounding of the f64 sum `Σ_j M_tj C_j`, C's rounding, and M, P ≠ D⁻¹V, DV (2.01·u), each at
/// most u·Σ_j|M_tj|Σ_s|B_s[i]||P_sj| (times 1.01 for the second-order terms): 4.1·u·that.
fn reconstruction_bound(full: &BasisSet, low: &BasisSet, d: &[f64], t: usize, i: usize) -> f64 {
    let m = low.mixing.as_ref().unwrap();
    let (k, r) = (full.terms.len(), m.rank);
    let n = data(full).len() / k;
    let mixed: f64 = (0..r)
        .map(|j| {
            (m.matrix[t * r + j] as f64).abs()
                * (0..k)
                    .map(|s| {
                        (data(full)[s * n + i] as f64 * d[s] * d[s] * m.matrix[s * r + j] as f64)
                            .abs()
                    })
                    .sum::<f64>()
        })
        .sum();
    4.1 * U * mixed
}

fn norm(v: impl Iterator<Item = f64>) -> f64 {
    v.map(|x| x * x).sum::<f64>().sqrt()
}

fn relit(basis: &BasisSet, w: &[Weight]) -> Vec<f32> {
    basis.relight(w).unwrap().as_slice().to_vec()
}

/// Deterministic mixed-sign, coloured weights.
fn test_weights(k: usize, seed: u64) -> Vec<Weight> {
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32 * 8.0 - 3.0
    };
    (0..k).map(|_| [next(), next(), next()]).collect()
}

#[test]
fn full_rank_relights_the_exact_sum_to_rounding() {
    for (name, full) in bases() {
        let k = full.terms.len();
        let low = full.compress(Rank::Fixed(k)).unwrap();
        assert_eq!(low.data.dim().0, k);
        for (which, w) in [
            ("default", full.default_weights()),
            ("mixed", test_weights(k, 7)),
        ] {
            let out = relit(&low, &w);
            let (want, s) = (exact(full, &w), s_bound(full, &low, &w));
            let d = scales(full);
            let n = want.len();
            let mut worst = 0.0f64;
            for i in 0..n {
                let sum_b: f64 = (0..k)
                    .map(|t| (data(full)[t * n + i] as f64 * d[t]).abs())
                    .sum();
                let sum_w: f64 = w
                    .iter()
                    .zip(&d)
                    .map(|(w, d)| (w[i % 3] as f64 / d).abs())
                    .sum();
                let bound = (k as f64 + 4.0) * 1.02 * U * s[i] + 1e-10 * sum_b * sum_w;
                let err = (out[i] as f64 - want[i]).abs();
                assert!(
                    err <= bound,
                    "{name} {which} float {i}: {} vs {} (err {err:e} > {bound:e})",
                    out[i],
                    want[i]
                );
                worst = worst.max(err / bound.max(f64::MIN_POSITIVE));
            }
            let rmse = relative_rmse(&out, &relit(full, &w));
            println!("{name} (K = {k}) {which}: worst error / bound {worst:.3}, relative RMSE vs uncompressed {rmse:.2e}");
            // Far below any truncation: rounding only.
            assert!(rmse < 1e-5, "{name} {which}: {rmse:e}");
        }
        // Term images reconstruct the terms (see `reconstruction_bound`), plus V's orthonormality.
        let n = data(full).len() / k;
        let d = scales(full);
        for t in 0..k {
            let got = low.term_image(t);
            for (i, (g, b)) in got.iter().zip(&data(full)[t * n..(t + 1) * n]).enumerate() {
                let sum_b: f64 = (0..k)
                    .map(|s| (data(full)[s * n + i] as f64 * d[s]).abs())
                    .sum();
                let bound = reconstruction_bound(full, &low, &d, t, i) + 1e-10 * sum_b / d[t];
                assert!(
                    (*g as f64 - *b as f64).abs() <= bound,
                    "{name} term {t} float {i}: {g} vs {b}"
                );
            }
        }
    }
}

/// The relative Frobenius error of the reconstructed, scaled terms, `‖(A − C_r M_rᵀ)·D‖_F /
/// ‖A·D‖_F`, is `e_r = sqrt(Σ_{j>r} σ_j²/Σ σ_j²)` in exact arithmetic (Eckart–Young on A·D; a
/// theorem, monotone in r), and the relative RMSE of the relit default lighting is
/// `Decomposition::predicted_error` (an identity through the per-channel Gram matrices).
/// Measured against predicted, the allowance is (a) rounding: per float (r + 4)·1.02·u·S_r for
/// the compressed side (module docs), γ_K·Σ|w||B| for the uncompressed relight,
/// `reconstruction_bound` for a reconstructed term value, taken as vector norms relative to the
/// reference norm; plus (b) the f64 Gram route: G's entries are sums of at most `pixels` products,
/// so |ΔG_c| ≤ pixels·u₆₄·|A_c|ᵀ|A_c|, and the eigensolver adds ~K·u₆₄·‖DGD‖; a predicted e² then
/// errs by at most Δ = (pixels + 64)·K·u₆₄ (relative to ‖AD‖_F², resp. to
/// Σ_c‖A_cD‖_F²‖D⁻¹w_c‖²/‖Aw‖² for the relit error), and e itself by min(√Δ, Δ/ê).
#[test]
fn error_falls_with_rank_and_matches_the_singular_value_prediction() {
    for (name, full) in bases() {
        let k = full.terms.len();
        let n = data(full).len() / k;
        let pixels = n / 3;
        let decomposition = Decomposition::new(full).unwrap();
        let sigma = &decomposition.singular_values;
        assert!(
            sigma.windows(2).all(|s| s[0] >= s[1]),
            "{name}: σ not descending: {sigma:?}"
        );
        let w = full.default_weights();
        let reference = relit(full, &w);
        let ref_norm = norm(reference.iter().map(|&x| x as f64));
        let unc = norm(magnitude(full, &w).iter().map(|m| 1.01 * k as f64 * U * m)) / ref_norm;
        let d = decomposition.scales.clone();
        let a_norm = norm(
            data(full)
                .iter()
                .enumerate()
                .map(|(i, &x)| x as f64 * d[i / n]),
        );
        let d_frobenius = (pixels as f64 + 64.0) * k as f64 * U64;
        let channel_energy: f64 = (0..3)
            .map(|c| {
                let a_c: f64 = (0..k * n)
                    .filter(|i| i % n % 3 == c)
                    .map(|i| (data(full)[i] as f64 * d[i / n]).powi(2))
                    .sum();
                a_c * w
                    .iter()
                    .zip(&d)
                    .map(|(w, d)| (w[c] as f64 / d).powi(2))
                    .sum::<f64>()
            })
            .sum();
        let d_weights = (pixels as f64 + 64.0) * k as f64 * U64 * channel_energy / ref_norm.powi(2);
        let within = |predicted: f64, measured: f64, rounding: f64, d: f64| {
            (predicted - measured).abs()
                <= rounding + d.sqrt().min(d / predicted.max(f64::MIN_POSITIVE))
        };
        let (mut last_frobenius, mut last_relit, mut last_grey) =
            (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let grey: Vec<Weight> = vec![[1.0; 3]; k];
        let grey_ref = relit(full, &grey);
        println!(
            "{name} (K = {k}), σ/σ₁ = {:?}",
            sigma
                .iter()
                .map(|s| format!("{:.2e}", s / sigma[0]))
                .collect::<Vec<_>>()
        );
        println!("  r  e_r (σ)     terms ‖·‖_F   default: predicted  measured    grey: measured");
        for r in 1..=k {
            let low = decomposition.compress(full, r).unwrap();
            // Frobenius error of the reconstructed terms.
            let (mut num, mut round) = (0.0f64, 0.0f64);
            for t in 0..k {
                let image = low.term_image(t);
                let dt = d[t];
                for (i, (&g, &b)) in image
                    .iter()
                    .zip(&data(full)[t * n..(t + 1) * n])
                    .enumerate()
                {
                    num += ((g as f64 - b as f64) * dt).powi(2);
                    round += (reconstruction_bound(full, &low, &d, t, i) * dt).powi(2);
                }
            }
            let frobenius = num.sqrt() / a_norm;
            let e_r = decomposition.truncation_error(r);
            assert!(
                within(e_r, frobenius, round.sqrt() / a_norm, d_frobenius),
                "{name} r = {r}: Frobenius error {frobenius:e}, predicted {e_r:e}"
            );
            // The relit default lighting.
            let out = relit(&low, &w);
            let measured = relative_rmse(&out, &reference);
            let predicted = decomposition.predicted_error(r, &w);
            let comp = norm(
                s_bound(full, &low, &w)
                    .iter()
                    .map(|s| (r as f64 + 4.0) * 1.02 * U * s),
            ) / ref_norm;
            let rounding = 1.01 * (comp + unc * (1.0 + predicted));
            assert!(
                within(predicted, measured, rounding, d_weights),
                "{name} r = {r}: relit error {measured:e}, predicted {predicted:e} (rounding {rounding:e})"
            );
            let grey_measured = relative_rmse(&relit(&low, &grey), &grey_ref);
            println!("  {r:2} {e_r:.3e}   {frobenius:.3e}     {predicted:.3e}          {measured:.3e}   {grey_measured:.3e}");
            // Monotone: a theorem for the Frobenius error and for grey weights
            // (‖A_⊥w‖² = Σ_{j>r} σ_j²(v_jᵀw)²), up to the rounding of both sides. For coloured
            // weights the channels' rows weigh the dropped components unequally, so it is not a
            // theorem, but it holds for the default lighting of both scenes (measured above).
            let floor = 2.0 * (round.sqrt() / a_norm + rounding) + d_frobenius.sqrt();
            assert!(
                frobenius <= last_frobenius + floor,
                "{name} r = {r}: Frobenius {frobenius:e} > {last_frobenius:e}"
            );
            assert!(
                measured <= last_relit + floor,
                "{name} r = {r}: relit {measured:e} > {last_relit:e}"
            );
            assert!(
                grey_measured <= last_grey + floor,
                "{name} r = {r}: grey {grey_measured:e} > {last_grey:e}"
            );
            (last_frobenius, last_relit, last_grey) = (frobenius, measured, grey_measured);
        }
        assert!(
            decomposition.truncation_error(1) > 1e-3,
            "{name}: the test needs a basis of rank > 1"
        );
    }
}

#[test]
fn max_error_picks_the_smallest_sufficient_rank() {
    let full = sh_basis();
    let decomposition = Decomposition::new(full).unwrap();
    for e in [0.5, 0.1, 0.03, 0.01, 1e-3, 1e-6] {
        let r = decomposition.rank(Rank::MaxError(e)).unwrap();
        assert!(decomposition.truncation_error(r) <= e, "e = {e}: r = {r}");
        assert!(
            r == 1 || decomposition.truncation_error(r - 1) > e,
            "e = {e}: r = {r} is not the smallest"
        );
        let low = full.compress(Rank::MaxError(e)).unwrap();
        assert_eq!(low.mixing.as_ref().unwrap().rank, r);
        assert_eq!(
            low.mixing.as_ref().unwrap().truncation_error(),
            decomposition.truncation_error(r)
        );
    }
    let k = full.terms.len();
    for bad in [
        Rank::Fixed(0),
        Rank::Fixed(k + 1),
        Rank::MaxError(0.0),
        Rank::MaxError(1.0),
        Rank::MaxError(-0.1),
        Rank::MaxError(f64::NAN),
    ] {
        let e = full.compress(bad).unwrap_err().to_string();
        assert!(
            e.contains("out of range") && !e.contains('\n'),
            "{bad:?}: {e}"
        );
    }
    let low = full.compress(Rank::Fixed(3)).unwrap();
    let e = low.compress(Rank::Fixed(2)).unwrap_err().to_string();
    assert!(e.contains("already compressed"), "{e}");
}

/// Components and mixing do not depend on the thread count (fixed blocks, summed in order).
#[test]
fn compression_is_bit_identical_for_one_or_two_threads() {
    let full = sh_basis();
    let with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| full.compress(Rank::Fixed(7)).unwrap())
    };
    let (one, two) = (with(1), with(2));
    let bits = |b: &BasisSet| b.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(one.mixing, two.mixing);
}

fn low_rank_sh() -> &'static BasisSet {
    static BASIS: OnceLock<BasisSet> = OnceLock::new();
    BASIS.get_or_init(|| sh_basis().compress(Rank::Fixed(8)).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// relight(w1 + w2) = relight(w1) + relight(w2) on a rank-8 basis of 19 terms.
    /// Bound: C is the same in all three relights, so only the weights' path rounds: each relight
    /// errs from `C·Mᵀw` by (γ_r + u)·T_r(w) (kernel, ṽ) ≤ (r + 1)·1.01·u·T_r(w); forming w1 + w2
    /// in f32 adds u·T_r(w1 + w2) ≤ u·(T_r(w1) + T_r(w2)); the final R1 + R2 one more
    /// ≈ u·(T_r(w1) + T_r(w2)). T_r(w1 + w2) ≤ T_r(w1) + T_r(w2), so all is
    /// ≤ (2r + 5)·1.02·u·(T_r(w1) + T_r(w2)).
    #[test]
    fn compressed_relight_superposes_within_rounding(
        w1 in prop::collection::vec([-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0], 19),
        w2 in prop::collection::vec([-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0], 19),
    ) {
        let low = low_rank_sh();
        let r = low.mixing.as_ref().unwrap().rank as f64;
        let sum: Vec<Weight> = w1.iter().zip(&w2).map(|(a, b)| [a[0] + b[0], a[1] + b[1], a[2] + b[2]]).collect();
        let (r12, r1, r2) = (relit(low, &sum), relit(low, &w1), relit(low, &w2));
        let (t1, t2) = (t_bound(low, &w1), t_bound(low, &w2));
        for i in 0..r12.len() {
            let bound = (2.0 * r + 5.0) * 1.02 * U * (t1[i] + t2[i]);
            let err = (r12[i] as f64 - (r1[i] + r2[i]) as f64).abs();
            prop_assert!(err <= bound, "float {}: {} vs {} + {} (err {:e} > {:e})", i, r12[i], r1[i], r2[i], err, bound);
        }
    }

    /// Scaling every term weight by 2^k scales the f64 component weights exactly, their f32
    /// rounding and every kernel product and sum: bit-exact (no under- or overflow here).
    #[test]
    fn compressed_relight_scales_by_powers_of_two_bit_exactly(
        w in prop::collection::vec([-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0], 19),
        k in -30i32..=30,
    ) {
        let low = low_rank_sh();
        let factor = 2f32.powi(k);
        let scaled: Vec<Weight> = w.iter().map(|w| w.map(|c| c * factor)).collect();
        let (a, b) = (relit(low, &w), relit(low, &scaled));
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            prop_assert_eq!((x * factor).to_bits(), y.to_bits(), "float {}: {} · 2^{} vs {}", i, x, k, y);
        }
        // Through the rig too, direction term included.
        let mut rig = low.rig.clone();
        rig.lights.iter_mut().for_each(|l| l.intensity *= factor);
        rig.ambient.iter_mut().for_each(|a| a.color *= factor);
        rig.environment.iter_mut().for_each(|e| e.scale *= factor);
        let (a, b) = (low.relight_rig(&low.rig).unwrap(), low.relight_rig(&rig).unwrap());
        for (x, y) in a.as_slice().iter().zip(b.as_slice()) {
            prop_assert_eq!((x * factor).to_bits(), y.to_bits());
        }
    }
}

#[test]
fn compressed_file_reads_back_bit_exactly() {
    let dir = tempfile::tempdir().unwrap();
    for (name, full) in bases() {
        for r in [1, 3, full.terms.len()] {
            let low = full.compress(Rank::Fixed(r)).unwrap();
            let path = dir.path().join(format!("{name}_{r}.exr"));
            low.save(&path, Precision::F32).unwrap();
            let back = BasisSet::load(&path).unwrap();
            let bits = |b: &BasisSet| b.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&back), bits(&low), "{name} r = {r}");
            assert_eq!(back, low, "{name} r = {r}");
            let sv = |b: &BasisSet| {
                b.mixing
                    .as_ref()
                    .unwrap()
                    .singular_values
                    .iter()
                    .map(|s| s.to_bits())
                    .collect::<Vec<_>>()
            };
            assert_eq!(sv(&back), sv(&low));
            assert_eq!(back.layer_names(), full.layer_names());
            let relit_bits = |b: &BasisSet| {
                b.relight_rig(&b.rig)
                    .unwrap()
                    .as_slice()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            };
            assert_eq!(relit_bits(&back), relit_bits(&low));
            // And as f16: the components rounded to half, the rest unchanged.
            low.save(&path, Precision::F16).unwrap();
            let half = BasisSet::load(&path).unwrap();
            assert_eq!(half.mixing, low.mixing);
            for (h, v) in half.data.iter().zip(low.data.iter()) {
                assert_eq!(*h, half::f16::from_f32(*v).to_f32());
            }
        }
    }
    // The uncompressed file is unchanged by all this: it still reads back to itself.
    let path = dir.path().join("full.exr");
    sh_basis().save(&path, Precision::F32).unwrap();
    assert_eq!(&BasisSet::load(&path).unwrap(), sh_basis());
}

/// The contact sheet of a compressed basis is that of its reconstructed terms (which match the
/// originals to rounding: `full_rank_relights_the_exact_sum_to_rounding`). It is not the
/// original's sheet bit for bit: each tile's exposure comes from the 99th percentile of its
/// positive values, and reconstruction turns exact zeros into ±10⁻⁹ noise, half of it positive,
/// which moves that percentile a little (here by up to 3 of 255 levels on 1.5% of the values).
#[test]
fn contact_sheet_shows_the_reconstructed_terms() {
    let full = demo_basis();
    let k = full.terms.len();
    let low = full.compress(Rank::Fixed(k)).unwrap();
    let mut reconstructed = full.clone();
    for t in 0..k {
        reconstructed
            .data
            .index_axis_mut(ndarray::Axis(0), t)
            .assign(&low.term_image(t));
    }
    let sheet = relight::demo::contact_sheet(&low);
    assert_eq!(sheet, relight::demo::contact_sheet(&reconstructed));
    let original = relight::demo::contact_sheet(full);
    let diffs: Vec<u8> = original
        .as_raw()
        .iter()
        .zip(sheet.as_raw())
        .map(|(x, y)| x.abs_diff(*y))
        .collect();
    let mean = diffs.iter().map(|&d| d as f64).sum::<f64>() / diffs.len() as f64;
    assert!(mean < 0.5, "mean level difference {mean}");
}

// ---------------------------------------------------------------------------------------------
// CLI

fn run(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run relight")
}

fn one_line_error(out: &std::process::Output, needle: &str) {
    assert!(
        !out.status.success(),
        "expected failure: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let stderr = String::from_utf8(out.stderr.clone()).unwrap();
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    assert!(
        stderr.starts_with("error: ") && stderr.contains(needle),
        "{stderr}"
    );
}

#[test]
fn cli_compress_info_apply_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let full = demo_basis();
    full.save(&d.join("basis.exr"), Precision::F32).unwrap();
    let out = run(
        d,
        &["compress", "basis.exr", "--rank", "2", "-o", "low.exr"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.contains("rank 2 of 4 terms"), "{stdout}");
    assert!(
        stdout.contains("predicted") && stdout.contains("measured") && stdout.contains("MiB"),
        "{stdout}"
    );
    let low = BasisSet::load(&d.join("low.exr")).unwrap();
    assert_eq!(low, full.compress(Rank::Fixed(2)).unwrap());
    let info = String::from_utf8(run(d, &["info", "low.exr"]).stdout).unwrap();
    assert!(info.contains("compressed: rank 2 of 4 terms"), "{info}");
    assert!(!String::from_utf8(run(d, &["info", "basis.exr"]).stdout)
        .unwrap()
        .contains("compressed"));
    let out = run(
        d,
        &[
            "compress",
            "basis.exr",
            "--max-error",
            "0.05",
            "-o",
            "e.exr",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // apply on the compressed basis: what the library computes.
    assert!(run(d, &["apply", "low.exr", "-o", "x.exr"])
        .status
        .success());
    let written = relight::io::read_exr_rgb(&d.join("x.exr")).unwrap();
    assert_eq!(written, low.relight_rig(&low.rig).unwrap());

    for (args, needle) in [
        (
            vec!["--rank", "0"],
            "--rank: rank 0 is out of range: it must be between 1 and 4, the basis' number of terms",
        ),
        (
            vec!["--rank", "5"],
            "--rank: rank 5 is out of range: it must be between 1 and 4, the basis' number of terms",
        ),
        (
            vec!["--max-error", "0"],
            "--max-error: max error 0 is out of range: it must be strictly between 0 and 1",
        ),
        (
            vec!["--max-error", "1"],
            "--max-error: max error 1 is out of range: it must be strictly between 0 and 1",
        ),
        (
            vec!["--max-error", "1.5"],
            "--max-error: max error 1.5 is out of range: it must be strictly between 0 and 1",
        ),
        (
            vec!["--max-error", "-0.1"],
            "--max-error: max error -0.1 is out of range: it must be strictly between 0 and 1",
        ),
        (
            vec!["--max-error", "nan"],
            "--max-error: max error NaN is out of range: it must be strictly between 0 and 1",
        ),
    ] {
        let mut all = vec!["compress", "basis.exr"];
        all.extend(&args);
        all.extend(["-o", "bad.exr"]);
        one_line_error(&run(d, &all), needle);
        assert!(!d.join("bad.exr").exists(), "{args:?} left an output");
    }
    one_line_error(
        &run(d, &["compress", "low.exr", "--rank", "1", "-o", "bad.exr"]),
        "already compressed",
    );
    one_line_error(
        &run(
            d,
            &["compress", "basis.exr", "--rank", "1", "-o", "bad.png"],
        ),
        "must end in .exr",
    );
}
