//! Golden outputs (issue 13): short versions of catch_ball, draw_line, write, the custom-law
//! example and the point-mass smoke test, run through the runner, and one control loop of the
//! real plugins on the point mass without the runner, must reproduce the outputs recorded in
//! `tests/golden/*.txt` bit for bit.
//!
//! # What is recorded
//! One `key = value` line per item, so that a failure names what changed:
//! - per trial: the summary entry (JSON; `serde_json` writes every `f64` in its shortest
//!   round-trip form, so equal text is equal bits), the CSV's row count and columns, and an
//!   FNV-1a 64 hash of every CSV column's text; the hash of the learned profiles;
//! - per condition: the mean-demonstration CSV, column by column;
//! - per skill stored in the run's database: its metadata, the hashes of its motion and force
//!   parameters, its fit report; per stored trial: skill, law, robot and a hash of its metrics
//!   and learned profiles;
//! - the summary's other fields.
//!
//! Not recorded: wall-clock fields (`timing.json`, the database's `created`/`recorded`/
//! `finished`), and identities that change with the config schema rather than with the
//! results: the summary's `config_hash` (a hash of the serialized configs) and the demos'
//! file names (a hash of the demonstration phase's key). The skill names (`<name>-<hash>`) are
//! recorded: they are what a database user sees.
//!
//! The values are those of x86_64 Linux (glibc's `libm` computes `exp`, `sin`, ...): another
//! platform may differ in the last bits. Optimisation level does not change them (Rust does not
//! contract or reassociate floating-point operations), so dev and release builds agree.
//!
//! # When a difference is intended
//! Rerun with `COMPLIANT_BLESS=1 cargo test -p compliant-tests --test tests golden` to rewrite
//! the files, and say in the commit which lines changed and why (`git diff tests/golden`).

use std::collections::BTreeMap;
use std::path::Path;

use compliant_control::{ControlLoop, ControllerConfig, LoopParts};
use compliant_core::ControlSpace;
use compliant_runner::sweep::{RunOptions, run};
use compliant_skilldb::{SkillQuery, SkillStore, SqliteStore, TrialQuery};

use crate::common::root;
use crate::tick_parts::{TICKS, basis, dofs, encoder, force, law, robot};

/// 64-bit FNV-1a, hex.
fn fnv(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

type Lines = BTreeMap<String, String>;

/// Lines of a CSV text: row count, column names, one hash per column (of its cells' text).
fn csv_lines(out: &mut Lines, key: &str, text: &str) {
    let mut rows = text.lines().filter(|l| !l.is_empty());
    let header: Vec<&str> = rows.next().unwrap_or_default().split(',').collect();
    let mut cols = vec![String::new(); header.len()];
    let mut n = 0;
    for r in rows {
        for (c, cell) in cols.iter_mut().zip(r.split(',')) {
            c.push_str(cell);
            c.push('\n');
        }
        n += 1;
    }
    out.insert(format!("{key} rows"), n.to_string());
    out.insert(format!("{key} columns"), header.join(","));
    for (name, c) in header.iter().zip(&cols) {
        out.insert(format!("{key} col {name}"), fnv(c.as_bytes()));
    }
}

fn json<T: ?Sized + serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).expect("serializable")
}

/// Run the config `tests/golden/<case>.toml` and list its outputs.
fn run_lines(case: &str) -> Lines {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("run");
    let db = tmp.path().join("golden.db");
    let cfg = root().join("tests/golden").join(format!("{case}.toml"));
    let opts = RunOptions {
        out: Some(out.clone()),
        progress: Some(false),
        no_figures: true,
        db: Some(db.clone()),
        ..Default::default()
    };
    let r = run(&cfg, &opts).unwrap_or_else(|e| panic!("{case}: {e:#}"));
    let mut lines = Lines::new();
    let mut summary = serde_json::to_value(&r.summary).expect("summary");
    let obj = summary.as_object_mut().expect("an object");
    obj.remove("config_hash");
    obj.remove("trials");
    obj.remove("demos");
    lines.insert("summary".into(), summary.to_string());
    for t in &r.summary.trials {
        let key = format!("trial {}/s{}", t.condition, t.seed);
        lines.insert(key.clone(), json(t));
        let csv = t.csv.as_ref().expect("every golden trial writes its CSV");
        let text = std::fs::read_to_string(r.dir.join(csv)).expect("trial csv");
        csv_lines(&mut lines, &format!("{key} csv"), &text);
        let stem = Path::new(csv).file_stem().expect("stem").to_string_lossy().into_owned();
        let learned = r.dir.join("trials").join(format!("{stem}.learned.json"));
        if let Ok(text) = std::fs::read_to_string(&learned) {
            lines.insert(format!("{key} learned"), fnv(text.as_bytes()));
        }
    }
    for (cond, rel) in &r.summary.demos {
        let text = std::fs::read_to_string(r.dir.join(rel)).expect("demo csv");
        csv_lines(&mut lines, &format!("demo {cond} csv"), &text);
    }
    let store = SqliteStore::open_existing(&db).expect("the run's database");
    for s in store.find_skills(&SkillQuery::default()).expect("skills") {
        let sk = store.skill(&s.name).expect("read").expect("listed");
        let key = format!("skill {}", s.name);
        let mut meta = serde_json::to_value(&sk).expect("skill");
        let obj = meta.as_object_mut().expect("an object");
        for k in ["created", "motion", "force", "fit"] {
            obj.remove(k);
        }
        lines.insert(format!("{key} meta"), meta.to_string());
        lines.insert(format!("{key} motion"), fnv(json(&sk.motion).as_bytes()));
        lines.insert(format!("{key} force"), fnv(json(&sk.force).as_bytes()));
        lines.insert(format!("{key} fit"), json(&sk.fit));
    }
    for rec in store.trials(&TrialQuery::default()).expect("trials") {
        let t = &rec.trial;
        lines.insert(
            format!("db-trial {}/s{}", t.condition, t.seed),
            format!(
                "skill={} law={:?} robot={:?} metrics={} learned={}",
                t.skill,
                t.law,
                t.robot,
                fnv(json(&t.metrics).as_bytes()),
                fnv(json(&t.learned).as_bytes())
            ),
        );
    }
    lines
}

