//! The common case of [`LatLong::box_average`](super::LatLong::box_average), a footprint
//! square within 2×2 texels, for four directions at a time in AVX's 4-lane f64 vectors.
//!
//! Each lane performs the scalar `box_at`'s operations in its order, all of them correctly
//! rounded IEEE operations (no FMA), so a lane's value is the scalar one bit for bit. `min`
//! and `max` here compare values that are never NaN (the lanes where an input is NaN are left
//! to the scalar path) and, where two zeros meet, both +0 (a difference of equal values), so
//! `vminpd`/`vmaxpd` and Rust's `f64::min`/`max` agree; truncation to `i32` is `as i64` for
//! the non-negative values below 2³¹ it is applied to (texel rows, and columns offset by one
//! map width: a map 2³⁰ texels wide or more goes the scalar way). A lane whose square
//! leaves 2×2 texels, or whose overlaps sum to zero, is not written: the caller takes the
//! scalar path there.

use super::LatLong;
use glam::Vec3;

/// Four lanes.
pub(super) const WIDTH: usize = 4;

/// The 2×2 box averages of the lanes about `(u[k], v[k])` (direction y component `y[k]`,
/// half-width `half[k]` > 0) into `out[k]`, as bit `k` of the result for the lanes written;
/// `None` where the CPU lacks AVX or the map is 2³⁰ texels wide or more (every lane to the
/// scalar path).
pub(super) fn box_2x2(
    map: &LatLong,
    u: &[f64; WIDTH],
    v: &[f64; WIDTH],
    y: &[f32; WIDTH],
    half: &[f32; WIDTH],
    out: &mut [Vec3; WIDTH],
) -> Option<u32> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") && map.width < 1 << 30 {
        // SAFETY: the CPU supports AVX (checked just above).
        return Some(unsafe { avx::box_2x2(map, u, v, y, half, out) });
    }
    let _ = (map, u, v, y, half, out);
    None
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{LatLong, WIDTH};
    use glam::Vec3;
    use std::arch::x86_64::*;
    use std::f64::consts::PI;

    #[target_feature(enable = "avx")]
    pub(super) unsafe fn box_2x2(
        map: &LatLong,
        u: &[f64; WIDTH],
        v: &[f64; WIDTH],
        y: &[f32; WIDTH],
        half: &[f32; WIDTH],
        out: &mut [Vec3; WIDTH],
    ) -> u32 {
        let (w, h) = (map.width as f64, map.height as f64);
        let splat = |x: f64| _mm256_set1_pd(x);
        let (u, v) = (_mm256_loadu_pd(u.as_ptr()), _mm256_loadu_pd(v.as_ptr()));
        let y = _mm256_cvtps_pd(_mm_loadu_ps(y.as_ptr()));
        let half = _mm256_cvtps_pd(_mm_loadu_ps(half.as_ptr()));
        // Lanes with a NaN anywhere go the scalar way (`min`/`max` differ on NaN), and so do
        // those without a square (half-width 0: the caller's lookup).
        let ordered = _mm256_and_pd(
            _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_ORD_Q>(u, v),
                _mm256_cmp_pd::<_CMP_ORD_Q>(y, half),
            ),
            _mm256_cmp_pd::<_CMP_GT_OQ>(half, _mm256_setzero_pd()),
        );
        let (add, sub, mul, div) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd, _mm256_div_pd);
        let (min, max) = (_mm256_min_pd, _mm256_max_pd);
        // y.clamp(−1, 1): neither bound is reached by a zero, and NaN lanes are dropped.
        let y = min(max(y, splat(-1.0)), splat(1.0));
        let sin = max(_mm256_sqrt_pd(sub(splat(1.0), mul(y, y))), splat(1e-9));
        let (cy, cx) = (mul(v, splat(h)), mul(u, splat(w)));
        let dv = mul(half, splat(h / PI));
        let du = min(div(mul(half, splat(w / (2.0 * PI))), sin), splat(0.5 * w));
        // (cy − dv).max(0) and the like below: a difference of 0 is +0, as is the bound.
        let (y0, y1) = (max(sub(cy, dv), splat(0.0)), min(add(cy, dv), splat(h)));
        let (x0, x1) = (sub(cx, du), add(cx, du));
        let j0 = _mm256_cvttpd_epi32(y0);
        let i0 = _mm_sub_epi32(
            _mm256_cvttpd_epi32(add(x0, splat(w))),
            _mm_set1_epi32(map.width as i32),
        );
        let row_split = _mm256_cvtepi32_pd(_mm_add_epi32(j0, _mm_set1_epi32(1)));
        let column_split = _mm256_cvtepi32_pd(_mm_add_epi32(i0, _mm_set1_epi32(1)));
        let within = _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_LE_OQ>(y1, add(row_split, splat(1.0))),
            _mm256_cmp_pd::<_CMP_LE_OQ>(x1, add(column_split, splat(1.0))),
        );
        let theta_c = mul(splat(PI), v);
        let (ya, yb) = (min(y1, row_split), max(y0, row_split));
        let row = |from: __m256d, to: __m256d| {
            let length = max(sub(to, from), splat(0.0));
            let theta = div(mul(splat(PI), add(from, to)), splat(2.0 * h));
            mul(length, add(sin, mul(y, sub(theta, theta_c))))
        };
        let (r0, r1) = (row(y0, ya), row(yb, y1));
        let c0 = sub(min(x1, column_split), x0);
        let c1 = max(sub(x1, column_split), splat(0.0));
        let total = mul(add(r0, r1), add(c0, c1));
        let positive = _mm256_cmp_pd::<_CMP_GT_OQ>(total, splat(0.0));
        let done = _mm256_movemask_pd(_mm256_and_pd(_mm256_and_pd(ordered, within), positive));
        if done == 0 {
            return 0;
        }
        // The four texels of each lane, widened, channel by channel: t[c][corner][lane].
        let (mut rows, mut columns) = ([0i32; WIDTH], [0i32; WIDTH]);
        _mm_storeu_si128(rows.as_mut_ptr() as *mut __m128i, j0);
        _mm_storeu_si128(columns.as_mut_ptr() as *mut __m128i, i0);
        let mut t = [[[0.0f64; WIDTH]; 4]; 3];
        for lane in 0..WIDTH {
            if done & (1 << lane) == 0 {
                continue;
            }
            let (j, i) = (rows[lane] as i64, columns[lane] as i64);
            let texel = |j: i64, i: i64| map.texel_near(j, i);
            for (corner, value) in [
                texel(j, i),
                texel(j, i + 1),
                texel(j + 1, i),
                texel(j + 1, i + 1),
            ]
            .into_iter()
            .enumerate()
            {
                for c in 0..3 {
                    t[c][corner][lane] = value[c] as f64;
                }
            }
        }
        let inverse = div(splat(1.0), total);
        let mut channels = [[0.0f32; WIDTH]; 3];
        for c in 0..3 {
            let [t00, t01, t10, t11] = t[c].map(|corner| _mm256_loadu_pd(corner.as_ptr()));
            let top = mul(add(mul(t00, c0), mul(t01, c1)), r0);
            let bottom = mul(add(mul(t10, c0), mul(t11, c1)), r1);
            let value = _mm256_cvtpd_ps(mul(add(top, bottom), inverse));
            _mm_storeu_ps(channels[c].as_mut_ptr(), value);
        }
        for lane in 0..WIDTH {
            if done & (1 << lane) != 0 {
                out[lane] = Vec3::new(channels[0][lane], channels[1][lane], channels[2][lane]);
            }
        }
        done as u32
    }
}
