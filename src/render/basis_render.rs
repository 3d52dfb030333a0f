//! The basis renderer: rayon over tiles; per pixel, `spp` camera samples, one primary hit per
//! sample shared by every term; per term, its estimator at unit intensity, summed in f64 and
//! divided by `spp` once. Each pixel depends only on (scene, seed, pixel), so the result is
//! bit-identical whatever the number of threads.

use super::camera_rays::{self, BatchPixel};
use super::checkpoint::Checkpoints;
use super::estimate::{ShTransfer, ShadeContext, ShadingPoints};
use super::fingerprint::fingerprint;
use super::path::{trace_path, CameraRay, PathEvent, PathPart, SampleId};
use super::point_lanes::PointLights;
use super::sampler::{PixelSequence, StreamSequence};
use super::wavelet::{assemble_transport, slot_floats, write_slots, CubeTransfer};
use super::{Estimator, Plan, Progress, Stream, TILE};
use crate::basis::Shard;
use crate::basis::{Background, BasisMeta, BasisSet, WaveletTransport};
use crate::environment::WaveletSettings;
use crate::error::{Error, Result};
use crate::geometry::{SceneGeometry, SurfaceHit};
use crate::image::buffer;
use crate::material::{ChannelMap, Material};
use crate::scene::Scene;
use crate::sh::eval_into;
use glam::{DVec3, Vec3};
use ndarray::{Array3, Array4};
use rayon::prelude::*;
use std::ops::Range;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Floats per pixel of the background (direction term): the mean escaped direction (weighted by
/// throughput), the RGB throughput of the escaping samples (their fraction, times the
/// reflectances of any mirrors on the way) and the half-width of their footprint.
const BACKGROUND_FLOATS: usize = 7;

/// Camera rays, or view rays, made at once ([`for_each_sample`]).
const LANES: usize = 8;

/// The footprint half-width per RMS angular distance: samples uniform over a square of
/// half-width h lie at RMS distance h·√(2/3) from its centre.
const FOOTPRINT_PER_RMS: f64 = 1.224_744_871_391_589;

/// How a basis render is split and kept: which share of the tiles it renders (`None`: all,
/// and the basis is not marked as a shard), and the folder of per-tile checkpoints it
/// resumes from and writes to, if any.
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    pub shard: Option<Shard>,
    pub checkpoints: Option<PathBuf>,
}

/// What a render did besides its basis: how many of its tiles came from checkpoints, and
/// how long building the BVH took (part of the render's time; a renderer that builds its
/// acceleration structure while loading the scene leaves it out of its render time).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderReport {
    pub tiles: usize,
    pub resumed: usize,
    pub geometry: Duration,
}

/// Renders every term of `plan` for `scene`.
pub fn render_basis(scene: &Scene, plan: &Plan, progress: &dyn Progress) -> Result<BasisSet> {
    render_basis_with(scene, plan, &RenderOptions::default(), progress).map(|(b, _)| b)
}

/// Renders the share `options.shard` (or all) of every term of `plan` for `scene` (the other
/// tiles stay zero), resuming from and writing `options.checkpoints` if given; a shard or a
/// checkpointed render carries the render's fingerprint. The checkpoint folder is left for
/// the caller to remove once the basis is safely written.
pub fn render_basis_with(
    scene: &Scene,
    plan: &Plan,
    options: &RenderOptions,
    progress: &dyn Progress,
) -> Result<(BasisSet, RenderReport)> {
    let layout = PixelLayout::new(plan);
    check_memory_budget(scene, &layout)?;
    if layout.wavelet.is_some() && plan.shifts > 1 {
        return Err(Error::Invalid(format!(
            "{}: the wavelet environment basis does not take fluorescence that moves light between channels ({}): use basis = \"sh\"",
            scene.name,
            plan.features.fluorescent.join(", ")
        )));
    }
    // Only shards and checkpoints need it (hashing a large map or mesh takes a moment).
    let fingerprint = (options.shard.is_some() || options.checkpoints.is_some())
        .then(|| fingerprint(scene, plan));
    let checkpoints = match (&options.checkpoints, fingerprint) {
        (Some(dir), Some(f)) => Some(Checkpoints::open(dir, f, layout.floats)?),
        _ => None,
    };
    let start = Instant::now();
    let geometry = SceneGeometry::with_emitters(&scene.shapes, &scene.emitters());
    let built = start.elapsed();
    let renderer = TermRenderer::new(scene, plan, &geometry, layout);
    let (tiles, mut report) = render_share(
        scene,
        layout.floats,
        progress,
        (options.shard.unwrap_or(Shard::WHOLE), checkpoints.as_ref()),
        |x, y, out| renderer.pixel(x, y, out),
    )?;
    report.geometry = built;
    let (data, background) = assemble(&tiles, &layout, scene);
    check_finite(&data, scene, plan)?;
    let wavelet = layout.wavelet.map(|settings| {
        let (width, height) = (scene.render.width as usize, scene.render.height as usize);
        let offset = layout.wavelet_offset();
        assemble_transport(&tiles, (offset, layout.floats), (width, height), settings)
    });
    if let Some(w) = &wavelet {
        check_finite_transport(w, scene)?;
    }
    let meta = BasisMeta {
        width: scene.render.width,
        height: scene.render.height,
        spp: scene.render.spp,
        view_rays: scene.view_rays(),
        seed: scene.render.seed,
        fingerprint,
        shard: options.shard,
    };
    let basis = BasisSet {
        meta,
        rig: scene.rig(),
        terms: plan.term_ids(),
        data,
        background,
        mixing: None,
        wavelet,
    };
    // A shard's cross terms are zero outside its tiles: only a whole basis can tell.
    let basis = match options.shard {
        None => basis.without_zero_crosses(),
        Some(_) => basis,
    };
    Ok((basis, report))
}

