//! A schema-version-1 database, written by hand here exactly as version 1 of the crate wrote
//! it, is migrated to the current version on open, keeping every row.

use compliant_skilldb::{
    APPLICATION_ID, SCHEMA_VERSION, SkillStore, SqliteStore, Trial, encode_f64_le,
};
use rusqlite::{Connection, params};

/// Schema version 1, frozen (a copy, on purpose: the crate's copy must not drift from it).
const V1: &str = "
CREATE TABLE schema_history (version INTEGER PRIMARY KEY, applied TEXT NOT NULL);
CREATE TABLE skills (
    id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, task TEXT NOT NULL, robot TEXT NOT NULL,
    space TEXT NOT NULL CHECK (space IN ('task', 'joint')), dofs TEXT NOT NULL,
    n_dofs INTEGER NOT NULL CHECK (n_dofs > 0), n_basis INTEGER NOT NULL CHECK (n_basis >= 0),
    alpha_s REAL NOT NULL, basis TEXT NOT NULL, encoder TEXT NOT NULL,
    force_encoder TEXT NOT NULL, motion_encoder TEXT NOT NULL, duration REAL NOT NULL,
    fit_dofs TEXT NOT NULL, format_version INTEGER NOT NULL, created TEXT NOT NULL,
    source_hash TEXT NOT NULL, recorded TEXT NOT NULL);
CREATE INDEX skills_by_task ON skills (task);
CREATE INDEX skills_by_robot ON skills (robot);
CREATE TABLE skill_arrays (
    skill_id INTEGER NOT NULL REFERENCES skills (id) ON DELETE CASCADE, name TEXT NOT NULL,
    rows INTEGER NOT NULL CHECK (rows >= 0), cols INTEGER NOT NULL CHECK (cols >= 0),
    data BLOB NOT NULL CHECK (length(data) = 8 * rows * cols),
    PRIMARY KEY (skill_id, name)) WITHOUT ROWID;
CREATE TABLE tags (
    skill_id INTEGER NOT NULL REFERENCES skills (id) ON DELETE CASCADE, tag TEXT NOT NULL,
    PRIMARY KEY (skill_id, tag)) WITHOUT ROWID;
CREATE INDEX tags_by_tag ON tags (tag);
CREATE TABLE trials (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    skill_id INTEGER NOT NULL REFERENCES skills (id) ON DELETE RESTRICT,
    condition TEXT NOT NULL, seed INTEGER NOT NULL, law TEXT, robot TEXT, output TEXT,
    started TEXT NOT NULL, finished TEXT NOT NULL, recorded TEXT NOT NULL);
CREATE INDEX trials_by_skill ON trials (skill_id, id);
CREATE TABLE trial_arrays (
    trial_id INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE, name TEXT NOT NULL,
    rows INTEGER NOT NULL CHECK (rows >= 0), cols INTEGER NOT NULL CHECK (cols >= 0),
    data BLOB NOT NULL CHECK (length(data) = 8 * rows * cols),
    PRIMARY KEY (trial_id, name)) WITHOUT ROWID;
CREATE TABLE trial_metrics (
    trial_id INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE, name TEXT NOT NULL,
    kind TEXT NOT NULL CHECK (kind IN ('number', 'bool')), value REAL, bits INTEGER NOT NULL,
    PRIMARY KEY (trial_id, name)) WITHOUT ROWID;
";

/// A v1 database holding skill `old` (1 DOF, N = 2) with tag `paper` and one trial.
pub fn make_v1(path: &std::path::Path) {
    let c = Connection::open(path).unwrap();
    c.execute_batch(V1).unwrap();
    c.pragma_update(None, "application_id", APPLICATION_ID).unwrap();
    c.pragma_update(None, "user_version", 1).unwrap();
    c.execute("INSERT INTO schema_history VALUES (1, '2026-01-01T00:00:00.000Z')", []).unwrap();
    c.execute(
        "INSERT INTO skills VALUES (1, 'old', 'draw_line', 'sawyer', 'task', '[\"x\"]', 1, 2,
            4.0, '{\"type\":\"gaussian\",\"n\":2}', '{\"type\":\"dmp\"}',
            '{\"type\":\"force_profile\"}', 'dmp', 1.5, '[\"x\"]', 1,
            '2026-01-01T00:00:00Z', 'abc', '2026-01-01T00:00:00.000Z')",
        [],
    )
    .unwrap();
    let arr = |name: &str, v: &[f64]| {
        c.execute(
            "INSERT INTO skill_arrays VALUES (1, ?1, 1, ?2, ?3)",
            params![name, v.len() as i64, encode_f64_le(v)],
        )
        .unwrap();
    };
    arr("theta_p", &[0.1, 0.2, 0.3]);
    arr("start", &[0.0]);
    arr("goal", &[0.5]);
    arr("theta_fd", &[-1.0, -2.0]);
    arr("fit_rmse", &[1e-4]);
    c.execute("INSERT INTO tags VALUES (1, 'paper')", []).unwrap();
    c.execute(
        "INSERT INTO trials (skill_id, condition, seed, law, robot, output, started, finished,
             recorded)
         VALUES (1, 'nominal', 42, 'biomimetic', NULL, NULL, 'a', 'b', 'c')",
        [],
    )
    .unwrap();
    c.execute(
        "INSERT INTO trial_metrics VALUES (1, 'rmse_x_m', 'number', 0.25, ?1)",
        [0.25f64.to_bits() as i64],
    )
    .unwrap();
}

