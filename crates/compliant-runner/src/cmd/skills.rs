//! `compliant skills`: manage the parametric skill database.
//!
//! ```text
//! compliant skills list [--task T] [--robot R] [--tag G]
//! compliant skills show NAME [--trials N]
//! compliant skills trials [--skill NAME] [--sweep S] [--limit N]
//! compliant skills export NAME FILE        (FILE `-` writes to stdout)
//! compliant skills import FILE [--as NAME]
//! compliant skills tag NAME TAG... [--remove]
//! compliant skills rm NAME [--yes] [--with-trials]
//! ```
//! Every subcommand takes `--db PATH` (default: `$COMPLIANT_DB`, else `./compliant.db`) and
//! `--json` (machine-readable output instead of a table). Only `import` creates a database;
//! the others need an existing one. `rm` asks for confirmation on a terminal and requires
//! `--yes` otherwise; it never deletes trials unless `--with-trials` is given.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use crate::exit::{ExitCode, ResultExt};
use compliant_skilldb::{
    SkillBundle, SkillDbError, SkillQuery, SkillStore, SqliteStore, TrialOrder, TrialPolicy,
    TrialQuery, TrialRecord, resolve_db_path,
};

/// Arguments of `compliant skills`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Skill database file [default: $COMPLIANT_DB if set, else ./compliant.db].
    #[arg(long, global = true, value_name = "PATH")]
    db: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long, global = true)]
    json: bool,
    #[command(subcommand)]
    command: SkillsCommand,
}

#[derive(Debug, clap::Subcommand)]
enum SkillsCommand {
    /// List the stored skills, optionally filtered (filters combine with AND).
    List {
        /// Only skills of this task.
        #[arg(long)]
        task: Option<String>,
        /// Only skills learned on this robot.
        #[arg(long)]
        robot: Option<String>,
        /// Only skills with this tag.
        #[arg(long)]
        tag: Option<String>,
    },
    /// Show one skill: its parameters, tags and latest trials.
    Show {
        /// Skill name.
        name: String,
        /// How many of the latest trials to show.
        #[arg(long, default_value_t = 10, value_name = "N")]
        trials: usize,
    },
    /// List trials (of a skill, of a sweep, or all), oldest first.
    Trials {
        /// Only trials of this skill.
        #[arg(long)]
        skill: Option<String>,
        /// Only trials of this sweep.
        #[arg(long)]
        sweep: Option<String>,
        /// Only the latest N trials (still printed oldest first).
        #[arg(long, value_name = "N")]
        limit: Option<usize>,
    },
    /// Export a skill with its tags and trials as a JSON bundle.
    Export {
        /// Skill name.
        name: String,
        /// Output file (`-` for stdout); written to a temporary file, then renamed.
        file: PathBuf,
    },
    /// Import a JSON bundle (a skill with its trials); nothing is stored if it is invalid.
    Import {
        /// Bundle file (`-` for stdin).
        file: PathBuf,
        /// Store the skill under this name instead (e.g. for another robot).
        #[arg(long = "as", value_name = "NAME")]
        rename: Option<String>,
    },
    /// Add tags to a skill (or remove them with --remove).
    Tag {
        /// Skill name.
        name: String,
        /// Tags.
        #[arg(required = true)]
        tags: Vec<String>,
        /// Remove the tags instead of adding them.
        #[arg(long)]
        remove: bool,
    },
    /// Remove a skill. Asks on a terminal; requires --yes otherwise.
    Rm {
        /// Skill name.
        name: String,
        /// Do not ask (required when stdin is not a terminal).
        #[arg(long)]
        yes: bool,
        /// Also delete the skill's trials (without it, a skill with trials is kept).
        #[arg(long)]
        with_trials: bool,
    },
}

