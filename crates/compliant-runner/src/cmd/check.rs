//! `compliant check`: validate an experiment config without running it.

use std::path::PathBuf;

use anyhow::anyhow;

use crate::experiment::Experiment;

/// Arguments of `compliant check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Experiment configs (TOML) to check.
    #[arg(required = true)]
    pub configs: Vec<PathBuf>,
}

/// Run `compliant check`: parse every file, resolve every condition, build every component
/// (backend, basis, encoders, law, controller, safety layer) and read every demonstration file,
/// without running.
///
/// # Errors
/// The first problem, as `file:line: key.path: message`.
pub fn run(args: Args) -> anyhow::Result<()> {
    for c in &args.configs {
        let exp = Experiment::load(c).map_err(|e| anyhow!(e))?;
        exp.check().map_err(|e| anyhow!(e))?;
        exp.check_inputs()?;
        println!(
            "{}: ok ({} conditions, {} trials)",
            c.display(),
            exp.file.conditions.len(),
            exp.trials.len()
        );
        // The law's scale analysis and the inert-law warning (issue 12).
        print!("{}", crate::scales::law_scales(&exp)?);
    }
    Ok(())
}
