//! Shards of a sweep: which are complete, missing or incomplete, and `compliant merge`.
//!
//! # Design
//! A shard `I/N` runs trial `k` when `k mod N = I` (see [`crate::sweep`]), so from any one
//! shard's summary (`trials_total`, `shard`) the whole set is known: `merge` names every shard
//! that is missing (no `summary.json`) or incomplete (interrupted, or fewer trials than its
//! slice), with the trials it should hold, and fails with [`ExitCode::TrialFailed`](exit::ExitCode::TrialFailed) (4); `compliant run
//! --shard I/N --resume` (or `compliant sweep --resume`) runs only what is missing.
//!
//! Each shard may have written its own skill database (the cluster layout: one database per
//! shard, because SQLite's WAL mode does not work on a network file system); `merge --db`
//! gathers the shards' skills and trials into one database. Each shard's `timing.json` says
//! which database it used.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};

use crate::exit;
use crate::outputs::{RunDir, Series, Summary, TrialSummary};
use crate::sweep::{draw_figures, trial_stem, write_summary};

/// Options of `compliant merge`.
#[derive(Debug, Clone, Default)]
pub struct MergeOptions {
    /// Output run directory.
    pub out: PathBuf,
    /// Replace an existing one.
    pub force: bool,
    /// Accept an incomplete set of shards.
    pub partial: bool,
    /// Gather the shards' skills and trials into this skill database (each shard's database
    /// is named in its `timing.json`). `None`: no database is touched.
    pub db: Option<PathBuf>,
}

/// Directory name of shard `i` of `n` inside a sweep directory (`shard-I-of-N`).
pub fn shard_dir_name(i: usize, n: usize) -> String {
    format!("shard-{i}-of-{n}")
}

/// The trial indices of shard `i` of `n` in a sweep of `total` trials.
pub fn shard_trials(i: usize, n: usize, total: usize) -> Vec<usize> {
    (0..total).filter(|k| k % n == i).collect()
}

/// State of one shard's run directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShardState {
    /// Every trial of the shard is there.
    Complete,
    /// No `summary.json`.
    Missing,
    /// Interrupted, or fewer trials than the shard's slice.
    Incomplete {
        /// Trials present.
        present: usize,
        /// Trials the shard should hold.
        expected: usize,
        /// The run was stopped by a signal.
        interrupted: bool,
    },
}

/// The state of shard `i/n`'s run directory `dir`, checked against the sweep (`experiment`,
/// `config_hash`, `total` trials).
///
/// # Errors
/// A `summary.json` that does not read, or belongs to another config or another shard.
pub fn shard_state(
    dir: &Path,
    (i, n): (usize, usize),
    experiment: &str,
    config_hash: &str,
    total: usize,
) -> anyhow::Result<ShardState> {
    let p = dir.join("summary.json");
    if !p.exists() {
        return Ok(ShardState::Missing);
    }
    let s = Summary::read(&p)?;
    if s.experiment != experiment || s.config_hash != config_hash || s.trials_total != total {
        bail!(
            "{} is a run of another config (experiment `{}`, config hash {}; this sweep: `{}`, {})",
            dir.display(),
            s.experiment,
            s.config_hash,
            experiment,
            config_hash
        );
    }
    let sn = s.shard.unwrap_or((0, 1));
    if sn != (i, n) {
        bail!("{} holds shard {}/{}, not {i}/{n}", dir.display(), sn.0, sn.1);
    }
    let expected = shard_trials(i, n, total).len();
    Ok(if s.interrupted || s.trials.len() < expected {
        ShardState::Incomplete { present: s.trials.len(), expected, interrupted: s.interrupted }
    } else {
        ShardState::Complete
    })
}

fn list(v: &[usize]) -> String {
    const SHOWN: usize = 12;
    let mut s = v.iter().take(SHOWN).map(ToString::to_string).collect::<Vec<_>>().join(", ");
    if v.len() > SHOWN {
        let _ = write!(s, ", ... ({} more)", v.len() - SHOWN);
    }
    s
}

