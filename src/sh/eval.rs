//! Evaluation of the real SH basis at a direction, by recurrence, in f64.
//!
//! Every basis function factors as `Y_lm(x, y, z) = N_l^|m|(z) · T_m(x, y)` with
//!
//! * `T_0 = 1`, `T_m = √2 · Re (x + iy)^m`, `T_−m = √2 · Im (x + iy)^m` (= √2 sin^m θ cos mφ and
//!   √2 sin^m θ sin mφ), built by the complex-power recurrence
//!   `(x + iy)^m = (x + iy)^(m−1) · (x + iy)`: no trigonometry, exact zeros at the poles;
//! * `N_l^m(z) = K_l^m P_l^m(z) / sin^m θ` the orthonormalised associated Legendre function with
//!   its `sin^m θ` factor removed (a polynomial in z), `K_l^m = √((2l+1)/(4π) · (l−m)!/(l+m)!)`,
//!   `P_l^m` without the Condon–Shortley phase. It is built by the fully normalised recurrences
//!   (Holmes & Featherstone, "A unified approach to the Clenshaw summation and the recursive
//!   computation of very high degree and order normalised associated Legendre functions",
//!   J. Geodesy 76, 279–299, 2002, here without the `sin^m θ` factors):
//!
//! ```text
//! N_0^0 = 1/√(4π),   N_m^m = N_(m−1)^(m−1) · √((2m+1)/(2m))
//! N_l^m = a_l^m (z N_(l−1)^m − N_(l−2)^m / a_(l−1)^m),   a_l^m = √((4l²−1)/(l²−m²))
//! ```
//!
//! (with `N_(m−1)^m = 0`; `1/a_(l−1)^m` is Holmes & Featherstone's `b_l^m`). No factorial
//! appears, so nothing overflows; the forward recurrence in l is stable. `N_l^m(±1)` grows
//! with l (about 10¹² at l = 64, m = 32) but it only ever multiplies `(x + iy)^m`, which is
//! small there, so every value stays within `√((2l+1)/(4π))`. The factors `a`, `1/a` and
//! `N_m^m` for l ≤ 64 are tabulated once per process (on the first call, about 35 KB), so a
//! call costs a few multiply-adds per (l, m) and never allocates; higher bands compute the same
//! factors inline (no maximum order; the tests cover order 70).
//!
//! The recurrence assumes `x² + y² + z² = 1`; directions are used as given, not renormalised.

use glam::{DVec3, Vec3};
use std::f64::consts::SQRT_2;
use std::sync::OnceLock;

use super::coefficient_count;
#[cfg(test)]
use super::index;

/// 1/√(4π): `Y_00`.
const Y00: f64 = 0.282_094_791_773_878_14;

/// Bands whose recurrence factors are tabulated (higher bands compute the same values inline).
const TABLE_ORDER: usize = 64;

/// The recurrence factors for `m ≤ l ≤ TABLE_ORDER`, packed at `l(l+1)/2 + m`: `a_l^m` and
/// `b_l^m = 1/a_(l−1)^m` (both 0 at l = m), and the diagonal `N_m^m`.
struct Factors {
    a: Vec<f64>,
    b: Vec<f64>,
    diagonal: Vec<f64>,
}

/// Built once per process on first use (about 35 KB): every call after that is table look-ups.
static FACTORS: OnceLock<Factors> = OnceLock::new();

/// `a_l^m = √((4l²−1)/(l²−m²))`, for l > m.
fn a(l: usize, m: usize) -> f64 {
    let (l2, m2) = ((l * l) as f64, (m * m) as f64);
    ((4.0 * l2 - 1.0) / (l2 - m2)).sqrt()
}

/// `N_m^m / N_(m−1)^(m−1) = √((2m+1)/(2m))`, for m > 0.
fn diagonal_step(m: usize) -> f64 {
    ((2 * m + 1) as f64 / (2 * m) as f64).sqrt()
}

fn factors() -> &'static Factors {
    FACTORS.get_or_init(|| {
        let packed = (TABLE_ORDER + 1) * (TABLE_ORDER + 2) / 2;
        let (mut fa, mut fb) = (vec![0.0; packed], vec![0.0; packed]);
        let mut diagonal = vec![Y00; TABLE_ORDER + 1];
        for m in 0..=TABLE_ORDER {
            if m > 0 {
                diagonal[m] = diagonal[m - 1] * diagonal_step(m);
            }
            for l in m + 1..=TABLE_ORDER {
                fa[l * (l + 1) / 2 + m] = a(l, m);
                fb[l * (l + 1) / 2 + m] = if l == m + 1 { 0.0 } else { 1.0 / a(l - 1, m) };
            }
        }
        Factors {
            a: fa,
            b: fb,
            diagonal,
        }
    })
}

