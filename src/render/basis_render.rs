//! The basis renderer: rayon over tiles; per pixel, `spp` camera samples, one primary hit per
//! sample shared by every term; per term, its estimator at unit intensity, summed in f64 and
//! divided by `spp` once. Each pixel depends only on (scene, seed, pixel), so the result is
//! bit-identical whatever the number of threads.

use super::estimate::{ShTransfer, ShadeContext};
use super::path::{trace_path, PathEvent, SampleId};
use super::{pixel_offset, stream_sample, Plan, Progress, Stream, TILE};
use crate::basis::{Background, BasisMeta, BasisSet};
use crate::error::{Error, Result};
use crate::geometry::SceneGeometry;
use crate::scene::Scene;
use crate::sh::eval_into;
use glam::{DVec3, Vec3};
use ndarray::{Array3, Array4};
use rayon::prelude::*;

/// The most memory a basis may take (f32, all terms), checked before anything is allocated.
pub const BASIS_MEMORY_BUDGET: u64 = 8 << 30;

/// Floats per pixel of the background (direction term): the mean escaped direction (weighted by
/// throughput) and the RGB throughput of the escaping samples (their fraction, times the
/// reflectances of any mirrors on the way).
const BACKGROUND_FLOATS: usize = 6;

/// Renders every term of `plan` for `scene`.
pub fn render_basis(scene: &Scene, plan: &Plan, progress: &dyn Progress) -> Result<BasisSet> {
    let (width, height) = (scene.render.width, scene.render.height);
    let k = plan.terms.len();
    let background = plan.environment.is_some();
    let floats = k * 3 + if background { BACKGROUND_FLOATS } else { 0 };
    let bytes = width as u64 * height as u64 * 4 * floats as u64;
    if bytes > BASIS_MEMORY_BUDGET {
        return Err(Error::Invalid(format!(
            "{}: a {width}×{height} basis of {k} terms needs {:.1} GiB, over the budget of {} GiB",
            scene.name,
            bytes as f64 / (1u64 << 30) as f64,
            BASIS_MEMORY_BUDGET >> 30
        )));
    }
    let geometry = SceneGeometry::build(&scene.shapes);
    let context = ShadeContext {
        scene,
        geometry: &geometry,
    };
    let sh_range = plan.sh_terms();
    let simple: Vec<_> = plan.terms[..sh_range.start]
        .iter()
        .map(|t| t.estimator)
        .collect();
    let transfer = plan.environment.as_ref().map(ShTransfer::new);
    let tiles = render_tiles(scene, floats, progress, |x, y, out| {
        let mut sums = vec![[0.0f64; 3]; k];
        let mut sh = vec![Vec3::ZERO; sh_range.len()];
        let mut scratch = vec![0.0f32; sh_range.len()];
        let (mut escaped, mut escaped_direction) = (DVec3::ZERO, Vec3::ZERO);
        for_each_sample(&context, x, y, |id, origin, direction| {
            trace_path(&context, id, origin, direction, |event| match event {
                PathEvent::Escape {
                    direction,
                    throughput,
                    direct_view: true,
                } => {
                    escaped += throughput.as_dvec3();
                    escaped_direction += direction * throughput.element_sum();
                }
                PathEvent::Escape {
                    direction,
                    throughput,
                    direct_view: false,
                } => {
                    // The environment through a mirror, seen from a shaded vertex: its SH
                    // series in that direction.
                    if let Some(transfer) = &transfer {
                        eval_into(transfer.order, direction, &mut scratch);
                        for (sum, &y) in sums[sh_range.clone()].iter_mut().zip(&scratch) {
                            add(sum, throughput * y);
                        }
                    }
                }
                PathEvent::Vertex {
                    hit,
                    wo,
                    throughput,
                    depth,
                } => {
                    for (sum, &estimator) in sums.iter_mut().zip(&simple) {
                        add(sum, throughput * context.estimate(estimator, hit, wo));
                    }
                    if let Some(transfer) = &transfer {
                        sh.fill(Vec3::ZERO);
                        let u = stream_sample(
                            scene.render.sampler,
                            scene.render.seed,
                            id.pixel,
                            id.index,
                            Stream::ShTransfer,
                            depth,
                        );
                        context.estimate_sh(transfer, hit, wo, u, &mut scratch, &mut sh);
                        for (sum, v) in sums[sh_range.clone()].iter_mut().zip(&sh) {
                            add(sum, throughput * *v);
                        }
                    }
                }
            });
        });
        let spp = scene.render.spp as f64;
        for (o, s) in out.chunks_exact_mut(3).zip(&sums) {
            for c in 0..3 {
                o[c] = (s[c] / spp) as f32;
            }
        }
        if background {
            let d = escaped_direction.normalize_or_zero();
            let e = escaped / spp;
            out[k * 3..].copy_from_slice(&[d.x, d.y, d.z, e.x as f32, e.y as f32, e.z as f32]);
        }
    });
    let mut data = Array4::<f32>::zeros((k, height as usize, width as usize, 3));
    let mut directions = Array3::<f32>::zeros((height as usize, width as usize, 3));
    let mut throughput = Array3::<f32>::zeros((height as usize, width as usize, 3));
    for tile in tiles {
        for (i, pixel) in tile.values.chunks_exact(floats).enumerate() {
            let (x, y) = (
                (tile.x0 + i as u32 % tile.width) as usize,
                (tile.y0 + i as u32 / tile.width) as usize,
            );
            for (term, rgb) in pixel[..k * 3].chunks_exact(3).enumerate() {
                for c in 0..3 {
                    data[[term, y, x, c]] = rgb[c];
                }
            }
            if background {
                for c in 0..3 {
                    directions[[y, x, c]] = pixel[k * 3 + c];
                    throughput[[y, x, c]] = pixel[k * 3 + 3 + c];
                }
            }
        }
    }
    if let Some(((k, y, x, _), v)) = data.indexed_iter().find(|(_, v)| !v.is_finite()) {
        return Err(Error::Invalid(format!(
            "{}: term `{}` is not finite at pixel ({x}, {y}) ({v}): a value beyond f32's 3.4e38 (a point light almost on a surface?)",
            scene.name, plan.terms[k].layer
        )));
    }
    let meta = BasisMeta {
        width,
        height,
        spp: scene.render.spp,
        seed: scene.render.seed,
    };
    let background = background.then_some(Background {
        directions,
        throughput,
    });
    Ok(BasisSet {
        meta,
        rig: scene.rig(),
        terms: plan.term_ids(),
        data,
        background,
        mixing: None,
    })
}