/// What a pixel's floats hold: `k` RGB terms, then the background floats if there is one,
/// then the wavelet slots if the environment is in the wavelet basis.
#[derive(Clone, Copy)]
struct PixelLayout {
    k: usize,
    background: bool,
    wavelet: Option<WaveletSettings>,
    floats: usize,
}

impl PixelLayout {
    /// The layout of `plan`: a background exactly when it has an environment.
    fn new(plan: &Plan) -> Self {
        let k = plan.terms.len();
        let background = plan.environment.is_some();
        let wavelet = plan.environment.as_ref().and_then(|e| e.wavelet);
        let floats = k * 3
            + if background { BACKGROUND_FLOATS } else { 0 }
            + wavelet.as_ref().map_or(0, slot_floats);
        PixelLayout {
            k,
            background,
            wavelet,
            floats,
        }
    }

    /// Where the wavelet slots start in a pixel's floats.
    fn wavelet_offset(&self) -> usize {
        self.k * 3
            + if self.background {
                BACKGROUND_FLOATS
            } else {
                0
            }
    }
}

/// A basis needs at least one term, and its images must fit the memory budget (checked before
/// anything is allocated).
fn check_memory_budget(scene: &Scene, layout: &PixelLayout) -> Result<()> {
    if layout.k == 0 && layout.wavelet.is_none() {
        return Err(Error::Invalid(format!(
            "{}: the scene has no lights, no [ambient] and no [environment]: a basis would have no terms",
            scene.name
        )));
    }
    let (width, height) = (scene.render.width, scene.render.height);
    let bytes = width as u128 * height as u128 * 4 * layout.floats as u128;
    let what = match layout.wavelet {
        None => format!("a {width}×{height} basis of {} terms", layout.k),
        // The tiles hold every pixel's slots until the render ends: the bound is theirs.
        Some(w) => format!(
            "a {width}×{height} basis of {} terms and a wavelet transport of up to {} coefficients per pixel (16 bytes each while rendering; `wavelet_kept` lowers it)",
            layout.k, w.kept
        ),
    };
    crate::io::check_budget(&scene.name, &what, bytes)
}

/// The memory bound of the wavelet transport of `plan` for `scene`, in bytes, if it has one:
/// what the render holds for its slots (16 bytes per kept coefficient and pixel, plus 4 for
/// the count), stated before anything renders.
pub fn wavelet_bytes(scene: &Scene, plan: &Plan) -> Option<u128> {
    let w = plan.environment.as_ref()?.wavelet?;
    let pixels = scene.render.width as u128 * scene.render.height as u128;
    Some(pixels * 4 * slot_floats(&w) as u128)
}

/// What every pixel reads, prepared once per render: the shading context, the estimators of
/// the terms before the SH ones, the SH range and transfer, and how many channel shifts each
/// term of a light of its own has images for (3 with fluorescence: itself, `cross1.`, `cross2.`,
/// the cross terms `shift · sources` further on).
struct TermRenderer<'a> {
    context: ShadeContext<'a>,
    layout: PixelLayout,
    simple: Vec<Estimator>,
    sh_range: Range<usize>,
    transfer: Option<ShTransfer>,
    cube: Option<CubeTransfer>,
    shifts: usize,
    sources: usize,
    /// Whether a vertex's light terms are estimated together, their shadow rays traced
    /// after them ([`ShadeContext::batches_lights`]), and its point and spot lights grouped.
    light_batch: bool,
    /// Whether every term is a light that every batch takes ([`ShadeContext::all_in_batch`]):
    /// then a vertex's terms are the batch's values, with no term to ask about.
    whole_batch: bool,
    point_lights: PointLights,
}

