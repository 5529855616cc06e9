//! A loaded experiment: every condition of a config file resolved, and the trial list.
//!
//! # Design
//! The runner's modules, in the order a run uses them (each imports only those before it):
//! - [`crate::config`] and [`crate::document`]: the TOML layers, conditions and sweeps;
//! - this module: [`Experiment::load`] resolves every condition and lists the trials
//!   (conditions x seeds, in config order; a trial's index is its place in that list, which is
//!   what `--shard` slices);
//! - [`crate::demo`]: the demonstration sources (tutor, CSV files, hold, a stored skill) and the
//!   mean demonstration;
//! - [`crate::skill`]: phase 1 (fitting) and the skill record, shared with `compliant fit`;
//! - [`crate::learn`]: the demonstration phase of a condition (demonstrate, fit), run once per
//!   distinct (demo, skill, base backend) and shared by the trials that use it;
//! - [`crate::rig`]: the one function that builds a trial's components (backend, basis,
//!   encoders, law, controller, control loop); `compliant check` ([`Experiment::check`]) and
//!   every trial use it;
//! - [`crate::trial`]: one trial's reproductions; [`crate::metrics`]: what is measured;
//! - [`crate::sweep`]: trials in parallel, shards, outputs, the skill database; `merge`.
//!
//! A trial builds fresh components from its resolved config and its seed, so trials are
//! independent and can run in any order or on any machine with the same result.

use std::path::{Path, PathBuf};

use anyhow::anyhow;
use compliant_core::ControlSpace;
use compliant_robot::RobotBackendConfig;

use crate::config::{ConditionSpec, DemoConfig, ExperimentConfig, ExperimentFile, TutorPath};
use crate::document::ConfigError;

/// One trial: a condition and a seed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrialSpec {
    /// Index in the full trial list.
    pub index: usize,
    /// Condition index.
    pub condition: usize,
    /// Seed.
    pub seed: u64,
}

/// A loaded experiment: the file, every condition resolved, the trial list.
#[derive(Debug)]
pub struct Experiment {
    /// The file.
    pub file: ExperimentFile,
    /// Resolved config of each condition.
    pub configs: Vec<ExperimentConfig>,
    /// The backend of the base scene, where the demonstrations are made
    /// ([`ExperimentFile::base_backend`]).
    pub base_backend: Box<dyn RobotBackendConfig>,
    /// Conditions x seeds.
    pub trials: Vec<TrialSpec>,
}

impl Experiment {
    /// Load a config file and resolve every condition.
    ///
    /// # Errors
    /// [`ConfigError`] with file, line and key path.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        Self::load_with(path, &[])
    }

    /// Load a config file with command-line overrides (`--set KEY=VALUE`, see
    /// [`ExperimentFile::load_with`]) and resolve every condition.
    ///
    /// # Errors
    /// [`ConfigError`] with file (or `--set` argument), line and key path.
    pub fn load_with(path: &Path, sets: &[String]) -> Result<Self, ConfigError> {
        let file = ExperimentFile::load_with(path, sets)?;
        let mut configs = Vec::new();
        let mut trials = Vec::new();
        for i in 0..file.conditions.len() {
            let c = file.resolve(i)?;
            validate_top(&file, i, &c)?;
            for &seed in &c.seeds {
                trials.push(TrialSpec { index: trials.len(), condition: i, seed });
            }
            configs.push(c);
        }
        let base_backend = file.base_backend()?;
        Ok(Self { file, configs, base_backend, trials })
    }

    /// The experiment's name.
    pub fn name(&self) -> &str {
        &self.configs[0].name
    }

    /// Condition `i`.
    pub fn condition(&self, i: usize) -> &ConditionSpec {
        &self.file.conditions[i]
    }
}

fn validate_top(file: &ExperimentFile, i: usize, c: &ExperimentConfig) -> Result<(), ConfigError> {
    use crate::document::KeyPath;
    let bad = |k: &str, m: &str| Err(file.locate(i, &KeyPath::parse(k), m));
    if !(c.dt.is_finite() && c.dt > 0.0) {
        return bad("dt", &format!("must be a positive number of seconds, got {}", c.dt));
    }
    if !(c.duration.is_finite() && c.duration > 0.0) {
        return bad(
            "duration",
            &format!("must be a positive number of seconds, got {}", c.duration),
        );
    }
    if c.duration / c.dt > 5.0e7 {
        return bad("duration", "more than 5e7 ticks");
    }
    if c.seeds.is_empty() {
        return bad("seeds", "needs at least one seed");
    }
    if c.iterations == 0 || c.iterations > 1000 {
        return bad("iterations", &format!("must be in 1..=1000, got {}", c.iterations));
    }
    if c.outputs.csv_every == 0 {
        return bad("outputs.csv_every", "must be at least 1");
    }
    if c.metrics.force_window == 0 {
        return bad("metrics.force_window", "must be at least 1");
    }
    match &c.demo {
        DemoConfig::Tutor { count, press_force, path, .. } => {
            if *count == 0 {
                return bad("demo.count", "must be at least 1");
            }
            if !(press_force.is_finite() && *press_force >= 0.0) {
                return bad("demo.press_force", &format!("must be >= 0, got {press_force}"));
            }
            if let TutorPath::Line { duration, .. } = path
                && !(duration.is_finite() && *duration > 0.0)
            {
                return bad("demo.path.duration", &format!("must be positive, got {duration}"));
            }
        }
        DemoConfig::Hold { duration } if !(duration.is_finite() && *duration > 0.0) => {
            return bad("demo.duration", &format!("must be positive, got {duration}"));
        }
        DemoConfig::Csv { files, .. } if files.is_empty() => {
            return bad("demo.files", "needs at least one file");
        }
        DemoConfig::Csv { columns, delimiter, time_unit, .. } => {
            // The DOF names are checked when the files are read (they need the backend).
            if let Err((k, m)) = crate::config::csv_options(
                columns,
                delimiter.as_deref(),
                time_unit.as_deref(),
                None,
            ) {
                return bad(&format!("demo.{k}"), &m);
            }
        }
        _ => {}
    }
    Ok(())
}

/// DOF names of a control space: `x, y, z` in task space, the joint names in joint space.
pub fn dof_names(space: ControlSpace, joints: &[String]) -> Vec<String> {
    match space {
        ControlSpace::Task => vec!["x".into(), "y".into(), "z".into()],
        ControlSpace::Joint => joints.to_vec(),
    }
}

/// Resolve a path from the config against the config's directory.
pub fn resolve_path(exp: &Experiment, p: &Path) -> PathBuf {
    if p.is_absolute() { p.to_path_buf() } else { exp.file.base_dir().join(p) }
}

/// Context for errors of a trial.
pub fn trial_context(exp: &Experiment, t: &TrialSpec) -> String {
    format!("condition `{}`, seed {}", exp.condition(t.condition).name, t.seed)
}

/// Convenience: load and check.
///
/// # Errors
/// As [`Experiment::load`] and [`Experiment::check`].
pub fn load_checked(path: &Path) -> anyhow::Result<Experiment> {
    let exp = Experiment::load(path).map_err(|e| anyhow!(e))?;
    exp.check().map_err(|e| anyhow!(e))?;
    Ok(exp)
}
