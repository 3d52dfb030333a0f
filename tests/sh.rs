//! The SH module against closed forms, exact quadrature and the rotation group's properties.
//! Every tolerance is derived beside its assertion; `U` is the f32 unit roundoff 2⁻²⁴.

use glam::{DVec3, Mat3, Vec3};
use relight::environment::LatLong;
use relight::sh::*;
use std::f64::consts::PI;

#[path = "sh/rotation.rs"]
mod rotation;
#[path = "sh/zonal.rs"]
mod zonal;

const U: f64 = 1.0 / 16_777_216.0;

/// Deterministic pseudo-random numbers in [0, 1) (SplitMix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn unit(&mut self) -> DVec3 {
        let z = 2.0 * self.next() - 1.0;
        let phi = 2.0 * PI * self.next();
        let s = (1.0 - z * z).sqrt();
        DVec3::new(s * phi.cos(), s * phi.sin(), z)
    }
}

/// Coefficients in [−1, 1]·(1 + l)⁻¹ per channel: a smooth, non-trivial test function.
fn known(order: usize, seed: u64) -> ShRgb {
    let mut rng = Rng(seed);
    let mut sh = ShRgb::zero(order);
    for l in 0..=order {
        for m in -(l as i32)..=l as i32 {
            let mut c = || ((2.0 * rng.next() - 1.0) / (1 + l) as f64) as f32;
            sh.coefficients[index(l, m)] = Vec3::new(c(), c(), c());
        }
    }
    sh
}

fn band(c: &[Vec3], l: usize) -> &[Vec3] {
    &c[l * l..(l + 1) * (l + 1)]
}

fn norm(c: &[Vec3]) -> f64 {
    c.iter()
        .map(|v| v.as_dvec3().length_squared())
        .sum::<f64>()
        .sqrt()
}

fn max_diff(a: &[Vec3], b: &[Vec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x - *y).abs().max_element() as f64)
        .fold(0.0, f64::max)
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n, exact for degree ≤ 2n − 1).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            loop {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    (p0, p1) = (
                        p1,
                        ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64,
                    );
                }
                let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let step = p1 / dp;
                x -= step;
                if step.abs() < 1e-16 {
                    return (x, 2.0 / ((1.0 - x * x) * dp * dp));
                }
            }
        })
        .collect()
}

#[test]
fn basis_is_orthonormal_by_exact_quadrature() {
    // Y_i·Y_j (l ≤ 10) is a trigonometric polynomial of degree ≤ 20 in φ — 32 uniform φ nodes
    // integrate it exactly — whose φ-mean is a polynomial of degree ≤ 20 in z = cos θ, exact
    // under 16-point Gauss–Legendre (degree ≤ 31). So the only error is f64 rounding: 512
    // nodes × a few ulps of values ≤ 1.3² gives ~1e-13; assert 1e-12 (the brief asked 1e-6).
    let (order, n_phi) = (10, 32);
    let count = coefficient_count(order);
    let mut gram = vec![0.0; count * count];
    let mut y = vec![0.0; count];
    for (z, weight) in gauss_legendre(16) {
        for k in 0..n_phi {
            let phi = 2.0 * PI * k as f64 / n_phi as f64;
            let s = (1.0 - z * z).sqrt();
            eval_into_f64(order, DVec3::new(s * phi.cos(), s * phi.sin(), z), &mut y);
            let w = weight * 2.0 * PI / n_phi as f64;
            for i in 0..count {
                for j in 0..count {
                    gram[i * count + j] += w * y[i] * y[j];
                }
            }
        }
    }
    for i in 0..count {
        for j in 0..count {
            let want = if i == j { 1.0 } else { 0.0 };
            let got = gram[i * count + j];
            assert!((got - want).abs() < 1e-12, "<Y{i}, Y{j}> = {got}");
        }
    }
}