/// Run `compliant skills`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let path = resolve_db_path(args.db.as_deref());
    let out = &mut std::io::stdout().lock();
    match args.command {
        SkillsCommand::List { task, robot, tag } => {
            let db = open_existing(&path)?;
            let skills = db.find_skills(&SkillQuery { name: None, task, robot, tag })?;
            if args.json {
                writeln!(out, "{}", serde_json::to_string_pretty(&skills)?)?;
            } else if skills.is_empty() {
                writeln!(out, "no skills in {}", path.display())?;
            } else {
                let rows = skills
                    .iter()
                    .map(|s| {
                        vec![
                            s.name.clone(),
                            s.task.clone(),
                            s.robot.clone(),
                            format!("{:?}", s.space).to_lowercase(),
                            s.dofs.join(","),
                            s.n_basis.to_string(),
                            s.trials.to_string(),
                            s.tags.join(","),
                            s.created.clone(),
                        ]
                    })
                    .collect();
                let head =
                    ["NAME", "TASK", "ROBOT", "SPACE", "DOFS", "N", "TRIALS", "TAGS", "CREATED"];
                write!(out, "{}", table(&head, rows))?;
            }
        }
        SkillsCommand::Show { name, trials } => {
            let db = open_existing(&path)?;
            let skill =
                db.skill(&name)?.ok_or(SkillDbError::SkillNotFound { name: name.clone() })?;
            let tags = db.tags(&name)?;
            let count = db.trial_count(&name)?;
            let mut latest = db.trials(&TrialQuery {
                skill: Some(name.clone()),
                limit: Some(trials),
                order: TrialOrder::NewestFirst,
                ..TrialQuery::default()
            })?;
            latest.reverse();
            if args.json {
                let doc = serde_json::json!({
                    "skill": skill, "tags": tags, "trials": count, "latest_trials": latest,
                });
                writeln!(out, "{}", serde_json::to_string_pretty(&doc)?)?;
            } else {
                let shape = |m: &nalgebra::DMatrix<f64>| format!("{}x{}", m.nrows(), m.ncols());
                let vec = |v: &[f64]| {
                    let items: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
                    format!("[{}]", items.join(", "))
                };
                let lines = [
                    ("name", skill.name.clone()),
                    ("task", skill.task.clone()),
                    ("robot", skill.robot.clone()),
                    ("space", format!("{:?}", skill.space).to_lowercase()),
                    ("dofs", skill.dofs.join(", ")),
                    ("phase alpha_s", skill.phase.alpha_s.to_string()),
                    ("duration [s]", skill.motion.duration.to_string()),
                    ("start", vec(skill.motion.start.as_slice())),
                    ("goal", vec(skill.motion.goal.as_slice())),
                    (
                        "theta_p",
                        format!("{} ({})", shape(&skill.motion.weights), skill.motion.encoder),
                    ),
                    ("theta_Fd", shape(&skill.force.weights)),
                    ("basis", skill.basis.to_string()),
                    ("encoder", skill.encoder.to_string()),
                    ("force encoder", skill.force_encoder.to_string()),
                    ("fit RMSE", vec(&skill.fit.rmse)),
                    ("created", skill.created.clone()),
                    ("source hash", skill.source_hash.clone()),
                    ("tags", tags.join(", ")),
                    ("trials", count.to_string()),
                ];
                for (k, v) in lines {
                    writeln!(out, "{k:<14} {v}")?;
                }
                if !latest.is_empty() {
                    writeln!(out, "\nlatest {} trials:", latest.len())?;
                    write!(out, "{}", trial_table(&latest))?;
                }
            }
        }
        SkillsCommand::Trials { skill, sweep, limit } => {
            let db = open_existing(&path)?;
            if let Some(s) = &skill {
                db.trial_count(s)?; // a clear error for an unknown skill
            }
            let mut recs = db.trials(&TrialQuery {
                skill,
                sweep,
                condition: None,
                limit,
                order: TrialOrder::NewestFirst,
            })?;
            recs.reverse();
            if args.json {
                writeln!(out, "{}", serde_json::to_string_pretty(&recs)?)?;
            } else if recs.is_empty() {
                writeln!(out, "no trials")?;
            } else {
                write!(out, "{}", trial_table(&recs))?;
            }
        }
        SkillsCommand::Export { name, file } => {
            let db = open_existing(&path)?;
            let bundle = db.export(&name)?;
            let text = bundle.to_json_pretty()? + "\n";
            if file == Path::new("-") {
                out.write_all(text.as_bytes())?;
            } else {
                compliant_data::write_atomic(&file, text.as_bytes())
                    .with_context(|| format!("cannot write {}", file.display()))
                    .exit_code(ExitCode::Failure)?;
                let msg = format!(
                    "exported skill `{name}` ({} trials, {} tags) to {}",
                    bundle.trials.len(),
                    bundle.tags.len(),
                    file.display()
                );
                report(
                    out,
                    args.json,
                    &msg,
                    &serde_json::json!({
                        "skill": name, "trials": bundle.trials.len(), "file": file,
                    }),
                )?;
            }
        }
        SkillsCommand::Import { file, rename } => {
            let text = if file == Path::new("-") {
                std::io::read_to_string(std::io::stdin())
                    .context("reading the bundle from stdin")?
            } else {
                compliant_core::read_text(&file, 1 << 30)
                    .with_context(|| format!("reading {}", file.display()))
                    .exit_code(ExitCode::Data)?
            };
            let bundle = SkillBundle::from_json(&text)
                .with_context(|| format!("{}", file.display()))
                .exit_code(ExitCode::Data)?;
            // Every component config the bundle carries is built and checked against its
            // arrays before anything is stored (a basis that disagrees with the weights, an
            // unknown plugin type, a learned profile of the wrong size).
            crate::skill::check_bundle(&bundle)
                .with_context(|| format!("{}: skill `{}`", file.display(), bundle.skill.name))
                .exit_code(ExitCode::Data)?;
            let mut db = open(&path)?;
            let rep = db
                .import(&bundle, rename.as_deref())
                .with_context(|| format!("importing {}", file.display()))?;
            let msg = format!(
                "imported skill `{}` with {} trials and {} tags into {}",
                rep.skill,
                rep.trials,
                rep.tags,
                path.display()
            );
            report(out, args.json, &msg, &serde_json::to_value(&rep)?)?;
        }
        SkillsCommand::Tag { name, tags, remove } => {
            let mut db = open_existing(&path)?;
            if remove {
                db.remove_tags(&name, &tags)?;
            } else {
                db.add_tags(&name, &tags)?;
            }
            let now = db.tags(&name)?;
            let msg = format!("skill `{name}` tags: {}", now.join(", "));
            report(out, args.json, &msg, &serde_json::json!({"skill": name, "tags": now}))?;
        }
        SkillsCommand::Rm { name, yes, with_trials } => {
            let mut db = open_existing(&path)?;
            let trials = db.trial_count(&name)?;
            if trials > 0 && !with_trials {
                bail!(
                    "skill `{name}` has {trials} trials; nothing was removed. Trials are never \
                     deleted implicitly: pass --with-trials to delete them with the skill, or \
                     `compliant skills export {name} FILE` first to keep a copy"
                );
            }
            if !yes {
                if !std::io::stdin().is_terminal() {
                    bail!(
                        "refusing to remove skill `{name}` without --yes (stdin is not a \
                         terminal, so I cannot ask); nothing was removed"
                    );
                }
                let what = if trials > 0 {
                    format!("skill `{name}` and its {trials} trials")
                } else {
                    format!("skill `{name}`")
                };
                eprint!("remove {what} from {}? [y/N] ", path.display());
                std::io::stderr().flush()?;
                let mut answer = String::new();
                std::io::stdin().read_line(&mut answer)?;
                if !matches!(answer.trim(), "y" | "Y" | "yes") {
                    bail!("not confirmed; nothing was removed");
                }
            }
            let policy = if with_trials { TrialPolicy::DeleteTrials } else { TrialPolicy::Refuse };
            let deleted = db.remove_skill(&name, policy)?;
            let msg = format!("removed skill `{name}` ({deleted} trials deleted)");
            report(
                out,
                args.json,
                &msg,
                &serde_json::json!({
                    "removed": name, "trials_deleted": deleted,
                }),
            )?;
        }
    }
    Ok(())
}

