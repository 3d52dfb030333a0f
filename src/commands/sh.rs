//! `relight sh project`: a map's SH coefficients as lighting-file TOML.

use super::checked;
use anyhow::Result;
use clap::{Args, Subcommand};
use relight::sh::Window;
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum ShCommand {
    /// Project a lat-long map (EXR or .hdr) onto SH bands 0..=L; print `[environment] sh = …`.
    Project(ProjectArgs),
}

#[derive(Args)]
pub struct ProjectArgs {
    pub map: PathBuf,
    #[arg(long, value_parser = checked(relight::scene::check_sh_order))]
    pub order: u32,
    /// Ringing window applied to the coefficients.
    #[arg(long, value_enum, default_value_t = Window::None)]
    pub window: Window,
    /// Also write the map reconstructed from the coefficients (the truncation) as EXR.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

pub fn run(command: &ShCommand) -> Result<()> {
    let ShCommand::Project(args) = command;
    let map = relight::environment::load_map(&args.map)?;
    let sh = relight::sh::ShRgb::project(&map, args.order as usize).windowed(args.window);
    let comment = format!(
        "SH order {} of {} ({}×{}), index l² + l + m",
        args.order,
        args.map.display(),
        map.width,
        map.height
    );
    // The map first: a bad output path fails before anything is printed.
    if let Some(out) = &args.output {
        relight::environment::save_map(&sh.reconstruct(map.width, map.height), out)?;
        eprintln!("wrote {} (the map as the truncated series)", out.display());
    }
    print!("{}", relight::scene::sh_lighting_toml(&sh, &comment));
    Ok(())
}
