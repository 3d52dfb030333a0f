//! The per-term estimators, shared by the basis renderer and `direct`: given a camera-ray hit,
//! the radiance towards the camera of one term at unit intensity. One path serves every light
//! type through [`LightKind::sample`](crate::light::LightKind::sample); the SH transfer
//! estimates all bands at once from one direction per sample.

use super::point_lanes::{Lanes, PointAt, PointLights};
use super::sampler::{light_sample, stream_sample, Stream};
use super::{EnvironmentPlan, Estimator, TransferPath};
use crate::environment::MapSampler;
use crate::geometry::{offset_origin, SceneGeometry, ShadowRay, SurfaceHit};
use crate::light::{Incident, LightKind, Occlusion, SHADOW_SHORTENING};
use crate::lighting::EnvironmentSetting;
use crate::material::{sample_cosine, shift_channels, Brdf, ChannelMap, Frame, Lambert, Material};
use crate::scene::Scene;
use crate::sh::{eval_into, lambert_convolution};
use glam::Vec3;

/// The white Lambertian surface: a fluorescent surface's re-emission per unit of its albedo.
pub(super) const WHITE: Material = Material::Lambert(Lambert { albedo: Vec3::ONE });

/// What the estimators read: the scene and its BVH (and the scene's view rays per sample,
/// resolved once per render).
pub struct ShadeContext<'a> {
    pub scene: &'a Scene,
    pub geometry: &'a SceneGeometry,
    pub view_rays: u32,
}

impl<'a> ShadeContext<'a> {
    pub fn new(scene: &'a Scene, geometry: &'a SceneGeometry) -> Self {
        ShadeContext {
            scene,
            geometry,
            view_rays: scene.view_rays(),
        }
    }
}

/// What the SH transfer estimator needs, prepared once per render.
pub struct ShTransfer {
    pub order: usize,
    pub shadows: bool,
    paths: Vec<TransferPath>,
    /// `A_l / π` per coefficient index: the closed-form Lambertian transfer per unit albedo.
    lambert: Vec<f32>,
}

impl ShTransfer {
    pub fn new(plan: &EnvironmentPlan) -> Self {
        let order = plan.order as usize;
        let lambert = (0..=order)
            .flat_map(|l| {
                std::iter::repeat_n(
                    (lambert_convolution(l) / std::f64::consts::PI) as f32,
                    2 * l + 1,
                )
            })
            .collect();
        ShTransfer {
            order,
            shadows: plan.shadows,
            paths: plan.paths.clone(),
            lambert,
        }
    }
}

/// The environment as `direct` samples it: the full map, by importance sampling.
pub struct EnvironmentLight<'a> {
    pub setting: &'a EnvironmentSetting,
    pub sampler: MapSampler,
}

/// A shading point: where, with which normals, seen from where.
pub(super) struct ShadingPoint {
    pub(super) position: Vec3,
    /// Where the shadow ray starts (before the offset against self-intersection).
    shadow_position: Vec3,
    /// Whether the shading normal is interpolated (Phong-shaded mesh).
    smooth: bool,
    geometric_normal: Vec3,
    pub(super) shading_normal: Vec3,
    error_scale: f32,
    /// The frame about `shading_normal`, and the direction towards the viewer in it: made once
    /// per point, shared by every term shaded there.
    pub(super) frame: Frame,
    pub(super) wo_local: Vec3,
}

/// The points a hit is shaded at, with their weights ([`ShadeContext::shading_points`]).
/// (Lives on the stack for one vertex: the Gouraud variant's size costs nothing there, a box
/// would cost an allocation per sample.)
#[allow(clippy::large_enum_variant)]
pub(super) enum ShadingPoints {
    /// The hit itself, weight 1.
    One(ShadingPoint),
    /// A Gouraud-shaded triangle's three vertices, with barycentric weights.
    Vertices([ShadingPoint; 3], [f32; 3]),
}

/// A light's share at a shading point before its shadow ray is traced
/// ([`ShadeContext::unshadowed`]).
enum Unshadowed {
    /// Nothing arrives: the light is behind the surface, or the BRDF gives nothing.
    Dark,
    /// This arrives, with nothing to trace.
    Lit(Vec3),
    /// `value` arrives if the shadow ray from `origin` is unoccluded.
    Shadowed {
        value: Vec3,
        origin: Vec3,
        ray: ShadowRay,
    },
}

