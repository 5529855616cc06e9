//! `compliant sweep`: write (and optionally submit) the files that run an experiment's trials
//! as shards on a cluster (a SLURM job array with an afterok merge job, or a Kubernetes Indexed
//! Job) and merge them; see [`crate::cluster`].

use std::path::PathBuf;

use crate::cluster::{SweepOptions, Target, plan, submit};

/// Arguments of `compliant sweep`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("target").required(true).args(["slurm", "k8s"])))]
pub struct Args {
    /// The experiment config (TOML).
    pub config: PathBuf,
    /// Write SLURM scripts: a job array over the shards and a merge job after them (afterok).
    #[arg(long)]
    pub slurm: bool,
    /// Write a Kubernetes Indexed Job (one pod per shard) and a merge Job.
    #[arg(long)]
    pub k8s: bool,
    /// Number of shards (default: the number of trials, at most 8).
    #[arg(long)]
    pub shards: Option<usize>,
    /// Sweep directory: scripts, shard run directories and databases, logs
    /// (default `runs/<name>.sweep`).
    #[arg(long)]
    pub dir: Option<PathBuf>,
    /// Merged run directory (default `runs/<name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skill database the merge gathers the shards' trials into (default: `outputs.db` of the
    /// config, else `$COMPLIANT_DB`, else `./compliant.db`).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Store the skill and trials in no database.
    #[arg(long)]
    pub no_db: bool,
    /// CPUs per shard (its `--jobs`; SLURM `--cpus-per-task`, a pod's cpu request).
    #[arg(long, default_value_t = 1)]
    pub cpus: usize,
    /// SLURM partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// SLURM time limit of each job (e.g. `2:00:00`).
    #[arg(long)]
    pub time: Option<String>,
    /// SLURM memory per shard (e.g. `4G`).
    #[arg(long)]
    pub mem: Option<String>,
    /// SLURM account.
    #[arg(long)]
    pub account: Option<String>,
    /// Kubernetes: the container image (with `compliant` on its PATH).
    #[arg(long, default_value = "compliant:latest")]
    pub image: String,
    /// Kubernetes: the persistent volume claim mounted at /data (holding the config and the
    /// sweep directory at the paths they have here).
    #[arg(long, default_value = "compliant-data")]
    pub pvc: String,
    /// Kubernetes: pods at once (default: all shards).
    #[arg(long)]
    pub parallelism: Option<usize>,
    /// The `compliant` binary the jobs run (default: this one, by its absolute path, for
    /// SLURM; `compliant` for Kubernetes).
    #[arg(long)]
    pub bin: Option<PathBuf>,
    /// Only the shards that are missing or incomplete (each shard keeps its finished trials).
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Start over: remove the shard results in the sweep directory, replace the merged run.
    #[arg(long)]
    pub force: bool,
    /// Submit: run the submit script (needs `sbatch`, or `kubectl` for --k8s).
    #[arg(long)]
    pub submit: bool,
    /// With --submit and --slurm: return when the merge job has finished (`sbatch --wait`),
    /// with its exit code.
    #[arg(long, requires = "submit")]
    pub wait: bool,
}

/// Run `compliant sweep`.
///
/// # Errors
/// Config errors, a sweep directory holding results (without --resume or --force), I/O errors,
/// a failed submission.
pub fn run(args: Args) -> anyhow::Result<()> {
    let target = if args.k8s { Target::Kubernetes } else { Target::Slurm };
    let opts = SweepOptions {
        target,
        shards: args.shards,
        dir: args.dir,
        out: args.out,
        db: args.db,
        no_db: args.no_db,
        cpus: args.cpus,
        partition: args.partition,
        time: args.time,
        mem: args.mem,
        account: args.account,
        image: args.image,
        pvc: args.pvc,
        parallelism: args.parallelism,
        bin: args.bin,
        resume: args.resume,
        force: args.force,
    };
    let p = plan(&args.config, &opts)?;
    println!(
        "{} trials in {} shards; {} to run ({}); merged run: {}",
        p.trials,
        p.shards,
        p.to_run.len(),
        if p.to_run.len() == p.shards {
            "all".to_string()
        } else {
            crate::cluster::array_spec(&p.to_run)
        },
        p.out.display()
    );
    for f in &p.files {
        println!("wrote {}", f.display());
    }
    if args.submit {
        let extra: Vec<String> = if args.wait { vec!["--wait".into()] } else { Vec::new() };
        submit(&p, target, &extra)?;
    } else {
        println!("submit with: bash {}", p.submit.display());
    }
    Ok(())
}