#[test]
fn version_1_database_is_migrated_on_open_keeping_every_row() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v1.db");
    make_v1(&path);
    let mut db = SqliteStore::open(&path).unwrap();
    assert_eq!(db.schema_version().unwrap(), SCHEMA_VERSION);
    assert!(db.check_integrity().unwrap().is_empty());

    let s = db.skill("old").unwrap().unwrap();
    assert_eq!(s.motion.weights.as_slice(), &[0.1, 0.2, 0.3]);
    assert_eq!(s.force.weights.as_slice(), &[-1.0, -2.0]);
    assert_eq!(s.motion.goal.as_slice(), &[0.5]);
    assert_eq!(s.motion.duration, 1.5);
    assert_eq!(db.tags("old").unwrap(), vec!["paper"]);
    let old = db.latest_trial("old").unwrap().unwrap();
    assert_eq!(old.trial.seed, 42);
    assert_eq!(old.trial.sweep, None, "v1 trials have no sweep");
    assert_eq!(old.trial.metrics["rmse_x_m"].as_f64(), Some(0.25));

    // The v2 feature works on the migrated database.
    let mut t = Trial::new("old", "nominal", 43);
    t.sweep = Some("s1".into());
    db.add_trial(&t).unwrap();
    assert_eq!(db.sweep_trials("s1").unwrap().len(), 1);
    drop(db);

    // The migration is recorded and not re-run.
    let c = Connection::open(&path).unwrap();
    let versions: Vec<i64> = c
        .prepare("SELECT version FROM schema_history ORDER BY version")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(versions, (1..=SCHEMA_VERSION).collect::<Vec<_>>());
    drop(c);
    let db = SqliteStore::open(&path).unwrap();
    assert_eq!(db.trial_count("old").unwrap(), 2);
}

/// Version 3 names joint-space force metrics in N m: a migrated database renames
/// `force_rmse_<joint>_n` of joint-space skills' trials to `_nm` and leaves task-space ones (N)
/// and every other metric alone.
#[test]
fn joint_torque_metrics_are_renamed_to_newton_metres() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v1.db");
    make_v1(&path); // skill 1 `old`: task space, trial 1
    let c = Connection::open(&path).unwrap();
    c.execute(
        "INSERT INTO skills SELECT 2, 'arm', task, 'panda', 'joint', dofs, n_dofs, n_basis,
             alpha_s, basis, encoder, force_encoder, motion_encoder, duration, fit_dofs,
             format_version, created, 'def', recorded FROM skills WHERE id = 1",
        [],
    )
    .unwrap();
    c.execute(
        "INSERT INTO trials (skill_id, condition, seed, law, robot, output, started, finished,
             recorded)
         VALUES (2, 'A', 0, 'biomimetic', 'panda', NULL, 'a', 'b', 'c')",
        [],
    )
    .unwrap();
    let metric = |trial: i64, name: &str, v: f64| {
        c.execute(
            "INSERT INTO trial_metrics VALUES (?1, ?2, 'number', ?3, ?4)",
            params![trial, name, v, v.to_bits() as i64],
        )
        .unwrap();
    };
    metric(1, "force_rmse_x_n", 1.5);
    metric(2, "force_rmse_fer_joint2_n", 18.1);
    metric(2, "rmse_fer_joint2", 0.03);
    drop(c);

    let db = SqliteStore::open(&path).unwrap();
    assert!(db.check_integrity().unwrap().is_empty());
    let task = db.latest_trial("old").unwrap().unwrap().trial.metrics;
    assert_eq!(task["force_rmse_x_n"].as_f64(), Some(1.5), "task-space forces stay in N");
    let joint = db.latest_trial("arm").unwrap().unwrap().trial.metrics;
    assert_eq!(joint["force_rmse_fer_joint2_nm"].as_f64(), Some(18.1));
    assert!(!joint.contains_key("force_rmse_fer_joint2_n"), "{joint:?}");
    assert_eq!(joint["rmse_fer_joint2"].as_f64(), Some(0.03));
}