/// [`ShadeContext::unshadowed`] of lane `lane` of a group of point and spot lights at `point` (a regular
/// lane: [`Lanes::regular`]), whose shadow rays start at `origin`: the same tests in the same
/// order, and the BRDF, which is evaluated light by light.
#[inline(always)]
fn lane_share(
    lanes: &Lanes,
    lane: usize,
    material: &Material,
    point: &ShadingPoint,
    origin: Vec3,
) -> Unshadowed {
    if lanes.facing & (1 << lane) == 0 {
        return Unshadowed::Dark;
    }
    let at = (lanes.cos_theta[lane], lanes.irradiance[lane]);
    let Some(value) = lit_value(material, point, || lanes.wi_local(lane), at) else {
        return Unshadowed::Dark;
    };
    let ray = ShadowRay {
        direction: lanes.ray_direction(lane),
        distance: lanes.ray_distance[lane],
    };
    Unshadowed::Shadowed { value, origin, ray }
}

/// `f(wo, wi) · cosθi · E` at `point` for light arriving along `wi_local()` (in the point's
/// frame) at `(cos_theta, irradiance)`, `cos_theta` not ≤ 0, or `None` where the BRDF gives
/// nothing: the step [`ShadeContext::unshadowed`] and [`lane_share`] share.
///
/// A BRDF that is one constant above the surface ([`Brdf::constant`]) needs no incident
/// direction: its value is that constant where `wo` lies above (`wo.z ≤ 0` gives 0, as `eval`
/// tests it) and `wi` does, which the caller's `cos_theta` says (it is `wi_local.z`, the same
/// dot product with the same normal).
#[inline(always)]
fn lit_value(
    material: &Material,
    point: &ShadingPoint,
    wi_local: impl FnOnce() -> Vec3,
    (cos_theta, irradiance): (f32, f32),
) -> Option<Vec3> {
    let f = match material.constant() {
        Some(_) if point.wo_local.z <= 0.0 => Vec3::ZERO,
        Some(f) => f,
        None => material.eval(point.wo_local, wi_local()),
    };
    if f == Vec3::ZERO {
        return None;
    }
    Some(f * (cos_theta * irradiance))
}

/// The most shadow rays of a shading point held back before they are traced.
const BATCH: usize = 8;

/// The fewest lights whose shadow rays are worth holding back (measured: with one or two, the
/// batch's bookkeeping costs more than it saves).
const FEWEST_BATCHED: usize = 3;

/// The shadow rays of one shading point held back, with the terms and values they decide.
struct ShadowBatch {
    origin: Vec3,
    terms: [usize; BATCH],
    values: [Vec3; BATCH],
    rays: [ShadowRay; BATCH],
    len: usize,
}

impl ShadowBatch {
    #[inline(always)]
    fn new() -> Self {
        let ray = ShadowRay {
            direction: Vec3::Z,
            distance: 0.0,
        };
        ShadowBatch {
            origin: Vec3::ZERO,
            terms: [0; BATCH],
            values: [Vec3::ZERO; BATCH],
            rays: [ray; BATCH],
            len: 0,
        }
    }
}

impl ShadingPoints {
    /// `value` at the one point, or its sum over the vertices times their weights (in vertex
    /// order, from 0): what [`for_each`](Self::for_each) adding `value · weight` gives, but
    /// for the sign of a zero (−0 at the one point, where the sum from 0 gives +0), which no
    /// sum it is added to can tell.
    #[inline(always)]
    pub(super) fn sum(&self, mut value: impl FnMut(&ShadingPoint) -> Vec3) -> Vec3 {
        match self {
            ShadingPoints::One(point) => value(point),
            ShadingPoints::Vertices(points, weights) => {
                let mut sum = Vec3::ZERO;
                for (point, &weight) in points.iter().zip(weights) {
                    sum += value(point) * weight;
                }
                sum
            }
        }
    }

    /// Calls `shade` with each point and its weight, in vertex order.
    #[inline]
    pub(super) fn for_each(&self, mut shade: impl FnMut(&ShadingPoint, f32)) {
        match self {
            ShadingPoints::One(point) => shade(point, 1.0),
            ShadingPoints::Vertices(points, weights) => {
                for (point, &weight) in points.iter().zip(weights) {
                    shade(point, weight);
                }
            }
        }
    }
}

impl ShadingPoint {
    #[inline]
    fn new(
        (position, shadow_position, smooth): (Vec3, Vec3, bool),
        (geometric_normal, shading_normal): (Vec3, Vec3),
        wo: Vec3,
        error_scale: f32,
    ) -> Self {
        let frame = Frame::from_normal(shading_normal);
        ShadingPoint {
            position,
            shadow_position,
            smooth,
            geometric_normal,
            shading_normal,
            error_scale,
            frame,
            wo_local: frame.local_from_world(wo),
        }
    }

    /// The point as [`PointGroup::at`](super::point_lanes::PointGroup::at) takes it.
    #[inline]
    pub(super) fn lanes_at(&self) -> PointAt {
        PointAt {
            position: self.position,
            origin: offset_origin(
                self.shadow_position,
                self.geometric_normal,
                self.error_scale,
            ),
            geometric_normal: self.geometric_normal,
            shading_normal: self.shading_normal,
            smooth: self.smooth,
        }
    }

