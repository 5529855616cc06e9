//! `compliant skills`: list, show, trials, export, import, tag, rm; the database path (flag,
//! environment, default); bad input exits with its code (2 usage, 3 a file that is not a skill
//! database or a malformed bundle), a clear message, and no change.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use compliant_adapt::LearnedProfiles;
use compliant_core::{CanonicalSystem, ControlSpace};
use compliant_encoder::{FitReport, MotionParams, ProfileParams};
use compliant_skilldb::{
    Metric, SKILL_FORMAT_VERSION, Skill, SkillBundle, SkillStore, SqliteStore, Trial,
};
use nalgebra::{DMatrix, DVector};

fn skill(name: &str) -> Skill {
    let dofs: Vec<String> = ["x", "y", "z"].iter().map(|s| s.to_string()).collect();
    // Values with long expansions, to check that nothing is rounded on the way.
    let f = |r, c, k: f64| DMatrix::from_fn(r, c, |i, j| k / (1.0 + i as f64 + 7.0 * j as f64));
    Skill {
        format_version: SKILL_FORMAT_VERSION,
        name: name.into(),
        task: "draw_line".into(),
        robot: "sawyer".into(),
        space: ControlSpace::Task,
        dofs: dofs.clone(),
        phase: CanonicalSystem::default(),
        basis: serde_json::json!({"type": "gaussian", "n": 15}),
        encoder: serde_json::json!({"type": "dmp"}),
        force_encoder: serde_json::json!({"type": "force_profile"}),
        motion: MotionParams {
            encoder: "dmp".into(),
            weights: f(3, 15, 0.1), // N = 15, the basis's (import checks it)
            start: DVector::from_vec(vec![0.1, 0.2, 0.3]),
            goal: DVector::from_vec(vec![0.4, -0.2, 1.0 / 3.0]),
            duration: 2.5,
        },
        force: ProfileParams { weights: f(3, 15, -10.0) },
        fit: FitReport { dofs, rmse: vec![1e-4, 2e-4, 3e-4] },
        created: "2026-12-13T14:00:00.000Z".into(),
        source_hash: "feed".into(),
    }
}

fn trial(skill: &str, seed: u64) -> Trial {
    let mut t = Trial::new(skill, "push_y=10N", seed);
    t.sweep = Some("sweep-1".into());
    t.law = Some("biomimetic".into());
    let m = DMatrix::from_fn(3, 15, |i, j| (seed as f64 + 1.0) / (3.0 + i as f64 + j as f64));
    t.learned = Some(LearnedProfiles {
        theta_ks: m.clone() * 300.0,
        theta_kd: m.clone() * 30.0,
        theta_f: m,
    });
    t.metrics.insert("rmse_y_m".into(), Metric::Number(1.0 / 7.0));
    t.metrics.insert("caught".into(), Metric::Bool(true));
    t
}

/// A bundle file with skill `name` (tag `paper`) and `n` trials.
fn bundle_file(dir: &Path, name: &str, n: u64) -> (PathBuf, SkillBundle) {
    let b = SkillBundle::new(
        skill(name),
        vec!["paper".into()],
        (0..n).map(|s| trial(name, s)).collect(),
    );
    let p = dir.join(format!("{name}.json"));
    std::fs::write(&p, b.to_json_pretty().unwrap()).unwrap();
    (p, b)
}

