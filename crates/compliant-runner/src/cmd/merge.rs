//! `compliant merge`: join the run directories of `compliant run --shard I/N`.

use std::path::PathBuf;

use crate::sweep::MergeOptions;

/// Arguments of `compliant merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Run directories of the shards.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Merged run directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing merged run directory.
    #[arg(long)]
    pub force: bool,
    /// Merge even if some trials are missing.
    #[arg(long)]
    pub partial: bool,
}

/// Run `compliant merge`.
///
/// # Errors
/// Shards of different configs, overlapping or missing trials, I/O errors.
pub fn run(args: Args) -> anyhow::Result<()> {
    let s = crate::sweep::merge(
        &args.shards,
        &MergeOptions { out: args.out.clone(), force: args.force, partial: args.partial },
    )?;
    print!("{}", s.markdown());
    println!("\n{} trials merged into {}", s.trials.len(), args.out.display());
    Ok(())
}
