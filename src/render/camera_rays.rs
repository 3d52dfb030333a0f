//! A batch of camera directions: points `first..first + N` of a pixel's sequence through the
//! camera, in vector lanes. On an x86-64 CPU with AVX2 the same code runs compiled for AVX2,
//! chosen at run time, so the build itself stays portable. `RELIGHT_PORTABLE=1` keeps the
//! portable code on such a CPU, to compare the two.
//!
//! Both give the same directions bit for bit: the same operations in the same order on the
//! same IEEE types (Rust never fuses a multiply and an add on its own). AVX2 changes the width
//! and the encoding: eight 32-bit lanes to a register, and a 32-bit multiply of lanes for the
//! Sobol scrambles' hashes, which SSE2 emulates with shuffles. Only this batch work is built
//! twice: compiled for AVX2 as a whole (`-C target-cpu=native`), the renderer is 4–11% faster,
//! and this is about a third of the instructions that saves on `diffuse`; the shadow walks
//! built twice gained nothing measurable (`docs/performance.md`, Render speed).

use super::sampler::PixelSequence;
use crate::geometry::Camera;
use glam::Vec3;

/// The pixel of a batch and the image's size.
#[derive(Clone, Copy, Debug)]
pub(super) struct BatchPixel {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

/// The directions of points `first..first + N` of `sequence` through `pixel`.
#[inline]
pub(super) fn directions<const N: usize>(
    camera: &Camera,
    sequence: &PixelSequence,
    first: u32,
    pixel: BatchPixel,
) -> [Vec3; N] {
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: `avx2()` holds only where the CPU has AVX2.
        return unsafe { directions_avx2(camera, sequence, first, pixel) };
    }
    directions_portable(camera, sequence, first, pixel)
}

/// Whether to run the AVX2 build: the CPU has AVX2 and `RELIGHT_PORTABLE` is not `1`
/// (asked once per process).
#[cfg(target_arch = "x86_64")]
fn avx2() -> bool {
    static AVX2: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVX2.get_or_init(|| !portable_requested() && std::arch::is_x86_feature_detected!("avx2"))
}

/// `RELIGHT_PORTABLE=1`: the portable build everywhere. Any value but `1`, `0` or empty is
/// ignored with a warning.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn portable_requested() -> bool {
    match std::env::var("RELIGHT_PORTABLE").as_deref() {
        Ok("1") => true,
        Ok("0") | Ok("") | Err(std::env::VarError::NotPresent) => false,
        Ok(other) => {
            eprintln!("warning: RELIGHT_PORTABLE '{other}' is neither 1 nor 0: ignored");
            false
        }
        Err(std::env::VarError::NotUnicode(_)) => {
            eprintln!("warning: RELIGHT_PORTABLE is not text: ignored");
            false
        }
    }
}

/// [`directions_portable`] compiled for AVX2.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn directions_avx2<const N: usize>(
    camera: &Camera,
    sequence: &PixelSequence,
    first: u32,
    pixel: BatchPixel,
) -> [Vec3; N] {
    directions_portable(camera, sequence, first, pixel)
}

/// The directions, compiled for whichever CPU its caller is compiled for (inlined into both).
#[inline(always)]
fn directions_portable<const N: usize>(
    camera: &Camera,
    sequence: &PixelSequence,
    first: u32,
    pixel: BatchPixel,
) -> [Vec3; N] {
    let (dx, dy) = sequence.offsets::<N>(first);
    let points = (
        dx.map(|d| pixel.x as f32 + d),
        dy.map(|d| pixel.y as f32 + d),
    );
    camera.directions(points, pixel.width, pixel.height)
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::scene::PixelSampler;

    /// Both builds give the same directions bit for bit, with both samplers, at pixels across
    /// a 1920 × 1080 image and at sequence positions up to the last, through a camera at an
    /// odd angle. (The whole render is compared in `tests/cli.rs`.)
    #[test]
    fn the_avx2_build_gives_the_portable_builds_directions() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 on this CPU: there is one build, nothing to compare");
            return;
        }
        let camera = Camera::look_at(
            Vec3::new(0.3, 1.7, 5.9),
            Vec3::new(-0.2, 0.1, 0.05),
            Vec3::Y,
            37.0,
        )
        .unwrap();
        let mut compared = 0;
        for sampler in [PixelSampler::Sobol, PixelSampler::Random] {
            for (x, y) in [(0, 0), (1919, 1079), (517, 3), (7, 1001)] {
                let pixel = BatchPixel {
                    x,
                    y,
                    width: 1920,
                    height: 1080,
                };
                let sequence = PixelSequence::new(sampler, 11, y * 1920 + x);
                for first in [0, 8, 64, 4096, 1 << 20, u32::MAX - 7] {
                    let portable: [Vec3; 8] = directions_portable(&camera, &sequence, first, pixel);
                    // SAFETY: the CPU has AVX2, checked above.
                    let avx2: [Vec3; 8] =
                        unsafe { directions_avx2(&camera, &sequence, first, pixel) };
                    for (p, a) in portable.iter().zip(&avx2) {
                        let bits = |v: &Vec3| v.to_array().map(f32::to_bits);
                        assert_eq!(bits(p), bits(a), "pixel ({x}, {y}), points from {first}");
                        compared += 1;
                    }
                }
            }
        }
        assert_eq!(compared, 2 * 4 * 6 * 8);
    }
}
