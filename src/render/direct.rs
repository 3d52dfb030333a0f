//! `direct`: one lighting configuration rendered the ordinary way — per sample, loop over every
//! light and accumulate weight × estimate — with the same per-pixel, per-term sample sequences
//! as the basis renderer. For lights and ambient it and the relit basis therefore differ only by
//! floating-point rounding: the basis rounds each term's mean to f32 and the relight sums K f32
//! products, so `|relit − direct| ≤ (K + 3)·2⁻²⁴ · Σ_k |w_k|·B_k` per channel (see
//! `tests/linearity.rs`). The environment is not projected to SH here: `direct` samples the full
//! map and the BRDF (one direction each per camera sample, combined by multiple importance
//! sampling), so it is the ground truth for SH truncation.

use super::basis_render::{add, for_each_sample, render_tiles, Tile};
use super::estimate::{fluorescent_map, EnvironmentLight, ShadeContext, WHITE};
use super::path::{trace_path, PathEvent, SampleId};
use super::point_lanes::PointLights;
use super::{Estimator, Plan, Progress, Stream};
use crate::environment::MapSampler;
use crate::error::Result;
use crate::geometry::{SceneGeometry, SurfaceHit};
use crate::image::Image;
use crate::lighting::Rig;
use crate::material::{ChannelMap, Material};
use crate::scene::Scene;
use glam::Vec3;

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
    let (width, height) = (scene.render.width as u128, scene.render.height as u128);
    crate::io::check_budget(
        &scene.name,
        &format!("a {width}×{height} image"),
        width * height * 12,
    )?;
    let geometry = SceneGeometry::with_emitters(&scene.shapes, &scene.emitters());
    let lit = lit_terms(plan, rig);
    let estimators: Vec<Estimator> = lit.iter().map(|(e, _)| *e).collect();
    let context = ShadeContext::new(scene, &geometry);
    let renderer = DirectRenderer {
        light_batch: context.batches_lights(&estimators, plan.shifts > 1),
        point_lights: context.point_lights(&estimators),
        context,
        estimators,
        lit,
        environment: environment_light(plan, rig),
        shadows: plan.environment.as_ref().is_some_and(|e| e.shadows),
        fluorescent: plan.shifts > 1,
    };
    let tiles = render_tiles(scene, 3, progress, |x, y, out| renderer.pixel(x, y, out));
    let image = assemble(&tiles, scene);
    check_finite(&image, scene)?;
    Ok(image)
}

/// The terms before the SH ones whose weight in `rig` is not zero, with their weights.
fn lit_terms(plan: &Plan, rig: &Rig) -> Vec<(Estimator, [f32; 3])> {
    let sh_start = plan.sh_terms().start;
    let weights = rig.weights(&plan.term_ids()[..sh_start]);
    plan.terms[..sh_start]
        .iter()
        .zip(weights)
        .filter(|(_, w)| *w != [0.0; 3])
        .map(|(t, w)| (t.estimator, w))
        .collect()
}

/// The rig's environment, if enabled and planned, with an importance sampler of its map (an
/// inline-SH environment reconstructed at [`SH_MAP_RESOLUTION`]).
fn environment_light<'a>(plan: &Plan, rig: &'a Rig) -> Option<EnvironmentLight<'a>> {
    rig.environment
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
        })
}

/// What every pixel of `direct` reads: the shading context, the lit terms and the environment.
struct DirectRenderer<'a> {
    context: ShadeContext<'a>,
    lit: Vec<(Estimator, [f32; 3])>,
    /// The lit terms' estimators, in `lit`'s order.
    estimators: Vec<Estimator>,
    /// Whether a vertex's lights are estimated together ([`ShadeContext::batches_lights`]),
    /// and their point and spot lights grouped.
    light_batch: bool,
    point_lights: PointLights,
    environment: Option<EnvironmentLight<'a>>,
    shadows: bool,
    /// Whether light changes channel on the way (fluorescence): throughputs and estimates are
    /// channel maps, not only their diagonals.
    fluorescent: bool,
}

