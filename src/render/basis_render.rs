//! The basis renderer: rayon over tiles; per pixel, `spp` camera samples, one primary hit per
//! sample shared by every term; per term, its estimator at unit intensity, summed in f64 and
//! divided by `spp` once. Each pixel depends only on (scene, seed, pixel), so the result is
//! bit-identical whatever the number of threads.

use super::estimate::ShadeContext;
use super::{pixel_offset, Plan, Progress, TILE};
use crate::basis::{BasisMeta, BasisSet};
use crate::error::{Error, Result};
use crate::geometry::{SceneGeometry, SurfaceHit};
use crate::relight::Rig;
use crate::scene::Scene;
use glam::Vec3;
use ndarray::Array4;
use rayon::prelude::*;

/// The most memory a basis may take (f32, all terms), checked before anything is allocated.
pub const BASIS_MEMORY_BUDGET: u64 = 8 << 30;

/// Renders every term of `plan` for `scene`.
pub fn render_basis(scene: &Scene, plan: &Plan, progress: &dyn Progress) -> Result<BasisSet> {
    let (width, height) = (scene.render.width, scene.render.height);
    let k = plan.terms.len();
    let bytes = width as u64 * height as u64 * 3 * 4 * k as u64;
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
    let estimators: Vec<_> = plan.terms.iter().map(|t| t.estimator).collect();
    let tiles = render_tiles(scene, k * 3, progress, |x, y, out| {
        let mut sums = vec![[0.0f64; 3]; k];
        for_each_sample(&context, x, y, |hit, wo| {
            for (sum, &estimator) in sums.iter_mut().zip(&estimators) {
                let v = context.estimate(estimator, hit, wo);
                for c in 0..3 {
                    sum[c] += v[c] as f64;
                }
            }
        });
        let spp = scene.render.spp as f64;
        for (o, s) in out.chunks_exact_mut(3).zip(&sums) {
            for c in 0..3 {
                o[c] = (s[c] / spp) as f32;
            }
        }
    });
    let mut data = Array4::<f32>::zeros((k, height as usize, width as usize, 3));
    for tile in tiles {
        for (i, pixel) in tile.values.chunks_exact(k * 3).enumerate() {
            let (x, y) = (
                tile.x0 + i as u32 % tile.width,
                tile.y0 + i as u32 / tile.width,
            );
            for (term, rgb) in pixel.chunks_exact(3).enumerate() {
                for c in 0..3 {
                    data[[term, y as usize, x as usize, c]] = rgb[c];
                }
            }
        }
    }
    let meta = BasisMeta {
        width,
        height,
        spp: scene.render.spp,
        seed: scene.render.seed,
    };
    Ok(BasisSet {
        meta,
        rig: Rig::from_scene(scene),
        terms: plan.term_ids(),
        data,
    })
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

/// Calls `shade(hit, wo)` for each of the pixel's samples whose camera ray hits a surface;
/// samples that escape contribute nothing to any term.
#[inline]
pub(super) fn for_each_sample(
    context: &ShadeContext,
    x: u32,
    y: u32,
    mut shade: impl FnMut(&SurfaceHit, Vec3),
) {
    let settings = &context.scene.render;
    let camera = &context.scene.camera;
    let pixel = y * settings.width + x;
    for s in 0..settings.spp {
        let (dx, dy) = pixel_offset(settings.sampler, settings.seed, pixel, s);
        let direction = camera.direction(
            x as f32 + dx,
            y as f32 + dy,
            settings.width,
            settings.height,
        );
        if let Some(hit) = context.geometry.closest(camera.position, direction) {
            shade(&hit, -direction);
        }
    }
}
