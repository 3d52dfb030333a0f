//! The speed/accuracy trade: what each knob of a basis render buys.
//!
//! [`run`] renders a high-quality reference of the scene with [`render_direct`] (the full
//! environment map importance-sampled, not its SH projection), twice with independent seeds so
//! that the reference's own noise is measured rather than assumed. Then, one knob at a time,
//! everything else at the scene's values:
//!
//! - **spp** 1, 2, 4 … `max_spp`, for the scene's QMC sampler (Owen-scrambled Sobol) and for
//!   independent random samples, averaged over `seeds` seeds: basis render time against error;
//!   the log-log slope of each is the sampler's convergence rate;
//! - **view rays** 1, 2, 4, 8, 16 per sample at the scene's spp (scenes with an area light):
//!   render time against error, what `[render] view_rays` buys at the emitters' edges;
//! - **SH order** 0 … `max_order` (scenes with an `[environment]` in SH): render time against
//!   the truncation plus noise error;
//! - for an environment in the wavelet basis instead, the **cube size** N = 4, 8, … up to the
//!   scene's (render time against error), and the **wavelet threshold** of the scene's basis
//!   cut again to 0 … 0.3 (`WaveletTransport::cut`: relight time and bytes against error);
//! - **precision** f32 / f16 of the basis at relight time;
//! - **rank** of the low-rank compressed basis ([`Decomposition`]).
//!
//! Each row reports basis render time, relight time, basis bytes and [`ErrorMetrics`] of the
//! relit image against the reference. A `direct` row records the cost of re-rendering one
//! lighting change the ordinary way at the scene's spp, the baseline a relight replaces.

mod choose;
mod measure;
mod metrics;
mod plot;
mod report;
mod select;

pub use choose::{check_target_error, choose, pilot_options};
pub use metrics::{log_log_slope, smooth_mask, ErrorMetrics, RELATIVE_FLOOR};
pub use plot::{plot, PLOT_SIZE};
pub use report::{read_csv, table, write_csv, CSV_HEADER};
pub use select::{pick, Pick, Quality};

use crate::basis::{BasisSet, Decomposition, Precision};
use crate::error::Result;
use crate::image::Image;
use crate::relight::Relighter;
use crate::render::{render_basis, render_direct, NoProgress, Plan};
use crate::scene::{PixelSampler, Scene, ShOrder, ViewRays};
use measure::{mean_image, median_seconds, ranks, scaled, Judge};
use std::time::Instant;

/// What [`run`] measures.
#[derive(Clone, Debug, PartialEq)]
pub struct TradeOptions {
    /// Seeds averaged for every stochastic row.
    pub seeds: u32,
    /// spp of each of the two reference renders.
    pub reference_spp: u32,
    /// The largest spp of the spp knob (a power of two is reached only up to it).
    pub max_spp: u32,
    /// The largest SH order of the order knob.
    pub max_order: u32,
    /// Image scale against the scene's resolution, in (0, 1]: the trade renders many images.
    pub scale: f64,
}

impl Default for TradeOptions {
    fn default() -> Self {
        TradeOptions {
            seeds: 4,
            reference_spp: 4096,
            max_spp: 1024,
            max_order: 10,
            scale: 1.0,
        }
    }
}

/// The knob a row varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knob {
    /// Two reference renders against each other: the noise floor of every other row.
    Reference,
    /// An ordinary render of the scene's lighting at its spp: the cost a relight replaces.
    Direct,
    Spp,
    SppRandom,
    ShOrder,
    Precision,
    Rank,
    CubeSize,
    WaveletThreshold,
    ViewRays,
}

/// Every knob, in report order.
const KNOBS: [Knob; 10] = [
    Knob::Reference,
    Knob::Direct,
    Knob::Spp,
    Knob::SppRandom,
    Knob::ViewRays,
    Knob::ShOrder,
    Knob::Precision,
    Knob::Rank,
    Knob::CubeSize,
    Knob::WaveletThreshold,
];

/// The view rays per sample of the view-rays knob.
const VIEW_RAYS: [u32; 5] = [1, 2, 4, 8, 16];

/// The thresholds the wavelet threshold knob cuts the scene's basis to.
const THRESHOLDS: [f32; 6] = [0.0, 0.003, 0.01, 0.03, 0.1, 0.3];

