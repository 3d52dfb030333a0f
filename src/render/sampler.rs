//! Sample positions within a pixel. Every sequence is seeded from (scene seed, pixel) only, so a
//! pixel's samples are the same whatever the thread count, the tile order or the weights.

use crate::scene::PixelSampler;

/// The sub-pixel offset in [0, 1)² of sample `sample` of pixel `pixel` (row-major index).
#[inline]
pub fn pixel_offset(sampler: PixelSampler, seed: u64, pixel: u32, sample: u32) -> (f32, f32) {
    let (xs, ys) = PixelSequence::new(sampler, seed, pixel).offsets::<1>(sample);
    (xs[0], ys[0])
}

/// One pixel's sub-pixel sequence ([`pixel_offset`]) or its view rays' ([`Self::view`]),
/// with the work that depends on the seed and the pixel alone (its hashes and scrambles) done
/// once for all its points.
#[derive(Clone, Copy, Debug)]
pub struct PixelSequence {
    sampler: PixelSampler,
    /// The sequence's seed ([`PixelSampler::Random`]).
    seed: u32,
    /// Its Sobol scrambles ([`PixelSampler::Sobol`]).
    sobol: SobolScrambles,
}

impl PixelSequence {
    /// The camera rays' sequence of pixel `pixel`.
    #[inline]
    pub fn new(sampler: PixelSampler, seed: u64, pixel: u32) -> Self {
        Self::seeded(sampler, pixel_seed(seed, pixel))
    }

    /// The view rays' sequence of pixel `pixel`, its [`Stream::View`]: ray j of sample s is
    /// point s·n + j, n the view rays per sample, so that each sample's n rays (n a power of
    /// two) are a stratum of it and all of them together are stratified as one sequence of
    /// spp·n points. At the pixel centre with the `center` sampler.
    #[inline]
    pub fn view(sampler: PixelSampler, seed: u64, pixel: u32) -> Self {
        Self::seeded(sampler, view_seed(seed, pixel))
    }

    #[inline]
    fn seeded(sampler: PixelSampler, seed: u32) -> Self {
        PixelSequence {
            sampler,
            seed,
            sobol: SobolScrambles::new(seed),
        }
    }

    /// Points `first..first + N`, as x and y lanes: [`pixel_offset`] bit for bit (or the view
    /// sequence's points), in a loop without branches that the compiler can run in vector lanes.
    #[inline(always)]
    pub fn offsets<const N: usize>(&self, first: u32) -> ([f32; N], [f32; N]) {
        let (mut xs, mut ys) = ([0.5; N], [0.5; N]);
        match self.sampler {
            PixelSampler::Center => {}
            PixelSampler::Sobol => {
                for i in 0..N {
                    (xs[i], ys[i]) = self.sobol.point(first.wrapping_add(i as u32));
                }
            }
            PixelSampler::Random => {
                for i in 0..N {
                    (xs[i], ys[i]) = random_2d(self.seed, first.wrapping_add(i as u32));
                }
            }
        }
        (xs, ys)
    }
}

/// The seed of pixel `pixel`'s view rays' sequence.
#[inline]
fn view_seed(seed: u64, pixel: u32) -> u32 {
    hash(pixel_seed(seed, pixel) ^ hash(Stream::View as u32))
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
    /// The sub-pixel positions of the view rays (`[render] view_rays`): a sequence of its own,
    /// `view_rays` points per sample.
    View = 12,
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
    StreamSequence::new(sampler, seed, pixel, stream, depth).point(sample)
}

/// One stream's 2D sequence at one pixel and path vertex, its seed and scrambles worked out
/// once: `point(sample)` is [`stream_sample`] of that sample (which is made through it), for a
/// caller that draws every sample of the pixel from it.
#[derive(Clone, Copy, Debug)]
pub struct StreamSequence {
    sampler: PixelSampler,
    seed: u32,
    sobol: SobolScrambles,
}

impl StreamSequence {
    #[inline]
    pub fn new(sampler: PixelSampler, seed: u64, pixel: u32, stream: Stream, depth: u32) -> Self {
        let seed = hash(pixel_seed(seed, pixel) ^ hash(stream as u32 + (depth << 8)));
        StreamSequence::seeded(sampler, seed)
    }

    /// The sequence of 32-bit seed `seed`.
    #[inline]
    fn seeded(sampler: PixelSampler, seed: u32) -> Self {
        StreamSequence {
            sampler,
            seed,
            sobol: SobolScrambles::new(seed),
        }
    }

