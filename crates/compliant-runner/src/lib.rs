//! `compliant`: learn compliant skills from demonstrations and reproduce them with online
//! adaptation of impedance and force.
//!
//! This crate is a library (`compliant_runner`) and a thin binary, so that a user's own
//! binary can link extra plugin crates (its own adaptation law, say) and reuse the whole
//! command line: `fn main() { compliant_runner::main() }` (see `examples/custom-law` and
//! `docs/extending.md`). The root `tests/` package uses the library too.
//!
//! Subcommands live in `cmd/`, one module each; [`main`] only dispatches. How a run flows
//! through the other modules: [`experiment`]'s module docs. Every error is printed as one
//! paragraph (never a backtrace) and exits with the documented code of its kind ([`exit`]: 2
//! usage or config, 3 input data, 4 a trial failed or safe-stopped, 130 interrupted, 1 an
//! output could not be written).

#![warn(missing_docs)]

pub mod cluster;
mod cmd;
pub mod config;
pub mod demo;
/// `compliant model` as library functions: load a model the way the CLI does
/// ([`model::load_model`], [`model::resolve_frame`]) and its JSON ([`model::summary_json`],
/// [`model::state_json`]). The Python bindings use these, so both give the same numbers and
/// errors.
pub mod model {
    pub use crate::cmd::model::{load_model, resolve_frame, state_json, summary_json};
}
pub mod document;
pub mod exit;
pub mod experiment;
pub mod hash;
pub mod interrupt;
pub mod learn;
pub mod metrics;
pub mod outputs;
pub mod plots;
mod registry;
pub mod replay;
pub mod resume;
pub mod rig;
pub mod scales;
pub mod shards;
pub mod signal;
pub mod skill;
pub mod sweep;
#[cfg(test)]
mod tests;
pub mod trial;

use clap::{Parser, Subcommand};

/// Learn compliant manipulation skills from demonstrations and reproduce them while adapting
/// stiffness, damping and feedforward force online.
#[derive(Debug, Parser)]
#[command(name = "compliant", version, about, long_about = None)]
struct Cli {
    /// More log output on stderr: -v info (phases, conditions, files), -vv debug, -vvv trace.
    /// `RUST_LOG` (e.g. `RUST_LOG=compliant_runner=debug`) overrides both flags.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    /// Errors only: no warnings, no progress bar, no result table (`run`).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Fit motion (DMP) and desired force to a demonstration file and write the skill.
    Fit(cmd::fit::Args),
    /// Print a robot model's summary and its dynamics at a state.
    Model(cmd::model::Args),
    /// Run an experiment from a TOML config.
    Run(cmd::run::Args),
    /// Validate an experiment config without running it.
    Check(cmd::check::Args),
    /// Merge the results of sharded runs.
    Merge(cmd::merge::Args),
    /// Write the files that run a sweep's shards on SLURM or Kubernetes, and merge them.
    Sweep(cmd::sweep::Args),
    /// Manage the parametric skill database.
    Skills(cmd::skills::Args),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell) on stdout, e.g.
    /// `compliant completions bash > ~/.local/share/bash-completion/completions/compliant`.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// Install the stderr logger: level `warn` by default, `error` with `-q`, `info`/`debug`/`trace`
/// with `-v`/`-vv`/`-vvv`; a set `RUST_LOG` wins (its filter syntax: `info`,
/// `compliant_runner=debug`, ...).
fn init_logging(verbose: u8, quiet: bool) {
    let level = match (quiet, verbose) {
        (true, _) => "error",
        (false, 0) => "warn",
        (false, 1) => "info",
        (false, 2) => "debug",
        _ => "trace",
    };
    let filter = std::env::var("RUST_LOG")
        .ok()
        .filter(|v| !v.trim().is_empty())
        .and_then(|v| tracing_subscriber::EnvFilter::try_new(v).ok())
        .unwrap_or_else(|| tracing_subscriber::EnvFilter::new(level));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_target(false)
        .without_time()
        .try_init();
}

/// Parse the command line, run the subcommand, and on an error print it as one paragraph on
/// stderr and exit with its code ([`exit::code_of`]).
pub fn main() {
    let cli = Cli::parse();
    init_logging(cli.verbose, cli.quiet);
    let result = match cli.command {
        Command::Fit(a) => cmd::fit::run(a),
        Command::Model(a) => cmd::model::run(a),
        Command::Run(a) => cmd::run::run(a, cli.quiet),
        Command::Check(a) => cmd::check::run(a),
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut cmd = Cli::command();
            clap_complete::generate(shell, &mut cmd, "compliant", &mut std::io::stdout());
            Ok(())
        }
        Command::Merge(a) => cmd::merge::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Skills(a) => cmd::skills::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(exit::code_of(&e).code());
    }
}