/// Open (or create) the database, with the path in the error.
fn open(path: &Path) -> anyhow::Result<SqliteStore> {
    SqliteStore::open(path).with_context(|| format!("opening skill database {}", path.display()))
}

/// Open an existing database; a missing one gets a hint on how to make or find one.
fn open_existing(path: &Path) -> anyhow::Result<SqliteStore> {
    match SqliteStore::open_existing(path) {
        Err(SkillDbError::Missing { .. }) => bail!(
            "no skill database at {} (choose one with --db PATH or COMPLIANT_DB; \
             `compliant fit --db PATH` or `compliant skills import` creates one)",
            path.display()
        ),
        other => other.with_context(|| format!("opening skill database {}", path.display())),
    }
}

/// Print a one-line message, or its JSON form with `--json`.
fn report(
    out: &mut impl Write,
    json: bool,
    msg: &str,
    value: &serde_json::Value,
) -> anyhow::Result<()> {
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(value)?)?;
    } else {
        writeln!(out, "{msg}")?;
    }
    Ok(())
}

/// Trials as a table: id, skill, sweep, condition, seed, law, metrics, recorded.
fn trial_table(recs: &[TrialRecord]) -> String {
    let rows = recs
        .iter()
        .map(|r| {
            let t = &r.trial;
            let metrics: Vec<String> = t
                .metrics
                .iter()
                .map(|(k, v)| match v {
                    compliant_skilldb::Metric::Number(x) => format!("{k}={x:.4e}"),
                    compliant_skilldb::Metric::Bool(b) => format!("{k}={b}"),
                })
                .collect();
            vec![
                r.id.to_string(),
                t.skill.clone(),
                t.sweep.clone().unwrap_or_else(|| "-".into()),
                t.condition.clone(),
                t.seed.to_string(),
                t.law.clone().unwrap_or_else(|| "-".into()),
                if t.learned.is_some() { "yes" } else { "no" }.into(),
                r.recorded.clone(),
                metrics.join(" "),
            ]
        })
        .collect();
    let head =
        ["ID", "SKILL", "SWEEP", "CONDITION", "SEED", "LAW", "LEARNED", "RECORDED", "METRICS"];
    table(&head, rows)
}

/// Left-aligned columns separated by two spaces; the last column is not padded.
fn table(head: &[&str], rows: Vec<Vec<String>>) -> String {
    let mut width: Vec<usize> = head.iter().map(|h| h.chars().count()).collect();
    for r in &rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let mut s = String::new();
    let head: Vec<String> = head.iter().map(|h| h.to_string()).collect();
    for r in std::iter::once(&head).chain(&rows) {
        let n = r.len();
        for (i, (c, w)) in r.iter().zip(&width).enumerate() {
            if i + 1 == n {
                s.push_str(c);
            } else {
                s.push_str(&format!("{c:<w$}  "));
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_aligns_columns() {
        let t = table(&["A", "BB"], vec![vec!["xyz".into(), "1".into()]]);
        assert_eq!(t, "A    BB\nxyz  1\n");
    }
}
