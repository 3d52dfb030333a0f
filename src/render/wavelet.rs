//! The wavelet environment transport's rendering: per camera sample and shaded vertex, one
//! point in every cube texel (stratified across the pixel's samples), giving an unbiased
//! estimate of each texel's `∫_texel f cosθ V dω`; per pixel, the mean is Haar-transformed and
//! cut to its largest coefficients, which go into fixed slots of the pixel's floats (so tiles,
//! checkpoints and shards handle them as any other floats) and become the basis's sparse rows.

use super::basis_render::Tile;
use super::estimate::{ShadeContext, ShadingPoints};
use super::sampler::{stream_sample, texel_offset, texel_seed, Stream};
use crate::basis::{entry, select_largest, WaveletTransport};
use crate::environment::{haar, Cube, Texel, WaveletSettings};
use crate::material::{Brdf, Material};
use glam::Vec3;

/// What the wavelet transport estimator needs, prepared once per render.
pub(super) struct CubeTransfer {
    /// The knobs; `settings.samples` (at most the render's spp, as the plan has it) of each
    /// pixel's camera samples, the first ones, estimate the transport.
    pub settings: WaveletSettings,
    cube: Cube,
    shadows: bool,
    /// Each texel's centre, and the sine of the largest angle from a texel's centre to its
    /// corners: a texel whose centre is further than that below a surface is skipped whole.
    centres: Vec<Vec3>,
    reach: f32,
}

/// Floats per pixel for the wavelet slots of `settings`: the count, then per kept coefficient
/// its record `[r, g, b, index bits]` ([`entry`]).
pub(super) fn slot_floats(settings: &WaveletSettings) -> usize {
    1 + 4 * settings.kept
}

impl CubeTransfer {
    /// The transfer of the plan's `settings`.
    pub fn new(settings: WaveletSettings, shadows: bool) -> Self {
        let cube = settings.cube();
        let centres: Vec<Vec3> = (0..cube.texels())
            .map(|k| cube.centre(cube.texel(k)))
            .collect();
        // The largest centre-to-corner angle is that of a face's central texels.
        let (s0, t0, e) = cube.corner(Texel {
            face: 0,
            i: cube.size / 2,
            j: cube.size / 2,
        });
        let centre = Cube::direction(0, s0 + e / 2.0, t0 + e / 2.0);
        let corner = Cube::direction(0, s0 + e, t0 + e);
        let angle = centre.dot(corner).clamp(-1.0, 1.0).acos();
        // Texels off the centre are smaller; the corners of the face's central one are the
        // furthest of any, with 1% spare for the rounding of the f32 centres.
        let reach = (angle * 1.01).sin() as f32;
        CubeTransfer {
            settings,
            cube,
            shadows,
            centres,
            reach,
        }
    }

    pub fn texels(&self) -> usize {
        self.centres.len()
    }

    /// The texel index a direction falls in (for light reaching the camera by an escape after
    /// a shaded vertex: its throughput is binned there, so that it is relit by the texel's
    /// average).
    pub fn bin(&self, direction: Vec3) -> usize {
        self.cube.index(self.cube.texel_of(direction))
    }
}