    /// Point `sample` of the sequence.
    #[inline]
    pub fn point(&self, sample: u32) -> (f32, f32) {
        match self.sampler {
            PixelSampler::Random => random_2d(self.seed, sample),
            PixelSampler::Sobol | PixelSampler::Center => self.sobol.point(sample),
        }
    }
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
    StreamSequence::seeded(sampler, s).point(sample)
}

/// Point `sample` of the independent uniform sequence seeded by `s`.
#[inline]
fn random_2d(s: u32, sample: u32) -> (f32, f32) {
    (
        unit_float(hash(s ^ hash(sample.wrapping_mul(2)))),
        unit_float(hash(s ^ hash(sample.wrapping_mul(2) + 1))),
    )
}

/// The scrambles of one seed's Owen-scrambled Sobol sequence (dimensions 0 and 1): they depend
/// on the seed alone. Its points are bit for bit `(sobol_burley::sample(sample, 0, seed),
/// sobol_burley::sample(sample, 1, seed))`, without that loop over the index bits (a quarter of
/// a render's time, measured).
#[derive(Clone, Copy, Debug)]
struct SobolScrambles {
    /// Of the index (Owen's shuffle of the sequence's order).
    index: u32,
    /// Of dimension 0.
    x: u32,
    /// Of dimension 1.
    y: u32,
}

impl SobolScrambles {
    #[inline]
    fn new(seed: u32) -> Self {
        use sobol_burley::parts::hash;
        let dimension_seed = seed.wrapping_mul(0x9c8f_2d3b);
        SobolScrambles {
            index: hash(seed ^ 0x79c6_8e4a),
            x: hash(dimension_seed ^ 0x912f_69ba),
            y: hash(dimension_seed ^ 0x174f_18ab),
        }
    }

    /// The shuffled index is scrambled once for both dimensions. Sobol's first two generator
    /// matrices have closed forms: dimension 0 is the identity (the index's bits reversed) and
    /// dimension 1 is Pascal's triangle mod 2, whose direction vector k has bit m set exactly
    /// when m is a submask of k (Lucas' theorem). Output bit m is then the parity of the index
    /// bits k with k ⊇ m, which four shift-and-xor steps compute (the superset-sum transform
    /// over the 16 bit positions). Both are checked against `sobol_burley` for every 16-bit
    /// index.
    #[inline(always)]
    fn point(self, sample: u32) -> (f32, f32) {
        use sobol_burley::parts::{owen_scramble_rev, u32_to_f32_norm};
        let shuffled_rev = owen_scramble_rev(sample.reverse_bits(), self.index);
        let (dim0, dim1) = sobol_rev_01(shuffled_rev);
        let x = owen_scramble_rev(dim0, self.x);
        let y = owen_scramble_rev(dim1, self.y);
        (
            u32_to_f32_norm(x.reverse_bits()),
            u32_to_f32_norm(y.reverse_bits()),
        )
    }
}