fn compliant(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_compliant"))
        .args(args)
        .current_dir(dir)
        .env_remove("COMPLIANT_DB")
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "failed: {}\n{}", o.status, String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// Exit code 2 and the stderr text.
fn fails(o: &Output) -> String {
    fails_with(o, 2)
}

/// Exit code `code` and the stderr text.
fn fails_with(o: &Output, code: i32) -> String {
    assert_eq!(o.status.code(), Some(code), "stdout: {}", String::from_utf8_lossy(&o.stdout));
    String::from_utf8(o.stderr.clone()).unwrap()
}

#[test]
fn import_list_show_export_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (file, bundle) = bundle_file(d, "line", 3);
    let out = ok(&compliant(d, &["skills", "--db", "s.db", "import", file.to_str().unwrap()]));
    assert!(out.contains("imported skill `line` with 3 trials"), "{out}");

    let table = ok(&compliant(d, &["skills", "list", "--db", "s.db"]));
    let lines: Vec<&str> = table.lines().collect();
    assert!(lines[0].starts_with("NAME") && lines[0].contains("TRIALS"), "{table}");
    assert!(lines[1].starts_with("line ") && lines[1].contains("sawyer"), "{table}");
    assert!(lines[1].contains("x,y,z") && lines[1].contains("paper"), "{table}");

    let json: serde_json::Value =
        serde_json::from_str(&ok(&compliant(d, &["skills", "list", "--json", "--db", "s.db"])))
            .unwrap();
    assert_eq!(json[0]["name"], "line");
    assert_eq!(json[0]["trials"], 3);
    let none = ok(&compliant(d, &["skills", "list", "--db", "s.db", "--tag", "absent"]));
    assert!(none.contains("no skills"), "{none}");

    let show = ok(&compliant(d, &["skills", "show", "line", "--db", "s.db"]));
    assert!(show.contains("theta_Fd       3x15"), "{show}");
    assert!(show.contains("theta_p        3x15 (dmp)"), "{show}");
    assert!(show.contains("latest 3 trials"), "{show}");
    let show: serde_json::Value = serde_json::from_str(&ok(&compliant(
        d,
        &["skills", "show", "line", "--json", "--db", "s.db"],
    )))
    .unwrap();
    assert_eq!(show["trials"], 3);
    assert_eq!(show["latest_trials"].as_array().unwrap().len(), 3);

    let trials = ok(&compliant(d, &["skills", "trials", "--sweep", "sweep-1", "--db", "s.db"]));
    assert_eq!(trials.lines().count(), 4, "{trials}");

    ok(&compliant(d, &["skills", "export", "line", "out.json", "--db", "s.db"]));
    let back =
        SkillBundle::from_json(&std::fs::read_to_string(d.join("out.json")).unwrap()).unwrap();
    // Bit-exact through import, the database and export (PartialEq on f64 plus the JSON text
    // of the parameters, which differs if any bit differs).
    assert_eq!(back.skill, bundle.skill);
    assert_eq!(back.trials, bundle.trials);
    assert_eq!(
        serde_json::to_string(&back.skill).unwrap(),
        serde_json::to_string(&bundle.skill).unwrap()
    );
    let stdout = ok(&compliant(d, &["skills", "export", "line", "-", "--db", "s.db"]));
    assert_eq!(SkillBundle::from_json(&stdout).unwrap().trials, bundle.trials);

    // Transfer: import the export under another name into another database.
    ok(&compliant(d, &["skills", "--db", "t.db", "import", "out.json", "--as", "line_panda"]));
    let t = SqliteStore::open_existing(d.join("t.db")).unwrap();
    assert_eq!(t.trial_count("line_panda").unwrap(), 3);
}

#[test]
fn database_path_comes_from_flag_then_env_then_default() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (file, _) = bundle_file(d, "a", 0);
    let file = file.to_str().unwrap();
    // Default: ./compliant.db in the working directory.
    ok(&compliant(d, &["skills", "import", file]));
    assert!(d.join("compliant.db").exists());
    // Environment variable.
    let env_db = d.join("env.db");
    let o = Command::new(env!("CARGO_BIN_EXE_compliant"))
        .args(["skills", "import", file])
        .current_dir(d)
        .env("COMPLIANT_DB", &env_db)
        .output()
        .unwrap();
    ok(&o);
    assert!(env_db.exists());
    // The flag wins over the environment.
    let o = Command::new(env!("CARGO_BIN_EXE_compliant"))
        .args(["skills", "list", "--json", "--db", "compliant.db"])
        .current_dir(d)
        .env("COMPLIANT_DB", d.join("absent.db"))
        .output()
        .unwrap();
    assert!(ok(&o).contains("\"a\""));
    // A missing database is not created by a read command.
    let err = fails(&compliant(d, &["skills", "list", "--db", "nothing.db"]));
    assert!(err.contains("no skill database at nothing.db"), "{err}");
    assert!(!d.join("nothing.db").exists());
}

#[test]
fn rm_needs_yes_when_not_interactive_and_never_drops_trials_implicitly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (with, _) = bundle_file(d, "with", 2);
    let (without, _) = bundle_file(d, "without", 0);
    ok(&compliant(d, &["skills", "--db", "s.db", "import", with.to_str().unwrap()]));
    ok(&compliant(d, &["skills", "--db", "s.db", "import", without.to_str().unwrap()]));

    let err = fails(&compliant(d, &["skills", "rm", "without", "--db", "s.db"]));
    assert!(err.contains("--yes") && err.contains("nothing was removed"), "{err}");
    let err = fails(&compliant(d, &["skills", "rm", "with", "--yes", "--db", "s.db"]));
    assert!(err.contains("has 2 trials") && err.contains("--with-trials"), "{err}");
    let db = SqliteStore::open_existing(d.join("s.db")).unwrap();
    assert_eq!(db.trial_count("with").unwrap(), 2);
    assert!(db.skill("without").unwrap().is_some());
    drop(db);

    ok(&compliant(d, &["skills", "rm", "without", "--yes", "--db", "s.db"]));
    let out =
        ok(&compliant(d, &["skills", "rm", "with", "--yes", "--with-trials", "--db", "s.db"]));
    assert!(out.contains("2 trials deleted"), "{out}");
    let err = fails(&compliant(d, &["skills", "rm", "with", "--yes", "--db", "s.db"]));
    assert!(err.contains("no skill named `with`"), "{err}");
}

