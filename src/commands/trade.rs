//! `relight trade`: measure what each knob buys, write trade.csv, trade.png and trade.md.

use anyhow::Result;
use clap::Args;
use relight::trade::{self, TradeOptions};
use relight::Scene;
use std::path::PathBuf;

/// `relight trade`.
#[derive(Args)]
pub struct TradeArgs {
    pub scene: PathBuf,
    /// The camera of a .gltf/.glb scene, by node name (default: its first).
    #[arg(long)]
    pub camera: Option<String>,
    #[arg(short, long, default_value = "trade")]
    pub output: PathBuf,
    /// Seeds averaged for every stochastic row.
    #[arg(long, default_value_t = 4)]
    pub seeds: u32,
    /// spp of each of the two reference renders (at least 4 × --max-spp).
    #[arg(long, default_value_t = 4096)]
    pub reference_spp: u32,
    /// The largest spp measured (powers of two from 1).
    #[arg(long, default_value_t = 1024)]
    pub max_spp: u32,
    /// The largest SH order measured (scenes with an [environment]).
    #[arg(long, default_value_t = 10)]
    pub max_order: u32,
    /// Resolution scale in (0, 1]: the trade renders many images.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
}

pub fn run(args: &TradeArgs) -> Result<()> {
    let scene = Scene::load_with_camera(&args.scene, args.camera.as_deref())?;
    let output = &args.output;
    let options = &TradeOptions {
        seeds: args.seeds,
        reference_spp: args.reference_spp,
        max_spp: args.max_spp,
        max_order: args.max_order,
        scale: args.scale,
    };
    std::fs::create_dir_all(output)
        .map_err(|e| relight::Error::file(output, format!("cannot create output folder: {e}")))?;
    let start = std::time::Instant::now();
    let measured = trade::run(&scene, options, &mut |stage| eprintln!("trade: {stage}"))?;
    let table = trade::table(&measured);
    let (csv, png, md) = (
        output.join("trade.csv"),
        output.join("trade.png"),
        output.join("trade.md"),
    );
    trade::write_csv(&measured, &csv)?;
    trade::plot(&measured, &png)?;
    relight::io::write_atomic(&md, |w| {
        use std::io::Write;
        w.write_all(table.as_bytes())
            .map_err(|e| relight::Error::file(&md, format!("cannot write: {e}")))
    })?;
    println!("{table}");
    for f in [&csv, &png, &md] {
        println!("wrote {}", f.display());
    }
    println!("trade measured in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
