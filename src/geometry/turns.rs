//! `sin 2πt` and `cos 2πt` for a sampler's `t` in [0, 1] (the azimuth of the directions the
//! cosine and power-cosine samplers draw, of the points on a sphere light and of a subsurface
//! probe), without the C library: its `sincosf` took 4–5% of an environment map's render, and
//! its last bits may differ from one C library to the next, where this code gives the same
//! bits on every build (IEEE operations only, which Rust never fuses).
//!
//! The quarter turn nearest `t` is taken out exactly: `t − q/4` lies in [−1/8, 1/8] and, for
//! q ≥ 1, within a factor of two of q/4 (Sterbenz), so the difference is exact. What is left,
//! an angle x of at most π/4, goes through the minimax polynomials of Cephes' `sinf` and
//! `cosf` (Moshier, *Methods and Programs for Mathematical Functions*, 1989), accurate to
//! about an ulp there, and the quarter turn rotates the pair.

/// `(sin 2πt, cos 2πt)`, each within 1.2e-7 of the exact value for t in [0, 1] (tested
/// against f64 at a million points).
#[inline]
#[allow(clippy::excessive_precision)] // Cephes' coefficients as published
pub(crate) fn sin_cos_turns(t: f32) -> (f32, f32) {
    let q = (t * 4.0).round();
    let x = (t - q * 0.25) * std::f32::consts::TAU;
    let z = x * x;
    let sin =
        x + x * z * (-1.666_665_461_1e-1 + z * (8.332_160_873_6e-3 + z * -1.951_529_589_1e-4));
    let cos = 1.0 - 0.5 * z
        + z * z
            * (4.166_664_568_298_827e-2
                + z * (-1.388_731_625_493_765e-3 + z * 2.443_315_711_809_948e-5));
    // sin(qπ/2 + x), cos(qπ/2 + x): an odd q swaps the pair, and q mod 4 = 2, 3 negates the
    // sine, 1, 2 the cosine. With bit masks, not branches: q is as random as the sampler.
    let q = q as i32;
    let swap = (q & 1).wrapping_neg() as u32;
    let (s, c) = (sin.to_bits(), cos.to_bits());
    let sin_bits = ((s & !swap) | (c & swap)) ^ (((q & 2) as u32) << 30);
    let cos_bits = ((c & !swap) | (s & swap)) ^ ((((q + 1) & 2) as u32) << 30);
    (f32::from_bits(sin_bits), f32::from_bits(cos_bits))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against f64 at a million evenly spaced `t` and at the quarter turns' edges: each value
    /// within 1.2e-7, two f32 ulps of values in [½, 1) (the polynomial's own ulp; x's
    /// rounding in 2π·f, half an ulp of |x| ≤ π/4 times a slope ≤ 1; the result's rounding),
    /// and sin² + cos² within 3e-7 of 1 (twice that, plus the squares' roundings).
    #[test]
    fn the_turns_are_sine_and_cosine_of_two_pi_t() {
        let edges = (0..=8).flat_map(|k| {
            let t = k as f32 / 8.0;
            [t.next_down().max(0.0), t, t.next_up().min(1.0)]
        });
        let even = (0..=1_000_000).map(|i| i as f32 / 1e6);
        let mut worst = 0.0f64;
        for t in edges.chain(even) {
            let (s, c) = sin_cos_turns(t);
            let (es, ec) = (std::f64::consts::TAU * t as f64).sin_cos();
            let error = (s as f64 - es).abs().max((c as f64 - ec).abs());
            worst = worst.max(error);
            assert!(error <= 1.2e-7, "t = {t}: ({s}, {c}) against ({es}, {ec})");
            let norm = (s as f64).powi(2) + (c as f64).powi(2);
            assert!((norm - 1.0).abs() <= 3e-7, "t = {t}: sin² + cos² = {norm}");
        }
        assert!(
            worst > 0.0,
            "no value differed from f64's: nothing was compared"
        );
    }

    /// Where the exact values are representable, it gives them: the quarter turns.
    #[test]
    fn the_quarter_turns_are_exact() {
        for (t, expected) in [
            (0.0, (0.0, 1.0)),
            (0.25, (1.0, 0.0)),
            (0.5, (0.0, -1.0)),
            (0.75, (-1.0, 0.0)),
            (1.0, (0.0, 1.0)),
        ] {
            assert_eq!(sin_cos_turns(t), expected, "t = {t}");
        }
    }
}
