//! Render settings for a target error: the trade to pick from (a file written by `relight
//! trade`, or a quick pilot trade measured on the spot), the pick, and its application to a
//! scene. What `relight render --quality` / `--target-error` does, callable from the API.

use super::{pick, read_csv, run, Pick, TradeOptions};
use crate::error::Result;
use crate::scene::{Scene, ShOrder};
use std::path::Path;

/// Checks a target relative RMSE: strictly between 0 and 1.
pub fn check_target_error(e: f64) -> std::result::Result<f64, String> {
    if e > 0.0 && e < 1.0 {
        Ok(e)
    } else {
        Err(format!(
            "must be strictly between 0 and 1 (a relative RMSE), not {e}"
        ))
    }
}

/// The pilot trade measured when no trade file is given: small, few seeds, quick. At lower
/// resolution edges cover more of the image, so its errors err on the high side.
pub fn pilot_options(scene: &Scene) -> TradeOptions {
    TradeOptions {
        seeds: 2,
        reference_spp: 1024,
        max_spp: 256,
        max_order: 10,
        scale: (160.0 / scene.render.width.max(1) as f64).min(1.0),
    }
}

/// Picks spp and SH order for relative RMSE `target` from the trade in `trade_csv`, or from a
/// pilot trade of `scene` ([`pilot_options`]; `status` hears its stages) when there is none.
pub fn choose(
    scene: &Scene,
    target: f64,
    trade_csv: Option<&Path>,
    status: &mut dyn FnMut(&str),
) -> Result<Pick> {
    check_target_error(target).map_err(|m| crate::Error::Invalid(format!("target error {m}")))?;
    let rows = match trade_csv {
        Some(path) => read_csv(path)?,
        None => run(scene, &pilot_options(scene), status)?.rows,
    };
    Ok(pick(&rows, target))
}

impl Pick {
    /// Sets the picked spp (when the trade measured one) and SH order on `scene`.
    pub fn apply(&self, scene: &mut Scene) {
        if self.spp > 0 {
            scene.render.spp = self.spp;
        }
        if let Some(l) = self.sh_order {
            scene.render.sh_order = ShOrder::Fixed(l);
        }
    }
}
