//! The commands that produce images: `apply` (a basis under a lighting), `direct` (one
//! configuration, no basis), `sweep` (a basis under every frame of a sweep).

use super::{checked, precision, Bar};
use anyhow::Result;
use clap::Args;
use relight::scene::ViewRays;
use relight::{io, render_direct, BasisSet, Lighting, Plan, Rig, Scene};
use std::path::{Path, PathBuf};

/// `relight apply`.
#[derive(Args)]
pub struct ApplyArgs {
    pub basis: PathBuf,
    pub lighting: Option<PathBuf>,
    #[arg(short, long)]
    pub output: PathBuf,
    /// Exposure in stops, applied to PNG output only.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true,
          value_parser = checked(relight::io::check_exposure))]
    pub exposure: f32,
}

/// `relight direct`.
#[derive(Args)]
pub struct DirectArgs {
    pub scene: PathBuf,
    pub lighting: Option<PathBuf>,
    #[arg(short, long)]
    pub output: PathBuf,
    /// Override [render] spp.
    #[arg(long, value_parser = checked(relight::scene::check_spp))]
    pub spp: Option<u32>,
    /// Override [render] view_rays.
    #[arg(long, value_parser = checked(relight::scene::check_view_rays))]
    pub view_rays: Option<u32>,
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true,
          value_parser = checked(relight::io::check_exposure))]
    pub exposure: f32,
    /// The camera of a .gltf/.glb scene, by node name (default: its first).
    #[arg(long)]
    pub camera: Option<String>,
}

/// `relight sweep`.
#[derive(Args)]
pub struct SweepArgs {
    pub basis: PathBuf,
    pub sweep: PathBuf,
    #[arg(short, long)]
    pub output: PathBuf,
    /// Relight from half floats (half the bytes per frame).
    #[arg(long)]
    pub f16: bool,
}

pub fn apply(args: &ApplyArgs) -> Result<()> {
    io::OutputFormat::from_path(&args.output)?;
    let basis = BasisSet::load(&args.basis)?;
    let rig = lit_rig(&basis.rig, args.lighting.as_deref())?;
    let image = basis.relight_rig(&rig)?;
    io::save_image(&image, &args.output, args.exposure)?;
    println!("wrote {}", args.output.display());
    Ok(())
}

pub fn direct(args: &DirectArgs) -> Result<()> {
    io::OutputFormat::from_path(&args.output)?;
    let mut scene = Scene::load_with_camera(&args.scene, args.camera.as_deref())?;
    if let Some(spp) = args.spp {
        scene.render.spp = spp;
    }
    if let Some(n) = args.view_rays {
        scene.render.view_rays = ViewRays::Fixed(n);
    }
    let plan = Plan::new(&scene);
    let rig = lit_rig(&scene.rig(), args.lighting.as_deref())?;
    let image = render_direct(&scene, &plan, &rig, &Bar::new("direct"))?;
    io::save_image(&image, &args.output, args.exposure)?;
    println!("wrote {}", args.output.display());
    Ok(())
}

pub fn sweep(args: &SweepArgs) -> Result<()> {
    let file = relight::scene::SweepFile::load(&args.sweep)?;
    let basis = BasisSet::load(&args.basis)?;
    let relighter = relight::Relighter::new(&basis, precision(args.f16))?;
    let dir = &args.output;
    let written =
        relight::relight::write_frames(&relighter, &basis.rig, &file, dir, &Bar::new("sweep"))
            .map_err(|e| anyhow::anyhow!("{}: {e}", args.sweep.display()))?;
    let frames = written.files.len() as f64;
    println!(
        "wrote {frames} frames to {}: {:.1} frames/s with file writing, {:.0} frames/s relighting alone ({:?})",
        dir.display(),
        frames / written.total.as_secs_f64(),
        frames / written.relighting.as_secs_f64(),
        written.precision
    );
    Ok(())
}

fn lit_rig(rig: &Rig, lighting: Option<&Path>) -> Result<Rig> {
    match lighting {
        Some(path) => Ok(Lighting::load(path)?.apply(rig)?),
        None => Ok(rig.clone()),
    }
}