impl Knob {
    /// The name in `trade.csv` and the table.
    pub fn name(self) -> &'static str {
        match self {
            Knob::Reference => "reference",
            Knob::Direct => "direct",
            Knob::Spp => "spp",
            Knob::SppRandom => "spp_random",
            Knob::ShOrder => "sh_order",
            Knob::Precision => "precision",
            Knob::Rank => "rank",
            Knob::CubeSize => "cube_size",
            Knob::WaveletThreshold => "wavelet_threshold",
            Knob::ViewRays => "view_rays",
        }
    }

    pub fn parse(name: &str) -> Option<Knob> {
        KNOBS.into_iter().find(|k| k.name() == name)
    }
}

/// One measured setting.
#[derive(Clone, Debug, PartialEq)]
pub struct TradeRow {
    pub knob: Knob,
    /// The knob's setting as written (`64`, `f16`, `3`).
    pub value: String,
    /// spp and SH order of the basis the row relights (order `None` without an environment).
    pub spp: u32,
    pub sh_order: Option<u32>,
    /// Seeds whose errors were pooled.
    pub seeds: u32,
    /// Mean basis render time (for `direct` and `reference`, the render itself).
    pub render_seconds: f64,
    /// Median time of one relight (0 where there is none).
    pub relight_seconds: f64,
    /// Bytes of the stored term (or component) images.
    pub basis_bytes: u64,
    /// Against the reference, pooled over seeds.
    pub error: ErrorMetrics,
    /// Relative RMSE on the smooth pixels only (see [`smooth_mask`]).
    pub smooth_relative_rmse: f64,
    /// For precision and rank: relative RMSE against the f32, full-rank relight of the same
    /// basis, which is the error the knob alone adds (noise cancels).
    pub versus_full: Option<f64>,
}

/// A convergence rate: the fitted slope of error against spp.
#[derive(Clone, Debug, PartialEq)]
pub struct Slope {
    pub knob: Knob,
    /// `all` pixels or the `smooth` ones.
    pub pixels: &'static str,
    pub slope: f64,
    /// The spp range fitted: where the error is at least 4× the reference's own, so that the
    /// reference adds at most 3% to it (√(1 + 1/16)).
    pub fitted: (u32, u32),
}

/// The whole measurement.
#[derive(Clone, Debug, PartialEq)]
pub struct Trade {
    pub scene: String,
    pub width: u32,
    pub height: u32,
    pub reference_spp: u32,
    pub seeds: u32,
    /// The relative RMSE of the (two-seed mean) reference itself: half that between the two.
    pub reference_error: f64,
    pub smooth_reference_error: f64,
    pub rows: Vec<TradeRow>,
    pub slopes: Vec<Slope>,
}

/// Seeds of the two references, far from those of the knobs (which are `seed + i`).
const REFERENCE_SEED_OFFSET: u64 = 1 << 20;

/// Relative tolerance of [`smooth_mask`]: a neighbour within 5% is "no edge".
const SMOOTH_TOLERANCE: f64 = 0.05;

