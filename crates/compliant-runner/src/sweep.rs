//! Running the trials of an experiment (conditions x seeds) in parallel, in deterministic
//! shards, and merging shards.
//!
//! # Design
//! - The trial list is the conditions in config order times the seeds; trial `k` belongs to
//!   shard `k mod N` (`--shard I/N`, `I` from 0). Any machine running shard `I` of the same
//!   config runs the same trials, and each trial depends only on its config and seed.
//! - Trials run on a rayon pool of `--jobs` threads; results are collected in index order, so
//!   the outputs do not depend on the number of threads.
//! - Everything the summary holds is deterministic; `compliant merge` of the shards' run
//!   directories writes the same `summary.json`, CSVs and figures as the unsharded run
//!   ([`crate::shards`]).
//! - Each trial's files are written into the staging directory as soon as the trial ends; on
//!   SIGINT/SIGTERM ([`crate::interrupt`]) the trials that finished are committed as an
//!   interrupted run, and `--resume` ([`crate::resume`]) runs only the others.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, anyhow, bail};
use rayon::prelude::*;

pub use crate::shards::{MergeOptions, merge};

use crate::exit;
use crate::experiment::{Experiment, TrialSpec, trial_context};
use crate::hash::fnv_hex;
use crate::learn::{LearnedSkill, learn_skill, skill_key};
use crate::outputs::{
    FigureSettings, RunDir, SUMMARY_FORMAT_VERSION, Series, Summary, TrialSummary,
};
use crate::plots::standard_figures;
use crate::skill::{SkillMeta, skill_record};
use crate::trial::{TrialOutcome, run_trial};

/// Options of `compliant run`.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Run directory. Default `runs/<name>` (`runs/<name>-shard-I-of-N` for a shard).
    pub out: Option<PathBuf>,
    /// Replace an existing run directory.
    pub force: bool,
    /// Worker threads (default: all cores).
    pub jobs: Option<usize>,
    /// `(I, N)`: run only trials with `index mod N == I`.
    pub shard: Option<(usize, usize)>,
    /// Run only these conditions (by name).
    pub only: Option<Vec<String>>,
    /// Skip figures (faster; `compliant merge` can draw them later).
    pub no_figures: bool,
    /// Show a progress bar even when stderr is not a terminal (`Some(false)` hides it).
    pub progress: Option<bool>,
    /// Skill database (overrides `outputs.db`, `$COMPLIANT_DB` and `./compliant.db`).
    pub db: Option<PathBuf>,
    /// Do not write the skill and trials to a database.
    pub no_db: bool,
    /// Keep the finished trials of an existing run directory (same config and shard) and run
    /// only the others (see [`crate::resume`]).
    pub resume: bool,
    /// Command-line overrides `KEY=VALUE` (`--set`), applied over the config file in order
    /// ([`crate::config::ExperimentFile::load_with`]).
    pub sets: Vec<String>,
}

/// Parse `I/N`.
///
/// # Errors
/// A message when the text is not `I/N` with `0 <= I < N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (a, b) = s.split_once('/').ok_or_else(|| format!("`{s}`: expected I/N, e.g. 0/4"))?;
    let i: usize = a.trim().parse().map_err(|_| format!("`{s}`: I is not a number"))?;
    let n: usize = b.trim().parse().map_err(|_| format!("`{s}`: N is not a number"))?;
    if n == 0 || i >= n {
        return Err(format!("`{s}`: need 0 <= I < N (shards are numbered from 0)"));
    }
    Ok((i, n))
}

/// Hash of every resolved condition: shards of one sweep must agree on it.
pub fn config_hash(exp: &Experiment) -> anyhow::Result<String> {
    let names: Vec<&str> = exp.file.conditions.iter().map(|c| c.name.as_str()).collect();
    let v = serde_json::to_string(&(&names, &exp.configs)).context("serializing the config")?;
    Ok(fnv_hex(v.as_bytes()))
}

/// What `compliant run` produced.
#[derive(Debug)]
pub struct RunResult {
    /// The run directory.
    pub dir: PathBuf,
    /// Its summary.
    pub summary: Summary,
    /// Wall time \[s\].
    pub wall_s: f64,
    /// Trials kept from the run directory being resumed (0 without `--resume`); equal to the
    /// number of trials when there was nothing left to run.
    pub kept: usize,
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '.' { c } else { '_' })
        .collect()
}

