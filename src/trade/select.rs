//! `render --quality` and `--target-error`: the spp and SH order a measured trade says reach a
//! target relative RMSE.

use super::{log_log_slope, Knob, TradeRow};
use crate::scene::MAX_SPP;

/// A named target error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Quality {
    /// 10% relative RMSE: composition and lighting blocking.
    Draft,
    /// 3%: noise visible only on inspection.
    Preview,
    /// 1%: below what a viewer sees in a still.
    Final,
}

impl Quality {
    pub fn parse(name: &str) -> Option<Quality> {
        match name {
            "draft" => Some(Quality::Draft),
            "preview" => Some(Quality::Preview),
            "final" => Some(Quality::Final),
            _ => None,
        }
    }

    /// The relative RMSE the preset aims for.
    pub fn target_error(self) -> f64 {
        match self {
            Quality::Draft => 0.10,
            Quality::Preview => 0.03,
            Quality::Final => 0.01,
        }
    }
}

/// What [`pick`] chose and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Pick {
    pub spp: u32,
    /// `None` without SH order rows (no environment).
    pub sh_order: Option<u32>,
    /// The error the trade predicts at the pick.
    pub predicted_error: f64,
    pub reason: String,
}

/// Picks the cheapest settings whose measured relative RMSE is at most `target`:
///
/// - SH order: the smallest measured order within the target; if none is, the order of least
///   error (more bands cannot help then: noise or ringing dominates).
/// - spp: the smallest measured (QMC) spp within the target; beyond the measured range, the
///   power of two the fitted slope of the last four points predicts (at most 2¹⁶); if the error
///   has stopped falling, the largest measured spp, and the reason says the target is out of
///   reach.
pub fn pick(rows: &[TradeRow], target: f64) -> Pick {
    let mut reasons = Vec::new();
    let sh_order = pick_order(&measured(rows, Knob::ShOrder), target, &mut reasons);
    let (spp, predicted) = pick_spp(&measured(rows, Knob::Spp), target, &mut reasons);
    Pick {
        spp,
        sh_order,
        predicted_error: predicted,
        reason: reasons.join("; "),
    }
}

/// The (setting, relative RMSE) rows of `knob`, by setting: the SH order for
/// [`Knob::ShOrder`], else the spp.
fn measured(rows: &[TradeRow], knob: Knob) -> Vec<(u32, f64)> {
    let mut v: Vec<(u32, f64)> = rows
        .iter()
        .filter(|r| r.knob == knob)
        .map(|r| {
            let x = if knob == Knob::ShOrder {
                r.value.parse().unwrap_or(0)
            } else {
                r.spp
            };
            (x, r.error.relative_rmse)
        })
        .collect();
    v.sort_by_key(|p| p.0);
    v
}

/// The smallest order within `target`, else the order of least error; `None` without orders.
fn pick_order(orders: &[(u32, f64)], target: f64, reasons: &mut Vec<String>) -> Option<u32> {
    if orders.is_empty() {
        return None;
    }
    Some(match orders.iter().find(|p| p.1 <= target) {
        Some(&(l, e)) => {
            reasons.push(format!(
                "SH order {l}: the lowest measured at most {target} ({e:.3})"
            ));
            l
        }
        None => {
            let &(l, e) = orders
                .iter()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("non-empty");
            reasons.push(format!(
                "SH order {l}: the least error measured ({e:.3}); no order reaches {target}"
            ));
            l
        }
    })
}

/// The smallest measured spp within `target`, else an extrapolation; with the predicted error
/// (NaN and spp 0 without spp rows).
fn pick_spp(spps: &[(u32, f64)], target: f64, reasons: &mut Vec<String>) -> (u32, f64) {
    match (spps.iter().find(|p| p.1 <= target), spps.last()) {
        (Some(&(s, e)), _) => {
            reasons.push(format!(
                "{s} spp: the fewest measured at most {target} ({e:.3})"
            ));
            (s, e)
        }
        (None, None) => {
            reasons.push("no spp rows measured: the scene's spp is kept".into());
            (0, f64::NAN)
        }
        (None, Some(&(last, e_last))) => extrapolate_spp(spps, (last, e_last), target, reasons),
    }
}

