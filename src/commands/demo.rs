//! `relight demo`: the built-in scene rendered and relit, with what it wrote and how long it took.

use super::Bar;
use anyhow::Result;
use std::path::Path;
use std::time::Instant;

pub fn run(output: &Path) -> Result<()> {
    let start = Instant::now();
    let report = relight::demo::run(output, &Bar::new("demo"))?;
    println!("terms: {}", report.terms.join(", "));
    for f in &report.files {
        println!("wrote {}", f.display());
    }
    println!(
        "basis render {:.2} s; {} relights {:.2} ms in total; demo {:.2} s",
        report.render_time.as_secs_f64(),
        relight::demo::LIGHTINGS.len(),
        report.relight_time.as_secs_f64() * 1e3,
        start.elapsed().as_secs_f64()
    );
    println!("contact_sheet.png shows the basis images in the order of the terms above.");
    Ok(())
}