/// Measures the trade of `scene`; `status` receives a line per stage.
pub fn run(scene: &Scene, options: &TradeOptions, status: &mut dyn FnMut(&str)) -> Result<Trade> {
    let scene = &scaled(scene, options)?;
    status(&format!(
        "reference: 2 × {} spp at {}×{}",
        options.reference_spp, scene.render.width, scene.render.height
    ));
    let references = References::render(scene, options.reference_spp)?;
    let judge = Judge {
        reference: &references.mean,
        smooth: &references.smooth,
    };
    let mut rows = vec![references.row(options.reference_spp)];
    status(&format!(
        "direct: the scene's lighting at {} spp",
        scene.render.spp
    ));
    rows.push(direct_row(scene, &judge)?);
    for (knob, sampler) in [
        (Knob::Spp, scene.render.sampler),
        (Knob::SppRandom, PixelSampler::Random),
    ] {
        let spps = (0..=16)
            .map(|i| 1u32 << i)
            .take_while(|s| *s <= options.max_spp);
        for spp in spps {
            status(&format!("{}: {spp}", knob.name()));
            let mut s = scene.clone();
            s.render.spp = spp;
            s.render.sampler = sampler;
            rows.push(judge.seeded_row(&s, knob, spp.to_string(), options.seeds)?);
        }
    }
    if scene.has_area_lights() {
        let mut measured = Vec::new();
        for n in VIEW_RAYS {
            let mut s = scene.clone();
            s.render.view_rays = ViewRays::Fixed(n);
            // At a high spp fewer view rays fit a pixel's sequence: each count in use once.
            let used = s.view_rays();
            if measured.contains(&used) {
                continue;
            }
            measured.push(used);
            status(&format!("{}: {used}", Knob::ViewRays.name()));
            rows.push(judge.seeded_row(&s, Knob::ViewRays, used.to_string(), options.seeds)?);
        }
    }
    let wavelet = Plan::new(scene).environment.and_then(|e| e.wavelet);
    if let (Some(w), Some(env)) = (wavelet, &scene.environment) {
        for n in (2..=7).map(|k| 1usize << k).filter(|&n| n <= w.size) {
            status(&format!("cube_size: {n}"));
            let mut s = scene.clone();
            let e = s.environment.as_mut().expect("the scene's environment");
            e.basis = crate::light::BasisChoice::Wavelet;
            e.wavelet = crate::environment::WaveletSettings {
                size: n,
                kept: env.wavelet.kept.min(6 * n * n),
                ..env.wavelet
            };
            rows.push(judge.seeded_row(&s, Knob::CubeSize, n.to_string(), options.seeds)?);
        }
    } else if scene.environment.is_some() {
        for l in 0..=options.max_order {
            status(&format!("sh_order: {l}"));
            let mut s = scene.clone();
            s.render.sh_order = ShOrder::Fixed(l);
            rows.push(judge.seeded_row(&s, Knob::ShOrder, l.to_string(), options.seeds)?);
        }
    }
    status("precision and rank");
    rows.extend(precision_and_rank_rows(scene, &judge)?);
    let reference_error = references.between.relative_rmse / 2.0;
    let smooth_reference_error = references.smooth_between / 2.0;
    let slopes = slopes(&rows, reference_error, smooth_reference_error);
    Ok(Trade {
        scene: scene.name.clone(),
        width: scene.render.width,
        height: scene.render.height,
        reference_spp: options.reference_spp,
        seeds: options.seeds,
        reference_error,
        smooth_reference_error,
        rows,
        slopes,
    })
}

/// The two reference renders, their mean, its smooth pixels and their difference.
struct References {
    mean: Image,
    smooth: Vec<bool>,
    between: ErrorMetrics,
    smooth_between: f64,
    seconds: f64,
}

impl References {
    fn render(scene: &Scene, spp: u32) -> Result<References> {
        let (mut images, mut seconds) = (Vec::new(), 0.0);
        for r in 0..2 {
            let mut s = scene.clone();
            s.render.spp = spp;
            s.render.seed = scene.render.seed + REFERENCE_SEED_OFFSET + r;
            let start = Instant::now();
            images.push(render_direct(&s, &Plan::new(&s), &s.rig(), &NoProgress)?);
            seconds += start.elapsed().as_secs_f64() / 2.0;
        }
        let mean = mean_image(&images[0], &images[1]);
        let smooth = smooth_mask(&mean, SMOOTH_TOLERANCE);
        let between = ErrorMetrics::measure(&images[0], &images[1], None);
        let smooth_between =
            ErrorMetrics::measure(&images[0], &images[1], Some(&smooth)).relative_rmse;
        Ok(References {
            mean,
            smooth,
            between,
            smooth_between,
            seconds,
        })
    }

    /// The `reference` row: the two renders against each other.
    fn row(&self, spp: u32) -> TradeRow {
        TradeRow {
            knob: Knob::Reference,
            value: spp.to_string(),
            spp,
            sh_order: None,
            seeds: 2,
            render_seconds: self.seconds,
            relight_seconds: 0.0,
            basis_bytes: 0,
            error: self.between,
            smooth_relative_rmse: self.smooth_between,
            versus_full: None,
        }
    }
}

/// The SH order the plan of `scene` renders, if it has an environment in SH.
pub(super) fn order_of(scene: &Scene) -> Option<u32> {
    Plan::new(scene)
        .environment
        .filter(|e| e.wavelet.is_none())
        .map(|e| e.order)
}

/// The `direct` row: one ordinary render of the scene's lighting at its spp.
fn direct_row(scene: &Scene, judge: &Judge) -> Result<TradeRow> {
    let start = Instant::now();
    let image = render_direct(scene, &Plan::new(scene), &scene.rig(), &NoProgress)?;
    let render_seconds = start.elapsed().as_secs_f64();
    let (error, smooth_relative_rmse) = judge.measure(&[image]);
    Ok(TradeRow {
        knob: Knob::Direct,
        value: scene.render.spp.to_string(),
        spp: scene.render.spp,
        sh_order: order_of(scene),
        seeds: 1,
        render_seconds,
        relight_seconds: 0.0,
        basis_bytes: 0,
        error,
        smooth_relative_rmse,
        versus_full: None,
    })
}