/// A shaded vertex as a term's estimate takes it: the sample, the vertex's shading points and
/// material, the path's throughput to it and its depth.
type Vertex<'v> = (
    SampleId,
    &'v ShadingPoints,
    &'v Material,
    &'v ChannelMap,
    u32,
);

/// One pixel's running sums (f64, per term) and the scratch the SH estimators write into:
/// allocated once per pixel, so that the per-sample work allocates nothing.
struct PixelSums {
    sums: Vec<[f64; 3]>,
    /// One vertex's light terms, from [`ShadeContext::estimate_lights`] (scratch).
    lights: Vec<Vec3>,
    sh: Vec<Vec3>,
    /// With fluorescence: the white surface's SH transfer and each band's channel map.
    sh_white: Vec<Vec3>,
    sh_maps: Vec<ChannelMap>,
    /// The SH transfer's sequence where the camera ray lands (depth 0), made once per pixel.
    sh_sequence: Option<StreamSequence>,
    scratch: Vec<f32>,
    escaped: DVec3,
    escaped_direction: Vec3,
    /// `Σ throughput · direction` in f64: how far it falls short of `Σ throughput` measures
    /// the spread of the escaping directions (the footprint).
    escaped_resultant: DVec3,
    /// With the wavelet basis: each cube texel's transport sums, and the cut's scratch.
    transport: Vec<[f64; 3]>,
    cut: (Vec<[f64; 3]>, Vec<(f64, u32)>),
}

impl<'a> TermRenderer<'a> {
    /// Prepares the per-render state of `plan` for `scene` and its BVH.
    fn new(
        scene: &'a Scene,
        plan: &Plan,
        geometry: &'a SceneGeometry,
        layout: PixelLayout,
    ) -> Self {
        let sh_range = plan.sh_terms();
        let simple: Vec<Estimator> = plan.terms[..sh_range.start]
            .iter()
            .map(|t| t.estimator)
            .collect();
        let context = ShadeContext::new(scene, geometry);
        let light_batch = context.batches_lights(&simple, plan.shifts > 1);
        let point_lights = context.point_lights(&simple);
        let whole_batch = light_batch && context.all_in_batch(&simple);
        TermRenderer {
            context,
            layout,
            simple,
            sh_range,
            transfer: plan
                .environment
                .as_ref()
                .filter(|e| e.wavelet.is_none())
                .map(ShTransfer::new),
            cube: plan
                .environment
                .as_ref()
                .and_then(|e| e.wavelet.map(|w| CubeTransfer::new(w, e.shadows))),
            shifts: plan.shifts,
            sources: plan.source_terms(),
            light_batch,
            whole_batch,
            point_lights,
        }
    }

    /// Renders pixel (x, y) into `out`: every sample's path, then the means.
    fn pixel(&self, x: u32, y: u32, out: &mut [f32]) {
        let sh_terms = self.sh_range.len();
        let fluorescent_sh = if self.shifts > 1 { sh_terms } else { 0 };
        let mut pixel = PixelSums {
            sums: vec![[0.0f64; 3]; self.layout.k],
            lights: vec![
                Vec3::ZERO;
                if self.light_batch {
                    self.simple.len()
                } else {
                    0
                }
            ],
            sh: vec![Vec3::ZERO; sh_terms],
            sh_white: vec![Vec3::ZERO; fluorescent_sh],
            sh_maps: vec![ChannelMap::ZERO; fluorescent_sh],
            sh_sequence: self.sh_sequence(y * self.context.scene.render.width + x),
            scratch: vec![0.0f32; sh_terms],
            escaped: DVec3::ZERO,
            escaped_direction: Vec3::ZERO,
            escaped_resultant: DVec3::ZERO,
            transport: vec![[0.0; 3]; self.cube.as_ref().map_or(0, |c| c.texels())],
            cut: (Vec::new(), Vec::new()),
        };
        // A camera ray that met nothing reports only its escape, whose sums (`record`) only a
        // background takes: without one, such a ray is not followed.
        let misses = self.layout.background;
        for_each_sample(&self.context, (x, y, misses), |id, ray| {
            trace_path(&self.context, id, ray, |event| {
                self.record(&mut pixel, id, event)
            });
        });
        self.write_means(&mut pixel, out);
    }

    /// With an SH environment, the transfer's sequence of pixel `pixel` at its first vertices
    /// (depth 0): what [`ShadeContext::sample`] draws there, made once for all its samples.
    fn sh_sequence(&self, pixel: u32) -> Option<StreamSequence> {
        let render = &self.context.scene.render;
        self.transfer
            .as_ref()
            .map(|_| StreamSequence::new(render.sampler, render.seed, pixel, Stream::ShTransfer, 0))
    }

