//! Run directories, the per-trial time series and the run summary.
//!
//! # Design
//! A run is written into a staging directory `.<name>.partial-<pid>` beside the final one, every
//! file through [`compliant_data::write_atomic`] (temporary file, fsync, rename), and the staging
//! directory is renamed to the run directory only when everything is written: a run directory
//! is never half-written, and an existing one is replaced only with `--force` (or `--resume`,
//! which keeps its finished trials). A run stopped by SIGINT/SIGTERM commits the trials that
//! finished as a consistent run directory whose summary says `interrupted` (see
//! `crate::interrupt`); the staging directory is removed on every path except SIGKILL.
//!
//! The summary ([`Summary`]) holds no wall-clock times (those go to `timing.json`), so two runs
//! of one config and seed, or a merge of shards and the unsharded run, give identical files.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use compliant_robot::{Metric, SceneReport};
use serde::{Deserialize, Serialize};

use crate::exit::{ExitCode, ResultExt};

/// Version of `summary.json`.
pub const SUMMARY_FORMAT_VERSION: u32 = 1;

/// A run directory being written.
#[derive(Debug)]
pub struct RunDir {
    /// Final location.
    pub path: PathBuf,
    /// Staging location (renamed to `path` by [`RunDir::commit`]).
    pub staging: PathBuf,
    force: bool,
}

impl RunDir {
    /// Start writing a run into `path`.
    ///
    /// # Errors
    /// When `path` exists and `force` is false, or the staging directory cannot be made.
    pub fn create(path: &Path, force: bool) -> anyhow::Result<Self> {
        if path.exists() && !force {
            bail!(
                "run directory {} exists; pass --force to replace it, or choose another with --out",
                path.display()
            );
        }
        let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let name =
            path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or("run".into());
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging).ok();
        }
        std::fs::create_dir_all(&staging)
            .with_context(|| format!("cannot create {}", staging.display()))
            .exit_code(ExitCode::Failure)?;
        Ok(Self { path: path.to_path_buf(), staging, force })
    }

    /// Path of a file inside the staging directory.
    pub fn file(&self, rel: &str) -> PathBuf {
        self.staging.join(rel)
    }

    /// Write one file atomically inside the run.
    ///
    /// # Errors
    /// I/O errors.
    pub fn write(&self, rel: &str, bytes: &[u8]) -> anyhow::Result<()> {
        let path = self.file(rel);
        let dir = path.parent().unwrap_or(&self.staging);
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        compliant_data::write_atomic(&path, bytes)
            .with_context(|| format!("cannot write {}", path.display()))
            .exit_code(ExitCode::Failure)
    }

    /// Copy the file `rel` of the run directory `from` into this run, at the same `rel`.
    ///
    /// # Errors
    /// I/O errors, with the path.
    pub fn copy_from(&self, from: &Path, rel: &str) -> anyhow::Result<()> {
        let bytes = std::fs::read(from.join(rel))
            .with_context(|| format!("cannot read {}", from.join(rel).display()))?;
        self.write(rel, &bytes)
    }

    /// Move the finished run into place (replacing an old one only with `force`).
    ///
    /// # Errors
    /// I/O errors, or a run directory that appeared meanwhile without `force`.
    pub fn commit(self) -> anyhow::Result<PathBuf> {
        self.commit_inner().exit_code(ExitCode::Failure)
    }

    fn commit_inner(self) -> anyhow::Result<PathBuf> {
        // An old run directory is moved aside first and removed only once the new one is in
        // place, so at every moment one complete run directory exists.
        let mut old = None;
        if self.path.exists() {
            if !self.force {
                bail!("run directory {} appeared while running; not replaced", self.path.display());
            }
            let aside = self.staging.with_file_name(
                self.staging.file_name().map_or_else(String::new, |n| {
                    n.to_string_lossy().replacen(".partial-", ".old-", 1)
                }),
            );
            std::fs::rename(&self.path, &aside)
                .with_context(|| format!("cannot move the old {} aside", self.path.display()))?;
            old = Some(aside);
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.path) {
            if let Some(aside) = &old {
                std::fs::rename(aside, &self.path).ok();
            }
            return Err(e)
                .with_context(|| format!("cannot move the run to {}", self.path.display()));
        }
        if let Some(aside) = old {
            std::fs::remove_dir_all(&aside)
                .with_context(|| format!("cannot remove the old run {}", aside.display()))?;
        }
        let parent = self.path.parent().filter(|p| !p.as_os_str().is_empty());
        compliant_data::atomic::sync_dir(parent.unwrap_or(Path::new(".")))
            .with_context(|| format!("cannot flush the directory of {}", self.path.display()))?;
        Ok(self.path.clone())
    }

    /// Drop the staging directory (after a failure).
    pub fn abandon(self) {
        std::fs::remove_dir_all(&self.staging).ok();
    }
}

