//! `compliant sweep`: the files that run a sweep's shards on a cluster and merge them.
//!
//! # Design
//! A sweep directory (default `runs/<name>.sweep/`) holds everything of one sharded sweep:
//!
//! | file | what |
//! |---|---|
//! | `shards.sbatch` | SLURM: a job array, task `I` runs `compliant run CONFIG --shard I/N` with `--jobs $SLURM_CPUS_PER_TASK` |
//! | `merge.sbatch` | SLURM: `compliant merge` of the shards (into the run directory and the skill database) |
//! | `submit.sh` | SLURM: submits the array, then the merge with `--dependency=afterok` on it |
//! | `local.sh` | the same without SLURM: every shard (a few at a time), then the merge |
//! | `job.yaml`, `merge.yaml`, `submit-k8s.sh` | Kubernetes: an Indexed Job (`JOB_COMPLETION_INDEX` is the shard), the merge Job, and the `kubectl` commands |
//! | `shard-I-of-N/` | shard `I`'s run directory |
//! | `shard-I-of-N.db` | shard `I`'s skill database (one per shard: SQLite's WAL does not work on a network file system) |
//! | `logs/` | the jobs' output |
//!
//! Every shard runs with `--resume`, so a rerun of the array (or of one task) runs only the
//! trials that are not finished; `compliant sweep --resume` writes an array of only the shards
//! that are missing or incomplete. Paths in the SLURM scripts are absolute (the jobs `cd` to
//! the directory `compliant sweep` ran in); in the Kubernetes manifests they are relative to the
//! volume mounted as the working directory.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};

use crate::exit::ResultExt;
use crate::experiment::Experiment;
use crate::shards::{ShardState, shard_dir_name, shard_state};
use crate::sweep::config_hash;

/// Which cluster the files are for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// SLURM (`sbatch`).
    Slurm,
    /// Kubernetes (`kubectl`).
    Kubernetes,
}

/// Options of `compliant sweep`.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// SLURM or Kubernetes.
    pub target: Target,
    /// Number of shards (default: the number of trials, at most 8).
    pub shards: Option<usize>,
    /// Sweep directory (default `runs/<name>.sweep`).
    pub dir: Option<PathBuf>,
    /// Merged run directory (default `runs/<name>`).
    pub out: Option<PathBuf>,
    /// Skill database the merge gathers the trials into (default: `outputs.db`, else
    /// `$COMPLIANT_DB`, else `./compliant.db`).
    pub db: Option<PathBuf>,
    /// Store nothing in a database.
    pub no_db: bool,
    /// CPUs per shard (its `--jobs`).
    pub cpus: usize,
    /// SLURM partition.
    pub partition: Option<String>,
    /// SLURM time limit per shard (`--time`, e.g. `1:00:00`).
    pub time: Option<String>,
    /// SLURM memory per shard (`--mem`, e.g. `4G`).
    pub mem: Option<String>,
    /// SLURM account.
    pub account: Option<String>,
    /// Kubernetes: container image with `compliant` on its `PATH`.
    pub image: String,
    /// Kubernetes: persistent volume claim holding the config and the sweep directory.
    pub pvc: String,
    /// Kubernetes: pods at once (default: all shards).
    pub parallelism: Option<usize>,
    /// The `compliant` binary the jobs run (default: this executable for SLURM, `compliant`
    /// for Kubernetes).
    pub bin: Option<PathBuf>,
    /// Only the shards that are missing or incomplete.
    pub resume: bool,
    /// Start over: remove the sweep directory's shard results first.
    pub force: bool,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            target: Target::Slurm,
            shards: None,
            dir: None,
            out: None,
            db: None,
            no_db: false,
            cpus: 1,
            partition: None,
            time: None,
            mem: None,
            account: None,
            image: "compliant:latest".into(),
            pvc: "compliant-data".into(),
            parallelism: None,
            bin: None,
            resume: false,
            force: false,
        }
    }
}

/// What `compliant sweep` wrote.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    /// The sweep directory.
    pub dir: PathBuf,
    /// Number of shards.
    pub shards: usize,
    /// Number of trials.
    pub trials: usize,
    /// Shards the array runs (all, or with `--resume` those missing or incomplete).
    pub to_run: Vec<usize>,
    /// The submit script (`submit.sh` or `submit-k8s.sh`).
    pub submit: PathBuf,
    /// The merged run directory.
    pub out: PathBuf,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Quote a string for a POSIX shell (single quotes unless it is plain).
