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
    /// Override a config value, `KEY=VALUE` with a TOML value, repeatable (as `run --set`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Print one JSON object per config on stdout (`config`, `conditions`, `trials`,
    /// `warnings`) instead of the text; errors stay on stderr with their exit codes.
    #[arg(long)]
    pub json: bool,
}

/// Run `compliant check`: parse every file, resolve every condition, build every component
/// (backend, basis, encoders, law, controller, safety layer) and read every demonstration file,
/// without running.
///
/// # Errors
/// The first problem, as `file:line: key.path: message`.
pub fn run(args: Args) -> anyhow::Result<()> {
    for c in &args.configs {
        let exp = Experiment::load_with(c, &args.sets).map_err(|e| anyhow!(e))?;
        exp.check().map_err(|e| anyhow!(e))?;
        exp.check_inputs()?;
        // The law's scale analysis and the inert-law warning (issue 12).
        let scales = crate::scales::law_scales(&exp)?;
        // Fit sanity of the skills learned from CSV files (issue 15.4).
        let fit = exp.fit_warnings()?;
        if args.json {
            let warnings: Vec<String> = scales
                .lines()
                .filter_map(|l| l.trim_start().strip_prefix("warning: ").map(str::to_string))
                .chain(fit)
                .collect();
            let doc = serde_json::json!({
                "config": c,
                "ok": true,
                "conditions": exp.file.conditions.iter().map(|c| &c.name).collect::<Vec<_>>(),
                "trials": exp.trials.len(),
                "warnings": warnings,
            });
            println!("{doc}");
            continue;
        }
        println!(
            "{}: ok ({} conditions, {} trials)",
            c.display(),
            exp.file.conditions.len(),
            exp.trials.len()
        );
        print!("{scales}");
        for w in fit {
            println!("  warning: {w}");
        }
    }
    Ok(())
}
