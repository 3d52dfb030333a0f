//! `relight render`: the basis of a scene, at settings given, or picked from a measured trade
//! by `--quality` / `--target-error` (`relight::trade::choose`).

use super::{basis_summary, checked, precision, Bar};
use anyhow::Result;
use clap::Args;
use relight::basis::Layout;
use relight::render::{render_basis_with, RenderOptions, Shard};
use relight::scene::{ShOrder, ViewRays};
use relight::{Plan, Scene};
use std::path::{Path, PathBuf};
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
    /// Override [render] view_rays: camera rays per sample that see emitters and the
    /// environment directly.
    #[arg(long, value_parser = checked(relight::scene::check_view_rays))]
    pub view_rays: Option<u32>,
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
    /// Render only shard I of N (every N-th tile): `I/N`, or `auto` / `auto/N` for the index
    /// of a Slurm job array or a Kubernetes Indexed Job; `relight merge` joins the parts.
    #[arg(long, value_name = "I/N|auto[/N]")]
    pub shard: Option<String>,
    /// Keep every finished tile in OUTPUT.tiles/ and reuse the tiles found there: a killed
    /// render run again with --resume continues where it stopped, bit for bit.
    #[arg(long)]
    pub resume: bool,
}

impl RenderArgs {
    /// The relative RMSE to pick settings for (`--quality` or `--target-error`).
    fn target(&self) -> Option<f64> {
        self.quality.map(|q| q.target_error()).or(self.target_error)
    }
}

pub fn run(args: &RenderArgs) -> Result<()> {
    relight::basis::check_basis_path(&args.output)?;
    let shard = match &args.shard {
        None => None,
        Some(spec) => Some(
            Shard::resolve(spec, &|name| std::env::var(name).ok())
                .map_err(|e| anyhow::anyhow!("--shard: {e}"))?,
        ),
    };
    if args.shard.is_some() && args.f16 {
        anyhow::bail!("--shard writes f32 parts, so that the merge is exact: give --f16 to `relight merge` instead");
    }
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
    if let Some(n) = args.view_rays {
        scene.render.view_rays = ViewRays::Fixed(n);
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
    let checkpoints = args.resume.then(|| checkpoint_folder(&args.output));
    let options = RenderOptions {
        shard,
        checkpoints: checkpoints.clone(),
    };
    let start = Instant::now();
    let (basis, report) = render_basis_with(scene, &plan, &options, &Bar::new("render"))?;
    let elapsed = start.elapsed();
    basis.save_as(&args.output, precision(args.f16), args.layout)?;
    if let Some(dir) = &checkpoints {
        std::fs::remove_dir_all(dir).map_err(|e| {
            anyhow::anyhow!("{}: cannot remove the checkpoints: {e}", dir.display())
        })?;
    }
    let share = match shard {
        None => String::new(),
        Some(shard) => format!(", shard {shard}: {} tiles", report.tiles),
    };
    let resumed = match report.resumed {
        0 => String::new(),
        n => format!(", {n} tiles resumed from checkpoints"),
    };
    println!(
        "wrote {} ({}{share}{resumed}) in {:.3} s ({:.3} s of it building the BVH)",
        args.output.display(),
        basis_summary(&basis),
        elapsed.as_secs_f64(),
        report.geometry.as_secs_f64()
    );
    Ok(())
}

/// Where `render --resume` keeps the tiles of `output`: `<output>.tiles/` beside it.
fn checkpoint_folder(output: &Path) -> PathBuf {
    let mut name = output.as_os_str().to_owned();
    name.push(".tiles");
    PathBuf::from(name)
}