/// The precision and rank rows, all from one basis at the scene's settings.
fn precision_and_rank_rows(scene: &Scene, judge: &Judge) -> Result<Vec<TradeRow>> {
    let start = Instant::now();
    let basis = render_basis(scene, &Plan::new(scene), &NoProgress)?;
    let render_seconds = start.elapsed().as_secs_f64();
    let rig = scene.rig();
    let new_image = || Image::new(scene.render.width, scene.render.height);
    let mut full = new_image();
    basis.relight_rig_into(&rig, &mut full)?;
    let row = |knob, value: String, relight_seconds, basis_bytes, image: &Image| {
        let (error, smooth_relative_rmse) = judge.measure(std::slice::from_ref(image));
        TradeRow {
            knob,
            value,
            spp: scene.render.spp,
            sh_order: order_of(scene),
            seeds: 1,
            render_seconds,
            relight_seconds,
            basis_bytes,
            error,
            smooth_relative_rmse,
            versus_full: Some(ErrorMetrics::measure(image, &full, None).relative_rmse),
        }
    };
    let mut rows = Vec::new();
    for (precision, name) in [(Precision::F32, "f32"), (Precision::F16, "f16")] {
        let relighter = Relighter::new(&basis, precision)?;
        let mut image = new_image();
        let seconds = median_seconds(|| relighter.relight_rig_into(&rig, &mut image))?;
        let bytes = basis.bytes(precision);
        rows.push(row(Knob::Precision, name.into(), seconds, bytes, &image));
    }
    if let Some(w) = &basis.wavelet {
        for threshold in THRESHOLDS {
            let cut = BasisSet {
                wavelet: Some(w.cut(threshold, w.settings.kept)),
                ..basis.clone()
            };
            let relighter = Relighter::new(&cut, Precision::F32)?;
            let mut image = new_image();
            let seconds = median_seconds(|| relighter.relight_rig_into(&rig, &mut image))?;
            let bytes = cut.bytes(Precision::F32);
            rows.push(row(
                Knob::WaveletThreshold,
                threshold.to_string(),
                seconds,
                bytes,
                &image,
            ));
        }
    }
    if basis.terms.len() > 1 {
        let decomposition = Decomposition::new(&basis)?;
        for r in ranks(basis.terms.len()) {
            let compressed = decomposition.compress(&basis, r)?;
            let mut image = new_image();
            let seconds = median_seconds(|| compressed.relight_rig_into(&rig, &mut image))?;
            let bytes = compressed.bytes(Precision::F32);
            rows.push(row(Knob::Rank, r.to_string(), seconds, bytes, &image));
        }
    }
    Ok(rows)
}

/// The fitted convergence rates of the spp rows, on all and on smooth pixels, over the rows at
/// least 4× above the reference's own error there.
fn slopes(rows: &[TradeRow], reference_error: f64, smooth_reference_error: f64) -> Vec<Slope> {
    let all = |r: &TradeRow| r.error.relative_rmse;
    let smooth = |r: &TradeRow| r.smooth_relative_rmse;
    let mut slopes = Vec::new();
    for knob in [Knob::Spp, Knob::SppRandom] {
        for (pixels, floor, error) in [
            ("all", reference_error, all as fn(&TradeRow) -> f64),
            ("smooth", smooth_reference_error, smooth),
        ] {
            let points: Vec<(u32, f64)> = rows
                .iter()
                .filter(|r| r.knob == knob && error(r) >= 4.0 * floor)
                .map(|r| (r.spp, error(r)))
                .collect();
            let fit: Vec<(f64, f64)> = points.iter().map(|(s, e)| (*s as f64, *e)).collect();
            if let Some(slope) = log_log_slope(&fit) {
                slopes.push(Slope {
                    knob,
                    pixels,
                    slope,
                    fitted: (points[0].0, points[points.len() - 1].0),
                });
            }
        }
    }
    slopes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knob_names_round_trip() {
        for k in KNOBS {
            assert_eq!(Knob::parse(k.name()), Some(k));
        }
        let mut names: Vec<_> = KNOBS.iter().map(|k| k.name()).collect();
        names.dedup();
        assert_eq!(names.len(), KNOBS.len(), "distinct names");
    }
}
