//! Queries by name, task, robot, tag; latest trial; trials of a sweep; explicit removal.

use compliant_skilldb::{
    SkillDbError, SkillQuery, SkillStore, SqliteStore, TrialPolicy, TrialQuery,
};

use crate::common::{skill, trial};

fn db_with_three_skills(dir: &tempfile::TempDir) -> SqliteStore {
    let mut db = SqliteStore::open(dir.path().join("q.db")).unwrap();
    let mut a = skill("line_sawyer", 3, 15, 1);
    let mut b = skill("line_panda", 3, 15, 2);
    b.robot = "panda".into();
    let mut c = skill("write_sawyer", 3, 15, 3);
    c.task = "write".into();
    a.created = "2026-01-01T00:00:00Z".into();
    db.add_skill(&a, &["paper".into()]).unwrap();
    db.add_skill(&b, &["transfer".into(), "paper".into()]).unwrap();
    db.add_skill(&c, &[]).unwrap();
    db
}

fn names(v: Vec<compliant_skilldb::SkillSummary>) -> Vec<String> {
    v.into_iter().map(|s| s.name).collect()
}

#[test]
fn skills_are_found_by_name_task_robot_and_tag() {
    let dir = tempfile::tempdir().unwrap();
    let mut db = db_with_three_skills(&dir);
    let q = |name: Option<&str>, task: Option<&str>, robot: Option<&str>, tag: Option<&str>| {
        SkillQuery {
            name: name.map(Into::into),
            task: task.map(Into::into),
            robot: robot.map(Into::into),
            tag: tag.map(Into::into),
        }
    };
    assert_eq!(
        names(db.find_skills(&SkillQuery::default()).unwrap()),
        ["line_panda", "line_sawyer", "write_sawyer"]
    );
    assert_eq!(
        names(db.find_skills(&q(Some("line_panda"), None, None, None)).unwrap()),
        ["line_panda"]
    );
    assert_eq!(
        names(db.find_skills(&q(None, Some("draw_line"), None, None)).unwrap()),
        ["line_panda", "line_sawyer"]
    );
    assert_eq!(
        names(db.find_skills(&q(None, None, Some("sawyer"), None)).unwrap()),
        ["line_sawyer", "write_sawyer"]
    );
    assert_eq!(
        names(db.find_skills(&q(None, None, None, Some("paper"))).unwrap()),
        ["line_panda", "line_sawyer"]
    );
    assert_eq!(
        names(db.find_skills(&q(None, Some("draw_line"), Some("sawyer"), Some("paper"))).unwrap()),
        ["line_sawyer"]
    );
    assert!(db.find_skills(&q(None, None, None, Some("none"))).unwrap().is_empty());

    db.add_tags("write_sawyer", &["paper".into(), "paper".into()]).unwrap();
    db.remove_tags("line_panda", &["paper".into(), "absent".into()]).unwrap();
    assert_eq!(
        names(db.find_skills(&q(None, None, None, Some("paper"))).unwrap()),
        ["line_sawyer", "write_sawyer"]
    );
    let sum = &db.find_skills(&q(Some("line_panda"), None, None, None)).unwrap()[0];
    assert_eq!(sum.tags, ["transfer"]);
    assert_eq!((sum.dofs.len(), sum.n_basis, sum.trials), (3, 15, 0));
}

#[test]
fn latest_trial_and_sweep_trials_follow_insertion_order() {
    let dir = tempfile::tempdir().unwrap();
    let mut db = db_with_three_skills(&dir);
    assert!(db.latest_trial("line_sawyer").unwrap().is_none());
    let mut ids = Vec::new();
    for i in 0..6 {
        let mut t = trial(if i % 2 == 0 { "line_sawyer" } else { "line_panda" }, 3, 15, i);
        t.sweep = Some(if i < 4 { "sweep-1" } else { "sweep-2" }.into());
        // Clocks lie (another machine): order must not depend on them.
        t.started = format!("2030-01-0{}T00:00:00Z", 9 - i);
        ids.push(db.add_trial(&t).unwrap());
    }
    assert_eq!(db.latest_trial("line_sawyer").unwrap().unwrap().id, ids[4]);
    assert_eq!(db.latest_trial("line_panda").unwrap().unwrap().id, ids[5]);
    let s1: Vec<i64> = db.sweep_trials("sweep-1").unwrap().iter().map(|r| r.id).collect();
    assert_eq!(s1, ids[..4]);
    let s2 = db.sweep_trials("sweep-2").unwrap();
    assert_eq!(s2.iter().map(|r| r.id).collect::<Vec<_>>(), ids[4..]);
    let limited = db
        .trials(&TrialQuery {
            skill: Some("line_sawyer".into()),
            sweep: Some("sweep-1".into()),
            limit: Some(1),
            ..TrialQuery::default()
        })
        .unwrap();
    assert_eq!(limited.len(), 1);
    assert_eq!(limited[0].id, ids[0]);
    assert_eq!(db.trial_count("line_sawyer").unwrap(), 3);
}