/// Calls `put(l, index(l, m), Y_lm(d))` for every l ≤ `order` and |m| ≤ l, in f64.
///
/// Each index is visited once, in no particular order. Inlined into every caller, so a closure
/// that accumulates costs nothing beyond the sum. The values of a given (l, m) do not depend
/// on `order` (tabulated and inline factors are the same numbers).
#[inline]
pub(crate) fn for_each_basis(order: usize, d: DVec3, mut put: impl FnMut(usize, usize, f64)) {
    let table = factors();
    let (x, y, z) = (d.x, d.y, d.z);
    let mut diagonal = Y00; // N_m^m
    let (mut re, mut im) = (1.0, 0.0); // (x + iy)^m
    for m in 0..=order {
        if m > 0 {
            diagonal = match table.diagonal.get(m) {
                Some(tabulated) => *tabulated,
                None => diagonal * diagonal_step(m),
            };
            (re, im) = (re * x - im * y, re * y + im * x);
        }
        let (cos_part, sin_part) = (SQRT_2 * re, SQRT_2 * im);
        let (mut previous, mut before) = (0.0, 0.0); // N_(l−1)^m, N_(l−2)^m
        for l in m..=order {
            let n = if l == m {
                diagonal
            } else if l <= TABLE_ORDER {
                let k = l * (l + 1) / 2 + m;
                table.a[k] * (z * previous - table.b[k] * before)
            } else {
                let b = if l == m + 1 { 0.0 } else { 1.0 / a(l - 1, m) };
                a(l, m) * (z * previous - b * before)
            };
            (before, previous) = (previous, n);
            let centre = l * l + l;
            if m == 0 {
                put(l, centre, n);
            } else {
                put(l, centre + m, n * cos_part);
                put(l, centre - m, n * sin_part);
            }
        }
    }
}

/// Writes `Y_lm(d)` for all `(order + 1)²` basis functions into `out[index(l, m)]`.
///
/// `d` must be a unit vector (it is not renormalised). Computed in f64 and rounded once to f32;
/// allocation-free, any order (tested to 64); entries of `out` past `(order + 1)²` are left
/// untouched.
///
/// ```
/// use relight::sh::{eval_into, index};
/// let mut y = [0.0f32; 9];
/// eval_into(2, glam::Vec3::X, &mut y);
/// assert!((y[index(1, 1)] - 0.488_603).abs() < 1e-6); // Y11 = 0.488603 x
/// assert_eq!(y[index(1, -1)], 0.0); // Y1-1 = 0.488603 y
/// ```
///
/// # Panics
/// If `out.len() < coefficient_count(order)`.
pub fn eval_into(order: usize, d: Vec3, out: &mut [f32]) {
    let d = d.as_dvec3();
    // The orders a render's SH transfer takes most (a Lambertian scene's 2, glossy ones' 4
    // and up) with the order known where the recurrence is compiled, so that its loops unroll:
    // the same operations on the same factors, the same bits (tested). At order 2 it took
    // its share of an environment map's render from 4.6% to 3.1% (`perf record`).
    match order {
        1 => eval_unrolled::<1>(d, out),
        2 => eval_unrolled::<2>(d, out),
        3 => eval_unrolled::<3>(d, out),
        4 => eval_unrolled::<4>(d, out),
        _ => {
            let out = &mut out[..coefficient_count(order)];
            for_each_basis(order, d, |_, k, y| out[k] = y as f32);
        }
    }
}

/// [`eval_into`] for `ORDER`, a constant.
#[inline(always)]
fn eval_unrolled<const ORDER: usize>(d: DVec3, out: &mut [f32]) {
    let out = &mut out[..(ORDER + 1) * (ORDER + 1)];
    for_each_basis(ORDER, d, |_, k, y| out[k] = y as f32);
}

/// [`eval_into`] in f64 throughout: for references, quadrature and tests.
///
/// # Panics
/// If `out.len() < coefficient_count(order)`.
pub fn eval_into_f64(order: usize, d: DVec3, out: &mut [f64]) {
    let out = &mut out[..coefficient_count(order)];
    for_each_basis(order, d, |_, k, y| out[k] = y);
}

/// All `(order + 1)²` basis values at unit direction `d` in a new vector (allocates; prefer
/// [`eval_into`] in loops).
///
/// ```
/// use relight::sh::{eval, index};
/// let y = eval(2, glam::Vec3::Z);
/// assert_eq!(y.len(), 9);
/// assert!((y[index(2, 0)] - 0.315_392 * 2.0).abs() < 1e-6); // Y20 = 0.315392 (3z² − 1)
/// ```
#[must_use]
pub fn eval(order: usize, d: Vec3) -> Vec<f32> {
    let mut out = vec![0.0; coefficient_count(order)];
    eval_into(order, d, &mut out);
    out
}