pub fn sh_quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c)) {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn q(p: &Path) -> String {
    sh_quote(&p.display().to_string())
}

/// A name fit for a Kubernetes object (lower case, digits, `-`; at most 50 characters).
fn k8s_name(s: &str) -> String {
    let mut n: String = s
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' })
        .collect();
    n = n.trim_matches('-').to_string();
    n.truncate(50);
    let n = n.trim_end_matches('-').to_string();
    if n.is_empty() { "compliant".into() } else { n }
}

/// The SLURM `--array` list: `0-3`, or `1,4-6` for a subset.
pub fn array_spec(ids: &[usize]) -> String {
    let mut out = Vec::new();
    let mut k = 0;
    while k < ids.len() {
        let mut j = k;
        while j + 1 < ids.len() && ids[j + 1] == ids[j] + 1 {
            j += 1;
        }
        out.push(if j == k { ids[k].to_string() } else { format!("{}-{}", ids[k], ids[j]) });
        k = j + 1;
    }
    out.join(",")
}

fn abs(p: &Path) -> anyhow::Result<PathBuf> {
    std::path::absolute(p).with_context(|| format!("cannot make {} absolute", p.display()))
}

/// `p` relative to `base` (both absolute), when it is inside it.
fn relative_to(p: &Path, base: &Path) -> Option<PathBuf> {
    p.strip_prefix(base).ok().map(Path::to_path_buf)
}

/// Write the files of a sharded sweep of `config` (see the module docs).
///
/// # Errors
/// Config errors; a sweep directory that already holds shard results (without `resume` or
/// `force`); shard results of another config; I/O errors.
pub fn plan(config: &Path, opts: &SweepOptions) -> anyhow::Result<SweepPlan> {
    let exp = Experiment::load(config).map_err(|e| anyhow!(e))?;
    exp.check().map_err(|e| anyhow!(e))?;
    let total = exp.trials.len();
    let n = opts.shards.unwrap_or(total.min(8)).max(1);
    if n > total {
        bail!("--shards {n}: the sweep has only {total} trials (at most one shard per trial)");
    }
    if opts.cpus == 0 {
        bail!("--cpus must be at least 1");
    }
    let cwd = std::env::current_dir().context("cannot read the working directory")?;
    let name = exp.name().to_string();
    let stem: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '.' { c } else { '_' })
        .collect();
    let dir = abs(&opts
        .dir
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("{stem}.sweep"))))?;
    let out = abs(&opts.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&stem)))?;
    let config_abs = abs(config)?;
    let db = if opts.no_db
        || exp.configs[0].outputs.db.as_ref().is_some_and(|p| p.as_os_str().is_empty())
    {
        None
    } else {
        Some(abs(&compliant_skilldb::resolve_db_path(
            opts.db.as_deref().or(exp.configs[0].outputs.db.as_deref()),
        ))?)
    };
    let hash = config_hash(&exp)?;

    // Which shards to run.
    let mut states = Vec::with_capacity(n);
    for i in 0..n {
        let d = dir.join(shard_dir_name(i, n));
        states.push(shard_state(&d, (i, n), &name, &hash, total).with_context(|| {
            format!(
                "{} holds results that are not this sweep's; pass --force to start over",
                dir.display()
            )
        })?);
    }
    let started: Vec<usize> = (0..n)
        .filter(|i| {
            states[*i] != ShardState::Missing
                || dir.join(format!("{}.db", shard_dir_name(*i, n))).exists()
        })
        .collect();
    let to_run: Vec<usize> = if opts.force {
        for i in 0..n {
            let d = dir.join(shard_dir_name(i, n));
            if d.exists() {
                std::fs::remove_dir_all(&d)
                    .with_context(|| format!("cannot remove {}", d.display()))?;
            }
            let f = dir.join(format!("{}.db", shard_dir_name(i, n)));
            for ext in ["", "-wal", "-shm"] {
                let f = PathBuf::from(format!("{}{ext}", f.display()));
                if f.exists() {
                    std::fs::remove_file(&f)
                        .with_context(|| format!("cannot remove {}", f.display()))?;
                }
            }
        }
        (0..n).collect()
    } else if opts.resume {
        (0..n).filter(|i| states[*i] != ShardState::Complete).collect()
    } else {
        if !started.is_empty() {
            bail!(
                "{} already holds results of this sweep (shards {}); pass --resume to run only \
                 the missing and incomplete shards, or --force to start over",
                dir.display(),
                array_spec(&started)
            );
        }
        (0..n).collect()
    };
    if out.exists() && !opts.force && !opts.resume {
        bail!(
            "run directory {} exists; pass --force to replace it, or choose another with --out",
            out.display()
        );
    }
    std::fs::create_dir_all(dir.join("logs"))
        .with_context(|| format!("cannot create {}", dir.join("logs").display()))?;

    let shard_dirs: Vec<PathBuf> = (0..n).map(|i| dir.join(shard_dir_name(i, n))).collect();
    let mut files = Vec::new();
    let mut write = |name: &str, text: &str| -> anyhow::Result<PathBuf> {
        let p = dir.join(name);
        compliant_data::write_atomic(&p, text.as_bytes())
            .with_context(|| format!("cannot write {}", p.display()))
            .exit_code(crate::exit::ExitCode::Failure)?;
        files.push(p.clone());
        Ok(p)
    };
    let header = format!(
        "# Sweep `{name}` ({}): {total} trials in {n} shards, trial k in shard k mod {n}.\n\
         # Written by `compliant sweep`; see docs/experiments.md, \"Running on a cluster\".\n",
        config_abs.display()
    );
    let submit = match opts.target {
        Target::Slurm => {
            let bin = match &opts.bin {
                Some(b) => b.clone(),
                None => std::env::current_exe().context("cannot find this executable")?,
            };
            let bin = if bin.components().count() > 1 { abs(&bin)? } else { bin };
            let mut common = String::new();
            for (k, v) in
                [("partition", &opts.partition), ("time", &opts.time), ("account", &opts.account)]
            {
                if let Some(v) = v {
                    let _ = writeln!(common, "#SBATCH --{k}={v}");
                }
            }
            let mut shards = format!(
                "#!/bin/bash\n{header}# Task I of the job array runs shard I; submit with submit.sh beside this file.\n"
            );
            let _ = writeln!(shards, "#SBATCH --job-name={}-shards", k8s_name(&name));
            let _ = writeln!(
                shards,
                "#SBATCH --array={}",
                array_spec(if to_run.is_empty() { &[0] } else { &to_run })
            );
            let _ = writeln!(shards, "#SBATCH --cpus-per-task={}", opts.cpus);
            if let Some(m) = &opts.mem {
                let _ = writeln!(shards, "#SBATCH --mem={m}");
            }
            shards.push_str(&common);
            let _ =
                writeln!(shards, "#SBATCH --output={}", dir.join("logs/shard-%a.out").display());
            let shard_db = match &db {
                Some(_) => format!("--db {}/shard-\"$i\"-of-{n}.db", q(&dir)),
                None => "--no-db".into(),
            };
            let _ = write!(
                shards,
                "set -euo pipefail\ncd {}\ni=${{SLURM_ARRAY_TASK_ID:?run by sbatch, or set SLURM_ARRAY_TASK_ID}}\n\
                 exec {} run {} \\\n    \
                 --shard \"$i/{n}\" --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --resume \\\n    \
                 --out {}/shard-\"$i\"-of-{n} \\\n    {shard_db}\n",
                q(&cwd),
                q(&bin),
                q(&config_abs),
                q(&dir),
            );
            write("shards.sbatch", &shards)?;

            let mut merge = format!(
                "#!/bin/bash\n{header}# The merge job: after every shard succeeded (submit.sh submits it with afterok).\n"
            );
            let _ = writeln!(merge, "#SBATCH --job-name={}-merge", k8s_name(&name));
            let _ = writeln!(merge, "#SBATCH --cpus-per-task=1");
            merge.push_str(&common);
            let _ = writeln!(merge, "#SBATCH --output={}", dir.join("logs/merge.out").display());
            let _ = write!(merge, "set -euo pipefail\ncd {}\nexec {} merge", q(&cwd), q(&bin));
            for d in &shard_dirs {
                let _ = write!(merge, " \\\n    {}", q(d));
            }
            let _ = write!(merge, " \\\n    --out {} --force", q(&out));
            if let Some(db) = &db {
                let _ = write!(merge, " --db {}", q(db));
            }
            merge.push('\n');
            write("merge.sbatch", &merge)?;

            let mut submit = format!(
                "#!/bin/bash\n{header}# Submits the shards as a job array and the merge once every shard succeeded\n\
                 # (afterok; a failed shard cancels the merge). Arguments go to the merge's sbatch:\n\
                 # `bash submit.sh --wait` returns when the merge has finished, with its exit code\n\
                 # (4 when SLURM cancelled it because a shard failed).\n\
                 set -euo pipefail\nhere=$(cd \"$(dirname \"$0\")\" && pwd)\nmkdir -p {}\n",
                q(&dir.join("logs"))
            );
            if to_run.is_empty() {
                submit.push_str(
                    "# Every shard is complete: only the merge.\narray=\"\"\n\
                     merge=$(sbatch --parsable \"$@\" \"$here/merge.sbatch\")\n",
                );
            } else {
                let _ = write!(
                    submit,
                    "array=$(sbatch --parsable \"$here/shards.sbatch\")\narray=${{array%%;*}}\n\
                     echo \"shards: job array $array (tasks {})\"\n\
                     merge=$(sbatch --parsable --dependency=afterok:\"$array\" --kill-on-invalid-dep=yes \"$@\" \"$here/merge.sbatch\")\n",
                    array_spec(&to_run)
                );
            }
            // `sbatch --wait` exits 0 for a job that SLURM cancelled because its afterok could
            // not be satisfied (a shard failed; measured with slurm 22.05): ask for its state.
            let _ = write!(
                submit,
                "merge=${{merge%%;*}}\necho \"merge: job $merge\"\n\
                 for a in \"$@\"; do\n  [ \"$a\" = --wait ] || continue\n  \
                 state=$(scontrol -o show job \"$merge\" 2>/dev/null | sed -n 's/.* JobState=\\([A-Z_]*\\).*/\\1/p' || true)\n  \
                 if [ -n \"$state\" ] && [ \"$state\" != COMPLETED ]; then\n    \
                 echo \"error: the merge job $merge did not run to completion ($state); shard tasks:\" >&2\n    \
                 [ -z \"$array\" ] || scontrol -o show job \"$array\" 2>/dev/null \\\n      \
                 | sed -n 's/.* ArrayTaskId=\\([0-9]*\\) .* JobState=\\([A-Z_]*\\) .* ExitCode=\\([0-9:]*\\).*/  shard \\1: \\2 (exit code \\3)/p' >&2 || true\n    \
                 echo \"logs in {}; run \\`compliant sweep\\` again with the same options and --resume --submit to rerun only the shards that did not complete\" >&2\n    \
                 exit 4\n  fi\ndone\n",
                dir.join("logs").display()
            );
            let p = write("submit.sh", &submit)?;

            let mut local = format!(
                "#!/bin/bash\n{header}# The same without SLURM: every shard, P at a time (`bash local.sh P`, default 1),\n\
                 # each with {} threads, then the merge.\n\
                 set -euo pipefail\nhere=$(cd \"$(dirname \"$0\")\" && pwd)\n",
                opts.cpus
            );
            if !to_run.is_empty() {
                let _ = write!(
                    local,
                    "printf '%s\\n' {} | xargs -P \"${{1:-1}}\" -I{{}} \\\n    env SLURM_ARRAY_TASK_ID={{}} SLURM_CPUS_PER_TASK={} bash \"$here/shards.sbatch\"\n",
                    to_run.iter().map(ToString::to_string).collect::<Vec<_>>().join(" "),
                    opts.cpus
                );
            }
            local.push_str("bash \"$here/merge.sbatch\"\n");
            write("local.sh", &local)?;
            p
        }
        Target::Kubernetes => {
            let rel = |p: &Path, what: &str| -> anyhow::Result<String> {
                relative_to(p, &cwd).map(|r| r.display().to_string()).ok_or_else(|| {
                    anyhow!(
                        "--k8s: the {what} {} is not inside the working directory {} (the \
                         volume the pods mount); run `compliant sweep` from a directory that \
                         holds it",
                        p.display(),
                        cwd.display()
                    )
                })
            };
            let bin = opts.bin.clone().unwrap_or_else(|| PathBuf::from("compliant"));
            let cfg = rel(&config_abs, "config")?;
            let d = rel(&dir, "sweep directory")?;
            let o = rel(&out, "merged run directory")?;
            let db_rel = db.as_ref().map(|p| rel(p, "skill database")).transpose()?;
            let kname = k8s_name(&name);
            let shard_db = match &db {
                Some(_) => format!("--db {}/shard-\"$i\"-of-{n}.db", sh_quote(&d)),
                None => "--no-db".into(),
            };
            let shard_cmd = format!(
                "i=$JOB_COMPLETION_INDEX; exec {} run {} --shard \"$i/{n}\" --out {}/shard-\"$i\"-of-{n} {shard_db} --jobs {} --resume",
                q(&bin),
                sh_quote(&cfg),
                sh_quote(&d),
                opts.cpus
            );
            let mut merge_cmd = format!("exec {} merge", q(&bin));
            for i in 0..n {
                let _ = write!(merge_cmd, " {}/{}", sh_quote(&d), shard_dir_name(i, n));
            }
            let _ = write!(merge_cmd, " --out {} --force", sh_quote(&o));
            if let Some(db) = &db_rel {
                let _ = write!(merge_cmd, " --db {}", sh_quote(db));
            }
            let pod = |cmd: &str, cpus: usize| {
                serde_json::json!({
                    "restartPolicy": "Never",
                    "terminationGracePeriodSeconds": 60,
                    "containers": [{
                        "name": "compliant",
                        "image": opts.image,
                        "workingDir": "/data",
                        "command": ["sh", "-c", cmd],
                        "resources": {
                            "requests": {"cpu": cpus.to_string()},
                            "limits": {"cpu": cpus.to_string()},
                        },
                        "volumeMounts": [{"name": "data", "mountPath": "/data"}],
                    }],
                    "volumes": [{"name": "data", "persistentVolumeClaim": {"claimName": opts.pvc}}],
                })
            };
            let job = serde_json::json!({
                "apiVersion": "batch/v1",
                "kind": "Job",
                "metadata": {"name": format!("{kname}-shards")},
                "spec": {
                    "completionMode": "Indexed",
                    "completions": n,
                    "parallelism": opts.parallelism.unwrap_or(n).clamp(1, n),
                    "backoffLimit": n,
                    "template": {"spec": pod(&shard_cmd, opts.cpus)},
                },
            });
            let merge = serde_json::json!({
                "apiVersion": "batch/v1",
                "kind": "Job",
                "metadata": {"name": format!("{kname}-merge")},
                "spec": {
                    "backoffLimit": 0,
                    "template": {"spec": pod(&merge_cmd, 1)},
                },
            });
            let note = format!(
                "{header}# The pods mount the volume claim `{}` at /data, their working directory: it must hold\n\
                 # the config and the sweep directory at the same relative paths as here.\n",
                opts.pvc
            );
            write(
                "job.yaml",
                &format!(
                    "{note}# Pod I of the Indexed Job runs shard I (JOB_COMPLETION_INDEX).\n{}",
                    to_yaml(&job)
                ),
            )?;
            write(
                "merge.yaml",
                &format!(
                    "{note}# The merge: apply after the shards' Job is complete (submit-k8s.sh does).\n{}",
                    to_yaml(&merge)
                ),
            )?;
            let submit = format!(
                "#!/bin/sh\n{header}# Runs the shards' Indexed Job, waits for it to complete, then runs the merge Job.\n\
                 set -eu\nhere=$(cd \"$(dirname \"$0\")\" && pwd)\n\
                 kubectl delete job {kname}-shards {kname}-merge --ignore-not-found\n\
                 kubectl apply -f \"$here/job.yaml\"\n\
                 kubectl wait --for=condition=complete --timeout=-1s job/{kname}-shards\n\
                 kubectl apply -f \"$here/merge.yaml\"\n\
                 kubectl wait --for=condition=complete --timeout=-1s job/{kname}-merge\n"
            );
            write("submit-k8s.sh", &submit)?
        }
    };
    Ok(SweepPlan { dir, shards: n, trials: total, to_run, submit, out, files })
}

