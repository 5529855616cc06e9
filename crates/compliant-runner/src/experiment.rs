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
            alpha_written_once(&file, i)?;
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

    /// The DOF names a demonstration of condition `i` must have: x, y, z in task space, the
    /// backend's joints in joint space (the backend is built to read them).
    fn demo_dofs(&self, i: usize) -> anyhow::Result<Vec<String>> {
        let c = &self.configs[i];
        Ok(match c.controller.space {
            ControlSpace::Task => dof_names(ControlSpace::Task, &[]),
            ControlSpace::Joint => {
                let ctx = compliant_robot::BackendContext {
                    seed: 0,
                    base_dir: self.file.base_dir(),
                    ..Default::default()
                };
                let b = c
                    .backend
                    .build(&ctx)
                    .map_err(|e| anyhow!(self.file.build_error(i, "backend", &e)))?;
                dof_names(ControlSpace::Joint, &b.spec().joints)
            }
        })
    }
}

/// The most ticks of a trial, and samples of a generated demonstration: 4 million (about an
/// hour at 1 kHz; the per-tick record of a 7-joint arm is then about 1 GB).
pub const MAX_TICKS: f64 = 4.0e6;

impl Experiment {
    /// Read every demonstration file the conditions name (`demo.source = "csv"`) and check it
    /// against the condition's control space, as the demonstration phase will: a missing or
    /// malformed CSV, or one whose DOFs are not the controller's, fails here and not in `run`.
    ///
    /// # Errors
    /// The first unusable file (exit code 3), naming the file, line and column, and the
    /// condition and key that names the file.
    pub fn check_inputs(&self) -> anyhow::Result<()> {
        use crate::exit::{ExitCode, ResultExt, with_code};
        let mut seen: Vec<(PathBuf, Vec<String>)> = Vec::new();
        for (i, c) in self.configs.iter().enumerate() {
            if let DemoConfig::Tutor { .. } = &c.demo {
                // A stroke file is read (and the path sampled) here, as the run will.
                crate::demo::path_start(c, &self.file.base_dir()).map_err(|e| {
                    e.context(format!("`demo.path` of condition `{}`", self.condition(i).name))
                })?;
                continue;
            }
            let DemoConfig::Csv { files, columns, delimiter, time_unit } = &c.demo else {
                continue;
            };
            let dofs = self.demo_dofs(i)?;
            for (k, f) in files.iter().enumerate() {
                let p = self.file.base_dir().join(f);
                if seen.iter().any(|(q, d)| *q == p && *d == dofs) {
                    continue;
                }
                let at = |e: anyhow::Error| {
                    e.context(format!(
                        "`demo.files[{k}]` of condition `{}`",
                        self.condition(i).name
                    ))
                };
                let opt = crate::config::csv_options(
                    columns,
                    delimiter.as_deref(),
                    time_unit.as_deref(),
                    Some(dofs.clone()),
                )
                .map_err(|(k, m)| anyhow!("demo.{k}: {m}"))?;
                let d = compliant_data::load_demo_with(&p, &opt)
                    .exit_code(ExitCode::Data)
                    .map_err(at)?;
                if d.dofs != dofs {
                    return Err(at(with_code(
                        ExitCode::Data,
                        anyhow!(
                            "{}: DOFs {:?} (the header's columns), but the controller's {:?} \
                             space has {:?}",
                            p.display(),
                            d.dofs,
                            c.controller.space,
                            dofs
                        ),
                    )));
                }
                seen.push((p, dofs.clone()));
            }
        }
        Ok(())
    }