/// Merge the run directories of shards into one run directory.
///
/// # Errors
/// Shards of different configs or holding the same trial; missing or incomplete shards
/// (unless `partial`), named with their trials, with [`ExitCode::TrialFailed`](exit::ExitCode::TrialFailed); I/O and database errors.
pub fn merge(shards: &[PathBuf], opts: &MergeOptions) -> anyhow::Result<Summary> {
    if shards.is_empty() {
        bail!("no shard directories given");
    }
    let mut sums: Vec<(PathBuf, Summary)> = Vec::new();
    let mut absent: Vec<PathBuf> = Vec::new();
    for s in shards {
        let p = s.join("summary.json");
        if p.exists() {
            sums.push((s.clone(), Summary::read(&p)?));
        } else {
            absent.push(s.clone());
        }
    }
    if sums.is_empty() {
        bail!(
            "none of the given directories holds a run (no summary.json in {})",
            shards.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    let (p0, first) = &sums[0];
    let mut trials: BTreeMap<usize, (PathBuf, TrialSummary)> = BTreeMap::new();
    let mut demos = BTreeMap::new();
    for (p, s) in &sums {
        if s.experiment != first.experiment
            || s.config_hash != first.config_hash
            || s.trials_total != first.trials_total
        {
            bail!(
                "{} is from another config than {} (experiment `{}` vs `{}`, config hash {} vs {})",
                p.display(),
                p0.display(),
                s.experiment,
                first.experiment,
                s.config_hash,
                first.config_hash
            );
        }
        for t in &s.trials {
            if trials.insert(t.index, (p.clone(), t.clone())).is_some() {
                bail!(
                    "trial {} (condition `{}`, seed {}) is in more than one shard",
                    t.index,
                    t.condition,
                    t.seed
                );
            }
        }
        for (c, rel) in &s.demos {
            demos.entry(c.clone()).or_insert_with(|| (p.clone(), rel.clone()));
        }
    }
    if let Some(problem) = completeness(&sums, &absent, &trials, first.trials_total)
        && !opts.partial
    {
        return Err(exit::with_code(exit::ExitCode::TrialFailed, anyhow!(problem)));
    }
    // Everything the database step needs is checked before anything is written.
    let dbs = match &opts.db {
        Some(_) => Some(shard_databases(&sums)?),
        None => None,
    };
    let dir = RunDir::create(&opts.out, opts.force)?;
    let r = (|| -> anyhow::Result<Summary> {
        for (p, rel) in demos.values() {
            dir.copy_from(p, rel)?;
        }
        for (p, t) in trials.values() {
            if let Some(rel) = &t.csv {
                dir.copy_from(p, rel)?;
            }
            let learned = format!("trials/{}.learned.json", trial_stem(t));
            if p.join(&learned).exists() {
                dir.copy_from(p, &learned)?;
            }
            let iterations = crate::sweep::iterations_csv(t);
            if p.join(&iterations).exists() {
                dir.copy_from(p, &iterations)?;
            }
        }
        for entry in std::fs::read_dir(p0)? {
            let name = entry?.file_name().to_string_lossy().into_owned();
            if name.starts_with("config") {
                dir.copy_from(p0, &name)?;
            }
        }
        let summary = Summary {
            shard: None,
            demos: demos.iter().map(|(c, (_, rel))| (c.clone(), rel.clone())).collect(),
            trials: trials.into_values().map(|(_, t)| t).collect(),
            interrupted: false,
            ..first.clone()
        };
        write_summary(&dir, &summary)?;
        draw_figures(&dir, &summary, |rel| {
            Series::from_csv(&std::fs::read_to_string(dir.file(rel))?)
                .map_err(|e| anyhow!("{rel}: {e}"))
        })?;
        Ok(summary)
    })();
    let summary = match r {
        Ok(s) => {
            dir.commit()?;
            s
        }
        Err(e) => {
            dir.abandon();
            return Err(e);
        }
    };
    if let (Some(target), Some(dbs)) = (&opts.db, dbs) {
        gather_databases(target, &dbs, &summary, &opts.out).with_context(|| {
            format!(
                "the merged run is in {}, but gathering the shards' trials into {} failed",
                opts.out.display(),
                target.display()
            )
        })?;
    }
    Ok(summary)
}

/// `None` when the shards hold every trial; else a message naming the missing and incomplete
/// shards (or trials) and how to complete the set.
fn completeness(
    sums: &[(PathBuf, Summary)],
    absent: &[PathBuf],
    trials: &BTreeMap<usize, (PathBuf, TrialSummary)>,
    total: usize,
) -> Option<String> {
    let counts: BTreeSet<usize> = sums.iter().map(|(_, s)| s.shard.map_or(1, |x| x.1)).collect();
    let mut lines = Vec::new();
    let mut bad = 0;
    let mut n_shards = None;
    if counts.len() == 1 {
        let n = *counts.first().expect("one count");
        n_shards = Some(n);
        let present: BTreeMap<usize, &(PathBuf, Summary)> =
            sums.iter().map(|x| (x.1.shard.map_or(0, |s| s.0), x)).collect();
        for i in 0..n {
            let want = shard_trials(i, n, total);
            match present.get(&i) {
                None => {
                    bad += 1;
                    let name = shard_dir_name(i, n);
                    let where_ = absent
                        .iter()
                        .find(|p| {
                            p.file_name().is_some_and(|f| f.to_string_lossy().contains(&name))
                        })
                        .map_or_else(
                            || "no directory given".to_string(),
                            |p| format!("{} has no summary.json", p.display()),
                        );
                    lines.push(format!(
                        "  shard {i}/{n}: missing ({where_}); trials {}",
                        list(&want)
                    ));
                }
                Some((p, s)) => {
                    let have: BTreeSet<usize> = s.trials.iter().map(|t| t.index).collect();
                    let lacking: Vec<usize> =
                        want.iter().copied().filter(|k| !have.contains(k)).collect();
                    if s.interrupted || !lacking.is_empty() {
                        bad += 1;
                        lines.push(format!(
                            "  shard {i}/{n}: incomplete ({}: {} of {} trials{}); missing trials {}",
                            p.display(),
                            have.len(),
                            want.len(),
                            if s.interrupted { ", interrupted" } else { "" },
                            list(&lacking)
                        ));
                    }
                }
            }
        }
    }
    let missing: Vec<usize> = (0..total).filter(|i| !trials.contains_key(i)).collect();
    if bad == 0 && missing.is_empty() {
        return None;
    }
    let mut msg = match n_shards {
        Some(n) => format!(
            "{bad} of {n} shards are missing or incomplete ({} of {total} trials present):\n{}\n",
            trials.len(),
            lines.join("\n")
        ),
        None => format!(
            "{} of {total} trials present; missing trial indices: {}\n",
            trials.len(),
            list(&missing)
        ),
    };
    msg.push_str(
        "run them with `compliant run CONFIG --shard I/N --resume --out DIR` for each (a \
         sweep made by `compliant sweep`: the same command with --resume, which reruns only \
         these), or pass --partial to merge what is there",
    );
    if !absent.is_empty() && n_shards.is_none() {
        let _ = write!(
            msg,
            "; no summary.json in {}",
            absent.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    Some(msg)
}

/// The skill database each shard used (from its `timing.json`).
fn shard_databases(sums: &[(PathBuf, Summary)]) -> anyhow::Result<Vec<(PathBuf, PathBuf)>> {
    let mut v = Vec::new();
    for (p, _) in sums {
        let t = p.join("timing.json");
        let text = std::fs::read_to_string(&t).with_context(|| {
            format!("cannot read {} (it names the shard's skill database)", t.display())
        })?;
        let j: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("{}: not JSON", t.display()))?;
        let db = match j.get("db") {
            Some(serde_json::Value::String(s)) => PathBuf::from(s),
            Some(serde_json::Value::Null) => bail!(
                "{} was run without a skill database (--no-db); merge without --db",
                p.display()
            ),
            _ => bail!(
                "{}: no `db` field: this shard was run by an older `compliant`; merge without --db",
                t.display()
            ),
        };
        if !db.exists() {
            bail!("{}: the shard's skill database {} does not exist", t.display(), db.display());
        }
        v.push((p.clone(), db));
    }
    Ok(v)
}

/// Copy the skills and trials of the merged run's trials from the shards' databases into
/// `target`, each trial once (a trial already stored there for this sweep, condition and seed
/// is not stored again), with its output path pointing into the merged run directory.
fn gather_databases(
    target: &Path,
    dbs: &[(PathBuf, PathBuf)],
    merged: &Summary,
    out: &Path,
) -> anyhow::Result<usize> {
    use compliant_skilldb::{SkillStore, SqliteStore};
    let sweep = format!("{}-{}", merged.experiment, merged.config_hash);
    let mut dst = SqliteStore::open(target).map_err(|e| anyhow!("{}: {e}", target.display()))?;
    let same_file = |a: &Path| match (a.canonicalize(), target.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    };
    let outputs: BTreeMap<(String, u64), Option<String>> = merged
        .trials
        .iter()
        .map(|t| {
            (
                (t.condition.clone(), t.seed),
                t.csv.as_ref().map(|r| out.join(r).display().to_string()),
            )
        })
        .collect();
    let mut stored: BTreeSet<(String, u64)> = dst
        .sweep_trials(&sweep)
        .map_err(|e| anyhow!("{e}"))?
        .into_iter()
        .map(|r| (r.trial.condition, r.trial.seed))
        .collect();
    let mut added = 0;
    let mut skills_done = BTreeSet::new();
    for (_, db) in dbs {
        if same_file(db) {
            continue;
        }
        let src = SqliteStore::open_existing(db).map_err(|e| anyhow!("{}: {e}", db.display()))?;
        let recs = src.sweep_trials(&sweep).map_err(|e| anyhow!("{}: {e}", db.display()))?;
        let mut new = Vec::new();
        for r in recs {
            let key = (r.trial.condition.clone(), r.trial.seed);
            let Some(output) = outputs.get(&key) else { continue };
            if !stored.insert(key) {
                continue;
            }
            if skills_done.insert(r.trial.skill.clone()) {
                let skill = src
                    .skill(&r.trial.skill)
                    .map_err(|e| anyhow!("{}: {e}", db.display()))?
                    .ok_or_else(|| anyhow!("{}: no skill `{}`", db.display(), r.trial.skill))?;
                let tags = src.tags(&r.trial.skill).map_err(|e| anyhow!("{e}"))?;
                dst.ensure_skill(&skill, &tags).map_err(|e| anyhow!("{e}"))?;
            }
            let mut t = r.trial;
            t.output.clone_from(output);
            new.push(t);
        }
        added += new.len();
        dst.add_trials(&new).map_err(|e| anyhow!("{}: {e}", target.display()))?;
    }
    Ok(added)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_slices_partition_the_trials() {
        let all: Vec<usize> = (0..4).flat_map(|i| shard_trials(i, 4, 10)).collect();
        let mut sorted = all.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..10).collect::<Vec<_>>());
        assert_eq!(shard_trials(1, 4, 10), vec![1, 5, 9]);
        assert_eq!(
            list(&(0..15).collect::<Vec<_>>()),
            "0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, ... (3 more)"
        );
    }
}