/// File stem of a trial's outputs.
pub fn trial_stem(t: &TrialSummary) -> String {
    format!("{:03}-{}-s{}", t.index, sanitize(&t.condition), t.seed)
}

/// Run an experiment.
///
/// # Errors
/// Config errors (with file, line, key path), setup errors, I/O errors. A trial that diverges
/// is recorded as stopped, not an error. A run stopped by SIGINT/SIGTERM (see
/// [`crate::interrupt`]) commits the trials that finished and returns an error with
/// [`ExitCode::Interrupted`](exit::ExitCode::Interrupted) saying how to resume.
pub fn run(config: &Path, opts: &RunOptions) -> anyhow::Result<RunResult> {
    let start = Instant::now();
    let exp = Experiment::load_with(config, &opts.sets).map_err(|e| anyhow!(e))?;
    exp.check().map_err(|e| anyhow!(e))?;
    exp.check_inputs()?;
    tracing::info!(
        "{}: experiment `{}`, {} conditions, {} trials",
        config.display(),
        exp.name(),
        exp.file.conditions.len(),
        exp.trials.len()
    );
    if let Some(only) = &opts.only {
        for o in only {
            if !exp.file.conditions.iter().any(|c| &c.name == o) {
                let names: Vec<&str> =
                    exp.file.conditions.iter().map(|c| c.name.as_str()).collect();
                bail!(
                    "no condition `{o}` in {} (conditions: {})",
                    config.display(),
                    names.join(", ")
                );
            }
        }
    }
    let selected: Vec<TrialSpec> = exp
        .trials
        .iter()
        .filter(|t| opts.shard.is_none_or(|(i, n)| t.index % n == i))
        .filter(|t| opts.only.as_ref().is_none_or(|o| o.contains(&exp.condition(t.condition).name)))
        .cloned()
        .collect();
    let out = opts.out.clone().unwrap_or_else(|| {
        let name = sanitize(exp.name());
        match opts.shard {
            Some((i, n)) => PathBuf::from("runs").join(format!("{name}-shard-{i}-of-{n}")),
            None => PathBuf::from("runs").join(name),
        }
    });
    let hash = config_hash(&exp)?;
    let kept = if opts.resume {
        let idx: Vec<usize> = selected.iter().map(|t| t.index).collect();
        crate::resume::load(&out, exp.name(), &hash, opts.shard, &idx)?
    } else {
        None
    };
    if let Some(k) = &kept
        && k.complete(selected.len())
    {
        let trials = k.trials.len();
        return Ok(RunResult {
            dir: out,
            summary: k.summary.clone(),
            wall_s: start.elapsed().as_secs_f64(),
            kept: trials,
        });
    }
    preflight_db(&exp, opts)?;
    let dir = RunDir::create(&out, opts.force || opts.resume)?;
    let db = db_path(&exp, opts);
    match run_into(&exp, &selected, kept.as_ref(), opts, &dir) {
        Ok(parts) => {
            let wall_s = start.elapsed().as_secs_f64();
            let timing = serde_json::json!({
                "wall_s": wall_s,
                "jobs": opts.jobs.unwrap_or_else(rayon::current_num_threads),
                "trials": parts.summary.trials.len(),
                "trials_run": parts.summary.trials.len() - parts.kept,
                "interrupted": parts.summary.interrupted,
                "db": db.as_ref().map(|p| std::path::absolute(p).unwrap_or_else(|_| p.clone())),
            });
            dir.write("timing.json", serde_json::to_string_pretty(&timing)?.as_bytes())?;
            let path = dir.commit()?;
            if let Some(db) = &db {
                store_in_db(&exp, db, opts.resume, &path, &parts).with_context(|| {
                    format!(
                        "the run is in {}, but storing it in the skill database {} failed",
                        path.display(),
                        db.display()
                    )
                })?;
            }
            if parts.summary.interrupted {
                let done = parts.summary.trials.len();
                let stored = match &db {
                    Some(d) => format!(" and in the skill database {}", d.display()),
                    None => String::new(),
                };
                return Err(exit::with_code(
                    exit::ExitCode::Interrupted,
                    anyhow!(
                        "interrupted by {}: {done} of {} trials finished; they are in {} (marked \
                         interrupted){stored}. Run the same command with --resume to run the \
                         other {}",
                        crate::interrupt::signal_name().unwrap_or("a signal"),
                        selected.len(),
                        path.display(),
                        selected.len() - done
                    ),
                ));
            }
            Ok(RunResult { dir: path, summary: parts.summary, wall_s, kept: parts.kept })
        }
        Err(e) => {
            dir.abandon();
            if crate::interrupt::is_interrupted(&e) {
                return Err(exit::with_code(
                    exit::ExitCode::Interrupted,
                    anyhow!(
                        "interrupted by {} before any trial finished: nothing was written{}",
                        crate::interrupt::signal_name().unwrap_or("a signal"),
                        if kept.is_some() {
                            format!(" ({} is as it was)", out.display())
                        } else {
                            String::new()
                        }
                    ),
                ));
            }
            Err(e)
        }
    }
}