    /// Adds what one path event contributes to the pixel's sums.
    #[inline]
    fn record(&self, pixel: &mut PixelSums, id: SampleId, event: PathEvent) {
        match event {
            // Only mirrors on the way: the diagonal is all there is.
            PathEvent::Escape {
                direction,
                throughput,
                direct_view: true,
            } => {
                let throughput = throughput.shifts[0];
                pixel.escaped += throughput.as_dvec3();
                pixel.escaped_direction += direction * throughput.element_sum();
                // Unit in f64, for the footprint (why: `unit_f64`).
                pixel.escaped_resultant += unit_f64(direction) * throughput.element_sum() as f64;
            }
            PathEvent::Escape {
                direction,
                throughput,
                direct_view: false,
            } => self.escape_after_vertex(pixel, direction, throughput),
            PathEvent::Emission { light, throughput } => {
                let term = self
                    .simple
                    .iter()
                    .position(|&e| e == Estimator::DirectLight { light });
                if let Some(term) = term {
                    for s in 0..self.shifts {
                        add(
                            &mut pixel.sums[s * self.sources + term],
                            throughput.shifts[s],
                        );
                    }
                }
            }
            PathEvent::Vertex {
                hit,
                material,
                wo,
                throughput,
                depth,
            } => {
                // The points (and their frames) are made once for every term estimated here.
                let points = self.context.shading_points(hit, wo);
                if self.light_batch {
                    // The lights first, their shadow rays held back and traced after them.
                    let sample = (id.pixel, id.index, depth);
                    self.context.estimate_lights(
                        (&self.simple, &self.point_lights),
                        &points,
                        material,
                        sample,
                        &mut pixel.lights,
                    );
                }
                if self.whole_batch {
                    // The light terms come first among the sums, in the batch's order.
                    let throughput = throughput.shifts[0];
                    for (sum, &v) in pixel.sums.iter_mut().zip(&pixel.lights) {
                        add(sum, throughput * v);
                    }
                } else {
                    let vertex = (id, &points, material, &throughput, depth);
                    for (t, &estimator) in self.simple.iter().enumerate() {
                        if !self.light_batch {
                            self.add_term(&mut pixel.sums, (t, estimator), vertex);
                        } else if self.context.in_batch(estimator, material) {
                            add(&mut pixel.sums[t], throughput.shifts[0] * pixel.lights[t]);
                        } else {
                            self.add_term_apart(&mut pixel.sums, (t, estimator), vertex);
                        }
                    }
                }
                self.sh_vertex(pixel, id, (hit, &points, material), throughput, depth);
                if let Some(cube) = self.cube.as_ref().filter(|c| id.index < c.settings.samples) {
                    self.context.estimate_cube(
                        cube,
                        &points,
                        material,
                        (id.pixel, id.index, depth),
                        throughput.shifts[0],
                        &mut pixel.transport,
                    );
                }
            }
        }
    }

    /// Adds term `t`'s estimate at a vertex (`estimator` at `points` on `material`, times
    /// `throughput`) to its sums, and with fluorescence to its cross terms' sums.
    #[inline(always)]
    fn add_term(
        &self,
        sums: &mut [[f64; 3]],
        (t, estimator): (usize, Estimator),
        (id, points, material, throughput, depth): Vertex,
    ) {
        let sample = (id.pixel, id.index, depth);
        if self.shifts == 1 {
            let v = self
                .context
                .estimate_at(estimator, points, material, sample);
            add(&mut sums[t], throughput.shifts[0] * v);
        } else {
            let v = self
                .context
                .estimate_map_at(estimator, points, material, sample);
            self.add_shifts(sums, t, throughput, &v);
        }
    }

    /// [`add_term`](Self::add_term) out of line, for a term a light batch leaves out (an area
    /// light at a glossy surface): inlined there too, it made the batch's own loop slower
    /// (16 lights: 77 instructions per sample more, measured).
    #[inline(never)]
    fn add_term_apart(&self, sums: &mut [[f64; 3]], term: (usize, Estimator), vertex: Vertex) {
        self.add_term(sums, term, vertex);
    }

    /// Adds the shifts of `throughput · v` to source term `t` and its cross terms.
    #[inline]
    fn add_shifts(&self, sums: &mut [[f64; 3]], t: usize, throughput: &ChannelMap, v: &ChannelMap) {
        for s in 0..self.shifts {
            add(
                &mut sums[s * self.sources + t],
                throughput.product_shift(v, s),
            );
        }
    }