#[test]
fn removing_a_skill_never_deletes_trials_implicitly() {
    let dir = tempfile::tempdir().unwrap();
    let mut db = db_with_three_skills(&dir);
    db.add_trial(&trial("line_sawyer", 3, 15, 1)).unwrap();
    db.add_trial(&trial("line_sawyer", 3, 15, 2)).unwrap();
    let err = db.remove_skill("line_sawyer", TrialPolicy::Refuse).unwrap_err();
    assert!(matches!(err, SkillDbError::SkillHasTrials { trials: 2, .. }), "{err}");
    assert_eq!(db.trial_count("line_sawyer").unwrap(), 2, "nothing deleted");
    // A skill without trials goes with Refuse.
    assert_eq!(db.remove_skill("write_sawyer", TrialPolicy::Refuse).unwrap(), 0);
    assert!(db.skill("write_sawyer").unwrap().is_none());
    // Explicitly asked: trials, arrays, metrics, tags all go; the database stays consistent.
    assert_eq!(db.remove_skill("line_sawyer", TrialPolicy::DeleteTrials).unwrap(), 2);
    assert!(db.skill("line_sawyer").unwrap().is_none());
    assert!(db.trials(&TrialQuery::default()).unwrap().is_empty());
    assert!(db.check_integrity().unwrap().is_empty());
    assert!(matches!(
        db.remove_skill("line_sawyer", TrialPolicy::DeleteTrials),
        Err(SkillDbError::SkillNotFound { .. })
    ));
}

#[test]
fn the_schema_itself_refuses_to_orphan_trials() {
    // Defence in depth: even raw SQL cannot delete a skill that still has trials.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.db");
    let mut db = SqliteStore::open(&path).unwrap();
    db.add_skill(&skill("k", 3, 15, 1), &[]).unwrap();
    db.add_trial(&trial("k", 3, 15, 1)).unwrap();
    drop(db);
    let c = rusqlite::Connection::open(&path).unwrap();
    c.pragma_update(None, "foreign_keys", true).unwrap();
    assert!(c.execute("DELETE FROM skills WHERE name = 'k'", []).is_err());
}

#[test]
fn ensure_skill_stores_once_and_refuses_a_different_skill_of_the_same_name() {
    let dir = tempfile::tempdir().unwrap();
    let mut db = SqliteStore::open(dir.path().join("e.db")).unwrap();
    let s = skill("k", 3, 15, 1);
    assert!(db.ensure_skill(&s, &["run".into()]).unwrap());
    assert!(!db.ensure_skill(&s, &[]).unwrap(), "same source: kept");
    let mut other = skill("k", 3, 15, 2);
    other.source_hash = "different".into();
    assert!(matches!(db.ensure_skill(&other, &[]), Err(SkillDbError::SkillExists { .. })));
    assert!(crate::common::skill_bit_eq(&db.skill("k").unwrap().unwrap(), &s));
}

#[test]
fn stores_move_between_threads_and_the_trait_is_object_safe() {
    fn send<T: Send>() {}
    fn send_sync<T: Send + Sync>() {}
    send::<SqliteStore>();
    send::<Box<dyn SkillStore>>();
    send_sync::<compliant_skilldb::Skill>();
    send_sync::<compliant_skilldb::Trial>();
    send_sync::<compliant_skilldb::SkillBundle>();
    send_sync::<SkillDbError>();
    let dir = tempfile::tempdir().unwrap();
    let db: Box<dyn SkillStore> = Box::new(SqliteStore::open(dir.path().join("o.db")).unwrap());
    let db = std::thread::spawn(move || {
        assert!(db.find_skills(&SkillQuery::default()).unwrap().is_empty());
        db
    })
    .join()
    .unwrap();
    assert!(db.latest_trial("none").unwrap().is_none());
}
