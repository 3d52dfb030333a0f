//! `relight trade`: measure what each knob buys, write trade.csv, trade.png and trade.md.

use anyhow::Result;
use relight::trade::{self, TradeOptions};
use relight::Scene;
use std::path::Path;

pub fn run(scene: &Path, output: &Path, options: &TradeOptions) -> Result<()> {
    let scene = Scene::load(scene)?;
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