    /// The environment through a mirror, seen from a shaded vertex: its SH series in that
    /// direction, added to the SH terms (the same in every channel: each shift of the
    /// throughput goes to its own terms).
    #[inline]
    fn escape_after_vertex(&self, pixel: &mut PixelSums, direction: Vec3, throughput: ChannelMap) {
        if let Some(cube) = &self.cube {
            // Relit by the average of the texel it escapes through; every sample escapes, the
            // sums are divided by the transport's samples: weighted by their share.
            let share = cube.settings.samples as f32 / self.context.scene.render.spp as f32;
            add(
                &mut pixel.transport[cube.bin(direction)],
                throughput.shifts[0] * share,
            );
        }
        if let Some(transfer) = &self.transfer {
            eval_into(transfer.order, direction, &mut pixel.scratch);
            for s in 0..self.shifts {
                let start = s * self.sources;
                let range = start + self.sh_range.start..start + self.sh_range.end;
                for (sum, &y) in pixel.sums[range].iter_mut().zip(&pixel.scratch) {
                    add(sum, throughput.shifts[s] * y);
                }
            }
        }
    }

    /// The SH transfer at a shaded vertex, all bands from one direction, added to the SH terms.
    #[inline]
    fn sh_vertex(
        &self,
        pixel: &mut PixelSums,
        id: SampleId,
        (hit, points, material): (&SurfaceHit, &ShadingPoints, &Material),
        throughput: ChannelMap,
        depth: u32,
    ) {
        let Some(transfer) = &self.transfer else {
            return;
        };
        let u = match (depth, &pixel.sh_sequence) {
            (0, Some(sequence)) => sequence.point(id.index),
            _ => self
                .context
                .sample(id.pixel, id.index, Stream::ShTransfer, depth),
        };
        if self.shifts > 1 {
            self.context.estimate_sh_map(
                transfer,
                hit,
                points,
                material,
                u,
                &mut pixel.scratch,
                (&mut pixel.sh, &mut pixel.sh_white),
                &mut pixel.sh_maps,
            );
            for (j, v) in pixel.sh_maps.iter().enumerate() {
                self.add_shifts(&mut pixel.sums, self.sh_range.start + j, &throughput, v);
            }
            return;
        }
        pixel.sh.fill(Vec3::ZERO);
        self.context.estimate_sh(
            transfer,
            hit,
            points,
            material,
            u,
            &mut pixel.scratch,
            &mut pixel.sh,
        );
        let throughput = throughput.shifts[0];
        for (sum, v) in pixel.sums[self.sh_range.clone()].iter_mut().zip(&pixel.sh) {
            add(sum, throughput * *v);
        }
    }

    /// Writes the pixel's means (sums / spp, rounded to f32 once) and its background floats.
    fn write_means(&self, pixel: &mut PixelSums, out: &mut [f32]) {
        let k = self.layout.k;
        let spp = self.context.scene.render.spp as f64;
        for (o, s) in out.chunks_exact_mut(3).zip(&pixel.sums) {
            for c in 0..3 {
                o[c] = (s[c] / spp) as f32;
            }
        }
        if self.layout.background {
            let d = pixel.escaped_direction.normalize_or_zero();
            let e = pixel.escaped / spp;
            let footprint = footprint(pixel.escaped_resultant, pixel.escaped.element_sum());
            out[k * 3..k * 3 + BACKGROUND_FLOATS]
                .copy_from_slice(&[d.x, d.y, d.z, e.x as f32, e.y as f32, e.z as f32, footprint]);
        }
        if let Some(cube) = &self.cube {
            let slots = &mut out[self.layout.wavelet_offset()..];
            let samples = cube.settings.samples as f64;
            write_slots(
                &mut pixel.transport,
                samples,
                &cube.settings,
                &mut pixel.cut,
                slots,
            );
        }
    }
}

/// The footprint half-width of unit directions whose weighted sum is `resultant` and whose
/// weights sum to `total`: with R = |resultant|/total, their mean squared chord distance from
/// the mean direction is 2(1 − R) (≈ the squared angle), times [`FOOTPRINT_PER_RMS`]. Below
/// 1 − R = 1e-12 (a spread of 1.4e-6 rad, far below any map's texel) it is the f64 rounding of
/// the sum itself, and the footprint is 0: one sample, or all samples along one direction.
fn footprint(resultant: DVec3, total: f64) -> f32 {
    if total <= 0.0 {
        return 0.0;
    }
    let shortfall = 1.0 - resultant.length() / total;
    if shortfall < 1e-12 {
        return 0.0;
    }
    ((2.0 * shortfall).sqrt() * FOOTPRINT_PER_RMS) as f32
}