impl ShadeContext<'_> {
    /// Adds `throughput ×` one sample of every texel's transfer `∫_texel f cosθ V dω` at a hit
    /// into `out` (6N² sums, texel order): in texel t, the point of the pixel's
    /// [`Stream::WaveletTexel`] sample `index` rotated by the texel's own offset, uniform in the
    /// texel's face area and weighted by [`Cube::sample`]'s Jacobian (unbiased per texel for
    /// any f and V). Light from below the geometric surface cannot arrive; with shadows, one
    /// shadow ray per texel whose point is above the surface.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn estimate_cube(
        &self,
        transfer: &CubeTransfer,
        points: &ShadingPoints,
        material: &Material,
        (pixel, index, depth): (u32, u32, u32),
        throughput: Vec3,
        out: &mut [[f64; 3]],
    ) {
        let render = &self.scene.render;
        let base = stream_sample(
            render.sampler,
            render.seed,
            pixel,
            index,
            Stream::WaveletTexel,
            depth,
        );
        let (cube, n) = (transfer.cube, transfer.cube.size);
        let seed = texel_seed(render.seed, pixel, depth);
        points.for_each(|point, weight| {
            let normal = point.shading_normal;
            let (frame, wo_local) = (&point.frame, point.wo_local);
            for (face, j, i) in
                (0..6).flat_map(|f| (0..n).flat_map(move |j| (0..n).map(move |i| (f, j, i))))
            {
                let t = (face * n + j) * n + i;
                if transfer.centres[t].dot(normal) < -transfer.reach {
                    continue;
                }
                let offset = texel_offset(seed, t as u32);
                let u = (wrap(base.0 + offset.0), wrap(base.1 + offset.1));
                let (wi, jacobian) = cube.sample(Texel { face, i, j }, u);
                let cos_theta = wi.dot(normal);
                if cos_theta <= 0.0 {
                    continue;
                }
                let Some(origin) = point.shadow_origin(wi) else {
                    continue;
                };
                let f = material.eval(wo_local, frame.local_from_world(wi));
                if f == Vec3::ZERO {
                    continue;
                }
                if transfer.shadows && !self.geometry.unoccluded(origin, wi, f32::INFINITY) {
                    continue;
                }
                let v = throughput * f * (cos_theta * jacobian * weight);
                for c in 0..3 {
                    out[t][c] += v[c] as f64;
                }
            }
        });
    }
}

/// `x ∈ [0, 2)` wrapped into [0, 1) (exact: `x − 1` for x in [1, 2) is Sterbenz-exact).
#[inline]
fn wrap(x: f32) -> f32 {
    if x >= 1.0 {
        x - 1.0
    } else {
        x
    }
}

/// Writes the cut of one pixel's transport into its slots `out` ([`slot_floats`] long):
/// `sums / samples`, Haar-transformed per face, then its largest coefficients (by energy, the
/// squared norm over RGB) until what is left out holds at most `threshold²` of the row's
/// energy, at most `kept` of them, in ascending index order. `scratch` is reused.
pub(super) fn write_slots(
    sums: &mut [[f64; 3]],
    samples: f64,
    settings: &WaveletSettings,
    scratch: &mut (Vec<[f64; 3]>, Vec<(f64, u32)>),
    out: &mut [f32],
) {
    let (haar_scratch, order) = scratch;
    for s in sums.iter_mut() {
        *s = s.map(|v| v / samples);
    }
    haar::forward(sums, settings.size, haar_scratch);
    let coefficients = sums.iter().enumerate().map(|(k, s)| (k as u32, *s));
    select_largest(coefficients, settings.threshold, settings.kept, order);
    out.fill(0.0);
    out[0] = order.len() as f32;
    for (slot, &(_, k)) in out[1..].chunks_exact_mut(4).zip(order.iter()) {
        slot.copy_from_slice(&entry(k, sums[k as usize].map(|v| v as f32)));
    }
}

/// The sparse rows of every pixel from the tiles' slots (at `offset` in each pixel's
/// `floats`), pixels row-major.
pub(super) fn assemble_transport(
    tiles: &[Tile],
    (offset, floats): (usize, usize),
    (width, height): (usize, usize),
    settings: WaveletSettings,
) -> WaveletTransport {
    let mut counts = vec![0u64; width * height];
    for tile in tiles {
        for (x, y, pixel) in tile.pixels(floats) {
            counts[y * width + x] = pixel[offset] as u64;
        }
    }
    let mut rows = Vec::with_capacity(counts.len() + 1);
    rows.push(0u64);
    for c in &counts {
        rows.push(rows.last().expect("starts at 0") + c);
    }
    let total = *rows.last().expect("pixels + 1 offsets") as usize;
    let mut entries = vec![[0.0f32; 4]; total];
    for tile in tiles {
        for (x, y, pixel) in tile.pixels(floats) {
            let p = y * width + x;
            let start = rows[p] as usize;
            let slots = pixel[offset + 1..].chunks_exact(4).take(counts[p] as usize);
            for (record, slot) in entries[start..].iter_mut().zip(slots) {
                record.copy_from_slice(slot);
            }
        }
    }
    WaveletTransport {
        settings,
        rows,
        entries,
    }
}