/// Run the plan's submit script (`sbatch` or `kubectl` must be on the `PATH`), passing `args`
/// to the merge's `sbatch` (e.g. `--wait`).
///
/// # Errors
/// The submitting tool is missing, or the script fails.
pub fn submit(plan: &SweepPlan, target: Target, args: &[String]) -> anyhow::Result<()> {
    let tool = match target {
        Target::Slurm => "sbatch",
        Target::Kubernetes => "kubectl",
    };
    let found = std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(tool).is_file()));
    if !found {
        bail!(
            "--submit: `{tool}` is not on the PATH (not a {} login node?); the files are in {}: \
             submit {} from a machine that has it, or run `bash {}` to run the sweep here",
            if target == Target::Slurm { "SLURM" } else { "Kubernetes" },
            plan.dir.display(),
            plan.submit.display(),
            plan.dir.join("local.sh").display()
        );
    }
    let status = std::process::Command::new("bash")
        .arg(&plan.submit)
        .args(args)
        .status()
        .with_context(|| format!("cannot run {}", plan.submit.display()))?;
    if !status.success() {
        let e = anyhow!("{} failed ({status})", plan.submit.display());
        // 4 from submit.sh: the merge did not run to completion (a shard failed).
        return Err(if status.code() == Some(4) {
            crate::exit::with_code(crate::exit::ExitCode::TrialFailed, e)
        } else {
            e
        });
    }
    Ok(())
}

