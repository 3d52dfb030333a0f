//! `relight compress`: a truncated SVD of a basis, with the error it predicts and measures.

use anyhow::Result;
use relight::basis::Layout;
use relight::{BasisSet, Precision};
use std::path::Path;
use std::time::Instant;

pub fn compress(
    input: &Path,
    rank: Option<usize>,
    max_error: Option<f64>,
    output: &Path,
    f16: bool,
    layout: Layout,
) -> Result<()> {
    use relight::basis::{relative_rmse, Decomposition, Rank};
    if !output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
    {
        return Err(relight::Error::file(
            output,
            "a basis is an OpenEXR file: the output must end in .exr",
        )
        .into());
    }
    let rank = match (rank, max_error) {
        (Some(r), _) => {
            anyhow::ensure!(r >= 1, "--rank must be at least 1");
            Rank::Fixed(r)
        }
        (None, Some(e)) => {
            anyhow::ensure!(
                e > 0.0 && e < 1.0,
                "--max-error must be strictly between 0 and 1 (a relative error), not {e}"
            );
            Rank::MaxError(e)
        }
        (None, None) => anyhow::bail!("give --rank or --max-error"),
    };
    let basis = BasisSet::load(input)?;
    let k = basis.terms.len();
    if let (Rank::Fixed(r), None) = (rank, &basis.mixing) {
        anyhow::ensure!(r <= k, "--rank {r} exceeds the basis' {k} terms");
    }
    let start = Instant::now();
    let decomposition = Decomposition::new(&basis).map_err(|e| relight::Error::file(input, e))?;
    let decomposed = start.elapsed();
    let r = decomposition.rank(rank)?;
    let compressed = decomposition.compress(&basis, r)?;
    let elapsed = start.elapsed();
    let weights = basis.default_weights();
    let (full, low) = (basis.relight(&weights)?, compressed.relight(&weights)?);
    let measured = relative_rmse(low.as_slice(), full.as_slice());
    let precision = if f16 { Precision::F16 } else { Precision::F32 };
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
