//! The texel of a direction without the C library's `acos` and `atan2`: polynomials with a
//! known error bound, and the exact route wherever that bound could change the answer.
//!
//! [`LatLong::texel_of`](super::LatLong::texel_of) takes `⌊u·W⌋, ⌊v·H⌋` of `(u, v) = uv_of(d)`,
//! computed with libm's `acos` and `atan2` in f64 (23 ns per direction here, most of the time of
//! the direction term a relight adds per escaping pixel). This module computes the same angles
//! with Abramowitz & Stegun's approximations 4.4.46 (`acos`) and 4.4.49 (`atan`), evaluated in
//! f64 (rounding ≈ 10⁻¹⁵ rad, negligible). A&S give 2·10⁻⁸ rad for both; with the coefficients
//! as printed (10 digits) `acos` reaches 2.18·10⁻⁸ on a dense scan, so the bound used, and
//! tested, is 2.5·10⁻⁸. When both scaled coordinates lie farther than [`MARGIN`] (in radians,
//! 40× the bound) from a texel edge, the floor of the approximate coordinate is the floor of
//! the exact one, so the texel is the same; otherwise (a fraction 2·(W/2π + H/π)·MARGIN of the
//! directions, about 0.13% on a 2048 × 1024 map: at texel edges, the seam and the poles) the
//! caller takes the exact route. The result is bit-identical to the exact route either way,
//! which the tests check over a million directions and at texel edges.

use glam::Vec3;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Distance from a texel edge, in radians, under which the exact route decides.
const MARGIN: f64 = 1e-6;

/// Directions per batch: two AVX registers of f64 lanes, or four SSE2 ones.
pub(super) const LANES: usize = 8;
/// The batch answer for a direction left to the exact route.
pub(super) const UNDECIDED: u32 = u32::MAX;

/// `acos(y)`, |y| ≤ 1, within 2.5·10⁻⁸ (A&S 4.4.46 on |y|, reflected for y < 0).
#[inline(always)]
fn acos(y: f64) -> f64 {
    const A: [f64; 8] = [
        1.570_796_305_0,
        -0.214_598_801_6,
        0.088_978_987_4,
        -0.050_174_304_6,
        0.030_891_881_0,
        -0.017_088_125_6,
        0.006_670_090_1,
        -0.001_262_491_1,
    ];
    let x = y.abs();
    let p = A.iter().rev().fold(0.0, |acc, a| acc * x + a);
    let r = (1.0 - x).sqrt() * p;
    if y < 0.0 {
        PI - r
    } else {
        r
    }
}

/// `atan(t)`, 0 ≤ t ≤ 1, within 2.5·10⁻⁸ (A&S 4.4.49; 1.4·10⁻⁸ measured).
#[inline(always)]
fn atan_unit(t: f64) -> f64 {
    const A: [f64; 8] = [
        -0.333_331_452_8,
        0.199_935_508_5,
        -0.142_088_994_4,
        0.106_562_639_3,
        -0.075_289_640_0,
        0.042_909_613_8,
        -0.016_165_736_7,
        0.002_866_225_7,
    ];
    let s = t * t;
    let p = A.iter().rev().fold(0.0, |acc, a| acc * s + a);
    t * (1.0 + s * p)
}

/// `atan2(y, x)` in [−π, π], within 2.5·10⁻⁸; NaN for (0, 0). Branch-free (selects), so a
/// batch vectorises.
#[inline(always)]
fn atan2(y: f64, x: f64) -> f64 {
    let (ay, ax) = (y.abs(), x.abs());
    let steep = ay > ax;
    let t = if steep { ax } else { ay } / if steep { ay } else { ax };
    let mut r = atan_unit(t);
    r = if steep { FRAC_PI_2 - r } else { r };
    r = if x < 0.0 { PI - r } else { r };
    if y < 0.0 {
        -r
    } else {
        r
    }
}

/// `(⌊c⌋, whether c is farther than margin from an integer and ≥ 0)`; false for NaN.
#[inline(always)]
fn safe_floor(c: f64, margin: f64) -> (f64, bool) {
    let f = c.floor();
    let frac = c - f;
    (f, frac > margin && frac < 1.0 - margin && f >= 0.0)
}

/// The texel index `j·width + i` of each unit direction of the batch, or [`UNDECIDED`] near a
/// texel edge (or for a non-finite direction), where the exact route must decide.
pub(super) fn fast_texels(dirs: &[Vec3; LANES], width: usize, height: usize) -> [u32; LANES] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { fast_texels_avx2(dirs, width, height) };
    }
    fast_texels_portable(dirs, width, height)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fast_texels_avx2(dirs: &[Vec3; LANES], width: usize, height: usize) -> [u32; LANES] {
    fast_texels_portable(dirs, width, height)
}

/// The batch as plain lane-wise code: the same operations with or without AVX2 (no FMA, so
/// no change of rounding between the two).
#[inline(always)]
fn fast_texels_portable(dirs: &[Vec3; LANES], width: usize, height: usize) -> [u32; LANES] {
    let (w, h) = (width as f64, height as f64);
    let (margin_u, margin_v) = (MARGIN / TAU * w, MARGIN / PI * h);
    let mut out = [UNDECIDED; LANES];
    for (o, d) in out.iter_mut().zip(dirs) {
        let (x, y, z) = (d.x as f64, d.y as f64, d.z as f64);
        let theta = acos(y.clamp(-1.0, 1.0));
        let phi = atan2(x, -z);
        let phi = if phi < 0.0 { phi + TAU } else { phi };
        let (i, ok_u) = safe_floor(phi / TAU * w, margin_u);
        let (j, ok_v) = safe_floor(theta / PI * h, margin_v);
        let ok = ok_u && ok_v && i < w && j < h;
        *o = if ok { (j * w + i) as u32 } else { UNDECIDED };
    }
    out
}