/// A JSON value as block-style YAML (strings double-quoted, which YAML reads as JSON strings).
pub fn to_yaml(v: &serde_json::Value) -> String {
    fn scalar(v: &serde_json::Value) -> String {
        match v {
            serde_json::Value::String(s) => serde_json::to_string(s).expect("a string serializes"),
            other => other.to_string(),
        }
    }
    fn is_block(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Object(m) => !m.is_empty(),
            serde_json::Value::Array(a) => !a.is_empty(),
            _ => false,
        }
    }
    fn emit(v: &serde_json::Value, indent: usize, out: &mut String) {
        let pad = " ".repeat(indent);
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    if is_block(x) {
                        let _ = writeln!(out, "{pad}{k}:");
                        let inner = if x.is_array() { indent } else { indent + 2 };
                        emit(x, inner, out);
                    } else {
                        let _ = writeln!(out, "{pad}{k}: {}", empty_or_scalar(x));
                    }
                }
            }
            serde_json::Value::Array(a) => {
                for x in a {
                    if is_block(x) {
                        let mut sub = String::new();
                        emit(x, indent + 2, &mut sub);
                        // The first line of the item goes after the dash.
                        let sub = sub.trim_start_matches(' ');
                        let _ = write!(out, "{pad}- {sub}");
                    } else {
                        let _ = writeln!(out, "{pad}- {}", empty_or_scalar(x));
                    }
                }
            }
            other => {
                let _ = writeln!(out, "{pad}{}", scalar(other));
            }
        }
    }
    fn empty_or_scalar(v: &serde_json::Value) -> String {
        match v {
            serde_json::Value::Object(_) => "{}".into(),
            serde_json::Value::Array(_) => "[]".into(),
            other => scalar(other),
        }
    }
    let mut out = String::new();
    emit(v, 0, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_specs_and_quoting() {
        assert_eq!(array_spec(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_spec(&[1, 4, 5, 6, 9]), "1,4-6,9");
        assert_eq!(array_spec(&[2]), "2");
        assert_eq!(sh_quote("/a/b-c.toml"), "/a/b-c.toml");
        assert_eq!(sh_quote("it's here"), r"'it'\''s here'");
        assert_eq!(sh_quote(""), "''");
        assert_eq!(k8s_name("Catch_Ball sweep"), "catch-ball-sweep");
    }

    #[test]
    fn yaml_of_nested_maps_and_lists() {
        let v = serde_json::json!({
            "a": 1,
            "b": {"c": "x: y", "d": []},
            "e": [{"f": 2, "g": ["h"]}, "i"],
        });
        assert_eq!(
            to_yaml(&v),
            "a: 1\nb:\n  c: \"x: y\"\n  d: []\ne:\n- f: 2\n  g:\n  - \"h\"\n- \"i\"\n"
        );
    }
}