/// The skill database of a run, `None` when it stores nothing (`--no-db`, `outputs.db = ""`).
fn db_path(exp: &Experiment, opts: &RunOptions) -> Option<PathBuf> {
    let c0 = &exp.configs[0];
    if opts.no_db || c0.outputs.db.as_ref().is_some_and(|p| p.as_os_str().is_empty()) {
        return None;
    }
    Some(compliant_skilldb::resolve_db_path(opts.db.as_deref().or(c0.outputs.db.as_deref())))
}

/// What a run hands to the database step.
struct RunParts {
    /// The summary written (all trials of the run, kept and new, by index).
    summary: Summary,
    /// The learned skills, and which one each condition uses.
    skills: Vec<LearnedSkill>,
    cond_skill: BTreeMap<usize, usize>,
    /// What the database stores of each trial beyond its summary, in summary order.
    for_db: Vec<ForDb>,
    /// How many of the trials were kept from the run being resumed.
    kept: usize,
}

/// What the database stores of a trial beyond its summary.
#[derive(Debug)]
struct ForDb {
    /// The learned parametric profiles.
    learned: Option<compliant_adapt::LearnedProfiles>,
    /// The law's name.
    law: String,
}

/// The name of condition `cond`'s law (its config's `type`, which is `AdaptationLaw::name`),
/// for a trial kept by `--resume` (a trial that runs reports it itself).
fn law_name(exp: &Experiment, cond: usize) -> anyhow::Result<String> {
    Ok(serde_json::to_value(&exp.configs[cond].law)?
        .get("type")
        .and_then(|v| v.as_str())
        .unwrap_or_default()
        .to_string())
}

/// Write one finished trial's files into the staging directory; returns its summary with the
/// CSV's relative path.
fn write_trial(exp: &Experiment, dir: &RunDir, o: &TrialOutcome) -> anyhow::Result<TrialSummary> {
    let mut s = o.summary.clone();
    let stem = trial_stem(&s);
    tracing::info!(
        "trial {stem}: tool RMSE {:?} mm{}",
        s.tool_rmse.iter().map(|e| (e * 1e4).round() / 10.0).collect::<Vec<_>>(),
        s.error.as_deref().map(|e| format!(", stopped: {e}")).unwrap_or_default()
    );
    if exp.configs[exp.trials[s.index].condition].outputs.csv {
        let rel = format!("trials/{stem}.csv");
        dir.write(&rel, o.series.to_csv().as_bytes())?;
        s.csv = Some(rel);
    }
    if let Some(l) = &o.learned {
        dir.write(&format!("trials/{stem}.learned.json"), serde_json::to_string(l)?.as_bytes())?;
    }
    if let Some(it) = &o.iterations {
        dir.write(&iterations_csv(&s), it.to_csv().as_bytes())?;
    }
    Ok(s)
}

/// The per-reproduction profiles of a trial with `iterations > 1`
/// ([`TrialOutcome::iterations`]), relative to the run directory.
pub fn iterations_csv(t: &TrialSummary) -> String {
    format!("trials/{}.iterations.csv", trial_stem(t))
}