#[test]
fn bands_0_to_2_are_the_contract_polynomials() {
    let k = [
        1.0 / (4.0 * PI),
        3.0 / (4.0 * PI),
        15.0 / (4.0 * PI),
        5.0 / (16.0 * PI),
        15.0 / (16.0 * PI),
    ]
    .map(f64::sqrt);
    // The contract prints these to 6 decimals: each must round to its printed value.
    for (exact, printed) in k
        .iter()
        .zip([0.282095, 0.488603, 1.092548, 0.315392, 0.546274])
    {
        assert!((exact - printed).abs() <= 5e-7, "{exact} vs {printed}");
    }
    let mut rng = Rng(7);
    let mut y = [0.0f32; 9];
    for _ in 0..500 {
        let d = rng.unit().as_vec3();
        eval_into(2, d, &mut y);
        let (x, yy, z) = (d.x as f64, d.y as f64, d.z as f64);
        let want = [
            k[0],
            k[1] * yy,
            k[1] * z,
            k[1] * x,
            k[2] * x * yy,
            k[2] * yy * z,
            k[3] * (3.0 * z * z - 1.0),
            k[2] * x * z,
            k[4] * (x * x - yy * yy),
        ];
        // Same f32 direction on both sides, and for l ≤ 2 the recurrence yields exactly these
        // polynomials; the error is the final f32 rounding, ≤ U·|Y| ≤ 1.1 U ≈ 7e-8.
        for i in 0..9 {
            assert!(
                (y[i] as f64 - want[i]).abs() < 1e-6,
                "Y[{i}]({d}) = {} want {}",
                y[i],
                want[i]
            );
        }
    }
}

#[test]
fn high_orders_are_finite_and_exact_at_the_poles_and_the_equator() {
    let axes = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    for order in [20, 30, 64] {
        let mut y = vec![0.0f32; coefficient_count(order)];
        let mut y64 = vec![0.0f64; coefficient_count(order)];
        for d in axes {
            eval_into(order, d, &mut y);
            assert!(y.iter().all(|v| v.is_finite()), "order {order} at {d}");
            for l in 0..=order {
                // Addition theorem Σ_m Y_lm² = (2l+1)/4π; axes are exact in f32, so the only
                // error is each value's rounding: relative ≤ 2U + U², assert 1e-6.
                let sum: f64 = y[l * l..(l + 1) * (l + 1)]
                    .iter()
                    .map(|v| (*v as f64).powi(2))
                    .sum();
                let want = (2 * l + 1) as f64 / (4.0 * PI);
                assert!(
                    (sum / want - 1.0).abs() < 1e-6,
                    "order {order}, l {l} at {d}: {sum} vs {want}"
                );
            }
            if d.z != 0.0 {
                // At ±z only m = 0 survives: Y_l0(±z) = (±1)^l √((2l+1)/4π), the rest exactly 0
                // ((x + iy)^m = 0); the value is rounded once to f32: ≤ U·|Y|.
                for l in 0..=order {
                    for m in -(l as i32)..=l as i32 {
                        let size = ((2 * l + 1) as f64 / (4.0 * PI)).sqrt();
                        let want = if m == 0 {
                            (d.z as f64).powi(l as i32) * size
                        } else {
                            0.0
                        };
                        let got = y[index(l, m)] as f64;
                        assert!(
                            (got - want).abs() <= U * want.abs(),
                            "Y_{l},{m}({d}) = {got}, want {want}"
                        );
                    }
                }
            }
        }
        for k in 0..16 {
            // Equator and near-pole directions in f64 (an f32 direction is off the sphere by
            // ~1e-7, which the polynomial feels ~l times more): the same theorem to 1e-12
            // relative (f64 rounding, ~order × 1e-16 per value).
            let a = 2.0 * PI * k as f64 / 16.0;
            for d in [
                DVec3::new(a.cos(), a.sin(), 0.0),
                DVec3::new(1e-5 * a.cos(), 1e-5 * a.sin(), 1.0).normalize(),
            ] {
                eval_into_f64(order, d, &mut y64);
                for l in 0..=order {
                    let sum: f64 = y64[l * l..(l + 1) * (l + 1)].iter().map(|v| v * v).sum();
                    let want = (2 * l + 1) as f64 / (4.0 * PI);
                    assert!(
                        (sum / want - 1.0).abs() < 1e-12,
                        "order {order}, l {l} at {d}: {sum}"
                    );
                }
            }
        }
    }
}

