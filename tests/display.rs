//! The display encoding's table gives the byte of its definition, `display_byte`, for every
//! f32: exhaustively over the sRGB curve's power-law branch (where exactness rests on the
//! platform's `powf` being monotone), at every step of the linear branch, and at the specials.

use rayon::prelude::*;
use relight::io::{display_byte, display_byte_fast, to_srgb8, to_srgba8_into};
use relight::Image;

/// Every float of the power branch, (0.0031308, 1), about 7·10⁷ of them.
#[test]
fn the_table_is_exact_on_every_float_of_the_power_branch() {
    let (lo, hi) = (0.003_130_8f32.to_bits(), 1.0f32.to_bits());
    let wrong = (lo..hi)
        .into_par_iter()
        .filter(|&b| {
            let x = f32::from_bits(b);
            display_byte_fast(x) != display_byte(x)
        })
        .count();
    assert_eq!(wrong, 0, "of {} floats", hi - lo);
}

/// The linear branch: each byte step and its neighbours within 64 ulps, and a stride through
/// the rest (monotone there by IEEE arithmetic, so agreement at the steps is agreement
/// everywhere; the stride checks that argument).
#[test]
fn the_table_is_exact_on_the_linear_branch_and_at_the_specials() {
    let hi = 0.003_130_8f32.to_bits();
    let mut previous = 0u8;
    let mut steps = 0;
    for b in (0..=hi).step_by(7) {
        let x = f32::from_bits(b);
        assert_eq!(display_byte_fast(x), display_byte(x), "{x:e}");
        let byte = display_byte(x);
        if byte != previous {
            steps += 1;
            for near in b.saturating_sub(64)..=b + 64 {
                let y = f32::from_bits(near);
                assert_eq!(display_byte_fast(y), display_byte(y), "{y:e}");
            }
            previous = byte;
        }
    }
    assert!(steps >= 10, "the linear branch covers bytes 0 … 10");
    for x in [
        0.0,
        -0.0,
        -1.0,
        f32::MIN,
        f32::NAN,
        -f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        1.0,
        1.000_001,
        7.5,
        f32::MAX,
        f32::MIN_POSITIVE,
        1e-45,
        0.999_999_94,
    ] {
        assert_eq!(display_byte_fast(x), display_byte(x), "{x:e}");
    }
}

/// The image encoders are the per-value definition, at an exposure that is not a power of two.
#[test]
fn the_encoders_encode_each_value_by_its_definition() {
    let (w, h) = (37, 23);
    let mut image = Image::new(w, h);
    let mut state = 0x1234_5678u32;
    for v in image.as_mut_slice() {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        *v = (state as f32 / u32::MAX as f32) * 3.0 - 0.5;
    }
    image.as_mut_slice()[5] = f32::NAN;
    let exposure = -0.37f32;
    let scale = exposure.exp2();
    let expected: Vec<u8> = image
        .as_slice()
        .iter()
        .map(|&v| display_byte(v * scale))
        .collect();
    assert_eq!(to_srgb8(&image, exposure).into_raw(), expected);
    let mut rgba = Vec::new();
    to_srgba8_into(&image, exposure, &mut rgba);
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    assert_eq!(rgb, expected);
    assert!(rgba.chunks_exact(4).all(|p| p[3] == 255));
}