impl DirectRenderer<'_> {
    /// Renders pixel (x, y) into `out`: every sample's path, then the mean.
    fn pixel(&self, x: u32, y: u32, out: &mut [f32]) {
        let mut sum = [0.0f64; 3];
        // One vertex's light terms, from `estimate_lights` (scratch).
        let mut lights = vec![Vec3::ZERO; if self.light_batch { self.lit.len() } else { 0 }];
        // A ray that met nothing sees only the map, if there is one.
        let misses = self.environment.is_some();
        for_each_sample(&self.context, (x, y, misses), |id, ray| {
            trace_path(&self.context, id, ray, |event| match event {
                // Seen directly or through mirrors: the map itself, in both cases.
                PathEvent::Escape {
                    direction,
                    throughput,
                    ..
                } => {
                    if let Some(env) = &self.environment {
                        add(&mut sum, throughput.apply(env.setting.radiance(direction)));
                    }
                }
                PathEvent::Vertex {
                    hit,
                    material,
                    wo,
                    throughput,
                    depth,
                } => {
                    let sums = (&mut sum, &mut lights[..]);
                    self.vertex(sums, id, (hit, material), wo, throughput, depth)
                }
                // The emitter's own radiance, at its weight (a light not lit is not listed).
                PathEvent::Emission { light, throughput } => {
                    let lit = self
                        .lit
                        .iter()
                        .find(|(e, _)| *e == Estimator::DirectLight { light });
                    if let Some((_, weight)) = lit {
                        add_weighted(&mut sum, &throughput, weight, self.fluorescent);
                    }
                }
            });
        });
        for c in 0..3 {
            out[c] = (sum[c] / self.context.scene.render.spp as f64) as f32;
        }
    }

    /// Adds a shaded vertex's radiance: every lit term times its weight, and the environment
    /// (one map and one BRDF direction, combined by MIS).
    #[inline]
    fn vertex(
        &self,
        (sum, lights): (&mut [f64; 3], &mut [Vec3]),
        id: SampleId,
        (hit, material): (&SurfaceHit, &Material),
        wo: Vec3,
        throughput: ChannelMap,
        depth: u32,
    ) {
        // The points (and their frames) are made once for every lit term and the environment,
        // as the basis renderer makes them.
        let points = self.context.shading_points(hit, wo);
        if self.light_batch {
            let sample = (id.pixel, id.index, depth);
            let terms = (&self.estimators[..], &self.point_lights);
            self.context
                .estimate_lights(terms, &points, material, sample, lights);
        }
        for (t, (estimator, weight)) in self.lit.iter().enumerate() {
            if self.light_batch && self.context.in_batch(*estimator, material) {
                add_weighted(sum, &throughput.scaled(lights[t]), weight, self.fluorescent);
                continue;
            }
            let sample = (id.pixel, id.index, depth);
            let v = if self.fluorescent {
                throughput
                    * self
                        .context
                        .estimate_map_at(*estimator, &points, material, sample)
            } else {
                throughput.scaled(
                    self.context
                        .estimate_at(*estimator, &points, material, sample),
                )
            };
            add_weighted(sum, &v, weight, self.fluorescent);
        }
        if let Some(env) = &self.environment {
            let u = |stream| self.context.sample(id.pixel, id.index, stream, depth);
            let (u_light, u_brdf) = (u(Stream::EnvironmentLight), u(Stream::EnvironmentBrdf));
            let estimate = |material: &Material| {
                self.context.estimate_environment(
                    env,
                    self.shadows,
                    &points,
                    material,
                    u_light,
                    u_brdf,
                )
            };
            let own = estimate(material);
            // Fluorescence: the white surface's estimate (the light of each input channel),
            // moved by the crossing albedos; the map's shifts summed are the radiance.
            let v = match material {
                Material::Fluorescent(m) if m.crosses() => {
                    fluorescent_map(own, estimate(&WHITE), m).apply(Vec3::ONE)
                }
                _ => own,
            };
            add(sum, throughput.apply(v));
        }
    }
}

/// `sum += Σ_s v_s ⊙ shift(weight, s)` in f64 (the weight multiplies in f64, as the relight's
/// sum is compared with it): each shift of `v` meets the weight's channels it answers; without
/// `fluorescent`, `v` is diagonal and only `v_0 ⊙ weight` is summed.
#[inline]
fn add_weighted(sum: &mut [f64; 3], v: &ChannelMap, weight: &[f32; 3], fluorescent: bool) {
    let shifts = if fluorescent { 3 } else { 1 };
    for (s, v) in v.shifts[..shifts].iter().enumerate() {
        for c in 0..3 {
            sum[c] += weight[(c + s) % 3] as f64 * v[c] as f64;
        }
    }
}

/// The tiles gathered into one image.
fn assemble(tiles: &[Tile], scene: &Scene) -> Image {
    let mut image = Image::new(scene.render.width, scene.render.height);
    for tile in tiles {
        for (x, y, rgb) in tile.pixels(3) {
            for c in 0..3 {
                image.data[[y, x, c]] = rgb[c];
            }
        }
    }
    image
}

/// An error naming the first pixel that is not finite.
fn check_finite(image: &Image, scene: &Scene) -> Result<()> {
    if let Some(((y, x, _), v)) = image.data.indexed_iter().find(|(_, v)| !v.is_finite()) {
        return Err(crate::Error::Invalid(format!(
            "{}: pixel ({x}, {y}) is not finite ({v}): a value beyond f32's 3.4e38 (a point light almost on a surface?)",
            scene.name
        )));
    }
    Ok(())
}
