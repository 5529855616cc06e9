//! `compliant run`: run an experiment config (demonstrate, fit, reproduce every condition and
//! seed with online adaptation, measure, write the run directory).

use std::path::PathBuf;

use crate::exit::{ExitCode, with_code};
use crate::sweep::{RunOptions, parse_shard};

/// Arguments of `compliant run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The experiment config (TOML), e.g. `examples/experiments/catch_ball.toml`.
    pub config: PathBuf,
    /// Run directory (default `runs/<name>`; a shard defaults to `runs/<name>-shard-I-of-N`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing run directory.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Keep the finished trials of the run directory (an interrupted run, or a shard of a
    /// sweep that was stopped) and run only the others; nothing to do when it is complete.
    #[arg(long)]
    pub resume: bool,
    /// Worker threads for the trials (default: one per core).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Run one deterministic slice `I/N` of the trials (trial k when k mod N = I; I from 0),
    /// e.g. `--shard $SLURM_ARRAY_TASK_ID/8`; join the shards with `compliant merge`.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Run only these conditions (comma-separated names).
    #[arg(long, value_delimiter = ',')]
    pub only: Option<Vec<String>>,
    /// Do not draw figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Skill database for the learned skill and the trials (default: `outputs.db` of the
    /// config, else `$COMPLIANT_DB`, else `./compliant.db`).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Do not store the skill and trials in a database.
    #[arg(long)]
    pub no_db: bool,
    /// Override a config value: `KEY=VALUE` with a TOML value (`--set law.q_s=50`, `--set
    /// 'seeds=[0, 1]'`, `--set backend.scene.hover=0.0`), repeatable, applied in order over the
    /// file (and what it extends) as if written at its top level; conditions still override
    /// their own keys. Checked like the file: a wrong key or value names itself. Recorded in the
    /// run directory as `config-set.toml`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// Run `compliant run`.
///
/// # Errors
/// Config errors (file, line, key path), setup and I/O errors; SIGINT/SIGTERM (exit code 130,
/// the finished trials kept, see [`crate::interrupt`]); after a complete run whose outputs are
/// written, an error with exit code 4 when a trial failed or safe-stopped.
pub fn run(args: Args, quiet: bool) -> anyhow::Result<()> {
    crate::interrupt::install()
        .map_err(|e| anyhow::anyhow!("cannot install the SIGINT/SIGTERM handlers: {e}"))?;
    let opts = RunOptions {
        out: args.out,
        force: args.force,
        jobs: args.jobs,
        shard: args.shard,
        only: args.only,
        no_figures: args.no_figures,
        progress: if quiet { Some(false) } else { None },
        sets: args.sets,
        db: args.db,
        no_db: args.no_db,
        resume: args.resume,
    };
    let r = crate::sweep::run(&args.config, &opts)?;
    if args.resume && r.kept == r.summary.trials.len() {
        println!(
            "all {} trials in {} are complete; nothing to run",
            r.summary.trials.len(),
            r.dir.display()
        );
        return Ok(());
    }
    if !quiet {
        print!("{}", r.summary.markdown());
        let kept =
            if r.kept > 0 { format!(" ({} kept from before)", r.kept) } else { String::new() };
        println!(
            "\n{} trials{kept} in {:.2} s; results in {}",
            r.summary.trials.len(),
            r.wall_s,
            r.dir.display()
        );
    }
    let stopped: Vec<String> = r
        .summary
        .trials
        .iter()
        .filter_map(|t| {
            let why = match (&t.error, &t.safe_stop) {
                (Some(e), _) => e.clone(),
                (None, Some(s)) => s.to_string(),
                (None, None) => return None,
            };
            Some(format!("condition `{}` seed {}: {why}", t.condition, t.seed))
        })
        .collect();
    if !stopped.is_empty() {
        return Err(with_code(
            ExitCode::TrialFailed,
            anyhow::anyhow!(
                "{} of {} trials did not finish ({}); the run is complete in {}",
                stopped.len(),
                r.summary.trials.len(),
                stopped.join("; "),
                r.dir.display()
            ),
        ));
    }
    Ok(())
}
