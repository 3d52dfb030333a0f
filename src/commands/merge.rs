//! `relight merge`: the shards of a sharded render (`render --shard`) joined into one basis,
//! read one at a time (`relight::basis::Merger`).

use super::{basis_summary, precision};
use anyhow::Result;
use clap::Args;
use relight::basis::{Layout, Merger};
use relight::BasisSet;
use std::path::PathBuf;

/// `relight merge`.
#[derive(Args)]
pub struct MergeArgs {
    /// The parts, one per shard, in any order.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    #[arg(short, long)]
    pub output: PathBuf,
    /// Store the merged basis as half floats (f16).
    #[arg(long)]
    pub f16: bool,
    /// single or multipart, as for `render`.
    #[arg(long, value_enum, default_value_t = Layout::Single)]
    pub layout: Layout,
}

pub fn run(args: &MergeArgs) -> Result<()> {
    relight::basis::check_basis_path(&args.output)?;
    let mut merger: Option<Merger> = None;
    for path in &args.parts {
        let name = path.display().to_string();
        let part = BasisSet::load(path)?;
        match &mut merger {
            None => merger = Some(Merger::new(&name, part)?),
            Some(m) => m.add(&name, part)?,
        }
    }
    let basis = merger.expect("clap requires a part").finish()?;
    basis.save_as(&args.output, precision(args.f16), args.layout)?;
    println!(
        "wrote {} ({}) from {} shards",
        args.output.display(),
        basis_summary(&basis),
        args.parts.len()
    );
    Ok(())
}