/// The tiles gathered into the term images and, with an environment, the background.
fn assemble(
    tiles: &[Tile],
    layout: &PixelLayout,
    scene: &Scene,
) -> (Array4<f32>, Option<Background>) {
    let (k, width, height) = (
        layout.k,
        scene.render.width as usize,
        scene.render.height as usize,
    );
    let mut data = Array4::from_shape_vec(
        (k, height, width, 3),
        buffer::zeroed(k * height * width * 3),
    )
    .expect("k × height × width × 3 values");
    let mut directions = Array3::<f32>::zeros((height, width, 3));
    let mut throughput = Array3::<f32>::zeros((height, width, 3));
    let mut footprint = Array3::<f32>::zeros((height, width, 3));
    for tile in tiles {
        for (x, y, pixel) in tile.pixels(layout.floats) {
            for (term, rgb) in pixel[..k * 3].chunks_exact(3).enumerate() {
                for c in 0..3 {
                    data[[term, y, x, c]] = rgb[c];
                }
            }
            if layout.background {
                for c in 0..3 {
                    directions[[y, x, c]] = pixel[k * 3 + c];
                    throughput[[y, x, c]] = pixel[k * 3 + 3 + c];
                    footprint[[y, x, c]] = pixel[k * 3 + 6];
                }
            }
        }
    }
    let background = layout.background.then_some(Background {
        directions,
        throughput,
        footprint: Some(footprint),
    });
    (data, background)
}

/// An error naming the first term and pixel that is not finite.
fn check_finite(data: &Array4<f32>, scene: &Scene, plan: &Plan) -> Result<()> {
    if let Some(((k, y, x, _), v)) = data.indexed_iter().find(|(_, v)| !v.is_finite()) {
        return Err(Error::Invalid(format!(
            "{}: term `{}` is not finite at pixel ({x}, {y}) ({v}): a value beyond f32's 3.4e38 (a point light almost on a surface?)",
            scene.name, plan.terms[k].layer
        )));
    }
    Ok(())
}

/// An error naming the first pixel whose wavelet transport is not finite.
fn check_finite_transport(w: &WaveletTransport, scene: &Scene) -> Result<()> {
    let Some(k) = w
        .entries
        .iter()
        .position(|e| e[..3].iter().any(|c| !c.is_finite()))
    else {
        return Ok(());
    };
    let p = w.rows.partition_point(|&r| r <= k as u64) - 1;
    let width = scene.render.width as usize;
    Err(Error::Invalid(format!(
        "{}: the wavelet transport is not finite at pixel ({}, {}): a value beyond f32's 3.4e38",
        scene.name,
        p % width,
        p / width
    )))
}

/// `d` made unit in f64, for the footprint's resultant: an f32 direction is unit only to about
/// 6e-8, which alone would read as a spread of 3e-4 rad. A camera ray's or a mirror's
/// direction is unit in f32, so |d|² = 1 + ε with |ε| ≤ [`NEAR_UNIT`], and 1/|d| is the
/// series 1 − ε/2 + 3ε²/8 cut after its ε² term: the first term left out, 5ε³/16 < 4e-19, is
/// under a hundredth of f64's half-ulp, so this is 1/|d| to the series' own roundings, within
/// a few ulp of `normalize_or_zero` (tested), without its square root and division, which
/// took 3–7% of an environment map's render (`docs/performance.md`). Any other `d` takes
/// `normalize_or_zero`.
#[inline]
fn unit_f64(d: Vec3) -> DVec3 {
    let d = d.as_dvec3();
    // Exact: |d|² lies in [1/2, 2] (Sterbenz).
    let e = d.length_squared() - 1.0;
    if e.abs() <= NEAR_UNIT {
        d * (1.0 + e * (-0.5 + e * 0.375))
    } else {
        d.normalize_or_zero()
    }
}

/// How far from 1 the squared length of a direction [`unit_f64`] takes as unit may be: three
/// times the worst of 400,000 directions made unit in f32 by glam's `normalize` (3.3e-7, about
/// three f32 ulps of 1; tested).
const NEAR_UNIT: f64 = 1e-6;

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

impl Tile {
    /// Each pixel's `floats_per_pixel` values with its image coordinates (x, y).
    pub fn pixels(&self, floats_per_pixel: usize) -> impl Iterator<Item = (usize, usize, &[f32])> {
        self.values
            .chunks_exact(floats_per_pixel)
            .enumerate()
            .map(move |(i, values)| {
                let x = (self.x0 + i as u32 % self.width) as usize;
                let y = (self.y0 + i as u32 / self.width) as usize;
                (x, y, values)
            })
    }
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
    render_share(
        scene,
        floats_per_pixel,
        progress,
        (Shard::WHOLE, None),
        pixel,
    )
    .expect("no checkpoints, no errors")
    .0
}

