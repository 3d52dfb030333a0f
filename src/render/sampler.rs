//! Sample positions within a pixel. Every sequence is seeded from (scene seed, pixel) only, so a
//! pixel's samples are the same whatever the thread count, the tile order or the weights.

use crate::scene::PixelSampler;

/// The sub-pixel offset in [0, 1)² of sample `sample` of pixel `pixel` (row-major index).
#[inline]
pub fn pixel_offset(sampler: PixelSampler, seed: u64, pixel: u32, sample: u32) -> (f32, f32) {
    match sampler {
        PixelSampler::Center => (0.5, 0.5),
        PixelSampler::Sobol => {
            let s = pixel_seed(seed, pixel);
            (
                sobol_burley::sample(sample, 0, s),
                sobol_burley::sample(sample, 1, s),
            )
        }
        PixelSampler::Random => {
            let s = pixel_seed(seed, pixel);
            (
                unit_float(hash(s ^ hash(sample.wrapping_mul(2)))),
                unit_float(hash(s ^ hash(sample.wrapping_mul(2) + 1))),
            )
        }
    }
}

/// Which estimator a sample sequence belongs to: every estimator has its own, so that adding or
/// removing a term never changes another term's samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    /// Directions for the SH transfer (all bands share them).
    ShTransfer = 1,
    /// Directions sampled from the environment map (`direct`'s ground truth).
    EnvironmentLight = 2,
    /// The direction a path continues in from a shaded vertex (interreflection).
    Continue = 3,
    /// BRDF-sampled directions for `direct`'s environment estimate (MIS with the map's).
    EnvironmentBrdf = 4,
    /// Points on an area light (one stream per light: `light_sample`).
    AreaLight = 5,
    /// Directions for ambient occlusion.
    AmbientOcclusion = 6,
    /// BRDF directions towards an area light (MIS with its points; one stream per light).
    AreaLightBrdf = 7,
    /// The probe of the subsurface step: its axis and channel, and which hit on it.
    SubsurfaceChoice = 8,
    /// The probe's radius and angle about its axis.
    SubsurfaceRadius = 9,
    /// Whether a coated translucent surface's path goes on from its coat or from inside.
    SubsurfaceBranch = 10,
    /// The point inside each cube texel for the wavelet transport (one 2D sequence, rotated
    /// per texel: `texel_offset`).
    WaveletTexel = 11,
}

/// The seed of the per-texel offsets ([`texel_offset`]) of pixel `pixel` at vertex `depth`.
#[inline]
pub fn texel_seed(seed: u64, pixel: u32, depth: u32) -> u32 {
    hash(pixel_seed(seed, pixel) ^ hash(Stream::WaveletTexel as u32 + (depth << 8)))
}

/// The per-texel rotation (Cranley–Patterson) of the [`Stream::WaveletTexel`] sequence, from
/// the pixel and vertex's [`texel_seed`]: the same for every sample of the pixel, so each
/// texel's points are the pixel's (0, 2)-sequence shifted, still stratified across the samples.
#[inline]
pub fn texel_offset(texel_seed: u32, texel: u32) -> (f32, f32) {
    let t = hash(texel_seed ^ texel.wrapping_mul(0x9e37_79b9));
    (unit_float(hash(t)), unit_float(hash(t ^ 0x68e3_1da4)))
}

/// What is added to a vertex's depth for the point where light enters below it (the
/// subsurface step), so that the entry point's estimators draw their own sequences.
pub const ENTRY_DEPTH: u32 = 1 << 16;

/// A 2D point in [0, 1)² for sample `sample` of pixel `pixel` in estimator stream `stream` at
/// path vertex `depth` (0: where the camera ray lands), seeded from (scene seed, pixel, stream,
/// depth): Owen-scrambled Sobol, or independent uniform points
/// when the scene's sampler is [`PixelSampler::Random`] (so that a convergence comparison
/// changes every stream, not only the sub-pixel positions).
#[inline]
pub fn stream_sample(
    sampler: PixelSampler,
    seed: u64,
    pixel: u32,
    sample: u32,
    stream: Stream,
    depth: u32,
) -> (f32, f32) {
    let s = hash(pixel_seed(seed, pixel) ^ hash(stream as u32 + (depth << 8)));
    sample_2d(sampler, s, sample)
}

/// [`stream_sample`] for area light `light`'s own `stream` (`AreaLight`: its points on the
/// emitter; `AreaLightBrdf`: the BRDF's directions towards it).
#[inline]
pub fn light_sample(
    sampler: PixelSampler,
    seed: u64,
    pixel: u32,
    sample: u32,
    light: usize,
    depth: u32,
    stream: Stream,
) -> (f32, f32) {
    let stream = hash(stream as u32 + (depth << 8)) ^ hash(!(light as u32));
    sample_2d(sampler, hash(pixel_seed(seed, pixel) ^ stream), sample)
}

/// Point `sample` of the 2D sequence seeded by `s`.
#[inline]
fn sample_2d(sampler: PixelSampler, s: u32, sample: u32) -> (f32, f32) {
    match sampler {
        PixelSampler::Random => (
            unit_float(hash(s ^ hash(sample.wrapping_mul(2)))),
            unit_float(hash(s ^ hash(sample.wrapping_mul(2) + 1))),
        ),
        PixelSampler::Sobol | PixelSampler::Center => (
            sobol_burley::sample(sample, 0, s),
            sobol_burley::sample(sample, 1, s),
        ),
    }
}

/// A 32-bit seed for one pixel's sequence.
fn pixel_seed(seed: u64, pixel: u32) -> u32 {
    hash(hash((seed as u32) ^ hash((seed >> 32) as u32)) ^ pixel)
}

/// A 32-bit integer hash with good avalanche (Wellons' "lowbias32").
#[inline]
fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

/// The top 24 bits as a float in [0, 1).
#[inline]
fn unit_float(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / 16_777_216.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_are_in_the_unit_square_and_stratified() {
        for sampler in [PixelSampler::Sobol, PixelSampler::Random] {
            let points: Vec<_> = (0..64).map(|s| pixel_offset(sampler, 7, 123, s)).collect();
            assert!(points
                .iter()
                .all(|&(x, y)| (0.0..1.0).contains(&x) && (0.0..1.0).contains(&y)));
            if sampler == PixelSampler::Sobol {
                // (0, 2)-sequence property of Sobol: each of the 8×8 cells holds exactly one point.
                let mut cells = [0u8; 64];
                for &(x, y) in &points {
                    cells[(x * 8.0) as usize * 8 + (y * 8.0) as usize] += 1;
                }
                assert!(cells.iter().all(|&c| c == 1), "{cells:?}");
            }
        }
    }

    #[test]
    fn pixels_get_different_sequences() {
        assert_ne!(
            pixel_offset(PixelSampler::Sobol, 0, 1, 0),
            pixel_offset(PixelSampler::Sobol, 0, 2, 0)
        );
        assert_ne!(
            pixel_offset(PixelSampler::Sobol, 0, 1, 0),
            pixel_offset(PixelSampler::Sobol, 1, 1, 0)
        );
    }
}