#[test]
fn bad_files_and_bundles_exit_3_and_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (good, _) = bundle_file(d, "k", 1);
    ok(&compliant(d, &["skills", "--db", "s.db", "import", good.to_str().unwrap()]));
    let listing = || ok(&compliant(d, &["skills", "list", "--json", "--db", "s.db"]));
    let before = listing();

    // Not a database.
    std::fs::write(d.join("notes.txt"), "hello").unwrap();
    let err = fails_with(&compliant(d, &["skills", "list", "--db", "notes.txt"]), 3);
    assert!(err.contains("not a skill database"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("notes.txt")).unwrap(), "hello");

    // Malformed and wrong-version bundles.
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&good).unwrap()).unwrap();
    v["skill"]["name"] = "k2".into();
    v["trials"][0]["skill"] = "k2".into();
    let mut newer = v.clone();
    newer["format_version"] = 7.into();
    let mut torn = v.clone();
    torn["trials"][0]["learned"]["theta_f"] = serde_json::json!([[1.0], 1, 1]);
    for (name, text, expect, code) in [
        ("garbage.json", "{not json".to_string(), "not JSON", 3),
        ("newer.json", newer.to_string(), "format version 7", 3),
        ("torn.json", torn.to_string(), "theta_F", 3),
        ("dup.json", std::fs::read_to_string(&good).unwrap(), "already exists", 2),
    ] {
        std::fs::write(d.join(name), text).unwrap();
        let err = fails_with(&compliant(d, &["skills", "import", name, "--db", "s.db"]), code);
        assert!(err.contains(expect), "{name}: {err}");
        assert_eq!(listing(), before, "{name} changed the database");
    }
    let err = fails(&compliant(d, &["skills", "show", "nope", "--db", "s.db"]));
    assert!(err.contains("no skill named `nope`"), "{err}");
    let err = fails(&compliant(d, &["skills", "export", "nope", "x.json", "--db", "s.db"]));
    assert!(err.contains("no skill named `nope`"), "{err}");
    assert!(!d.join("x.json").exists());
}

#[test]
fn tags_are_added_removed_and_queried() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (f, _) = bundle_file(d, "k", 0);
    ok(&compliant(d, &["skills", "--db", "s.db", "import", f.to_str().unwrap()]));
    ok(&compliant(d, &["skills", "tag", "k", "fast", "soft", "--db", "s.db"]));
    let out = ok(&compliant(d, &["skills", "tag", "k", "paper", "--remove", "--db", "s.db"]));
    assert!(out.contains("fast, soft"), "{out}");
    let json = ok(&compliant(d, &["skills", "list", "--tag", "soft", "--json", "--db", "s.db"]));
    assert!(json.contains("\"k\""), "{json}");
}

#[test]
fn fit_with_db_stores_the_skill_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/demos");
    let demo = root.join("draw_line.csv");
    let demo = demo.to_str().unwrap();
    let fit = |name: &str| {
        compliant(d, &["fit", "--demo", demo, "--name", name, "--out", "line.json", "--db", "s.db"])
    };
    let out = ok(&fit("line"));
    assert!(out.contains("stored skill `line` in s.db"), "{out}");
    // The stored skill is the written one, bit for bit.
    let written: compliant_skilldb::Skill =
        serde_json::from_str(&std::fs::read_to_string(d.join("line.json")).unwrap()).unwrap();
    let db = SqliteStore::open_existing(d.join("s.db")).unwrap();
    let stored = db.skill("line").unwrap().unwrap();
    assert_eq!(serde_json::to_string(&stored).unwrap(), serde_json::to_string(&written).unwrap());
    drop(db);
    // Refitting the same demonstration is a no-op in the database.
    let again = ok(&fit("line"));
    assert!(again.contains("already in s.db"), "{again}");
    let list = ok(&compliant(d, &["skills", "list", "--json", "--db", "s.db"]));
    let list: serde_json::Value = serde_json::from_str(&list).unwrap();
    assert_eq!(list.as_array().unwrap().len(), 1);
    // A different skill under a taken name is refused, and no file is written.
    let other = root.join("write_b.csv");
    let o = compliant(
        d,
        &[
            "fit",
            "--demo",
            other.to_str().unwrap(),
            "--name",
            "line",
            "--out",
            "b.json",
            "--db",
            "s.db",
        ],
    );
    let err = fails(&o);
    assert!(err.contains("already stored") && err.contains("--name"), "{err}");
    assert!(!d.join("b.json").exists());
}