/// `sobol_burley::parts::sobol_rev(index_rev, d)` for d = 0 and 1 (only the index's top 16
/// bits count, as there).
#[inline]
fn sobol_rev_01(index_rev: u32) -> (u32, u32) {
    // Bit k of `used` is set when direction vector k enters the sum.
    let used = (index_rev & 0xffff_0000).reverse_bits();
    let mut pascal = used;
    for (shift, mask) in [(1, 0x5555), (2, 0x3333), (4, 0x0f0f), (8, 0x00ff)] {
        pascal ^= (pascal >> shift) & mask;
    }
    (used, pascal)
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
    fn closed_form_sobol_equals_the_loop_for_every_index() {
        // Every 16-bit index reaches the generator loop as the top half of `index_rev`; the
        // low half is ignored by both, so a few values of it are enough.
        for high in 0..=0xffffu32 {
            for low in [0, 1, 0x8000, 0xffff] {
                let index_rev = (high << 16) | low;
                let (d0, d1) = sobol_rev_01(index_rev);
                assert_eq!(
                    d0,
                    sobol_burley::parts::sobol_rev(index_rev, 0),
                    "{index_rev:#x}"
                );
                assert_eq!(
                    d1,
                    sobol_burley::parts::sobol_rev(index_rev, 1),
                    "{index_rev:#x}"
                );
            }
        }
        // And the whole point, scrambles included, for sample indices and seeds.
        for seed in [0, 1, 0xdead_beef, u32::MAX] {
            for sample in (0..4096).chain([65_535]) {
                let expected = (
                    sobol_burley::sample(sample, 0, seed),
                    sobol_burley::sample(sample, 1, seed),
                );
                let got = SobolScrambles::new(seed).point(sample);
                assert_eq!(got.0.to_bits(), expected.0.to_bits(), "{sample} {seed}");
                assert_eq!(got.1.to_bits(), expected.1.to_bits(), "{sample} {seed}");
            }
        }
    }

    #[test]
    fn a_pixels_lanes_are_its_points() {
        // Against the points written out from their definitions, lane by lane, at batch starts
        // that are and are not multiples of the lane count (and past u32::MAX, wrapping).
        for (seed, pixel) in [(0u64, 0u32), (7, 123), (u64::MAX, 65_535)] {
            let s = pixel_seed(seed, pixel);
            for first in [0u32, 5, 64, u32::MAX - 3] {
                let sobol =
                    PixelSequence::new(PixelSampler::Sobol, seed, pixel).offsets::<8>(first);
                let random =
                    PixelSequence::new(PixelSampler::Random, seed, pixel).offsets::<8>(first);
                let center =
                    PixelSequence::new(PixelSampler::Center, seed, pixel).offsets::<8>(first);
                let view =
                    PixelSequence::view(PixelSampler::Sobol, seed, pixel).offsets::<8>(first);
                let view_center =
                    PixelSequence::view(PixelSampler::Center, seed, pixel).offsets::<8>(first);
                let view_seed = hash(s ^ hash(Stream::View as u32));
                for i in 0..8 {
                    let sample = first.wrapping_add(i as u32);
                    let expected_sobol = (
                        sobol_burley::sample(sample, 0, s),
                        sobol_burley::sample(sample, 1, s),
                    );
                    let expected_random = (
                        unit_float(hash(s ^ hash(sample.wrapping_mul(2)))),
                        unit_float(hash(s ^ hash(sample.wrapping_mul(2).wrapping_add(1)))),
                    );
                    let bits = |(x, y): (f32, f32)| (x.to_bits(), y.to_bits());
                    assert_eq!(
                        bits((sobol.0[i], sobol.1[i])),
                        bits(expected_sobol),
                        "{first} {i}"
                    );
                    assert_eq!(
                        bits((random.0[i], random.1[i])),
                        bits(expected_random),
                        "{first} {i}"
                    );
                    assert_eq!((center.0[i], center.1[i]), (0.5, 0.5));
                    let expected_view = (
                        sobol_burley::sample(sample, 0, view_seed),
                        sobol_burley::sample(sample, 1, view_seed),
                    );
                    assert_eq!(
                        bits((view.0[i], view.1[i])),
                        bits(expected_view),
                        "{first} {i}"
                    );
                    assert_eq!((view_center.0[i], view_center.1[i]), (0.5, 0.5));
                }
            }
        }
    }

    /// A stream's points, against their definitions: the stream's seed from the pixel's,
    /// the stream and the depth, then Owen-scrambled Sobol dimensions 0 and 1
    /// (`sobol_burley`'s) or independent uniform points of that seed.
    #[test]
    fn a_streams_points_are_their_definitions() {
        for (pixel, stream, depth) in [(0, Stream::ShTransfer, 0), (77, Stream::Continue, 3)] {
            let seed = 0x1234_5678_9abc_def0u64;
            let s = hash(pixel_seed(seed, pixel) ^ hash(stream as u32 + (depth << 8)));
            for index in [0, 1, 2, 63, 1000, u32::MAX] {
                let sobol = (
                    sobol_burley::sample(index, 0, s),
                    sobol_burley::sample(index, 1, s),
                );
                let random = (
                    unit_float(hash(s ^ hash(index.wrapping_mul(2)))),
                    unit_float(hash(s ^ hash(index.wrapping_mul(2) + 1))),
                );
                for (sampler, expected) in [
                    (PixelSampler::Sobol, sobol),
                    (PixelSampler::Center, sobol),
                    (PixelSampler::Random, random),
                ] {
                    let drawn = stream_sample(sampler, seed, pixel, index, stream, depth);
                    assert_eq!(drawn, expected, "{sampler:?}, pixel {pixel}, index {index}");
                }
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
