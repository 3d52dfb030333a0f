//! `relight render`: the basis of a scene, at settings given, or picked from a measured trade
//! by `--quality` / `--target-error` (`relight::trade::choose`).

use anyhow::Result;
use relight::basis::Layout;
use relight::scene::ShOrder;
use relight::{render_basis, Plan, Precision, Scene};
use std::path::Path;
use std::time::Instant;

/// What `render` was asked for (clap has checked each value and their combinations).
pub struct RenderArgs<'a> {
    pub output: &'a Path,
    pub spp: Option<u32>,
    pub sh_order: Option<u32>,
    pub precision: Precision,
    /// The relative RMSE to pick settings for (`--quality` or `--target-error`).
    pub target: Option<f64>,
    pub trade: Option<&'a Path>,
    pub layout: Layout,
}

pub fn run(scene: &mut Scene, args: &RenderArgs, progress: &dyn relight::Progress) -> Result<()> {
    relight::basis::check_basis_path(args.output)?;
    if let Some(target) = args.target {
        if args.trade.is_none() {
            eprintln!("measuring a pilot trade (160 pixels wide, 2 seeds); give --trade trade.csv to use a full one");
        }
        let pick = relight::trade::choose(scene, target, args.trade, &mut |_| {})?;
        pick.apply(scene);
        println!(
            "picked {} spp{} for a relative RMSE of {target} (predicted {:.3}): {}",
            scene.render.spp,
            pick.sh_order
                .map_or(String::new(), |l| format!(", SH order {l}")),
            pick.predicted_error,
            pick.reason
        );
    }
    if let Some(spp) = args.spp {
        scene.render.spp = spp;
    }
    if let Some(l) = args.sh_order {
        if scene.environment.is_none() {
            eprintln!(
                "note: {} has no [environment]: --sh-order has no effect",
                scene.name
            );
        }
        scene.render.sh_order = ShOrder::Fixed(l);
    }
    let plan = Plan::new(scene);
    let start = Instant::now();
    let basis = render_basis(scene, &plan, progress)?;
    let elapsed = start.elapsed();
    basis.save_as(args.output, args.precision, args.layout)?;
    println!(
        "wrote {} ({} terms, {}×{}, {} spp) in {:.2} s",
        args.output.display(),
        basis.terms.len(),
        basis.meta.width,
        basis.meta.height,
        basis.meta.spp,
        elapsed.as_secs_f64()
    );
    Ok(())
}
