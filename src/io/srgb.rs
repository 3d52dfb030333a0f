//! The display encoding, 8-bit sRGB: `byte = ⌊255 · srgb(clamp(2^EV · v)) + ½⌋`, the one place
//! anything is clamped. [`display_byte`] is the definition; [`to_srgb8`] and [`to_srgba8_into`]
//! compute it through a table that gives the same byte for every f32 (tested exhaustively over
//! the curve's power-law branch), about ten times faster than `powf` per value.
//!
//! Why the table is exact: a byte is a non-decreasing step function of x = 2^EV · v. On the
//! linear branch (x ≤ 0.0031308) every step is an f32 multiplication or addition by a positive
//! constant, monotone under round-to-nearest; on the power branch monotonicity rests on the
//! platform's `powf` and is checked for all 7·10⁷ floats there by a test. A monotone step
//! function is fixed by its thresholds, and each table bucket (the floats sharing their top 16
//! bits) holds at most one of them, found by bisection over the bucket's floats, so one
//! comparison per value selects the byte.

use crate::image::Image;
use rayon::prelude::*;
use std::sync::OnceLock;

/// The sRGB opto-electronic transfer function (IEC 61966-2-1) of a linear value, clamped to [0, 1].
pub fn srgb_encode(linear: f32) -> f32 {
    let v = linear.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The display byte of `x` (a linear value already multiplied by 2^EV): the definition.
pub fn display_byte(x: f32) -> u8 {
    (srgb_encode(x) * 255.0 + 0.5) as u8
}

/// Table buckets: the positive floats below 1.0 by their top 16 bits.
const BUCKETS: usize = (1.0f32.to_bits() >> SHIFT) as usize;
const SHIFT: u32 = 16;

/// Per bucket: the byte of its smallest float, and the smallest float in it with a larger byte
/// (+∞ when the byte does not change inside the bucket).
struct Table {
    base: Vec<u8>,
    step: Vec<f32>,
}

fn table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut base = Vec::with_capacity(BUCKETS);
        let mut step = Vec::with_capacity(BUCKETS);
        for bucket in 0..BUCKETS as u32 {
            let first = bucket << SHIFT;
            let last = first | ((1 << SHIFT) - 1);
            let b = display_byte(f32::from_bits(first));
            let top = display_byte(f32::from_bits(last));
            // At most one step per bucket: a bucket spans at most 2⁻⁷ of its floats' value,
            // and one byte spans more than that everywhere on the curve (the slope times x is
            // at most 0.44, at x = 1: 1/255 > 0.44 · 2⁻⁷).
            assert!(
                top <= b.saturating_add(1),
                "two display steps in one bucket"
            );
            base.push(b);
            step.push(if top == b {
                f32::INFINITY
            } else {
                // The smallest float of the bucket whose byte is `top` (bisection on bits).
                let (mut lo, mut hi) = (first, last);
                while lo < hi {
                    let mid = lo + (hi - lo) / 2;
                    if display_byte(f32::from_bits(mid)) == top {
                        hi = mid;
                    } else {
                        lo = mid + 1;
                    }
                }
                f32::from_bits(lo)
            });
        }
        Table { base, step }
    })
}

/// [`display_byte`], through the table.
#[inline]
fn fast_byte(table: &Table, x: f32) -> u8 {
    if x > 0.0 && x < 1.0 {
        let i = (x.to_bits() >> SHIFT) as usize;
        table.base[i] + u8::from(x >= table.step[i])
    } else if x >= 1.0 {
        255
    } else {
        0 // zero, negative or NaN (the clamp gives 0 or NaN, and NaN as u8 is 0)
    }
}

/// [`display_byte`] of `x` through the table (for tests of the table).
pub fn display_byte_fast(x: f32) -> u8 {
    fast_byte(table(), x)
}

/// Values per parallel chunk (a multiple of 3: whole pixels).
const CHUNK: usize = 3 * 4096;

/// The display encoding of `image` at `2^exposure`, as 8-bit sRGB.
pub fn to_srgb8(image: &Image, exposure: f32) -> image::RgbImage {
    let (scale, table) = (exposure.exp2(), table());
    let mut bytes = vec![0u8; image.as_slice().len()];
    bytes
        .par_chunks_mut(CHUNK)
        .zip(image.as_slice().par_chunks(CHUNK))
        .for_each(|(out, values)| {
            for (o, &v) in out.iter_mut().zip(values) {
                *o = fast_byte(table, v * scale);
            }
        });
    image::RgbImage::from_raw(image.width(), image.height(), bytes).expect("3 bytes per pixel")
}

/// [`to_srgb8`] as RGBA (alpha 255) into `out`, resized to 4 bytes a pixel: the same bytes a
/// PNG of the image holds, laid out for a canvas' `ImageData`.
pub fn to_srgba8_into(image: &Image, exposure: f32, out: &mut Vec<u8>) {
    let (scale, table) = (exposure.exp2(), table());
    out.resize(image.as_slice().len() / 3 * 4, 0);
    out.par_chunks_mut(CHUNK / 3 * 4)
        .zip(image.as_slice().par_chunks(CHUNK))
        .for_each(|(out, values)| {
            for (o, v) in out.chunks_exact_mut(4).zip(values.chunks_exact(3)) {
                o[0] = fast_byte(table, v[0] * scale);
                o[1] = fast_byte(table, v[1] * scale);
                o[2] = fast_byte(table, v[2] * scale);
                o[3] = 255;
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_known_values() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        // 0.18 linear (mid grey) encodes to 0.4614 (IEC 61966-2-1).
        assert!((srgb_encode(0.18) - 0.4614).abs() < 1e-3);
        assert_eq!(
            srgb_encode(-1.0),
            0.0,
            "negative (SH) values clamp only at display"
        );
    }
}