/// The midpoint rule's leading error for coefficient `k` of the band-limited `f` on a map of
/// height H (project.rs): `−(h²/24)(c_k − 2π (f Y_k)(+y) − 2π (f Y_k)(−y))`, h = π/H.
fn midpoint_error(f: &ShRgb, k: usize, height: usize) -> DVec3 {
    let h = PI / height as f64;
    let mut y = vec![0.0; coefficient_count(f.order)];
    let mut pole = DVec3::ZERO;
    for d in [DVec3::Y, -DVec3::Y] {
        eval_into_f64(f.order, d, &mut y);
        pole += f.eval(d.as_vec3()).as_dvec3() * y[k];
    }
    -(h * h / 24.0) * (f.coefficients[k].as_dvec3() - 2.0 * PI * pole)
}

/// |projection − exact − predicted| per coefficient, from three sources. (1) The O(h⁴)
/// remainder: relative to the h² term it is ~(h·n)²/10 for integrands of degree n = 8, i.e.
/// 1e-3 × (≲ 2e-5) ≈ 2e-8. (2) Map values rounded to f32: ≤ U·Σ|f||Y|ΔΩ ≤ U·‖f‖₂ (Cauchy–
/// Schwarz), ‖f‖₂ ≈ 1 for `known` coefficients: 6e-8. (3) Texel directions rounded to f32
/// (≤ 1e-7 off the sphere): errors of random sign summed over 131 072 texels with weights
/// 4π/N, ≈ 4π·|∇(fY)|·1e-7/√N ≲ 4e-8. Sum ≲ 1.3e-7; assert 3e-7 (measured: 1.6e-8). The
/// plain `sin θ ΔθΔφ` solid angle would be off by h²/24·|c| ≈ 6e-6·|c| and fail.
const PROJECTION_RESIDUAL: f64 = 3e-7;

fn check_projection(projected: &ShRgb, f: &ShRgb, height: usize, what: &str) {
    for k in 0..f.coefficients.len() {
        let predicted = midpoint_error(f, k, height);
        let error = projected.coefficients[k].as_dvec3() - f.coefficients[k].as_dvec3();
        let residual = (error - predicted).abs().max_element();
        assert!(
            residual < PROJECTION_RESIDUAL,
            "{what}: coefficient {k}: error {error}, predicted {predicted}"
        );
        // The brief's 1e-4 then follows from the prediction, |h²/24 (c − 2π fY(±y))| with
        // h²/24 = 6.3e-6, which is itself below 1e-4 − residual for these functions.
        assert!(
            predicted.abs().max_element() < 1e-4 - PROJECTION_RESIDUAL,
            "{what}: {k}: {predicted}"
        );
        assert!(
            error.abs().max_element() < 1e-4,
            "{what}: coefficient {k}: error {error}"
        );
    }
}

#[test]
fn a_map_of_known_coefficients_projects_back_to_them() {
    let f = known(4, 11);
    let map = LatLong::from_fn(512, 256, |d| f.eval(d));
    check_projection(&ShRgb::project(&map, 4), &f, 256, "order 4, 512×256");
}

#[test]
fn reconstruct_samples_the_series_at_texel_centres() {
    let f = known(3, 5);
    let map = f.reconstruct(24, 12);
    assert_eq!(map, LatLong::from_fn(24, 12, |d| f.eval(d)));
}