    /// Fit sanity for `compliant check` (issue 15.4): phase 1 of every condition whose
    /// demonstrations are CSV files (read as [`Experiment::check_inputs`] reads them), and the
    /// warnings of [`crate::skill::fit_warnings`], each prefixed with the condition. Tutor
    /// demonstrations need the simulation and are fitted by `run` (which warns the same way).
    ///
    /// # Errors
    /// A file or fit that fails (as `run` would fail).
    pub fn fit_warnings(&self) -> anyhow::Result<Vec<String>> {
        use crate::exit::{ExitCode, ResultExt};
        let mut out = Vec::new();
        for (i, c) in self.configs.iter().enumerate() {
            let DemoConfig::Csv { files, columns, delimiter, time_unit } = &c.demo else {
                continue;
            };
            let dofs = self.demo_dofs(i)?;
            let opt = crate::config::csv_options(
                columns,
                delimiter.as_deref(),
                time_unit.as_deref(),
                Some(dofs),
            )
            .map_err(|(k, m)| anyhow!("demo.{k}: {m}"))?;
            let mut demos = Vec::new();
            for f in files {
                let p = self.file.base_dir().join(f);
                demos.push(compliant_data::load_demo_with(&p, &opt).exit_code(ExitCode::Data)?);
            }
            let fitted = crate::skill::fit(c.skill.components(), &demos)?;
            let name = &self.condition(i).name;
            out.extend(
                crate::skill::fit_warnings(&demos, &fitted.fit)
                    .into_iter()
                    .map(|w| format!("condition {name}: {w}")),
            );
        }
        Ok(out)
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
    // Sizes are checked before anything is allocated (the per-tick record holds every tick).
    let ticks = c.duration / c.dt;
    if ticks > MAX_TICKS {
        return bad(
            "duration",
            &format!(
                "{} s at dt = {} s is {ticks:.3e} ticks; at most {MAX_TICKS:.0e} per trial \
                 (about an hour at 1 kHz)",
                c.duration, c.dt
            ),
        );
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
        DemoConfig::Tutor { count, press_force, path, dt, .. } => {
            if *count == 0 || *count > 1000 {
                return bad("demo.count", &format!("must be in 1..=1000, got {count}"));
            }
            let demo_dt = dt.unwrap_or(c.dt);
            if !(demo_dt.is_finite() && demo_dt > 0.0) {
                return bad(
                    "demo.dt",
                    &format!("must be a positive number of seconds, got {demo_dt}"),
                );
            }
            match path {
                TutorPath::Line { duration, .. } if duration / demo_dt > MAX_TICKS => {
                    return bad(
                        "demo.path.duration",
                        &format!("{duration} s is more than {MAX_TICKS:.0e} samples"),
                    );
                }
                TutorPath::Glyph { size, speed, .. }
                | TutorPath::Strokes { size, speed, .. }
                | TutorPath::Text { size, speed, .. } => {
                    let glyphs = match path {
                        TutorPath::Text { chars, .. } => chars.chars().count(),
                        _ => 1,
                    };
                    if let TutorPath::Text { chars, .. } = path
                        && (chars.trim().is_empty() || glyphs > 40)
                    {
                        return bad(
                            "demo.path.chars",
                            &format!("must hold 1 to 40 characters, got {glyphs}"),
                        );
                    }
                    if let TutorPath::Strokes { character: Some(ch), .. } = path
                        && ch.chars().count() != 1
                    {
                        return bad(
                            "demo.path.char",
                            &format!("must be one character, got `{ch}`"),
                        );
                    }
                    if !(size.is_finite() && *size > 0.0) {
                        return bad("demo.path.size", &format!("must be positive, got {size}"));
                    }
                    if !(speed.is_finite() && *speed > 0.0) {
                        return bad("demo.path.speed", &format!("must be positive, got {speed}"));
                    }
                    // A glyph's pen path is at most ~50 heights long.
                    if 50.0 * glyphs as f64 * size / speed / demo_dt > MAX_TICKS {
                        return bad(
                            "demo.path.speed",
                            &format!("{speed} m/s is too slow: more than {MAX_TICKS:.0e} samples"),
                        );
                    }
                }
                _ => {}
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
        DemoConfig::Hold { duration } if duration / c.dt > MAX_TICKS => {
            return bad(
                "demo.duration",
                &format!("{duration} s is more than {MAX_TICKS:.0e} samples at dt = {} s", c.dt),
            );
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

/// The paper's single `alpha` (eqs 4-5 and 11) is the controller's `controller.alpha_track`;
/// the law gets it from there (`LawContext`). A `law.alpha_track` left from the configs that
/// wrote it twice is accepted only when it equals the controller's (its default, 30, when
/// `[controller]` does not set it): with another value the controller and the law would use two
/// alphas without a word. Checked on the merged table, before the typed config, so the message
/// names both keys whatever the law's own fields are.
fn alpha_written_once(file: &ExperimentFile, i: usize) -> Result<(), ConfigError> {
    use crate::document::KeyPath;
    let table = file.table(i);
    let number = |t: &str| {
        let v = table.get(t)?.as_table()?.get("alpha_track")?;
        v.as_float().or_else(|| v.as_integer().map(|n| n as f64))
    };
    let Some(law) = number("law") else { return Ok(()) };
    let (controller, written) = match number("controller") {
        Some(a) => (a, true),
        None => (compliant_control::ControllerConfig::default().alpha_track, false),
    };
    if law == controller {
        return Ok(());
    }
    let ctl = KeyPath::parse("controller.alpha_track");
    let at = if written {
        let e = file.locate(i, &ctl, "");
        let line = e.line.map(|l| format!(":{l}")).unwrap_or_default();
        format!("{}{line}", e.file.display())
    } else {
        "its default".to_string()
    };
    Err(file.locate(
        i,
        &KeyPath::parse("law.alpha_track"),
        &format!(
            "is {law} but `controller.alpha_track` is {controller} ({at}): alpha is written once, \
             in [controller], and the law uses the controller's; remove `law.alpha_track`"
        ),
    ))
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
    exp.check_inputs()?;
    Ok(exp)
}