    /// The shadow-ray origin for light arriving along `wi`, or `None` where light from `wi`
    /// cannot arrive (behind the geometric surface; smooth meshes let the shadow ray decide).
    #[inline]
    pub(super) fn shadow_origin(&self, wi: Vec3) -> Option<Vec3> {
        if !self.smooth && wi.dot(self.geometric_normal) <= 0.0 {
            return None;
        }
        Some(offset_origin(
            self.shadow_position,
            self.geometric_normal,
            self.error_scale,
        ))
    }
}

impl ShadeContext<'_> {
    /// The pair of `stream` for sample `index` of pixel `pixel` at path vertex `depth`, with
    /// the scene's sampler and seed.
    #[inline]
    pub fn sample(&self, pixel: u32, index: u32, stream: Stream, depth: u32) -> (f32, f32) {
        let render = &self.scene.render;
        stream_sample(render.sampler, render.seed, pixel, index, stream, depth)
    }

    /// The points a hit seen along `wo` is shaded at, with their weights: the hit itself, or
    /// for Gouraud the triangle's vertices with barycentric weights (each term evaluated at
    /// the vertices and interpolated: a fixed linear combination, so still linear in every
    /// light). Made once per vertex: every term estimated there shares them (and their frames).
    #[inline]
    pub(super) fn shading_points(&self, hit: &SurfaceHit, wo: Vec3) -> ShadingPoints {
        match &hit.gouraud {
            None => ShadingPoints::One(ShadingPoint::new(
                (hit.position, hit.shadow_position, hit.smooth),
                (hit.geometric_normal, hit.shading_normal),
                wo,
                hit.error_scale,
            )),
            Some(triangle) => {
                let g = self
                    .geometry
                    .gouraud_vertices(triangle, hit.geometric_normal);
                let point = |i: usize| {
                    ShadingPoint::new(
                        (g.positions[i], g.positions[i], false),
                        (g.normals[i], g.normals[i]),
                        (g.viewer - g.positions[i]).normalize_or_zero(),
                        hit.error_scale,
                    )
                };
                ShadingPoints::Vertices([point(0), point(1), point(2)], g.weights)
            }
        }
    }

    /// The sample pairs `estimator` uses at path vertex `depth` of sample `index` of pixel
    /// `pixel` on `material`: an area light's point on its emitter and, where the material has
    /// a specular lobe (MIS), its BRDF direction (their own streams); ambient occlusion's
    /// direction; other terms use none. (A Sobol point costs a loop over the index's bits:
    /// one not used is not computed.) Always inlined: in the x86-64-v3 build the compiler
    /// left it out of line once the cosine sampler's azimuth became inline code, and a render
    /// with area lights ran 3.8% more instructions per sample (cachegrind).
    #[inline(always)]
    pub fn estimator_sample(
        &self,
        estimator: Estimator,
        material: &Material,
        pixel: u32,
        index: u32,
        depth: u32,
    ) -> [(f32, f32); 2] {
        let render = &self.scene.render;
        match estimator {
            Estimator::DirectLight { light } if self.is_area_light(light) => {
                let u = |stream| {
                    light_sample(
                        render.sampler,
                        render.seed,
                        pixel,
                        index,
                        light,
                        depth,
                        stream,
                    )
                };
                let brdf = if material.has_specular() {
                    u(Stream::AreaLightBrdf)
                } else {
                    (0.5, 0.5)
                };
                [u(Stream::AreaLight), brdf]
            }
            Estimator::Ambient if self.scene.ambient.is_some_and(|a| a.occlusion.is_some()) => {
                let u = self.sample(pixel, index, Stream::AmbientOcclusion, depth);
                [u, (0.5, 0.5)]
            }
            _ => [(0.5, 0.5); 2],
        }
    }

    /// The radiance of one light or ambient term at a hit shaded as `material`, at the hit's
    /// [`shading_points`](Self::shading_points) (which carry the direction `wo` towards the
    /// camera), for sample `index` of pixel `pixel` at path vertex `depth`: the term's sample
    /// pairs ([`estimator_sample`](Self::estimator_sample)) are drawn only where it uses them.
    #[inline(always)]
    pub(super) fn estimate_at(
        &self,
        estimator: Estimator,
        points: &ShadingPoints,
        material: &Material,
        (pixel, index, depth): (u32, u32, u32),
    ) -> Vec3 {
        let u = || self.estimator_sample(estimator, material, pixel, index, depth);
        match estimator {
            Estimator::Ambient => match self.scene.ambient.and_then(|a| a.occlusion) {
                None => material.ambient_albedo(),
                Some(occlusion) => {
                    let [u, _] = u();
                    let mut sum = 0.0;
                    points.for_each(|point, weight| {
                        sum += self.unoccluded_share(point, occlusion, u) * weight
                    });
                    material.ambient_albedo() * sum
                }
            },
            Estimator::DirectLight { light } => {
                let kind = &self.scene.lights[light].kind;
                match kind {
                    // A glossy lobe sees a small emitter badly through points on it alone:
                    // its own direction too, combined by MIS.
                    LightKind::Area(emitter) if material.has_specular() => {
                        let u = u();
                        points.sum(|point| {
                            self.area_light_mis(light, kind, emitter, material, point, u)
                        })
                    }
                    LightKind::Area(_) => {
                        let [u, _] = u();
                        points.sum(|point| self.direct_light(kind, material, point, u))
                    }
                    // Point, spot and directional lights take no sample.
                    _ => points.sum(|point| self.direct_light(kind, material, point, (0.5, 0.5))),
                }
            }
            Estimator::Sh { .. } => unreachable!("SH terms are estimated together by estimate_sh"),
        }
    }

    /// Whether a renderer of `terms` estimates a vertex's lights together
    /// ([`estimate_lights`](Self::estimate_lights)): with at least [`FEWEST_BATCHED`] point,
    /// spot or directional lights, and without fluorescence (whose channel maps take the
    /// term-by-term path). Area lights join a batch but do not count towards one: their own
    /// sampling outweighs the shadow ray (three of them alone ran 3% slower batched, measured).
    pub(super) fn batches_lights(&self, terms: &[Estimator], fluorescent: bool) -> bool {
        let lights = terms
            .iter()
            .filter(|e| self.is_light_without_area(e))
            .count();
        !fluorescent && lights >= FEWEST_BATCHED
    }

    /// The point and spot lights among `terms`, grouped for
    /// [`estimate_lights`](Self::estimate_lights).
    pub(super) fn point_lights(&self, terms: &[Estimator]) -> PointLights {
        let lights: Vec<Option<&LightKind>> = terms
            .iter()
            .map(|e| match e {
                Estimator::DirectLight { light } => Some(&self.scene.lights[*light].kind),
                _ => None,
            })
            .collect();
        PointLights::new(&lights)
    }

    /// Whether [`estimate_lights`](Self::estimate_lights) estimates `estimator` on `material`:
    /// every light sampled on its own, that is all but an area light at a glossy surface
    /// (which adds a BRDF ray by MIS).
    #[inline]
    pub(super) fn in_batch(&self, estimator: Estimator, material: &Material) -> bool {
        match estimator {
            Estimator::DirectLight { light } => {
                !(self.is_area_light(light) && material.has_specular())
            }
            _ => false,
        }
    }

    /// Whether [`in_batch`](Self::in_batch) takes every term of `terms` on every material:
    /// all are point, spot or directional lights (an area light at a glossy surface is left
    /// out, and so is any other term).
    pub(super) fn all_in_batch(&self, terms: &[Estimator]) -> bool {
        terms.iter().all(|e| self.is_light_without_area(e))
    }

    /// Whether light `light` is an area light.
    #[inline]
    fn is_area_light(&self, light: usize) -> bool {
        matches!(self.scene.lights[light].kind, LightKind::Area(_))
    }

    /// Whether `estimator` is the term of a point, spot or directional light.
    fn is_light_without_area(&self, estimator: &Estimator) -> bool {
        matches!(*estimator, Estimator::DirectLight { light } if !self.is_area_light(light))
    }

    /// [`estimate_at`](Self::estimate_at) of every term of `terms` that
    /// [`in_batch`](Self::in_batch) takes, into the same index of `out` (zeroed first, the
    /// others left 0), at sample `index` of pixel `pixel` at path vertex `depth`; `lanes`
    /// are the point and spot lights of `terms`, grouped. At each shading point every light
    /// is shaded first (those of `lanes` four at a time, `PointGroup::at`), its shadow ray
    /// held back, and the rays are then traced one after another, [`BATCH`] at a time
    /// ([`SceneGeometry::unoccluded_rays`]): the same rays and values as `estimate_at`'s, and
    /// every term's sum over the points formed in its order (each term gets one addition per
    /// point, so the order the terms are shaded in changes nothing), so the values are its own
    /// bit for bit. (Not inlined: the term-by-term path stays as compact as it was.)
    #[inline(never)]
    pub(super) fn estimate_lights(
        &self,
        (terms, lanes): (&[Estimator], &PointLights),
        points: &ShadingPoints,
        material: &Material,
        (pixel, index, depth): (u32, u32, u32),
        out: &mut [Vec3],
    ) {
        out.fill(Vec3::ZERO);
        points.for_each(|point, weight| {
            let mut batch = ShadowBatch::new();
            // The point and spot lights four at a time; a lane outside the normal range of
            // distances is shaded as the other lights are. (Without any, no origin is formed.)
            if !lanes.groups.is_empty() {
                let at = point.lanes_at();
                for group in &lanes.groups {
                    let shared = group.at(&at, &point.frame);
                    for (lane, &t) in group.terms[..group.len].iter().enumerate() {
                        let share = if shared.regular & (1 << lane) != 0 {
                            lane_share(&shared, lane, material, point, at.origin)
                        } else {
                            self.light_share(terms[t], material, point, (pixel, index, depth))
                        };
                        self.add_share((t, share), weight, &mut batch, out);
                    }
                }
            }
            for (t, &estimator) in terms.iter().enumerate() {
                if lanes.grouped[t] || !self.in_batch(estimator, material) {
                    continue;
                }
                let share = self.light_share(estimator, material, point, (pixel, index, depth));
                self.add_share((t, share), weight, &mut batch, out);
            }
            self.trace_batch(&mut batch, weight, out);
        });
    }

    /// Adds term `t`'s `share` at a point of weight `weight` to `out`, or holds its shadow ray
    /// back in `batch` (tracing the batch once it is full).
    #[inline(always)]
    fn add_share(
        &self,
        (t, share): (usize, Unshadowed),
        weight: f32,
        batch: &mut ShadowBatch,
        out: &mut [Vec3],
    ) {
        match share {
            // A zero is added as `estimate_at` adds it: a sum of zeros keeps its sign bit as
            // there.
            Unshadowed::Dark => out[t] += Vec3::ZERO * weight,
            Unshadowed::Lit(value) => out[t] += value * weight,
            Unshadowed::Shadowed { value, origin, ray } => {
                // One origin per point (`ShadingPoint::shadow_origin` does not depend on the
                // direction).
                debug_assert!(batch.len == 0 || batch.origin == origin);
                let n = batch.len;
                (batch.origin, batch.terms[n]) = (origin, t);
                (batch.values[n], batch.rays[n]) = (value, ray);
                batch.len += 1;
                if batch.len == BATCH {
                    self.trace_batch(batch, weight, out);
                }
            }
        }
    }

    /// A light's share at `point` before its shadow ray is traced, one light alone.
    #[inline(always)]
    fn light_share(
        &self,
        estimator: Estimator,
        material: &Material,
        point: &ShadingPoint,
        (pixel, index, depth): (u32, u32, u32),
    ) -> Unshadowed {
        let Estimator::DirectLight { light } = estimator else {
            unreachable!("only lights are batched")
        };
        let kind = &self.scene.lights[light].kind;
        let [u, _] = self.estimator_sample(estimator, material, pixel, index, depth);
        match kind.sample(point.position, u) {
            Some(incident) => self.unshadowed(kind, material, point, &incident),
            None => Unshadowed::Dark,
        }
    }

    /// Traces the held-back shadow rays and adds each visible value, times `weight`, to its
    /// term in `out` (an occluded one adds 0, as `estimate_at` does); empties `batch`.
    #[inline]
    fn trace_batch(&self, batch: &mut ShadowBatch, weight: f32, out: &mut [Vec3]) {
        if batch.len == 0 {
            return;
        }
        let n = batch.len;
        let visible = self
            .geometry
            .unoccluded_rays(batch.origin, &batch.rays[..n]);
        for i in 0..n {
            let value = if visible & (1 << i) != 0 {
                batch.values[i]
            } else {
                Vec3::ZERO
            };
            out[batch.terms[i]] += value * weight;
        }
        batch.len = 0;
    }

    /// [`estimate_at`](Self::estimate_at) as a channel map: diagonal, except on a fluorescent
    /// surface, whose re-emission in other channels is the white Lambertian surface's estimate
    /// times the crossing albedos (from the same light sample: which one a term draws does not
    /// depend on the material).
    #[inline]
    pub(super) fn estimate_map_at(
        &self,
        estimator: Estimator,
        points: &ShadingPoints,
        material: &Material,
        sample: (u32, u32, u32),
    ) -> ChannelMap {
        let own = self.estimate_at(estimator, points, material, sample);
        match material {
            Material::Fluorescent(m) if m.crosses() => {
                let white = self.estimate_at(estimator, points, &WHITE, sample);
                fluorescent_map(own, white, m)
            }
            _ => ChannelMap::diagonal(own),
        }
    }

    /// [`estimate_sh`](Self::estimate_sh) as channel maps, into `out` (zeroed first):
    /// diagonal, except on a fluorescent surface (as [`estimate_map_at`](Self::estimate_map_at));
    /// `white` is scratch of `out`'s length.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn estimate_sh_map(
        &self,
        transfer: &ShTransfer,
        hit: &SurfaceHit,
        points: &ShadingPoints,
        material: &Material,
        u: (f32, f32),
        y: &mut [f32],
        (own, white): (&mut [Vec3], &mut [Vec3]),
        out: &mut [ChannelMap],
    ) {
        own.fill(Vec3::ZERO);
        self.estimate_sh(transfer, hit, points, material, u, y, own);
        match material {
            Material::Fluorescent(m) if m.crosses() => {
                white.fill(Vec3::ZERO);
                self.estimate_sh(transfer, hit, points, &WHITE, u, y, white);
                for ((o, &a), &w) in out.iter_mut().zip(own.iter()).zip(white.iter()) {
                    *o = fluorescent_map(a, w, m);
                }
            }
            _ => {
                for (o, &a) in out.iter_mut().zip(own.iter()) {
                    *o = ChannelMap::diagonal(a);
                }
            }
        }
    }

    /// One sample of ambient occlusion at a point: 1 if the cosine-weighted direction for `u`
    /// about the shading normal meets nothing within the occlusion distance, else 0 (also
    /// for a direction below the geometric surface, which cannot see the sky).
    #[inline]
    fn unoccluded_share(&self, point: &ShadingPoint, occlusion: Occlusion, u: (f32, f32)) -> f32 {
        let wi = point.frame.world_from_local(sample_cosine(u));
        match point.shadow_origin(wi) {
            Some(origin) if self.geometry.unoccluded(origin, wi, occlusion.distance) => 1.0,
            _ => 0.0,
        }
    }

    /// Area light `light` at a glossy point: one point on the emitter (`u[0]`) and one BRDF
    /// direction (`u[1]`), each weighted by the balance heuristic (Veach 1997, §9.2) between
    /// the emitter's solid-angle pdf and the BRDF's. The BRDF direction counts where its ray's
    /// first hit is this light's emitting surface. `kind` is the light, `LightKind::Area(emitter)`.
    fn area_light_mis(
        &self,
        light: usize,
        kind: &LightKind,
        emitter: &crate::light::Emitter,
        material: &Material,
        point: &ShadingPoint,
        u: [(f32, f32); 2],
    ) -> Vec3 {
        let (frame, wo_local) = (&point.frame, point.wo_local);
        let mut sum = Vec3::ZERO;
        if let Some(incident) = emitter.sample(point.position, u[0]) {
            let lit = self.lit_by(kind, material, point, &incident);
            if lit != Vec3::ZERO {
                let p_light = 1.0 / incident.irradiance;
                let p_brdf = material.pdf(wo_local, frame.local_from_world(incident.wi));
                sum += lit * (p_light / (p_light + p_brdf));
            }
        }
        let Some((wi_local, throughput)) = material.sample(wo_local, u[1]) else {
            return sum;
        };
        let wi = frame.world_from_local(wi_local);
        let Some(origin) = point.shadow_origin(wi) else {
            return sum;
        };
        let Some(hit) = self.geometry.closest(origin, wi) else {
            return sum;
        };
        match hit.emitter {
            Some(e) if e.light == light && e.emits => {
                let p_light = emitter.pdf(point.position, wi, hit.position, hit.geometric_normal);
                if p_light > 0.0 {
                    let p_brdf = material.pdf(wo_local, wi_local);
                    sum += throughput * (p_brdf / (p_brdf + p_light));
                }
            }
            _ => {}
        }
        sum
    }

    /// `f(wo, wi) · cosθi · E(d) · V` for a light at unit intensity (an area light: one
    /// sample of it, at `u`).
    #[inline]
    fn direct_light(
        &self,
        kind: &LightKind,
        material: &Material,
        point: &ShadingPoint,
        u: (f32, f32),
    ) -> Vec3 {
        match kind.sample(point.position, u) {
            Some(incident) => self.lit_by(kind, material, point, &incident),
            None => Vec3::ZERO,
        }
    }

    /// `f(wo, wi) · cosθi · E · V` for the light `kind` arriving as `incident`.
    #[inline]
    fn lit_by(
        &self,
        kind: &LightKind,
        material: &Material,
        point: &ShadingPoint,
        incident: &Incident,
    ) -> Vec3 {
        match self.unshadowed(kind, material, point, incident) {
            Unshadowed::Dark => Vec3::ZERO,
            Unshadowed::Lit(value) => value,
            Unshadowed::Shadowed { value, origin, ray } => {
                if self
                    .geometry
                    .unoccluded(origin, ray.direction, ray.distance)
                {
                    value
                } else {
                    Vec3::ZERO
                }
            }
        }
    }

    /// `f(wo, wi) · cosθi · E` for the light `kind` arriving as `incident`, and the shadow ray
    /// that decides V, if one must.
    #[inline(always)]
    fn unshadowed(
        &self,
        kind: &LightKind,
        material: &Material,
        point: &ShadingPoint,
        incident: &Incident,
    ) -> Unshadowed {
        let Some(origin) = point.shadow_origin(incident.wi) else {
            return Unshadowed::Dark;
        };
        let cos_theta = incident.wi.dot(point.shading_normal);
        if cos_theta <= 0.0 {
            return Unshadowed::Dark;
        }
        let wi_local = || point.frame.local_from_world(incident.wi);
        let at = (cos_theta, incident.irradiance);
        let Some(value) = lit_value(material, point, wi_local, at) else {
            return Unshadowed::Dark;
        };
        let towards = |target: Vec3, shortening: f32| {
            let to_light = target - origin;
            let distance = crate::light::length(to_light);
            // A light at the shadow ray's origin (within the self-intersection offset of the
            // surface) has nothing in between: visible, not dropped.
            if distance == 0.0 {
                return Unshadowed::Lit(value);
            }
            let ray = ShadowRay {
                direction: to_light / distance,
                distance: distance * shortening,
            };
            Unshadowed::Shadowed { value, origin, ray }
        };
        match *kind {
            LightKind::Point { position, .. } | LightKind::Spot { position, .. } => {
                towards(position, 1.0)
            }
            LightKind::Directional { .. } => {
                let ray = ShadowRay {
                    direction: incident.wi,
                    distance: f32::INFINITY,
                };
                Unshadowed::Shadowed { value, origin, ray }
            }
            // Up to just short of the sampled point, which lies on the emitter's own surface.
            LightKind::Area(_) => towards(
                point.position + incident.wi * incident.distance,
                1.0 - SHADOW_SHORTENING,
            ),
        }
    }

    /// Adds one sample of every SH band's transfer `∫ f cosθ V Y_lm dω` at a hit into `out`
    /// (`(L+1)²` entries), using the uniform pair `u` for the direction; `y` is scratch of the
    /// same length. Closed-form materials ignore `u`. `points` are the hit's
    /// [`shading_points`](Self::shading_points).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn estimate_sh(
        &self,
        transfer: &ShTransfer,
        hit: &SurfaceHit,
        points: &ShadingPoints,
        material: &Material,
        u: (f32, f32),
        y: &mut [f32],
        out: &mut [Vec3],
    ) {
        let path = transfer.paths[hit.material];
        points.for_each(|point, weight| {
            if path == TransferPath::ClosedForm {
                // Lambertian, unoccluded: albedo/π · A_l · Y_lm(n) (Ramamoorthi–Hanrahan 2001).
                eval_into(transfer.order, point.shading_normal, y);
                let albedo = material.ambient_albedo() * weight;
                for ((o, &y), &a) in out.iter_mut().zip(y.iter()).zip(&transfer.lambert) {
                    *o += albedo * (a * y);
                }
                return;
            }
            let Some((wi_local, throughput)) = material.sample(point.wo_local, u) else {
                return;
            };
            let wi = point.frame.world_from_local(wi_local);
            let Some(origin) = point.shadow_origin(wi) else {
                return;
            };
            if transfer.shadows && !self.geometry.unoccluded(origin, wi, f32::INFINITY) {
                return;
            }
            eval_into(transfer.order, wi, y);
            let throughput = throughput * weight;
            for (o, &y) in out.iter_mut().zip(y.iter()) {
                *o += throughput * y;
            }
        });
    }

    /// One sample of the environment's reflected radiance at a hit's `points`, `∫ f cosθ V L dω`, for
    /// `direct`: one direction from the full map's importance sampler (`u_light`) and one from
    /// the BRDF's (`u_brdf`), combined by the balance heuristic (Veach 1997, §9.2), so that
    /// sharp lobes under a broad sky and broad lobes under a sharp sun both converge. No SH.
    pub(super) fn estimate_environment(
        &self,
        light: &EnvironmentLight,
        shadows: bool,
        points: &ShadingPoints,
        material: &Material,
        u_light: (f32, f32),
        u_brdf: (f32, f32),
    ) -> Vec3 {
        let rotation = light.setting.rotation;
        let light_pdf = |wi: Vec3| light.sampler.pdf(rotation.transpose() * wi);
        let (local_direction, map_pdf, map_radiance) = light.sampler.sample(u_light.0, u_light.1);
        let mut sum = Vec3::ZERO;
        points.for_each(|point, weight| {
            let (frame, wo_local) = (&point.frame, point.wo_local);
            // The light's sample, weighted p_light / (p_light + p_brdf).
            if map_pdf > 0.0 {
                let wi = rotation * local_direction;
                let wi_local = frame.local_from_world(wi);
                let f = material.eval(wo_local, wi_local);
                if wi_local.z > 0.0 && f != Vec3::ZERO && self.reaches(point, wi, shadows) {
                    let mis = map_pdf / (map_pdf + material.pdf(wo_local, wi_local));
                    let radiance = map_radiance * light.setting.scale;
                    sum += f * radiance * (wi_local.z / map_pdf * mis * weight);
                }
            }
            // The BRDF's sample, weighted p_brdf / (p_light + p_brdf).
            if let Some((wi_local, throughput)) = material.sample(wo_local, u_brdf) {
                let wi = frame.world_from_local(wi_local);
                let brdf_pdf = material.pdf(wo_local, wi_local);
                if brdf_pdf > 0.0 && self.reaches(point, wi, shadows) {
                    let mis = brdf_pdf / (brdf_pdf + light_pdf(wi));
                    sum += throughput * light.setting.radiance(wi) * (mis * weight);
                }
            }
        });
        sum
    }

    /// Whether environment light arriving along `wi` reaches `point`: from above its geometric
    /// surface and, with `shadows`, unoccluded.
    #[inline]
    fn reaches(&self, point: &ShadingPoint, wi: Vec3, shadows: bool) -> bool {
        match point.shadow_origin(wi) {
            None => false,
            Some(origin) => !shadows || self.geometry.unoccluded(origin, wi, f32::INFINITY),
        }
    }
}

