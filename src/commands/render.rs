//! `relight render`: the basis of a scene, at settings given, or picked from a measured trade
//! by `--quality` / `--target-error` (`relight::trade::choose`).

use super::{checked, precision, Bar};
use anyhow::Result;
use clap::Args;
use relight::basis::Layout;
use relight::scene::ShOrder;
use relight::{render_basis, Plan, Scene};
use std::path::PathBuf;
use std::time::Instant;

/// `relight render`: clap has checked each value and their combinations.
#[derive(Args)]
pub struct RenderArgs {
    pub scene: PathBuf,
    #[arg(short, long)]
    pub output: PathBuf,
    /// The camera of a .gltf/.glb scene, by node name (default: its first).
    #[arg(long)]
    pub camera: Option<String>,
    /// Override [render] spp.
    #[arg(long, value_parser = checked(relight::scene::check_spp))]
    pub spp: Option<u32>,
    /// Override [render] sh_order (no effect without an [environment]).
    #[arg(long, value_parser = checked(relight::scene::check_sh_order))]
    pub sh_order: Option<u32>,
    /// Store the basis as half floats (f16) instead of f32.
    #[arg(long)]
    pub f16: bool,
    /// Pick spp and SH order for a target error: draft (10%), preview (3%), final (1%)
    /// relative RMSE, from a measured trade (a quick pilot unless --trade is given).
    #[arg(long, value_enum, group = "target", conflicts_with_all = ["spp", "sh_order"])]
    pub quality: Option<relight::trade::Quality>,
    /// Pick spp and SH order for this relative RMSE (0 < e < 1), like --quality.
    #[arg(long, group = "target", conflicts_with_all = ["spp", "sh_order"],
          value_parser = checked(relight::trade::check_target_error))]
    pub target_error: Option<f64>,
    /// A trade.csv written by `relight trade` for --quality / --target-error to pick from.
    #[arg(long, requires = "target")]
    pub trade: Option<PathBuf>,
    /// single: one part, channels <layer>.R/G/B (every compositor); multipart: one part
    /// per layer (reads a subset of terms faster).
    #[arg(long, value_enum, default_value_t = Layout::Single)]
    pub layout: Layout,
}

impl RenderArgs {
    /// The relative RMSE to pick settings for (`--quality` or `--target-error`).
    fn target(&self) -> Option<f64> {
        self.quality.map(|q| q.target_error()).or(self.target_error)
    }
}

pub fn run(args: &RenderArgs) -> Result<()> {
    relight::basis::check_basis_path(&args.output)?;
    let scene = &mut Scene::load_with_camera(&args.scene, args.camera.as_deref())?;
    if let Some(target) = args.target() {
        if args.trade.is_none() {
            eprintln!("measuring a pilot trade (160 pixels wide, 2 seeds); give --trade trade.csv to use a full one");
        }
        let pick = relight::trade::choose(scene, target, args.trade.as_deref(), &mut |_| {})?;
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
    let basis = render_basis(scene, &plan, &Bar::new("render"))?;
    let elapsed = start.elapsed();
    basis.save_as(&args.output, precision(args.f16), args.layout)?;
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