/// `(u, v)` of each unit direction of the batch (as `uv_of`, within 2.5·10⁻⁸ rad: the
/// polynomial angles), for box averages, whose edges need no more; as two arrays, so that the
/// lanes vectorise.
pub(super) fn fast_uv(dirs: &[Vec3; LANES]) -> ([f64; LANES], [f64; LANES]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { fast_uv_avx2(dirs) };
    }
    fast_uv_portable(dirs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fast_uv_avx2(dirs: &[Vec3; LANES]) -> ([f64; LANES], [f64; LANES]) {
    fast_uv_portable(dirs)
}

#[inline(always)]
fn fast_uv_portable(dirs: &[Vec3; LANES]) -> ([f64; LANES], [f64; LANES]) {
    let (mut u, mut v) = ([0.0; LANES], [0.0; LANES]);
    for k in 0..LANES {
        let d = dirs[k];
        let (x, y, z) = (d.x as f64, d.y as f64, d.z as f64);
        let theta = acos(y.clamp(-1.0, 1.0));
        let phi = atan2(x, -z);
        let phi = if phi < 0.0 { phi + TAU } else { phi };
        u[k] = (phi / TAU).min(1.0 - f64::EPSILON);
        v[k] = theta / PI;
    }
    (u, v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::environment::map::uv_of;

    /// The bound that [`MARGIN`] rests on: both approximations within 2.5·10⁻⁸ of libm on a
    /// dense grid, signs and quadrants included (module docs: A&S's 2·10⁻⁸ for unrounded
    /// coefficients, 2.18·10⁻⁸ as printed; f64 rounding adds ~10⁻¹⁵).
    #[test]
    fn approximations_are_within_their_bound() {
        let bound = 2.5e-8;
        for k in 0..=200_000 {
            let y = -1.0 + 2.0 * k as f64 / 200_000.0;
            assert!((acos(y) - y.acos()).abs() <= bound, "acos({y})");
        }
        for k in 0..200_000 {
            let a = -PI + TAU * (k as f64 + 0.5) / 200_000.0;
            let (s, c) = a.sin_cos();
            for r in [1e-3, 1.0, 7.5] {
                let err = (atan2(r * s, r * c) - (r * s).atan2(r * c)).abs();
                assert!(err <= bound, "atan2 at {a}: {err}");
            }
        }
    }

    fn exact(d: Vec3, w: usize, h: usize) -> (usize, usize) {
        let (u, v) = uv_of(d);
        (
            ((u * w as f64) as usize).min(w - 1),
            ((v * h as f64) as usize).min(h - 1),
        )
    }

    /// Wherever the fast route answers, it answers as the exact route does: a million
    /// pseudo-random directions, and directions a few ulps either side of texel edges.
    #[test]
    fn fast_texels_are_the_exact_texels() {
        let (w, h) = (2048, 1024);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut answered, mut total) = (0, 0);
        let mut batch = Vec::new();
        let mut check = |d: Vec3| {
            batch.push(d);
            if batch.len() < LANES {
                return;
            }
            let dirs: [Vec3; LANES] = std::array::from_fn(|l| batch[l]);
            for (d, index) in dirs.iter().zip(fast_texels(&dirs, w, h)) {
                total += 1;
                if index != UNDECIDED {
                    answered += 1;
                    let (i, j) = exact(*d, w, h);
                    assert_eq!(index as usize, j * w + i, "direction {d:?}");
                }
            }
            batch.clear();
        };
        for _ in 0..1_000_000 {
            let (u, v) = (next(), next());
            let z = 2.0 * v - 1.0;
            let r = (1.0 - z * z).sqrt();
            let a = TAU * u;
            check(Vec3::new((r * a.cos()) as f32, z as f32, (r * a.sin()) as f32).normalize());
        }
        // Texel edges (i/W, j/H), nudged by 0, ±1e-7 and ±1e-5 of a texel.
        for i in (0..=w).step_by(37) {
            for j in (0..=h).step_by(29) {
                for e in [0.0, 1e-7, -1e-7, 1e-5, -1e-5] {
                    let d = crate::environment::map::direction_of(
                        (i as f64 + e) / w as f64,
                        (j as f64 + e) / h as f64,
                    );
                    check(d.normalize());
                }
            }
        }
        for d in [Vec3::Y, -Vec3::Y, Vec3::X, -Vec3::X, Vec3::Z, -Vec3::Z] {
            check(d);
        }
        // The fast route decides nearly everything (the margin costs ~0.13%: module docs).
        assert!(
            answered as f64 > 0.99 * 1_000_000.0,
            "{answered} of {total}"
        );
        let nan = [Vec3::splat(f32::NAN); LANES];
        assert_eq!(fast_texels(&nan, w, h), [UNDECIDED; LANES]);
        // The portable loop (taken without AVX2) is the same code: the same answers.
        let dirs: [Vec3; LANES] =
            std::array::from_fn(|l| Vec3::new(0.3, 0.1 * l as f32 - 0.4, -1.0).normalize());
        assert_eq!(fast_texels(&dirs, w, h), fast_texels_portable(&dirs, w, h));
    }
}
