//! `relight compress`: a truncated SVD of a basis, with the error it predicts and measures.

use anyhow::Result;
use relight::basis::{relative_rmse, Decomposition, Layout, Rank};
use relight::{BasisSet, Precision};
use std::path::Path;
use std::time::Instant;

pub fn compress(
    input: &Path,
    rank: Rank,
    output: &Path,
    precision: Precision,
    layout: Layout,
) -> Result<()> {
    relight::basis::check_basis_path(output)?;
    let basis = BasisSet::load(input)?;
    let k = basis.terms.len();
    let start = Instant::now();
    let decomposition = Decomposition::new(&basis).map_err(|e| relight::Error::file(input, e))?;
    let decomposed = start.elapsed();
    let option = match rank {
        Rank::Fixed(_) => "--rank",
        Rank::MaxError(_) => "--max-error",
    };
    let r = decomposition
        .rank(rank)
        .map_err(|e| anyhow::anyhow!("{option}: {e}"))?;
    let compressed = decomposition.compress(&basis, r)?;
    let elapsed = start.elapsed();
    let weights = basis.default_weights();
    let (full, low) = (basis.relight(&weights)?, compressed.relight(&weights)?);
    let measured = relative_rmse(low.as_slice(), full.as_slice());
    compressed.save_as(output, precision, layout)?;
    let sigma = &decomposition.singular_values;
    let relative: Vec<String> = sigma
        .iter()
        .map(|s| format!("{:.3e}", s / sigma[0].max(f64::MIN_POSITIVE)))
        .collect();
    let list = |values: &[String]| match values.len() {
        0..=12 => values.join(" "),
        n => format!(
            "{} … {} ({n} values)",
            values[..3].join(" "),
            values[n - 2..].join(" ")
        ),
    };
    let mib = |bytes: u64| bytes as f64 / (1024.0 * 1024.0);
    let file_size = |p: &Path| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    let image_bytes = 4 * basis.data.len() as u64 / k as u64;
    println!("rank {r} of {k} terms");
    println!(
        "singular values / σ₁, kept: {}; dropped: {}",
        list(&relative[..r]),
        if r == k {
            "none".to_string()
        } else {
            list(&relative[r..])
        }
    );
    println!(
        "truncation error (relative Frobenius, from the singular values): {:.3e}",
        decomposition.truncation_error(r)
    );
    println!(
        "default lighting, relative RMSE of the term sum: predicted {:.3e}, measured {:.3e}",
        decomposition.predicted_error(r, &weights),
        measured
    );
    println!(
        "size: {k} → {r} images of {}×{}, {:.2} → {:.2} MiB in memory; file {:.2} → {:.2} MiB",
        basis.meta.width,
        basis.meta.height,
        mib(image_bytes * k as u64),
        mib(image_bytes * r as u64),
        mib(file_size(input)),
        mib(file_size(output))
    );
    println!(
        "wrote {} (decomposition {:.2} s, components {:.2} s)",
        output.display(),
        decomposed.as_secs_f64(),
        (elapsed - decomposed).as_secs_f64()
    );
    Ok(())
}