/// Runs `pixel(x, y, out)` for every pixel of the tiles of `shard`, in parallel over tiles;
/// with `checkpoints`, a tile finished by an earlier run is read back instead, and every tile
/// rendered is written there as soon as it is done.
fn render_share<F>(
    scene: &Scene,
    floats_per_pixel: usize,
    progress: &dyn Progress,
    (shard, checkpoints): (Shard, Option<&Checkpoints>),
    pixel: F,
) -> Result<(Vec<Tile>, RenderReport)>
where
    F: Fn(u32, u32, &mut [f32]) + Sync,
{
    let (width, height) = (scene.render.width, scene.render.height);
    let origins: Vec<(u32, u32)> = (0..height.div_ceil(TILE))
        .flat_map(|ty| (0..width.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .enumerate()
        .filter(|(t, _)| shard.owns(*t))
        .map(|(_, origin)| origin)
        .collect();
    let pixels: u64 = origins
        .iter()
        .map(|&(x0, y0)| (TILE.min(width - x0) * TILE.min(height - y0)) as u64)
        .sum();
    progress.start(pixels);
    let resumed = std::sync::atomic::AtomicUsize::new(0);
    let tiles = origins
        .into_par_iter()
        .map(|(x0, y0)| {
            let (tw, th) = (TILE.min(width - x0), TILE.min(height - y0));
            if let Some(tile) = checkpoints
                .map(|c| c.load(x0, y0, tw, th))
                .transpose()?
                .flatten()
            {
                resumed.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                progress.advance((tw * th) as u64);
                return Ok(tile);
            }
            let mut values = vec![0.0f32; (tw * th) as usize * floats_per_pixel];
            for (i, out) in values.chunks_exact_mut(floats_per_pixel).enumerate() {
                pixel(x0 + i as u32 % tw, y0 + i as u32 / tw, out);
            }
            let tile = Tile {
                x0,
                y0,
                width: tw,
                values,
            };
            if let Some(c) = checkpoints {
                c.save(&tile)?;
            }
            progress.advance((tw * th) as u64);
            Ok(tile)
        })
        .collect::<Result<Vec<Tile>>>()?;
    let report = RenderReport {
        tiles: tiles.len(),
        resumed: resumed.into_inner(),
        geometry: Duration::ZERO,
    };
    Ok((tiles, report))
}

/// Calls `shade(id, (origin, direction, part))` for each of the pixel's `spp` camera rays and,
/// with n > 1 view rays per sample (`[render] view_rays`), for the n view rays after each, at
/// weight 1/n (exact: n is a power of two); the camera ray then leaves what it sees directly
/// to them ([`PathPart`]). A ray that met nothing is shaded only with `misses` and where its
/// part reports its escape ([`PathPart::sees_directly`]): that escape is all its path reports.
#[inline]
pub(super) fn for_each_sample(
    context: &ShadeContext,
    (x, y, misses): (u32, u32, bool),
    mut shade: impl FnMut(SampleId, CameraRay),
) {
    let settings = &context.scene.render;
    let camera = &context.scene.camera;
    let pixel = y * settings.width + x;
    let view_rays = context.view_rays;
    let view = (view_rays > 1).then(|| PathPart::View {
        weight: 1.0 / view_rays as f32,
    });
    let part = if view.is_some() {
        PathPart::Shaded
    } else {
        PathPart::All
    };
    // Directions are made LANES at a time (in vector lanes), the camera rays' and the view
    // rays' each from their own sequence; past the last ray a batch's extra ones are not used.
    let image = BatchPixel {
        x,
        y,
        width: settings.width,
        height: settings.height,
    };
    let directions = |sequence: &PixelSequence, first: u32| {
        camera_rays::directions::<LANES>(camera, sequence, first, image)
    };
    let sequence = PixelSequence::new(settings.sampler, settings.seed, pixel);
    let view_sequence = PixelSequence::view(settings.sampler, settings.seed, pixel);
    let (mut view_batch, mut view_hits) = ([Vec3::ZERO; LANES], [None; LANES]);
    let view_total = settings.spp * view_rays;
    let origin = camera.position;
    let camera_ray = |direction, part, first| CameraRay {
        origin,
        direction,
        part,
        first,
    };
    for first in (0..settings.spp).step_by(LANES) {
        // A batch's camera rays are traced together (as many as there are samples left).
        let batch = directions(&sequence, first);
        let used = (settings.spp - first) as usize;
        let hits = context.geometry.first_primitives(origin, &batch, used);
        for ((index, direction), hit) in (first..settings.spp).zip(batch).zip(hits) {
            let id = SampleId { pixel, index };
            if hit.is_some() || (misses && part.sees_directly()) {
                shade(id, camera_ray(direction, part, Some(hit)));
            }
            let Some(view) = view else {
                continue;
            };
            // Ray j of sample s is ray s·n + j of the view sequence: the rays 0, 1, 2, … in
            // order, so a batch starts at every multiple of LANES.
            for ray in index * view_rays..(index + 1) * view_rays {
                let lane = ray as usize % LANES;
                if lane == 0 {
                    view_batch = directions(&view_sequence, ray);
                    let used = (view_total - ray) as usize;
                    view_hits = context.geometry.first_primitives(origin, &view_batch, used);
                }
                if view_hits[lane].is_some() || (misses && view.sees_directly()) {
                    shade(
                        id,
                        camera_ray(view_batch[lane], view, Some(view_hits[lane])),
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::NoProgress;

    /// Directions unit in f32 as the renderer makes them (`normalize` of random vectors over
    /// many magnitudes, and reflections of them): their squared length is within a third of
    /// [`NEAR_UNIT`] of 1, and [`unit_f64`] makes them unit as `normalize_or_zero` does, to
    /// 6u·|x| in each component x (u = 2⁻⁵³, the unit roundoff: each side is three roundings
    /// from d/|d|, a square root, a reciprocal and a product or the series' last two steps and
    /// the product, so each is within 3u·|x| of it to first order) and to 4e-16 in length (the
    /// same roundings in the sum of squares). Other vectors take `normalize_or_zero` itself,
    /// bit for bit.
    #[test]
    fn a_near_unit_direction_is_made_unit_in_f64() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        let (mut worst_e, mut worst_u) = (0.0f64, 0.0f64);
        for i in 0..200_000 {
            let scale = [1e-3, 1.0, 7.0, 1e4][i % 4];
            let v = Vec3::new(next(), next(), next()) * scale;
            let n = Vec3::new(next(), next(), next()).normalize_or_zero();
            let Some(d) = v.try_normalize() else { continue };
            // A mirror's direction, as `path.rs` reflects it.
            let r = (d - 2.0 * d.dot(n) * n).normalize_or_zero();
            for d in [d, r] {
                let e = d.as_dvec3().length_squared() - 1.0;
                worst_e = worst_e.max(e.abs());
                let (fast, exact) = (unit_f64(d), d.as_dvec3().normalize_or_zero());
                assert!(
                    (fast.length() - 1.0).abs() <= 4e-16,
                    "{d}: |{fast}| = {}",
                    fast.length()
                );
                for c in 0..3 {
                    let u = (fast[c] - exact[c]).abs() / (exact[c].abs() * f64::EPSILON / 2.0);
                    worst_u = worst_u.max(if exact[c] == 0.0 { 0.0 } else { u });
                    assert!(
                        exact[c] == fast[c] || u <= 6.0,
                        "{d}: {fast} against {exact}"
                    );
                }
            }
        }
        assert!(
            worst_e <= NEAR_UNIT / 3.0,
            "an f32 unit direction is {worst_e} from unit"
        );
        assert!(
            worst_u > 0.0,
            "the series never differed: nothing was compared"
        );
        for d in [
            Vec3::ZERO,
            Vec3::X * 2.0,
            Vec3::new(0.6, 0.8, 0.01),
            Vec3::splat(1e-20),
        ] {
            assert_eq!(unit_f64(d), d.as_dvec3().normalize_or_zero(), "{d}");
        }
    }

    /// The SH transfer's sequence a pixel keeps for its first vertices draws what the shading
    /// context draws for them, sample by sample, with either sampler.
    #[test]
    fn a_pixels_sh_sequence_is_the_streams_at_its_first_vertices() {
        for sampler in ["sobol", "random"] {
            let text = format!(
                "[render]\nwidth = 8\nheight = 4\nspp = 4\nsampler = \"{sampler}\"\nseed = 7\n\
                 [camera]\nposition = [0.0, 0.0, 4.0]\nlook_at = [0.0, 0.0, 0.0]\n\
                 [[material]]\nname = \"m\"\ntype = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]\n\
                 [[shape]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n\
                 [environment]\ntype = \"sky\"\nsun_direction = [0.6, 0.5, 0.4]\n"
            );
            let scene = Scene::from_toml(&text, "sh.toml", ".").unwrap();
            let plan = Plan::new(&scene);
            let geometry = SceneGeometry::with_emitters(&scene.shapes, &scene.emitters());
            let renderer = TermRenderer::new(&scene, &plan, &geometry, PixelLayout::new(&plan));
            for pixel in [0, 5, 31] {
                let sequence = renderer.sh_sequence(pixel).expect("an SH environment");
                for index in 0..64 {
                    let drawn = renderer.context.sample(pixel, index, Stream::ShTransfer, 0);
                    assert_eq!(
                        sequence.point(index),
                        drawn,
                        "{sampler}, pixel {pixel}, {index}"
                    );
                }
            }
            // The render itself runs on it.
            assert!(render_basis(&scene, &plan, &NoProgress).is_ok());
        }
    }
}
