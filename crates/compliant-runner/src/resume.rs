//! `compliant run --resume`: keep the finished trials of an existing run directory (an
//! interrupted run, or a shard that was stopped) and run only the others.
//!
//! A trial is kept when the existing directory's summary (same experiment, config hash and
//! shard) lists it and its per-tick CSV is there; its files are copied into the new run, so the
//! resumed run directory is the same, byte for byte, as a run that was never interrupted. The
//! database gets only the trials it does not hold yet for this sweep (condition and seed).

use std::path::{Path, PathBuf};

use anyhow::bail;

use crate::outputs::{Summary, TrialSummary};

/// What `--resume` keeps of an existing run directory.
#[derive(Debug)]
pub struct Kept {
    /// The existing run directory.
    pub dir: PathBuf,
    /// Its summary.
    pub summary: Summary,
    /// The finished trials it holds that this run selects, by index.
    pub trials: Vec<TrialSummary>,
}

impl Kept {
    /// Whether the existing run is complete for this selection: nothing to run.
    pub fn complete(&self, selected: usize) -> bool {
        !self.summary.interrupted && self.trials.len() == selected
    }
}

/// Read the existing run directory `out` for `--resume`.
///
/// `Ok(None)` when there is no run there yet (everything runs).
///
/// # Errors
/// `out` exists but is not a run directory, or is a run of another config or shard.
pub fn load(
    out: &Path,
    experiment: &str,
    config_hash: &str,
    shard: Option<(usize, usize)>,
    selected: &[usize],
) -> anyhow::Result<Option<Kept>> {
    let p = out.join("summary.json");
    if !p.exists() {
        if out.exists() && std::fs::read_dir(out).map(|mut d| d.next().is_some()).unwrap_or(true) {
            bail!(
                "--resume: {} exists but holds no run (no summary.json); choose another --out \
                 or replace it with --force",
                out.display()
            );
        }
        return Ok(None);
    }
    let s = Summary::read(&p)?;
    if s.experiment != experiment || s.config_hash != config_hash {
        bail!(
            "--resume: {} holds a run of another config (experiment `{}`, config hash {}; this \
             config: `{experiment}`, {config_hash}); replace it with --force or choose another --out",
            out.display(),
            s.experiment,
            s.config_hash
        );
    }
    if s.shard != shard {
        let f = |x: Option<(usize, usize)>| {
            x.map_or("no shard".to_string(), |(i, n)| format!("shard {i}/{n}"))
        };
        bail!(
            "--resume: {} holds {}, this run is {}; choose another --out",
            out.display(),
            f(s.shard),
            f(shard)
        );
    }
    let trials = s
        .trials
        .iter()
        .filter(|t| selected.contains(&t.index))
        .filter(|t| t.csv.as_ref().is_none_or(|rel| out.join(rel).is_file()))
        .cloned()
        .collect();
    Ok(Some(Kept { dir: out.to_path_buf(), summary: s, trials }))
}
