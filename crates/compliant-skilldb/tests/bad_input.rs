//! Bad input gives a clear error and changes nothing.

use std::path::Path;

use compliant_skilldb::{
    BUNDLE_FORMAT_VERSION, Metric, SkillBundle, SkillDbError, SkillQuery, SkillStore, SqliteStore,
    Trial, TrialQuery,
};
use nalgebra::DMatrix;

use crate::common::{skill, trial};

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

#[test]
fn a_file_that_is_not_a_database_is_refused_and_left_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    for (name, content) in [
        ("notes.txt", b"x,y,z\n1,2,3\n".to_vec()),
        ("short.bin", vec![0x53, 0x51]),
        ("zeros.bin", vec![0; 4096]),
    ] {
        let p = dir.path().join(name);
        std::fs::write(&p, &content).unwrap();
        let err = SqliteStore::open(&p).unwrap_err();
        assert!(matches!(err, SkillDbError::NotADatabase { .. }), "{name}: {err}");
        assert!(err.to_string().contains("not a skill database"), "{err}");
        assert_eq!(bytes(&p), content, "{name} was modified");
        assert!(!dir.path().join(format!("{name}-wal")).exists());
    }
    let err = SqliteStore::open(dir.path()).unwrap_err();
    assert!(matches!(err, SkillDbError::NotADatabase { .. }), "directory: {err}");
}

#[test]
fn another_applications_sqlite_file_is_refused_and_left_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("other.db");
    let c = rusqlite::Connection::open(&p).unwrap();
    c.execute_batch("CREATE TABLE photos (id INTEGER PRIMARY KEY, path TEXT); INSERT INTO photos VALUES (1, 'a.jpg');")
        .unwrap();
    drop(c);
    let before = bytes(&p);
    let err = SqliteStore::open(&p).unwrap_err();
    assert!(matches!(err, SkillDbError::ForeignDatabase { tables: 1, .. }), "{err}");
    assert_eq!(bytes(&p), before);
}

#[test]
fn a_newer_schema_is_refused_and_left_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("new.db");
    let mut db = SqliteStore::open(&p).unwrap();
    db.add_skill(&skill("k", 3, 15, 1), &[]).unwrap();
    drop(db);
    let c = rusqlite::Connection::open(&p).unwrap();
    c.pragma_update(None, "user_version", 99).unwrap();
    drop(c); // last connection: checkpoints the WAL into the file
    let before = bytes(&p);
    let err = SqliteStore::open(&p).unwrap_err();
    match &err {
        SkillDbError::NewerSchema { found, supported, .. } => {
            assert_eq!((*found, *supported), (99, compliant_skilldb::SCHEMA_VERSION));
        }
        other => panic!("expected NewerSchema, got {other}"),
    }
    assert!(err.to_string().contains("newer"), "{err}");
    assert_eq!(bytes(&p), before, "file was modified");
}

#[test]
fn open_existing_does_not_create_a_database() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("absent.db");
    let err = SqliteStore::open_existing(&p).unwrap_err();
    assert!(matches!(err, SkillDbError::Missing { .. }), "{err}");
    assert!(!p.exists());
}

/// Everything visible in a store, to check that a failed write changed nothing.
fn snapshot(db: &SqliteStore) -> String {
    let skills = db.find_skills(&SkillQuery::default()).unwrap();
    let trials = db.trials(&TrialQuery::default()).unwrap();
    format!("{skills:?}{trials:?}")
}

fn db_with_one_skill(dir: &tempfile::TempDir) -> SqliteStore {
    let mut db = SqliteStore::open(dir.path().join("b.db")).unwrap();
    db.add_skill(&skill("k", 3, 15, 1), &["t".into()]).unwrap();
    db.add_trial(&trial("k", 3, 15, 1)).unwrap();
    db
}

