//! `relight render`: the basis of a scene, at settings given, or picked from a measured trade
//! by `--quality` / `--target-error`.

use anyhow::Result;
use relight::basis::Layout;
use relight::scene::{ShOrder, MAX_SH_ORDER};
use relight::trade::{self, Quality, TradeOptions};
use relight::{render_basis, Plan, Precision, Scene};
use std::path::Path;
use std::time::Instant;

/// What `render` was asked for.
pub struct RenderArgs<'a> {
    pub output: &'a Path,
    pub spp: Option<u32>,
    pub sh_order: Option<u32>,
    pub f16: bool,
    pub quality: Option<Quality>,
    pub target_error: Option<f64>,
    pub trade: Option<&'a Path>,
    pub layout: Layout,
}

/// The pilot trade `--quality` runs when no `--trade` file is given: small, few seeds, quick.
/// At lower resolution edges cover more of the image, so its errors err on the high side.
fn pilot_options(scene: &Scene) -> TradeOptions {
    TradeOptions {
        seeds: 2,
        reference_spp: 1024,
        max_spp: 256,
        max_order: 10,
        scale: (160.0 / scene.render.width.max(1) as f64).min(1.0),
    }
}

pub fn run(scene: &mut Scene, args: &RenderArgs, progress: &dyn relight::Progress) -> Result<()> {
    if !args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
    {
        return Err(relight::Error::file(
            args.output,
            "a basis is an OpenEXR file: the output must end in .exr",
        )
        .into());
    }
    if let Some(target) = target(args)? {
        anyhow::ensure!(
            args.spp.is_none() && args.sh_order.is_none(),
            "--quality and --target-error choose spp and SH order: do not give --spp or --sh-order with them"
        );
        let rows = match args.trade {
            Some(path) => trade::read_csv(path)?,
            None => {
                eprintln!("measuring a pilot trade (160 pixels wide, 2 seeds); give --trade trade.csv to use a full one");
                trade::run(scene, &pilot_options(scene), &mut |_| {})?.rows
            }
        };
        let pick = trade::pick(&rows, target);
        if pick.spp > 0 {
            scene.render.spp = pick.spp;
        }
        if let Some(l) = pick.sh_order {
            scene.render.sh_order = ShOrder::Fixed(l);
        }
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
        anyhow::ensure!(
            (1..=relight::scene::MAX_SPP).contains(&spp),
            "--spp must be between 1 and {}",
            relight::scene::MAX_SPP
        );
        scene.render.spp = spp;
    }
    if let Some(l) = args.sh_order {
        anyhow::ensure!(
            l <= MAX_SH_ORDER,
            "--sh-order must be at most {MAX_SH_ORDER}, not {l}"
        );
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
    let precision = if args.f16 {
        Precision::F16
    } else {
        Precision::F32
    };
    basis.save_as(args.output, precision, args.layout)?;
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

/// The target relative RMSE of `--quality` or `--target-error`, if either is given.
fn target(args: &RenderArgs) -> Result<Option<f64>> {
    match (args.quality, args.target_error) {
        (Some(_), Some(_)) => anyhow::bail!("give --quality or --target-error, not both"),
        (Some(q), None) => Ok(Some(q.target_error())),
        (None, Some(e)) => {
            anyhow::ensure!(
                e > 0.0 && e < 1.0,
                "--target-error must be strictly between 0 and 1 (a relative RMSE), not {e}"
            );
            Ok(Some(e))
        }
        (None, None) => {
            anyhow::ensure!(
                args.trade.is_none(),
                "--trade needs --quality or --target-error"
            );
            Ok(None)
        }
    }
}
