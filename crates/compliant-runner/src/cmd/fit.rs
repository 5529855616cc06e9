//! `compliant fit`: phase 1 from demonstration files to a skill JSON.
//!
//! `compliant fit --demo FILE.csv [--demo more.csv] [--config skill.toml] [--name NAME]
//! --out skill.json` loads the demonstrations (CSV format of `compliant-data`,
//! `docs/data-formats.md`), fits the DMP and the desired force with the skill config
//! (`crate::skill`; every key optional), writes the skill JSON atomically
//! ([`compliant_data::write_atomic`]) and prints the per-DOF reproduction RMSE. Errors exit
//! with the documented codes (`crate::exit`: 2 for the command line or the skill config, 3 for
//! a demonstration file, 1 for an output that cannot be written).

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};

use crate::exit::{ExitCode, ResultExt};
use crate::skill::{SkillConfig, fit_skill};

/// Arguments of `compliant fit`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Demonstration CSV file (`t,x,y,z,fx,fy,fz`, any subset of DOFs); repeat for several
    /// demonstrations of the same skill (they are time-normalized).
    #[arg(long = "demo", value_name = "FILE.csv", required = true)]
    pub demos: Vec<PathBuf>,
    /// Skill config (TOML: `[basis]`, `[encoder]`, `[force]`, name, task, robot, space); every
    /// key is optional.
    #[arg(long, value_name = "skill.toml")]
    pub config: Option<PathBuf>,
    /// Skill name (overrides the config's `name`). Default: the first demonstration's file stem.
    #[arg(long)]
    pub name: Option<String>,
    /// Where to write the skill (JSON with a format version).
    #[arg(long, value_name = "skill.json")]
    pub out: PathBuf,
    /// Also store the skill in this skill database (created if missing; see `compliant skills`
    /// and docs/skilldb.md). Refitting the same demonstrations and config is a no-op there; a
    /// different skill of the same name is refused (choose another --name).
    #[arg(long, value_name = "PATH")]
    pub db: Option<PathBuf>,
    /// Read the files through a column map: `KEY=HEADER`, repeatable, KEY one of `t`, a DOF
    /// name (`x`, a joint name) or `f<dof>`; e.g. `--column t=%time --column
    /// x=field.pose.position.x`. Only mapped columns are read (docs/data-formats.md).
    #[arg(long = "column", value_name = "KEY=HEADER", value_parser = parse_column)]
    pub columns: Vec<(String, String)>,
    /// Field delimiter of the files: one character, or `tab`. Default `,`.
    #[arg(long, value_name = "CHAR")]
    pub delimiter: Option<String>,
    /// Unit of the time column: s, ms, us, ns (ROS stamps). Default s.
    #[arg(long, value_name = "UNIT")]
    pub time_unit: Option<String>,
    /// Print the result as one JSON object on stdout (skill, samples, per-DOF RMSE, warnings,
    /// files) instead of the table; errors stay on stderr with their exit codes.
    #[arg(long)]
    pub json: bool,
}

fn parse_column(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() && !v.is_empty() => {
            Ok((k.trim().to_string(), v.to_string()))
        }
        _ => Err(format!("expected KEY=HEADER (e.g. x=field.pose.position.x), got `{s}`")),
    }
}