/// Beyond the measured range: the power of two (at most [`MAX_SPP`]) the fitted slope of the
/// last four points predicts reaches `target`; the largest measured spp if the error has
/// stopped falling.
fn extrapolate_spp(
    spps: &[(u32, f64)],
    (last, e_last): (u32, f64),
    target: f64,
    reasons: &mut Vec<String>,
) -> (u32, f64) {
    let tail: Vec<(f64, f64)> = spps[spps.len().saturating_sub(4)..]
        .iter()
        .map(|&(s, e)| (s as f64, e))
        .collect();
    match log_log_slope(&tail) {
        Some(slope) if slope < -0.05 => {
            let need = last as f64 * (target / e_last).powf(1.0 / slope);
            let spp = (need.ceil() as u64).next_power_of_two().min(MAX_SPP as u64) as u32;
            let predicted = e_last * (spp as f64 / last as f64).powf(slope);
            reasons.push(format!(
                "{spp} spp: extrapolated from {last} spp ({e_last:.3}) along the measured slope {slope:.2}"
            ));
            (spp, predicted)
        }
        _ => {
            reasons.push(format!(
                "{last} spp: the error stopped falling at {e_last:.3}, above the target {target}"
            ));
            (last, e_last)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trade::ErrorMetrics;

    fn row(knob: Knob, x: u32, error: f64) -> TradeRow {
        TradeRow {
            knob,
            value: x.to_string(),
            spp: if knob == Knob::Spp { x } else { 16 },
            sh_order: None,
            seeds: 1,
            render_seconds: 0.0,
            relight_seconds: 0.0,
            basis_bytes: 0,
            error: ErrorMetrics {
                relative_rmse: error,
                ..Default::default()
            },
            smooth_relative_rmse: error,
            versus_full: None,
        }
    }

    #[test]
    fn picks_the_fewest_samples_within_the_target() {
        let rows: Vec<TradeRow> = (0..6)
            .map(|i| row(Knob::Spp, 1 << i, 0.2 / (1 << i) as f64))
            .collect();
        let p = pick(&rows, 0.03);
        assert_eq!((p.spp, p.sh_order), (8, None), "{}", p.reason);
        // Beyond the range: error = 0.2/spp, so 0.001 needs 200 → 256 spp.
        let p = pick(&rows, 0.001);
        assert_eq!(p.spp, 256, "{}", p.reason);
        // 0.2/256, up to f64 rounding of the fitted slope (exactly −1 here).
        assert!((p.predicted_error - 0.2 / 256.0).abs() < 1e-9);
    }

    #[test]
    fn a_flat_curve_says_the_target_is_out_of_reach() {
        let rows: Vec<TradeRow> = (0..6).map(|i| row(Knob::Spp, 1 << i, 0.05)).collect();
        let p = pick(&rows, 0.01);
        assert_eq!(p.spp, 32);
        assert!(p.reason.contains("stopped falling"), "{}", p.reason);
    }

    #[test]
    fn order_is_the_lowest_within_the_target_or_the_best() {
        let mut rows: Vec<TradeRow> = [0.5, 0.2, 0.05, 0.04, 0.06]
            .iter()
            .enumerate()
            .map(|(l, e)| row(Knob::ShOrder, l as u32, *e))
            .collect();
        rows.push(row(Knob::Spp, 16, 0.01));
        assert_eq!(pick(&rows, 0.1).sh_order, Some(2));
        let p = pick(&rows, 0.01);
        assert_eq!(p.sh_order, Some(3));
        assert!(p.reason.contains("no order reaches"), "{}", p.reason);
    }
}