/// Copy a kept trial's files from the run being resumed; returns its learned profiles.
fn copy_kept(
    dir: &RunDir,
    from: &Path,
    t: &TrialSummary,
) -> anyhow::Result<Option<compliant_adapt::LearnedProfiles>> {
    if let Some(rel) = &t.csv {
        dir.copy_from(from, rel)?;
    }
    if from.join(iterations_csv(t)).exists() {
        dir.copy_from(from, &iterations_csv(t))?;
    }
    let rel = format!("trials/{}.learned.json", trial_stem(t));
    if !from.join(&rel).exists() {
        return Ok(None);
    }
    dir.copy_from(from, &rel)?;
    let text = std::fs::read_to_string(from.join(&rel))
        .with_context(|| format!("cannot read {}", from.join(&rel).display()))?;
    Ok(Some(
        serde_json::from_str(&text)
            .with_context(|| format!("{}: not learned profiles", from.join(&rel).display()))?,
    ))
}

fn run_into(
    exp: &Experiment,
    selected: &[TrialSpec],
    kept: Option<&crate::resume::Kept>,
    opts: &RunOptions,
    dir: &RunDir,
) -> anyhow::Result<RunParts> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(j) = opts.jobs {
        builder = builder.num_threads(j.max(1));
    }
    let pool = builder.build().context("cannot start the worker threads")?;

    // Demonstration phase: one skill per distinct key, learned in parallel.
    let mut keys: Vec<String> = Vec::new();
    let mut cond_skill: BTreeMap<usize, usize> = BTreeMap::new();
    for t in selected {
        if cond_skill.contains_key(&t.condition) {
            continue;
        }
        let k = skill_key(exp, t.condition);
        let idx = match keys.iter().position(|x| *x == k) {
            Some(i) => i,
            None => {
                keys.push(k);
                keys.len() - 1
            }
        };
        cond_skill.insert(t.condition, idx);
    }
    let first_cond: Vec<usize> = (0..keys.len())
        .map(|k| {
            *cond_skill
                .iter()
                .find(|(_, v)| **v == k)
                .map(|(c, _)| c)
                .expect("every key has a condition")
        })
        .collect();
    let skills: Vec<LearnedSkill> = pool.install(|| {
        first_cond
            .par_iter()
            .map(|c| {
                learn_skill(exp, *c).with_context(|| {
                    format!("demonstration phase of condition `{}`", exp.condition(*c).name)
                })
            })
            .collect::<anyhow::Result<Vec<_>>>()
    })?;
    crate::interrupt::check()?;

    // Trials: the kept ones are copied, the others run; each finished trial's files are written
    // as soon as it ends, so an interrupt keeps them.
    let mut done: BTreeMap<usize, (TrialSummary, ForDb)> = BTreeMap::new();
    if let Some(k) = kept {
        for t in &k.trials {
            let db = ForDb {
                learned: copy_kept(dir, &k.dir, t)?,
                law: law_name(exp, exp.trials[t.index].condition)?,
            };
            done.insert(t.index, (t.clone(), db));
        }
    }
    let n_kept = done.len();
    let to_run: Vec<&TrialSpec> =
        selected.iter().filter(|t| !done.contains_key(&t.index)).collect();
    let show = opts.progress.unwrap_or_else(|| std::io::stderr().is_terminal());
    let bar = if show {
        let b = indicatif::ProgressBar::new(to_run.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} trials {elapsed} (eta {eta}) {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    // `None`: not run or abandoned because of an interrupt.
    let outcomes: Vec<Option<(TrialSummary, ForDb)>> = pool.install(|| {
        to_run
            .par_iter()
            .map(|t| {
                if crate::interrupt::requested() {
                    return Ok(None);
                }
                let s = &skills[cond_skill[&t.condition]];
                let o = match run_trial(exp, t, s, false) {
                    Ok(o) => o,
                    Err(e) if crate::interrupt::is_interrupted(&e) => return Ok(None),
                    Err(e) => return Err(e.context(trial_context(exp, t))),
                };
                let summary = write_trial(exp, dir, &o)?;
                bar.inc(1);
                Ok(Some((summary, ForDb { learned: o.learned, law: o.law })))
            })
            .collect::<anyhow::Result<Vec<_>>>()
    })?;
    bar.finish_and_clear();
    let interrupted = outcomes.iter().any(Option::is_none);
    for (s, l) in outcomes.into_iter().flatten() {
        done.insert(s.index, (s, l));
    }
    if interrupted && done.len() == n_kept && kept.is_none() {
        return Err(crate::interrupt::Interrupted.into());
    }

    // Outputs.
    let mut demos = BTreeMap::new();
    for (c, k) in &cond_skill {
        let rel = format!("demos/skill-{:016}.csv", fnv_hex(keys[*k].as_bytes()));
        dir.write(&rel, skills[*k].demo_series.to_csv().as_bytes())?;
        demos.insert(exp.condition(*c).name.clone(), rel);
    }
    let c0 = &exp.configs[0];
    let (trials, for_db): (Vec<_>, Vec<_>) = done.into_values().unzip();
    let summary = Summary {
        format_version: SUMMARY_FORMAT_VERSION,
        experiment: exp.name().to_string(),
        config_hash: config_hash(exp)?,
        trials_total: exp.trials.len(),
        shard: opts.shard,
        conditions: exp.file.conditions.iter().map(|c| c.name.clone()).collect(),
        demos,
        figures: FigureSettings {
            enabled: c0.outputs.figures,
            force_window: c0.metrics.force_window,
            plots: c0.outputs.plots.clone(),
            swept: exp
                .file
                .conditions
                .iter()
                .filter(|c| c.swept.is_some())
                .map(|c| c.name.clone())
                .collect(),
            style: c0.outputs.figure_style,
            descriptions: exp
                .file
                .conditions
                .iter()
                .filter(|c| c.swept.is_none() && !c.description.is_empty())
                .map(|c| (c.name.clone(), c.description.clone()))
                .collect(),
        },
        trials,
        interrupted,
    };
    write_summary(dir, &summary)?;
    let mut sets = String::new();
    for (i, d) in exp.file.docs.iter().enumerate() {
        if d.is_override() {
            sets.push_str(&d.text);
            continue;
        }
        let name = d.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let rel =
            if i == 0 { "config.toml".to_string() } else { format!("config-extends-{i}-{name}") };
        dir.write(&rel, d.text.as_bytes())?;
    }
    if !sets.is_empty() {
        let text = format!(
            "# The command line's --set overrides, applied in this order over config.toml (as if \
             written at its top level).\n{sets}"
        );
        dir.write("config-set.toml", text.as_bytes())?;
    }
    if !opts.no_figures && opts.shard.is_none() && !interrupted {
        draw_figures(dir, &summary, |rel| {
            Series::from_csv(&std::fs::read_to_string(dir.file(rel))?)
                .map_err(|e| anyhow!("{rel}: {e}"))
        })?;
    }
    Ok(RunParts { summary, skills, cond_skill, for_db, kept: n_kept })
}

/// Store the run's skills and trials (Algorithm 1: "add the learned parametric vectors to the
/// skill database"). A skill is named `<experiment>-<condition>-<hash of its sources>` when one
/// condition of the experiment learns it (each glyph of `write`), `<experiment>-<hash>` when
/// several share it (draw_line's A-E), so rerunning a config adds trials to the same skill.
fn store_in_db(
    exp: &Experiment,
    path: &Path,
    skip_stored: bool,
    run_dir: &Path,
    parts: &RunParts,
) -> anyhow::Result<()> {
    use compliant_skilldb::{Metric as DbMetric, SkillStore, SqliteStore, Trial};
    let RunParts { summary, skills, cond_skill, for_db, .. } = parts;
    let mut store = SqliteStore::open(path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let sweep = format!("{}-{}", exp.name(), summary.config_hash);
    // `--resume`: the trials stored before (when the run was interrupted) are not stored again.
    let stored: std::collections::BTreeSet<(String, u64)> = if skip_stored {
        store
            .sweep_trials(&sweep)
            .map_err(|e| anyhow!("{e}"))?
            .into_iter()
            .map(|r| (r.trial.condition, r.trial.seed))
            .collect()
    } else {
        Default::default()
    };
    let keys: Vec<String> = (0..exp.configs.len()).map(|i| skill_key(exp, i)).collect();
    let names: BTreeMap<usize, String> = cond_skill
        .iter()
        .map(|(&cond, &k)| (k, skill_name(exp, &keys, cond, &skills[k].source_hash)))
        .collect();
    let name_of = |k: usize| names[&k].clone();
    for (cond, k) in cond_skill {
        let name = name_of(*k);
        if store.skill(&name).map_err(|e| anyhow!("{e}"))?.is_some() {
            continue;
        }
        let c = &exp.configs[*cond];
        let s = &skills[*k];
        let task = if c.task.is_empty() { exp.name() } else { c.task.as_str() };
        let meta = SkillMeta {
            name: &name,
            task,
            robot: &s.robot,
            space: s.space,
            source_hash: &s.source_hash,
        };
        let skill = skill_record(
            &meta,
            c.skill.components(),
            &s.dofs,
            &s.motion,
            s.force.as_ref(),
            &s.fit,
        )?;
        let tags = vec![exp.name().to_string()];
        store.add_skill(&skill, &tags).map_err(|e| anyhow!("{e}"))?;
    }
    let now = compliant_skilldb::utc_now_rfc3339();
    let mut trials = Vec::new();
    for (t, db) in summary.trials.iter().zip(for_db) {
        if stored.contains(&(t.condition.clone(), t.seed)) {
            continue;
        }
        let cond = exp.trials[t.index].condition;
        let mut tr = Trial::new(name_of(cond_skill[&cond]), t.condition.clone(), t.seed);
        tr.sweep = Some(sweep.clone());
        tr.robot = Some(skills[cond_skill[&cond]].robot.clone());
        tr.law = Some(db.law.clone());
        tr.learned = db.learned.clone();
        for (d, v) in t.dofs.iter().zip(&t.rmse) {
            tr.metrics.insert(format!("rmse_{d}"), DbMetric::from(*v));
        }
        for (a, v) in ["x", "y", "z"].iter().zip(t.tool_rmse) {
            tr.metrics.insert(format!("tool_rmse_{a}_m"), DbMetric::from(v));
        }
        // Units in the name: N for task-space forces, N m for joint torques.
        let unit = match exp.configs[cond].controller.space {
            compliant_core::ControlSpace::Task => "n",
            compliant_core::ControlSpace::Joint => "nm",
        };
        for (d, v) in t.dofs.iter().zip(&t.force_rmse) {
            tr.metrics.insert(format!("force_rmse_{d}_{unit}"), DbMetric::from(*v));
        }
        if let Some(ck) = t.contact_kept {
            tr.metrics.insert("contact_kept".into(), DbMetric::from(ck));
        }
        for (k, v) in &t.scene {
            let m = match v {
                compliant_robot::Metric::Flag(b) => DbMetric::from(*b),
                compliant_robot::Metric::Value(x) => DbMetric::from(*x),
            };
            tr.metrics.insert(k.clone(), m);
        }
        tr.metrics.retain(|_, m| m.as_f64().is_none_or(f64::is_finite));
        tr.output = t.csv.as_ref().map(|rel| run_dir.join(rel).display().to_string());
        tr.finished = now.clone();
        trials.push(tr);
    }
    store.add_trials(&trials).map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// The database name of the skill that condition `cond` learns: `<experiment>-<condition>-<hash>`
/// if no other condition of the experiment (all of them, not only this shard's) learns the same
/// skill, else `<experiment>-<hash>`. Characters other than ASCII letters, digits, `_`, `.` and
/// `-` in a condition name become `_`.
/// `keys` holds [`skill_key`] of every condition.
fn skill_name(exp: &Experiment, keys: &[String], cond: usize, source_hash: &str) -> String {
    let sharing = keys.iter().filter(|k| **k == keys[cond]).count();
    let hash = &source_hash[..8];
    if sharing == 1 {
        let label: String = exp
            .condition(cond)
            .name
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() || "_.-".contains(c) { c } else { '_' })
            .collect();
        format!("{}-{label}-{hash}", exp.name())
    } else {
        format!("{}-{hash}", exp.name())
    }
}

/// Before any trial: an existing database file must be a skill database this build can write
/// (a file that is not one fails now, before any output is written, and is left unchanged). A
/// missing one is created only when the run stores into it.
fn preflight_db(exp: &Experiment, opts: &RunOptions) -> anyhow::Result<()> {
    use compliant_skilldb::SqliteStore;
    let c0 = &exp.configs[0];
    if opts.no_db || c0.outputs.db.as_ref().is_some_and(|p| p.as_os_str().is_empty()) {
        return Ok(());
    }
    let path = compliant_skilldb::resolve_db_path(opts.db.as_deref().or(c0.outputs.db.as_deref()));
    if path.exists() {
        SqliteStore::open_existing(&path)
            .with_context(|| format!("skill database {} (nothing was run)", path.display()))?;
    }
    Ok(())
}

pub(crate) fn write_summary(dir: &RunDir, summary: &Summary) -> anyhow::Result<()> {
    dir.write("summary.json", serde_json::to_string_pretty(summary)?.as_bytes())?;
    dir.write("summary.md", summary.markdown().as_bytes())
}

/// Draw the standard figures of a run: the first seed's trials of every non-swept condition
/// (at most eight), against the demonstration. Sweeps get a metric-against-value figure.
pub(crate) fn draw_figures(
    dir: &RunDir,
    summary: &Summary,
    load: impl Fn(&str) -> anyhow::Result<Series>,
) -> anyhow::Result<()> {
    if !summary.figures.enabled {
        return Ok(());
    }
    let Some(seed) = summary.trials.iter().map(|t| t.seed).min() else { return Ok(()) };
    let chosen: Vec<&TrialSummary> = summary
        .trials
        .iter()
        .filter(|t| {
            t.seed == seed && !summary.figures.swept.contains(&t.condition) && t.csv.is_some()
        })
        .take(8)
        .collect();
    if let Some(first) = chosen.first() {
        let mut trials = Vec::new();
        for t in &chosen {
            let demo_rel = summary
                .demos
                .get(&t.condition)
                .ok_or_else(|| anyhow!("no demonstration for `{}`", t.condition))?;
            let demo = Series::from_csv(&std::fs::read_to_string(dir.file(demo_rel))?)
                .map_err(|e| anyhow!("{demo_rel}: {e}"))?;
            trials.push((t.condition.clone(), load(t.csv.as_deref().expect("filtered"))?, demo));
        }
        let fig_dir = dir.file("figures");
        std::fs::create_dir_all(&fig_dir)?;
        let opts = crate::plots::figures::FigureOptions {
            style: summary.figures.style,
            force_window: summary.figures.force_window,
            which: summary.figures.plots.as_deref(),
            descriptions: &summary.figures.descriptions,
        };
        standard_figures(&fig_dir, &summary.experiment, &first.dofs, &trials, &opts)?;
    }
    // The learning figure of every such trial with several reproductions.
    let which = summary.figures.plots.as_deref();
    if which.is_none_or(|w| w.iter().any(|x| x == "learning")) {
        for t in summary.trials.iter().filter(|t| {
            t.seed == seed
                && !summary.figures.swept.contains(&t.condition)
                && t.iterations.len() > 1
        }) {
            let rel = iterations_csv(t);
            if !dir.file(&rel).exists() {
                continue;
            }
            let it = Series::from_csv(&std::fs::read_to_string(dir.file(&rel))?)
                .map_err(|e| anyhow!("{rel}: {e}"))?;
            let fig_dir = dir.file("figures");
            std::fs::create_dir_all(&fig_dir)?;
            crate::plots::learning_figure(
                &fig_dir,
                &summary.experiment,
                &t.condition,
                &t.dofs,
                &it,
                summary.figures.style,
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_syntax() {
        assert_eq!(parse_shard("0/4"), Ok((0, 4)));
        assert_eq!(parse_shard(" 3 / 4"), Ok((3, 4)));
        assert!(parse_shard("4/4").is_err());
        assert!(parse_shard("1/0").is_err());
        assert!(parse_shard("1").is_err());
    }
}
