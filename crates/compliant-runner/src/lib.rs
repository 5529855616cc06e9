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
}

/// Parse the command line, run the subcommand, and on an error print it as one paragraph on
/// stderr and exit with its code ([`exit::code_of`]).
pub fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Fit(a) => cmd::fit::run(a),
        Command::Model(a) => cmd::model::run(a),
        Command::Run(a) => cmd::run::run(a),
        Command::Check(a) => cmd::check::run(a),
        Command::Merge(a) => cmd::merge::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Skills(a) => cmd::skills::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(exit::code_of(&e).code());
    }
}