/// A fluorescent surface's estimate as a channel map: `own` (its channel-preserving part) on
/// the diagonal, and for shift s the crossing albedo times the white surface's estimate in the
/// channel the light comes from.
#[inline]
pub(super) fn fluorescent_map(
    own: Vec3,
    white: Vec3,
    m: &crate::material::Fluorescent,
) -> ChannelMap {
    ChannelMap {
        shifts: [
            own,
            m.crossing(1) * shift_channels(white, 1),
            m.crossing(2) * shift_channels(white, 2),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_numbers;
    use crate::material::Phong;

    /// `lit_value` of a constant BRDF (Lambert) is what evaluating it gives, bit for bit, for
    /// viewers above, in and below the surface (`wo.z` of 0 and −0 exactly) and for light at
    /// every cosine the callers pass (above 0), and it never asks for the incident direction;
    /// a model that is not constant (Phong) is evaluated.
    #[test]
    fn a_constant_brdf_is_lit_as_its_evaluation_is() {
        let mut next = test_numbers();
        let lambert = Material::Lambert(Lambert {
            albedo: Vec3::new(0.8, 0.3, 0.05),
        });
        let phong = Material::Phong(Phong {
            diffuse: Vec3::splat(0.3),
            specular: Vec3::splat(0.6),
            exponent: 12.0,
        });
        assert!(lambert.constant().is_some() && phong.constant().is_none());
        let (mut lit, mut dark) = (0, 0);
        for round in 0..4000 {
            let mut vector = || Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            let normal = vector();
            let (mut wo, wi) = (vector(), vector());
            match round % 5 {
                0 => wo = (wo - normal * wo.dot(normal)).normalize() + Vec3::ZERO,
                1 => wo = -normal,
                _ => {}
            }
            let point =
                ShadingPoint::new((Vec3::ZERO, Vec3::ZERO, false), (normal, normal), wo, 1.0);
            if round % 5 == 0 {
                // Exactly in the plane, of either sign.
                let sign = if round % 2 == 0 { 1.0 } else { -1.0 };
                let mut p =
                    ShadingPoint::new((Vec3::ZERO, Vec3::ZERO, false), (normal, normal), wo, 1.0);
                p.wo_local.z = 0.0 * sign;
                check(&lambert, &phong, &p, wi, (&mut lit, &mut dark));
            }
            check(&lambert, &phong, &point, wi, (&mut lit, &mut dark));
        }
        assert!(lit > 500 && dark > 500, "{lit} lit, {dark} dark");

        fn check(
            lambert: &Material,
            phong: &Material,
            point: &ShadingPoint,
            wi: Vec3,
            (lit, dark): (&mut u32, &mut u32),
        ) {
            let wi_local = point.frame.local_from_world(wi);
            let cos_theta = wi.dot(point.shading_normal);
            if cos_theta <= 0.0 {
                return;
            }
            let at = (cos_theta, 0.7);
            let evaluated = |m: &Material| {
                let f = m.eval(point.wo_local, wi_local);
                (f != Vec3::ZERO).then(|| f * (cos_theta * 0.7))
            };
            let bits = |v: Option<Vec3>| v.map(|v| v.to_array().map(f32::to_bits));
            let constant = lit_value(lambert, point, || panic!("asked for wi"), at);
            assert_eq!(
                bits(constant),
                bits(evaluated(lambert)),
                "wo {} wi {wi}",
                point.wo_local
            );
            let other = lit_value(phong, point, || wi_local, at);
            assert_eq!(
                bits(other),
                bits(evaluated(phong)),
                "wo {} wi {wi}",
                point.wo_local
            );
            *lit += constant.is_some() as u32;
            *dark += constant.is_none() as u32;
        }
    }
}