/// `Y_lm(d)` for one (l, m) by an independent slow route: the unnormalised recurrence for
/// `P_l^m(cos θ)` (Numerical Recipes' `plgndr`), `K_l^m` from a sum of logarithms, and
/// `cos mφ`, `sin mφ` from `atan2`. Only for tests.
#[cfg(test)]
fn reference(l: usize, m: i32, d: DVec3) -> f64 {
    let ma = m.unsigned_abs() as usize;
    let (z, s) = (d.z, (d.x * d.x + d.y * d.y).sqrt());
    // P_ma^ma = (2ma − 1)!! s^ma, then the unnormalised three-term recurrence.
    let mut pmm = 1.0;
    for i in 0..ma {
        pmm *= (2 * i + 1) as f64 * s;
    }
    let (mut before, mut previous) = (0.0, pmm);
    for k in ma + 1..=l {
        let p =
            ((2 * k - 1) as f64 * z * previous - (k + ma - 1) as f64 * before) / (k - ma) as f64;
        (before, previous) = (previous, p);
    }
    let ln_factorial = |n: usize| (1..=n).map(|i| (i as f64).ln()).sum::<f64>();
    let ln_k = 0.5
        * (((2 * l + 1) as f64 / (4.0 * std::f64::consts::PI)).ln() + ln_factorial(l - ma)
            - ln_factorial(l + ma));
    let phi = d.y.atan2(d.x);
    let azimuth = match m {
        0 => 1.0,
        m if m > 0 => SQRT_2 * (m as f64 * phi).cos(),
        _ => SQRT_2 * (ma as f64 * phi).sin(),
    };
    ln_k.exp() * previous * azimuth
}

#[cfg(test)]
mod tests {
    use super::*;

    fn directions() -> Vec<DVec3> {
        let mut v = vec![
            DVec3::new(0.3, -0.5, 0.81),
            DVec3::new(-0.9, 0.2, -0.1),
            DVec3::new(0.01, 0.02, 0.9997),
        ];
        v.push(DVec3::new(0.6, 0.8, 0.0)); // equator
        v.push(DVec3::new(-1e-3, 2e-3, -1.0)); // near the south pole
        v.into_iter().map(DVec3::normalize).collect()
    }

    #[test]
    fn order_30_matches_the_slow_reference() {
        // Both routes are f64; the reference's `exp(ln K)` carries a relative error of about
        // 1e-16 · |ln K| ≲ 1e-14 (|ln K| < 120 at l = 30) and the unnormalised recurrence about
        // 30 roundings; values are at most √(61/4π) ≈ 2.2, so 1e-11 absolute is well clear.
        let order = 30;
        let mut fast = vec![0.0; coefficient_count(order)];
        for d in directions() {
            eval_into_f64(order, d, &mut fast);
            for l in 0..=order {
                for m in -(l as i32)..=l as i32 {
                    let (got, want) = (fast[index(l, m)], reference(l, m, d));
                    assert!(
                        (got - want).abs() <= 1e-11,
                        "Y_{l},{m}({d}) = {got}, reference {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn bands_past_the_table_continue_the_same_recurrence() {
        // Inline factors are the tabulated numbers, so bands ≤ 64 are bit-identical at order
        // 70; bands 65..=70 against the reference (|ln K| < 600: ~1e-13 relative) to 1e-11.
        let d = DVec3::new(0.36, -0.48, 0.8);
        let (mut low, mut high) = (
            vec![0.0; coefficient_count(64)],
            vec![0.0; coefficient_count(70)],
        );
        eval_into_f64(64, d, &mut low);
        eval_into_f64(70, d, &mut high);
        assert_eq!(low[..], high[..low.len()]);
        for l in 65..=70 {
            for m in -(l as i32)..=l as i32 {
                let (got, want) = (high[index(l, m)], reference(l, m, d));
                assert!(
                    (got - want).abs() <= 1e-11,
                    "Y_{l},{m} = {got}, reference {want}"
                );
            }
        }
    }

    /// Every order, the unrolled ones among them, is the f64 recurrence rounded once to f32,
    /// bit for bit, and leaves the entries past its own untouched.
    #[test]
    fn each_order_is_the_f64_recurrence_rounded_once() {
        for order in 0..=8 {
            let n = coefficient_count(order);
            for d in directions() {
                let mut single = vec![f32::NAN; n + 3];
                let mut double = vec![0.0; n];
                eval_into(order, d.as_vec3(), &mut single);
                eval_into_f64(order, d.as_vec3().as_dvec3(), &mut double);
                for k in 0..n {
                    assert_eq!(
                        single[k].to_bits(),
                        (double[k] as f32).to_bits(),
                        "order {order}, index {k}"
                    );
                }
                assert!(
                    single[n..].iter().all(|v| v.is_nan()),
                    "order {order} wrote past its end"
                );
            }
        }
    }

    #[test]
    fn f32_output_is_the_f64_value_rounded_once() {
        let (order, d) = (12, Vec3::new(0.48, -0.6, 0.64));
        let (mut single, mut double) = (vec![0.0; 169], vec![0.0; 169]);
        eval_into(order, d, &mut single);
        eval_into_f64(order, d.as_dvec3(), &mut double);
        for k in 0..169 {
            assert_eq!(single[k], double[k] as f32, "index {k}");
        }
    }
}
