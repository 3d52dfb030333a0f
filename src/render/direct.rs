//! `direct`: one lighting configuration rendered the ordinary way — per sample, loop over every
//! light and accumulate weight × estimate — with the same per-pixel, per-term sample sequences
//! as the basis renderer. For lights and ambient it and the relit basis therefore differ only by
//! floating-point rounding: the basis rounds each term's mean to f32 and the relight sums K f32
//! products, so `|relit − direct| ≤ (K + 3)·2⁻²⁴ · Σ_k |w_k|·B_k` per channel (see
//! `tests/linearity.rs`). The environment is not projected to SH here: `direct` samples the full
//! map and the BRDF (one direction each per camera sample, combined by multiple importance
//! sampling), so it is the ground truth for SH truncation.

use super::basis_render::{add, for_each_sample, render_tiles};
use super::estimate::{EnvironmentLight, ShadeContext};
use super::path::{trace_path, PathEvent};
use super::{stream_sample, Estimator, Plan, Progress, Stream};
use crate::environment::MapSampler;
use crate::error::Result;
use crate::geometry::SceneGeometry;
use crate::image::Image;
use crate::lighting::Rig;
use crate::scene::Scene;

/// The resolution an inline-SH environment is reconstructed at for importance sampling.
const SH_MAP_RESOLUTION: (usize, usize) = (256, 128);

/// Renders `scene` lit by `rig` (e.g. [`Scene::rig`], changed by a lighting file). Terms
/// whose weight is zero are not evaluated.
pub fn render_direct(
    scene: &Scene,
    plan: &Plan,
    rig: &Rig,
    progress: &dyn Progress,
) -> Result<Image> {
    let geometry = SceneGeometry::build(&scene.shapes);
    let context = ShadeContext {
        scene,
        geometry: &geometry,
    };
    let sh_start = plan.sh_terms().start;
    let weights = rig.weights(&plan.term_ids()[..sh_start]);
    let lit: Vec<(Estimator, [f32; 3])> = plan.terms[..sh_start]
        .iter()
        .zip(weights)
        .filter(|(_, w)| *w != [0.0; 3])
        .map(|(t, w)| (t.estimator, w))
        .collect();
    let environment = rig
        .environment
        .as_ref()
        .filter(|e| e.enabled && plan.environment.is_some())
        .map(|setting| {
            let sampler = match &setting.map {
                Some(map) => MapSampler::new(map),
                None => MapSampler::new(
                    &setting
                        .sh
                        .reconstruct(SH_MAP_RESOLUTION.0, SH_MAP_RESOLUTION.1),
                ),
            };
            EnvironmentLight { setting, sampler }
        });
    let shadows = plan.environment.as_ref().is_some_and(|e| e.shadows);
    let tiles = render_tiles(scene, 3, progress, |x, y, out| {
        let mut sum = [0.0f64; 3];
        for_each_sample(&context, x, y, |id, origin, direction| {
            trace_path(&context, id, origin, direction, |event| match event {
                // Seen directly or through mirrors: the map itself, in both cases.
                PathEvent::Escape {
                    direction,
                    throughput,
                    ..
                } => {
                    if let Some(env) = &environment {
                        add(&mut sum, throughput * env.setting.radiance(direction));
                    }
                }
                PathEvent::Vertex {
                    hit,
                    wo,
                    throughput,
                    depth,
                } => {
                    for &(estimator, weight) in &lit {
                        // The weight multiplies in f64, as the relight's sum is compared with it.
                        let v = throughput * context.estimate(estimator, hit, wo);
                        for c in 0..3 {
                            sum[c] += weight[c] as f64 * v[c] as f64;
                        }
                    }
                    if let Some(env) = &environment {
                        let u = |stream| {
                            stream_sample(
                                scene.render.sampler,
                                scene.render.seed,
                                id.pixel,
                                id.index,
                                stream,
                                depth,
                            )
                        };
                        let (u_light, u_brdf) =
                            (u(Stream::EnvironmentLight), u(Stream::EnvironmentBrdf));
                        let v =
                            context.estimate_environment(env, shadows, hit, wo, u_light, u_brdf);
                        add(&mut sum, throughput * v);
                    }
                }
            });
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
    if let Some(((y, x, _), v)) = image.data.indexed_iter().find(|(_, v)| !v.is_finite()) {
        return Err(crate::Error::Invalid(format!(
            "{}: pixel ({x}, {y}) is not finite ({v}): a value beyond f32's 3.4e38 (a point light almost on a surface?)",
            scene.name
        )));
    }
    Ok(image)
}