/// Run `compliant fit`.
///
/// # Errors
/// Unreadable or invalid demonstrations or config, a failed fit, an unwritable output; each as
/// one message naming the file (and line, column or key where it applies).
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut config = match &args.config {
        Some(p) => SkillConfig::load(p).exit_code(ExitCode::Usage)?,
        None => SkillConfig::default(),
    };
    if let Some(n) = &args.name {
        config.name = Some(n.clone());
    }
    let columns: std::collections::BTreeMap<String, String> =
        args.columns.iter().cloned().collect();
    if columns.len() != args.columns.len() {
        bail!("--column: a key is given twice");
    }
    let opt = crate::config::csv_options(
        &columns,
        args.delimiter.as_deref(),
        args.time_unit.as_deref(),
        None,
    )
    .map_err(|(k, m)| match k.strip_prefix("columns.") {
        Some(key) => anyhow!("--column {key}=...: {m}"),
        None => anyhow!("--{}: {m}", k.replace('_', "-")),
    })?;
    let mut demos = Vec::with_capacity(args.demos.len());
    for p in &args.demos {
        demos.push(compliant_data::load_demo_with(p, &opt).exit_code(ExitCode::Data)?);
    }
    let stem = args.demos[0]
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "skill".into());
    if args.out.is_dir() {
        bail!("--out {}: is a directory, give a file name such as skill.json", args.out.display());
    }
    let fitted = fit_skill(&demos, &config, &stem).context("compliant fit")?;
    let skill = &fitted.skill;
    let json = serde_json::to_string_pretty(skill).context("serializing the skill")?;
    // NOTE: the database first: a name clash there (the likely failure) then leaves no file.
    let stored = match &args.db {
        Some(db) => Some((db, store_in_db(db, skill)?)),
        None => None,
    };
    compliant_data::write_atomic(&args.out, json.as_bytes())
        .map_err(|e| anyhow!("{}: cannot write: {e}", args.out.display()))
        .exit_code(ExitCode::Failure)?;

    let total: usize = demos.iter().map(|d| d.len()).sum();
    let warnings = crate::skill::fit_warnings(&demos, &skill.fit);
    if args.json {
        let doc = serde_json::json!({
            "skill": skill.name,
            "demonstrations": demos.len(),
            "samples": total,
            "dofs": skill.dofs,
            "basis_functions": skill.motion.weights.ncols(),
            "duration_s": skill.motion.duration,
            "position_rmse_m": skill.fit.rmse,
            "force_rmse": fitted.force_rmse,
            "warnings": warnings,
            "out": args.out,
            "db": stored.as_ref().map(|(db, new)| serde_json::json!({ "path": db, "stored": new })),
        });
        println!("{doc}");
        return Ok(());
    }
    for w in &warnings {
        tracing::warn!("{w}");
    }
    println!(
        "skill `{}`: {} demonstration(s), {total} samples, {} DOF(s), N = {} basis functions, duration {:.3} s",
        skill.name,
        demos.len(),
        skill.dofs.len(),
        skill.motion.weights.ncols(),
        skill.motion.duration
    );
    // Joint-space skills are in rad and N m (joint torques), task-space ones in m and N.
    let (pos_unit, force_unit) = match skill.space {
        compliant_core::ControlSpace::Task => ("mm", "N"),
        compliant_core::ControlSpace::Joint => ("mrad", "N m"),
    };
    println!("{:<6} {:>16} {:>16}", "dof", "position RMSE", "force RMSE");
    for (j, dof) in skill.dofs.iter().enumerate() {
        let force = match &fitted.force_rmse {
            Some(f) => format!("{:.4} {force_unit}", f[j]),
            None => "-".into(),
        };
        println!("{dof:<6} {:>11.3} {pos_unit:<4} {force:>16}", skill.fit.rmse[j] * 1e3);
    }
    println!("wrote {}", args.out.display());
    match stored {
        Some((db, true)) => println!("stored skill `{}` in {}", skill.name, db.display()),
        Some((db, false)) => {
            println!("skill `{}` already in {} (same source hash)", skill.name, db.display())
        }
        None => {}
    }
    Ok(())
}

/// Store the fitted skill in the database at `path`; `false` if the same skill (same source
/// hash) was already there.
fn store_in_db(path: &Path, skill: &compliant_skilldb::Skill) -> anyhow::Result<bool> {
    use compliant_skilldb::{SkillDbError, SkillStore, SqliteStore};
    let mut db = SqliteStore::open(path)
        .with_context(|| format!("opening skill database {}", path.display()))?;
    match db.ensure_skill(skill, &[]) {
        Err(SkillDbError::SkillExists { name }) => bail!(
            "{}: a different skill named `{name}` is already stored (other demonstrations or              config); choose another --name, or remove it with `compliant skills rm {name}`;              nothing was written",
            path.display()
        ),
        other => other.with_context(|| format!("storing the skill in {}", path.display())),
    }
}