/// `sum += v`, in f64.
#[inline]
pub(super) fn add(sum: &mut [f64; 3], v: Vec3) {
    for c in 0..3 {
        sum[c] += v[c] as f64;
    }
}

/// A rendered tile: `values` holds `floats_per_pixel` values per pixel, row-major in the tile.
pub(super) struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub width: u32,
    pub values: Vec<f32>,
}

/// Runs `pixel(x, y, out)` for every pixel, in parallel over tiles.
pub(super) fn render_tiles<F>(
    scene: &Scene,
    floats_per_pixel: usize,
    progress: &dyn Progress,
    pixel: F,
) -> Vec<Tile>
where
    F: Fn(u32, u32, &mut [f32]) + Sync,
{
    let (width, height) = (scene.render.width, scene.render.height);
    let origins: Vec<(u32, u32)> = (0..height.div_ceil(TILE))
        .flat_map(|ty| (0..width.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();
    progress.start(width as u64 * height as u64);
    origins
        .into_par_iter()
        .map(|(x0, y0)| {
            let (tw, th) = (TILE.min(width - x0), TILE.min(height - y0));
            let mut values = vec![0.0f32; (tw * th) as usize * floats_per_pixel];
            for (i, out) in values.chunks_exact_mut(floats_per_pixel).enumerate() {
                pixel(x0 + i as u32 % tw, y0 + i as u32 / tw, out);
            }
            progress.advance((tw * th) as u64);
            Tile {
                x0,
                y0,
                width: tw,
                values,
            }
        })
        .collect()
}

/// Calls `shade(id, origin, direction)` for each of the pixel's `spp` camera rays.
#[inline]
pub(super) fn for_each_sample(
    context: &ShadeContext,
    x: u32,
    y: u32,
    mut shade: impl FnMut(SampleId, Vec3, Vec3),
) {
    let settings = &context.scene.render;
    let camera = &context.scene.camera;
    let pixel = y * settings.width + x;
    for index in 0..settings.spp {
        let (dx, dy) = pixel_offset(settings.sampler, settings.seed, pixel, index);
        let direction = camera.direction(
            x as f32 + dx,
            y as f32 + dy,
            settings.width,
            settings.height,
        );
        shade(SampleId { pixel, index }, camera.position, direction);
    }
}