/// Outcome of one trial (one condition, one seed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialSummary {
    /// Index in the full (unsharded) trial list.
    pub index: usize,
    /// Condition name.
    pub condition: String,
    /// Seed.
    pub seed: u64,
    /// Control-space DOF names.
    pub dofs: Vec<String>,
    /// Per-DOF position RMSE against the demonstration, control-space units.
    pub rmse: Vec<f64>,
    /// Per-axis (x, y, z) tool position RMSE against the demonstration \[m\].
    pub tool_rmse: [f64; 3],
    /// Per-axis largest tool position error against the demonstration over the trial \[m\].
    #[serde(default)]
    pub tool_max_error: [f64; 3],
    /// Per-DOF force tracking RMSE, sensed (filtered) against desired \[N; N m for joint
    /// DOFs\].
    pub force_rmse: Vec<f64>,
    /// Fraction of pen-down ticks with contact (tasks with a desired force), else `None`.
    pub contact_kept: Option<f64>,
    /// The scene's own metrics (caught, rebound, ...).
    pub scene: SceneReport,
    /// Mean stiffness, damping and feedforward per DOF over the contact phase (or the whole
    /// trial without contact): `k_s`, `k_d`, `f`.
    pub means: BTreeMap<String, Vec<f64>>,
    /// Per-tick CSV, relative to the run directory.
    pub csv: Option<String>,
    /// Error that stopped the trial early (divergence), if any.
    pub error: Option<String>,
    /// The safe stop of the trial (`[safety]`): why and at which tick of the last reproduction;
    /// the trial ends when the safe behaviour's ramp is complete.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safe_stop: Option<compliant_control::SafeStop>,
    /// With `iterations > 1`: the tool RMSE (x, y, z) \[m\] of each reproduction, each starting
    /// from the profiles the previous one learned.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub iterations: Vec<[f64; 3]>,
}

/// The run's summary (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// [`SUMMARY_FORMAT_VERSION`].
    pub format_version: u32,
    /// Experiment name.
    pub experiment: String,
    /// Hash of the resolved configs of every condition (shards of one sweep share it).
    pub config_hash: String,
    /// Number of trials in the full sweep.
    pub trials_total: usize,
    /// `(index, count)` for a shard, `None` for a full or merged run.
    pub shard: Option<(usize, usize)>,
    /// Condition names in config order.
    pub conditions: Vec<String>,
    /// Demonstration series (CSV, relative) of each condition run here.
    pub demos: BTreeMap<String, String>,
    /// How figures are drawn (so `merge` draws the same ones).
    pub figures: FigureSettings,
    /// The trials of this run, by index.
    pub trials: Vec<TrialSummary>,
    /// The run was interrupted (SIGINT/SIGTERM): it holds only the trials that finished, and
    /// `compliant run --resume` runs the rest. Not written when false, so a complete run's
    /// file is the same as before this field existed.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub interrupted: bool,
}

impl Summary {
    /// Read a `summary.json`.
    ///
    /// # Errors
    /// Unreadable or malformed file, or a different format version.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let s: Summary = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a run summary", path.display()))?;
        if s.format_version != SUMMARY_FORMAT_VERSION {
            bail!(
                "{}: summary format {} (this build reads {SUMMARY_FORMAT_VERSION})",
                path.display(),
                s.format_version
            );
        }
        Ok(s)
    }

    /// The Markdown table of the run (`summary.md`).
    pub fn markdown(&self) -> String {
        let mut out = format!("# {}\n\n", self.experiment);
        let scene_keys: Vec<String> = {
            let mut k: Vec<String> =
                self.trials.iter().flat_map(|t| t.scene.keys().cloned()).collect();
            k.sort();
            k.dedup();
            k
        };
        let dofs = self.trials.first().map(|t| t.dofs.clone()).unwrap_or_default();
        let mut header = vec!["condition".to_string(), "seed".into()];
        header.extend(["x", "y", "z"].iter().map(|a| format!("RMSE {a} [cm]")));
        let joints = dofs.len() != 3 || dofs.iter().zip(["x", "y", "z"]).any(|(d, a)| d != a);
        if joints {
            header.push("RMSE joints [rad] (max)".into());
        }
        let any_force = self.trials.iter().any(|t| t.force_rmse.iter().any(|v| *v > 0.0));
        if any_force {
            // Joint-space runs measure joint torques.
            header.push(
                if joints { "torque RMSE [N m] (per joint)" } else { "force RMSE [N] (per DOF)" }
                    .into(),
            );
        }
        if self.trials.iter().any(|t| t.contact_kept.is_some()) {
            header.push("contact kept".into());
        }
        header.extend(scene_keys.iter().cloned());
        out.push_str(&format!("| {} |\n", header.join(" | ")));
        out.push_str(&format!("|{}\n", "---|".repeat(header.len())));
        for t in &self.trials {
            let mut row = vec![t.condition.clone(), t.seed.to_string()];
            row.extend(t.tool_rmse.iter().map(|v| format!("{:.2}", v * 100.0)));
            if header.iter().any(|h| h.starts_with("RMSE joints")) {
                row.push(format!("{:.4}", t.rmse.iter().cloned().fold(0.0, f64::max)));
            }
            if any_force {
                row.push(
                    t.force_rmse.iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>().join(", "),
                );
            }
            if header.iter().any(|h| h == "contact kept") {
                row.push(t.contact_kept.map(|c| format!("{:.1} %", c * 100.0)).unwrap_or_default());
            }
            for k in &scene_keys {
                row.push(match t.scene.get(k) {
                    Some(Metric::Flag(b)) => {
                        if *b {
                            "yes".into()
                        } else {
                            "no".into()
                        }
                    }
                    Some(Metric::Value(v)) => format!("{v:.4}"),
                    None => String::new(),
                });
            }
            if let Some(e) = &t.error {
                row[0] = format!("{} (stopped: {e})", row[0]);
            }
            if let Some(s) = &t.safe_stop {
                row[0] = format!("{} ({s})", row[0]);
            }
            out.push_str(&format!("| {} |\n", row.join(" | ")));
        }
        if self.interrupted {
            out.push_str(&format!(
                "\nInterrupted: {} trials of this run finished; `compliant run CONFIG --resume` \
                 runs the rest.\n",
                self.trials.len()
            ));
        }
        out
    }
}