#[test]
fn malformed_or_wrong_version_bundles_are_refused_and_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut db = db_with_one_skill(&dir);
    let good = SkillBundle::new(skill("new", 3, 15, 2), vec![], vec![trial("new", 3, 15, 3)]);
    let good_json: serde_json::Value =
        serde_json::from_str(&good.to_json_pretty().unwrap()).unwrap();
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = good_json.clone();
        f(&mut v);
        v.to_string()
    };
    let cases: Vec<(&str, String)> = vec![
        ("not json", "{ this is not json".into()),
        ("array", "[1, 2]".into()),
        (
            "no format",
            edit(&|v| {
                v.as_object_mut().unwrap().remove("format");
            }),
        ),
        ("other format", edit(&|v| v["format"] = "compliant-skill".into())),
        ("newer version", edit(&|v| v["format_version"] = 2.into())),
        ("version as text", edit(&|v| v["format_version"] = "1".into())),
        (
            "missing skill",
            edit(&|v| {
                v.as_object_mut().unwrap().remove("skill");
            }),
        ),
        ("unknown field", edit(&|v| v["extra"] = true.into())),
        ("unknown skill field", edit(&|v| v["skill"]["colour"] = "red".into())),
        ("truncated matrix", edit(&|v| v["skill"]["force"]["weights"][1] = 2.into())),
        ("trial of another skill", edit(&|v| v["trials"][0]["skill"] = "k".into())),
        (
            "trial wrong rows",
            edit(&|v| {
                v["trials"][0]["learned"]["theta_ks"] = serde_json::json!([[1.0, 2.0], 2, 1])
            }),
        ),
        ("metric of bad type", edit(&|v| v["trials"][0]["metrics"]["caught"] = "yes".into())),
        ("empty name", edit(&|v| v["skill"]["name"] = "".into())),
        ("newer skill format", edit(&|v| v["skill"]["format_version"] = 99.into())),
    ];
    let before = snapshot(&db);
    for (what, text) in cases {
        let err = match SkillBundle::from_json(&text) {
            Ok(b) => db.import(&b, None).unwrap_err(),
            Err(e) => e,
        };
        let ok = match what {
            "newer version" => matches!(err, SkillDbError::BundleVersion { found: 2, .. }),
            "trial wrong rows" => matches!(err, SkillDbError::Shape { .. }),
            "empty name" => matches!(err, SkillDbError::InvalidName { .. }),
            _ => matches!(err, SkillDbError::MalformedBundle { .. }),
        };
        assert!(ok, "{what}: unexpected error {err:?}");
        assert_eq!(snapshot(&db), before, "{what}: the database changed");
    }
    // A bundle built in code with a wrong version is refused by import itself.
    let mut b = good.clone();
    b.format_version = BUNDLE_FORMAT_VERSION + 1;
    assert!(matches!(db.import(&b, None), Err(SkillDbError::BundleVersion { .. })));
    // A name clash changes nothing, even though the trials are fine.
    let mut clash = good.clone();
    clash.skill.name = "k".into();
    for t in &mut clash.trials {
        t.skill = "k".into();
    }
    assert!(matches!(db.import(&clash, None), Err(SkillDbError::SkillExists { .. })));
    assert_eq!(snapshot(&db), before);
    // And the good one imports.
    db.import(&good, None).unwrap();
    assert_ne!(snapshot(&db), before);
}

#[test]
fn a_batch_with_one_bad_trial_stores_none_of_them() {
    let dir = tempfile::tempdir().unwrap();
    let mut db = db_with_one_skill(&dir);
    let before = snapshot(&db);
    // The third trial's skill does not exist: found inside the transaction, after two inserts.
    let batch = vec![trial("k", 3, 15, 5), trial("k", 3, 15, 6), trial("nope", 3, 15, 7)];
    let err = db.add_trials(&batch).unwrap_err();
    assert!(matches!(err, SkillDbError::SkillNotFound { .. }), "{err}");
    assert_eq!(snapshot(&db), before);
}

#[test]
fn inconsistent_skills_and_trials_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut db = db_with_one_skill(&dir);
    let before = snapshot(&db);

    let mut s = skill("s1", 3, 15, 9);
    s.force.weights[(1, 4)] = f64::NAN;
    let err = db.add_skill(&s, &[]).unwrap_err();
    assert!(matches!(err, SkillDbError::NonFinite { index: 13, .. }), "{err}");

    let mut s = skill("s2", 3, 15, 9);
    s.motion.weights = DMatrix::zeros(2, 20);
    assert!(matches!(db.add_skill(&s, &[]), Err(SkillDbError::Shape { .. })));

    let mut s = skill("s3", 3, 15, 9);
    s.motion.duration = 0.0;
    assert!(matches!(db.add_skill(&s, &[]), Err(SkillDbError::NonFinite { .. })));

    assert!(matches!(
        db.add_skill(&skill(" padded", 3, 15, 9), &[]),
        Err(SkillDbError::InvalidName { .. })
    ));
    assert!(matches!(
        db.add_skill(&skill("s4", 3, 15, 9), &["bad\ntag".into()]),
        Err(SkillDbError::InvalidName { .. })
    ));
    assert!(matches!(
        db.add_skill(&skill("k", 3, 15, 9), &[]),
        Err(SkillDbError::SkillExists { .. })
    ));

    let mut t = trial("k", 3, 15, 2);
    t.learned.as_mut().unwrap().theta_kd = DMatrix::zeros(3, 14);
    assert!(matches!(db.add_trial(&t), Err(SkillDbError::Shape { .. })));
    let mut t = trial("k", 2, 15, 2);
    assert!(matches!(db.add_trial(&t), Err(SkillDbError::Shape { .. })));
    t = trial("k", 3, 15, 2);
    t.learned.as_mut().unwrap().theta_f[(0, 0)] = f64::INFINITY;
    assert!(matches!(db.add_trial(&t), Err(SkillDbError::NonFinite { .. })));
    let mut t = Trial::new("k", "", 1);
    assert!(matches!(db.add_trial(&t), Err(SkillDbError::InvalidName { .. })));
    t.condition = "c".into();
    t.metrics.insert(String::new(), Metric::Bool(true));
    assert!(matches!(db.add_trial(&t), Err(SkillDbError::InvalidName { .. })));
    assert!(matches!(
        db.add_trial(&Trial::new("absent", "c", 1)),
        Err(SkillDbError::SkillNotFound { .. })
    ));
    assert_eq!(snapshot(&db), before, "a refused write changed the database");
}
