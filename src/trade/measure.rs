//! The measuring helpers of [`run`](super::run): the judge of relit images, option checks,
//! timing.

use super::{ErrorMetrics, Knob, TradeOptions, TradeRow};
use crate::basis::Precision;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::render::{render_basis, NoProgress, Plan};
use crate::scene::{Scene, MAX_SPP};
use std::time::Instant;

/// The reference and its smooth pixels; measures relit images against it.
pub(super) struct Judge<'a> {
    pub reference: &'a Image,
    pub smooth: &'a [bool],
}

impl Judge<'_> {
    /// Pooled metrics of `images` and their pooled smooth-pixel RMSE.
    pub fn measure(&self, images: &[Image]) -> (ErrorMetrics, f64) {
        let all: Vec<ErrorMetrics> = images
            .iter()
            .map(|im| ErrorMetrics::measure(im, self.reference, None))
            .collect();
        let smooth: Vec<ErrorMetrics> = images
            .iter()
            .map(|im| ErrorMetrics::measure(im, self.reference, Some(self.smooth)))
            .collect();
        (
            ErrorMetrics::pooled(&all),
            ErrorMetrics::pooled(&smooth).relative_rmse,
        )
    }

    /// Renders `scene`'s basis with `seeds` seeds, relights each with the scene's lighting and
    /// pools their errors; times are means (render) and the first seed's median (relight).
    pub fn seeded_row(
        &self,
        scene: &Scene,
        knob: Knob,
        value: String,
        seeds: u32,
    ) -> Result<TradeRow> {
        let (mut images, mut render_seconds, mut relight_seconds, mut bytes) =
            (Vec::new(), 0.0, 0.0, 0);
        for i in 0..seeds.max(1) {
            let mut s = scene.clone();
            s.render.seed = scene.render.seed + i as u64;
            let plan = Plan::new(&s);
            let start = Instant::now();
            let basis = render_basis(&s, &plan, &NoProgress)?;
            render_seconds += start.elapsed().as_secs_f64() / seeds.max(1) as f64;
            let rig = s.rig();
            let mut image = Image::new(s.render.width, s.render.height);
            if i == 0 {
                // A relighter keeps the wavelet light vector's buffers between relights.
                let relighter = crate::relight::Relighter::new(&basis, Precision::F32)?;
                relight_seconds = median_seconds(|| relighter.relight_rig_into(&rig, &mut image))?;
                bytes = basis.bytes(Precision::F32);
            } else {
                basis.relight_rig_into(&rig, &mut image)?;
            }
            images.push(image);
        }
        let (error, smooth_rmse) = self.measure(&images);
        Ok(TradeRow {
            knob,
            value,
            spp: scene.render.spp,
            sh_order: super::order_of(scene),
            seeds: seeds.max(1),
            render_seconds,
            relight_seconds,
            basis_bytes: bytes,
            error,
            smooth_relative_rmse: smooth_rmse,
            versus_full: None,
        })
    }
}

/// The scene at `options.scale` of its resolution, after checking the options.
pub(super) fn scaled(scene: &Scene, options: &TradeOptions) -> Result<Scene> {
    let invalid = |what: String| Err(Error::Invalid(format!("trade: {what}")));
    if !(options.scale > 0.0 && options.scale <= 1.0) {
        return invalid(format!("--scale must be in (0, 1], not {}", options.scale));
    }
    if options.seeds == 0 || options.max_spp == 0 || options.reference_spp == 0 {
        return invalid("--seeds, --max-spp and --reference-spp must be at least 1".into());
    }
    if options.reference_spp > MAX_SPP || options.max_spp > MAX_SPP {
        return invalid(format!("spp above the sampler's {MAX_SPP}"));
    }
    if options.reference_spp < 4 * options.max_spp {
        return invalid(format!(
            "--reference-spp {} is below 4 × --max-spp {}: the reference would be as noisy as the rows it judges",
            options.reference_spp, options.max_spp
        ));
    }
    let mut s = scene.clone();
    s.render.width = ((scene.render.width as f64 * options.scale).round() as u32).max(1);
    s.render.height = ((scene.render.height as f64 * options.scale).round() as u32).max(1);
    // The trade holds the basis and, beside it, a handful of images (two references, their
    // mean, the relit and the compared ones): budget for the terms plus 8 images, RGB f32.
    let terms = crate::render::Plan::new(&s).terms.len() as u128;
    let pixels = s.render.width as u128 * s.render.height as u128;
    crate::io::check_budget(
        &s.name,
        &format!(
            "the trade at {}×{} ({terms} terms and 8 images)",
            s.render.width, s.render.height
        ),
        pixels * 12 * (terms + 8),
    )?;
    Ok(s)
}

pub(super) fn mean_image(a: &Image, b: &Image) -> Image {
    let mut out = a.clone();
    for (o, v) in out.as_mut_slice().iter_mut().zip(b.as_slice()) {
        *o = 0.5 * (*o + *v);
    }
    out
}

/// Ranks measured for `k` terms: every rank up to 16, then powers of two, and `k`.
pub(super) fn ranks(k: usize) -> Vec<usize> {
    let mut r: Vec<usize> = (1..=k.min(16)).collect();
    r.extend((5..).map(|i| 1usize << i).take_while(|p| *p < k));
    if !r.contains(&k) {
        r.push(k);
    }
    r
}

/// The median of at least 5 timed runs of `f` (after one untimed warm-up), running for about
/// 0.2 s in all: a relight takes micro- to milliseconds, too short to time once.
pub(super) fn median_seconds(mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    f()?;
    let (mut times, budget) = (Vec::new(), Instant::now());
    while times.len() < 5 || (budget.elapsed().as_secs_f64() < 0.2 && times.len() < 1000) {
        let start = Instant::now();
        f()?;
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_cover_small_and_large_bases() {
        assert_eq!(ranks(4), vec![1, 2, 3, 4]);
        let r = ranks(81);
        assert_eq!(&r[14..], &[15, 16, 32, 64, 81]);
    }
}