/// A table of named columns of `f64` (a per-tick CSV in memory).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<f64>>,
}

impl Series {
    /// Index of a column.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// A column's values (empty when absent).
    pub fn col(&self, name: &str) -> Vec<f64> {
        match self.index(name) {
            Some(i) => self.rows.iter().map(|r| r[i]).collect(),
            None => Vec::new(),
        }
    }

    /// CSV text; numbers use Rust's shortest round-trip form, so reading back is exact.
    pub fn to_csv(&self) -> String {
        let mut s = self.columns.join(",");
        s.push('\n');
        for r in &self.rows {
            let mut first = true;
            for v in r {
                if !first {
                    s.push(',');
                }
                first = false;
                s.push_str(&v.to_string());
            }
            s.push('\n');
        }
        s
    }

    /// Parse CSV text written by [`Series::to_csv`].
    ///
    /// # Errors
    /// A message with the line of the first bad cell.
    pub fn from_csv(text: &str) -> Result<Self, String> {
        let mut lines = text.lines();
        let columns: Vec<String> =
            lines.next().ok_or("empty file")?.split(',').map(str::to_string).collect();
        let mut rows = Vec::new();
        for (i, l) in lines.enumerate() {
            if l.is_empty() {
                continue;
            }
            let r: Result<Vec<f64>, _> = l.split(',').map(str::parse::<f64>).collect();
            let r = r.map_err(|e| format!("line {}: {e}", i + 2))?;
            if r.len() != columns.len() {
                return Err(format!(
                    "line {}: {} cells, header has {}",
                    i + 2,
                    r.len(),
                    columns.len()
                ));
            }
            rows.push(r);
        }
        Ok(Self { columns, rows })
    }
}

/// Figure settings carried in the summary so that `merge` draws the same figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FigureSettings {
    /// Draw figures at all.
    pub enabled: bool,
    /// Moving-average window for forces.
    pub force_window: usize,
    /// Which figures.
    pub plots: Option<Vec<String>>,
    /// Conditions generated by sweeps (not drawn in the per-condition figures).
    pub swept: Vec<String>,
    /// `[outputs] figure_style` (absent: the default, `column`).
    #[serde(default, skip_serializing_if = "crate::plots::FigureStyle::is_default")]
    pub style: crate::plots::FigureStyle,
    /// The conditions' descriptions shown in the legends (only those that have one).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub descriptions: BTreeMap<String, String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_csv_round_trip_is_exact() {
        let s = Series {
            columns: vec!["t".into(), "x".into()],
            rows: vec![vec![0.1, 1.0 / 3.0], vec![0.2, -2.5e-17]],
        };
        assert_eq!(Series::from_csv(&s.to_csv()).unwrap(), s);
    }

    #[test]
    fn existing_run_dir_needs_force() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("run");
        let d = RunDir::create(&p, false).unwrap();
        d.write("a.txt", b"1").unwrap();
        d.commit().unwrap();
        assert_eq!(std::fs::read(p.join("a.txt")).unwrap(), b"1");
        let e = RunDir::create(&p, false).unwrap_err().to_string();
        assert!(e.contains("--force"), "{e}");
        let d = RunDir::create(&p, true).unwrap();
        d.write("b.txt", b"2").unwrap();
        d.commit().unwrap();
        assert!(!p.join("a.txt").exists() && p.join("b.txt").exists());
        let leftovers: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert_eq!(leftovers.len(), 1, "no staging directory or temp file is left");
    }
}
