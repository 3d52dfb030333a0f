//! `relight compress`: a truncated SVD of a basis, with the error it predicts and measures.

use super::precision;
use anyhow::Result;
use clap::Args;
use relight::basis::{relative_rmse, Decomposition, Layout, Rank};
use relight::BasisSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `relight compress`.
#[derive(Args)]
#[command(group(clap::ArgGroup::new("how").required(true).args(["rank", "max_error"])))]
pub struct CompressArgs {
    pub basis: PathBuf,
    /// Keep exactly this many components (1 ≤ r ≤ the number of terms).
    #[arg(long)]
    pub rank: Option<usize>,
    /// Keep the fewest components whose relative Frobenius truncation error is at most this
    /// (0 < e < 1).
    #[arg(long, allow_negative_numbers = true)]
    pub max_error: Option<f64>,
    #[arg(short, long)]
    pub output: PathBuf,
    /// Store the components as half floats (f16) instead of f32.
    #[arg(long)]
    pub f16: bool,
    /// single: one part, channels <layer>.R/G/B; multipart: one part per layer.
    #[arg(long, value_enum, default_value_t = Layout::Single)]
    pub layout: Layout,
}

pub fn run(args: &CompressArgs) -> Result<()> {
    let (input, output) = (args.basis.as_path(), args.output.as_path());
    let rank = match (args.rank, args.max_error) {
        (Some(r), _) => Rank::Fixed(r),
        (None, e) => Rank::MaxError(e.expect("clap requires --rank or --max-error")),
    };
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
    compressed.save_as(output, precision(args.f16), args.layout)?;
    print_spectrum(&decomposition.singular_values, r);
    let mib = |bytes: u64| bytes as f64 / (1024.0 * 1024.0);
    let file_size = |p: &Path| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    let image_bytes = 4 * basis.data.len() as u64 / k as u64;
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

/// The singular values relative to the first, kept and dropped (long lists elided).
fn print_spectrum(sigma: &[f64], r: usize) {
    let k = sigma.len();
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
}
