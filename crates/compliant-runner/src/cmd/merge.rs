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
    /// Also gather the shards' skills and trials into this skill database (each shard's
    /// database is named in its `timing.json`; a trial already stored is not stored again).
    #[arg(long)]
    pub db: Option<PathBuf>,
}

/// Run `compliant merge`.
///
/// # Errors
/// Shards of different configs, overlapping trials, I/O errors; missing or incomplete shards,
/// each named, with exit code 4.
pub fn run(args: Args) -> anyhow::Result<()> {
    let s = crate::sweep::merge(
        &args.shards,
        &MergeOptions {
            out: args.out.clone(),
            force: args.force,
            partial: args.partial,
            db: args.db.clone(),
        },
    )?;
    print!("{}", s.markdown());
    println!("\n{} trials merged into {}", s.trials.len(), args.out.display());
    if let Some(db) = &args.db {
        println!("skills and trials gathered into {}", db.display());
    }
    Ok(())
}
