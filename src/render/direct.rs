//! `direct`: one lighting configuration rendered the ordinary way — per sample, loop over every
//! light and accumulate weight × estimate — with the same per-pixel, per-term sample sequences
//! as the basis renderer. It and the relit basis therefore differ only by floating-point
//! rounding: the basis rounds each term's mean to f32 and the relight sums K f32 products, so
//! `|relit − direct| ≤ (K + 3)·2⁻²⁴ · Σ_k |w_k|·B_k` per channel (see `tests/linearity.rs`).

use super::basis_render::{for_each_sample, render_tiles};
use super::estimate::ShadeContext;
use super::{Plan, Progress};
use crate::error::{Error, Result};
use crate::geometry::SceneGeometry;
use crate::image::Image;
use crate::relight::Weight;
use crate::scene::Scene;

/// Renders `scene` lit with `weights` (one per term of `plan`, e.g. from
/// [`Rig::weights`](crate::relight::Rig::weights)). Terms whose weight is zero are not evaluated.
pub fn render_direct(
    scene: &Scene,
    plan: &Plan,
    weights: &[Weight],
    progress: &dyn Progress,
) -> Result<Image> {
    if weights.len() != plan.terms.len() {
        return Err(Error::Invalid(format!(
            "{} weights given for {} terms",
            weights.len(),
            plan.terms.len()
        )));
    }
    let geometry = SceneGeometry::build(&scene.shapes);
    let context = ShadeContext {
        scene,
        geometry: &geometry,
    };
    let lit: Vec<_> = plan
        .terms
        .iter()
        .zip(weights)
        .filter(|(_, w)| **w != [0.0; 3])
        .map(|(t, w)| (t.estimator, *w))
        .collect();
    let tiles = render_tiles(scene, 3, progress, |x, y, out| {
        let mut sum = [0.0f64; 3];
        for_each_sample(&context, x, y, |hit, wo| {
            for &(estimator, weight) in &lit {
                let v = context.estimate(estimator, hit, wo);
                for c in 0..3 {
                    sum[c] += weight[c] as f64 * v[c] as f64;
                }
            }
        });
        for c in 0..3 {
            out[c] = (sum[c] / scene.render.spp as f64) as f32;
        }
    });
    let mut image = Image::new(scene.render.width, scene.render.height);
    for tile in tiles {
        for (i, rgb) in tile.values.chunks_exact(3).enumerate() {
            let (x, y) = (
                (tile.x0 + i as u32 % tile.width) as usize,
                (tile.y0 + i as u32 / tile.width) as usize,
            );
            for c in 0..3 {
                image.data[[y, x, c]] = rgb[c];
            }
        }
    }
    Ok(image)
}