/// The control loop of the real plugins on the point mass (`tick_parts.rs`), per control space
/// and law: a hash of every recorded column over 2000 ticks.
fn tick_lines() -> Lines {
    let mut lines = Lines::new();
    for space in [ControlSpace::Joint, ControlSpace::Task] {
        for fixed in [false, true] {
            let b = basis();
            let parts = LoopParts {
                encoder: encoder(&b),
                force: Some(force(&b)),
                law: law(fixed, space, &b),
                controller: ControllerConfig { space, ..ControllerConfig::default() },
            };
            let mut robot = robot();
            let joints = robot.spec().joints.clone();
            let mut lp = ControlLoop::new(parts, robot.spec(), TICKS).expect("loop");
            lp.begin_demonstrated().expect("begin");
            lp.run(robot.as_mut(), TICKS).expect("run");
            let rec = lp.record();
            let key = format!("{space:?}-{}", if fixed { "fixed" } else { "biomimetic" });
            let names = rec.column_names(&dofs(), &joints);
            lines.insert(format!("{key} rows"), rec.len().to_string());
            lines.insert(format!("{key} columns"), names.join(","));
            let w = rec.width();
            for (j, name) in names.iter().enumerate() {
                let bytes: Vec<u8> = rec
                    .as_slice()
                    .chunks(w)
                    .flat_map(|row| row[j].to_bits().to_le_bytes())
                    .collect();
                lines.insert(format!("{key} col {name}"), fnv(&bytes));
            }
        }
    }
    lines
}

/// Compare `lines` with `tests/golden/<case>.txt` (or rewrite it with `COMPLIANT_BLESS=1`).
fn compare(case: &str, lines: &Lines) {
    let path = root().join("tests/golden").join(format!("{case}.txt"));
    let mut text = format!(
        "# Golden outputs of `{case}` (tests/golden.rs). Rewrite with COMPLIANT_BLESS=1 and explain\n\
         # every changed line in the commit.\n"
    );
    for (k, v) in lines {
        text.push_str(&format!("{k} = {v}\n"));
    }
    if std::env::var_os("COMPLIANT_BLESS").is_some() {
        std::fs::write(&path, &text).expect("write golden file");
        eprintln!("{case}: wrote {}", path.display());
        return;
    }
    let want_text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (record it with COMPLIANT_BLESS=1)", path.display()));
    let want: Lines = want_text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(|l| {
            let (k, v) = l.split_once(" = ").expect("`key = value`");
            (k.to_string(), v.to_string())
        })
        .collect();
    let mut diff = Vec::new();
    for (k, v) in &want {
        match lines.get(k) {
            None => diff.push(format!("  missing: {k} = {v}")),
            Some(got) if got != v => {
                diff.push(format!("  changed: {k}\n    was {v}\n    now {got}"))
            }
            Some(_) => {}
        }
    }
    for (k, v) in lines {
        if !want.contains_key(k) {
            diff.push(format!("  new:     {k} = {v}"));
        }
    }
    assert!(
        diff.is_empty(),
        "{case}: {} of {} golden lines differ from {} (intended? rerun with COMPLIANT_BLESS=1 \
         and explain each in the commit):\n{}",
        diff.len(),
        want.len(),
        path.display(),
        diff.join("\n")
    );
}

#[test]
fn golden_catch_ball() {
    compare("catch_ball", &run_lines("catch_ball"));
}

#[test]
fn golden_draw_line() {
    compare("draw_line", &run_lines("draw_line"));
}

#[test]
fn golden_write() {
    compare("write", &run_lines("write"));
}

#[test]
fn golden_custom_law() {
    compare("custom_law", &run_lines("custom_law"));
}

#[test]
fn golden_quick_pointmass() {
    compare("quick_pointmass", &run_lines("quick_pointmass"));
}

#[test]
fn golden_pointmass_tick() {
    compare("pointmass_tick", &tick_lines());
}

/// The healthy point-mass rollouts of `tick_parts.rs` (the golden `pointmass_tick` case and the
/// `control/tick` bench) run with the safety layer's defaults and must not stop: a stop would
/// hide in the golden hashes and would end the bench's measured rollout.
#[test]
fn the_point_mass_tick_rollouts_do_not_safe_stop() {
    let mut stops = Vec::new();
    for space in [ControlSpace::Joint, ControlSpace::Task] {
        for fixed in [false, true] {
            let b = basis();
            let parts = LoopParts {
                encoder: encoder(&b),
                force: Some(force(&b)),
                law: law(fixed, space, &b),
                controller: ControllerConfig { space, ..ControllerConfig::default() },
            };
            let mut robot = robot();
            let mut lp = ControlLoop::new(parts, robot.spec(), TICKS).expect("loop");
            lp.begin_demonstrated().expect("begin");
            lp.run(robot.as_mut(), TICKS).expect("run");
            if let Some(s) = lp.safe_stop() {
                stops.push(format!("{space:?} fixed={fixed}: {s}"));
            }
        }
    }
    assert!(stops.is_empty(), "{stops:?}");
}
