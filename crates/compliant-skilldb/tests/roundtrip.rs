//! Round trips through the database and through export/import are bit-exact.

use compliant_skilldb::{
    Metric, SkillBundle, SkillStore, SqliteStore, Trial, TrialOrder, TrialQuery,
};

use crate::common::{skill, skill_bit_eq, trial};

#[test]
fn skill_and_trials_round_trip_bit_exact_through_the_database() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.db");
    let s = skill("draw_line", 3, 15, 1);
    let trials: Vec<Trial> = (0..5).map(|i| trial("draw_line", 3, 15, i)).collect();
    {
        let mut db = SqliteStore::open(&path).unwrap();
        db.add_skill(&s, &["paper".into(), "sawyer".into()]).unwrap();
        for t in &trials {
            db.add_trial(t).unwrap();
        }
    }
    // Reopen: the values must come from disk, not from a cache.
    let db = SqliteStore::open_existing(&path).unwrap();
    let back = db.skill("draw_line").unwrap().unwrap();
    assert!(skill_bit_eq(&s, &back), "skill changed in the database");
    let recs = db
        .trials(&TrialQuery { skill: Some("draw_line".into()), ..TrialQuery::default() })
        .unwrap();
    assert_eq!(recs.len(), trials.len());
    for (t, r) in trials.iter().zip(&recs) {
        assert!(t.bit_eq(&r.trial), "trial changed:\n{t:?}\n{:?}", r.trial);
    }
    assert!(recs.windows(2).all(|w| w[0].id < w[1].id));
    assert_eq!(db.tags("draw_line").unwrap(), vec!["paper", "sawyer"]);
}

#[test]
fn non_finite_metrics_and_extreme_seeds_survive_the_database() {
    let dir = tempfile::tempdir().unwrap();
    let mut db = SqliteStore::open(dir.path().join("s.db")).unwrap();
    db.add_skill(&skill("k", 2, 4, 2), &[]).unwrap();
    let mut t = Trial::new("k", "diverged", u64::MAX);
    t.metrics.insert("rmse_x_m".into(), Metric::Number(f64::INFINITY));
    t.metrics.insert("rmse_y_m".into(), Metric::Number(f64::NAN));
    t.metrics.insert("peak_n".into(), Metric::Number(-0.0));
    t.metrics.insert("caught".into(), Metric::Bool(false));
    db.add_trial(&t).unwrap();
    let mut t2 = Trial::new("k", "c", 1 << 63);
    t2.learned = None;
    db.add_trial(&t2).unwrap();
    let back = db.trials(&TrialQuery::default()).unwrap();
    assert!(t.bit_eq(&back[0].trial), "{:?}", back[0].trial);
    assert!(t2.bit_eq(&back[1].trial));
    assert_eq!(back[0].trial.seed, u64::MAX);
    assert_eq!(
        db.latest_trial("k").unwrap().unwrap().trial.seed,
        1 << 63,
        "latest = last inserted"
    );
    let newest =
        db.trials(&TrialQuery { order: TrialOrder::NewestFirst, ..TrialQuery::default() }).unwrap();
    assert_eq!(newest[0].id, back[1].id);
}

#[test]
fn export_import_round_trip_is_bit_exact_between_databases() {
    let dir = tempfile::tempdir().unwrap();
    let s = skill("write_a", 3, 15, 3);
    let trials: Vec<Trial> = (10..14).map(|i| trial("write_a", 3, 15, i)).collect();
    let mut a = SqliteStore::open(dir.path().join("a.db")).unwrap();
    a.add_skill(&s, &["paper".into()]).unwrap();
    a.add_trials(&trials).unwrap();
    let json = a.export("write_a").unwrap().to_json_pretty().unwrap();
    // Through text, as between machines.
    let file = dir.path().join("write_a.json");
    std::fs::write(&file, &json).unwrap();
    let bundle = SkillBundle::from_json(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert!(skill_bit_eq(&s, &bundle.skill), "skill changed through JSON");
    for (t, b) in trials.iter().zip(&bundle.trials) {
        assert!(t.bit_eq(b), "trial changed through JSON");
    }
    let mut b = SqliteStore::open(dir.path().join("b.db")).unwrap();
    let rep = b.import(&bundle, None).unwrap();
    assert_eq!((rep.trials, rep.tags), (4, 1));
    assert!(skill_bit_eq(&s, &b.skill("write_a").unwrap().unwrap()));
    let back = b.trials(&TrialQuery::default()).unwrap();
    assert_eq!(back.len(), 4);
    for (t, r) in trials.iter().zip(&back) {
        assert!(t.bit_eq(&r.trial));
    }
    // And exported again, the document holds the same data (timestamps of export aside).
    let again = b.export("write_a").unwrap();
    assert_eq!(again.skill, bundle.skill);
    assert_eq!(again.trials, bundle.trials);

    // Import under another name into the same database (transfer to another robot).
    a.import(&bundle, Some("write_a_panda")).unwrap();
    assert_eq!(a.trial_count("write_a_panda").unwrap(), 4);
    assert_eq!(a.trial_count("write_a").unwrap(), 4);
}

#[test]
fn non_finite_metrics_survive_export_import() {
    let mut t = Trial::new("k", "c", 7);
    t.metrics.insert("a".into(), Metric::Number(f64::NEG_INFINITY));
    t.metrics.insert("b".into(), Metric::Number(f64::NAN));
    let b = SkillBundle::new(crate::common::skill("k", 2, 4, 4), vec![], vec![t.clone()]);
    let back = SkillBundle::from_json(&b.to_json_pretty().unwrap()).unwrap();
    assert!(t.bit_eq(&back.trials[0]));
}

#[test]
fn every_shape_round_trips_bit_exact_including_empty_profiles() {
    // M = 1..7 DOFs (a 7-joint arm), N = 0..40 basis functions: shapes, not just values,
    // must survive (an N = 0 profile is an empty, zero-length blob).
    let dir = tempfile::tempdir().unwrap();
    let mut db = SqliteStore::open(dir.path().join("shapes.db")).unwrap();
    for (k, (m, n)) in [(1, 0), (1, 1), (2, 7), (3, 15), (6, 40), (7, 25)].into_iter().enumerate() {
        let name = format!("s{k}");
        let s = skill(&name, m, n, 100 + k as u64);
        let t = trial(&name, m, n, 200 + k as u64);
        db.add_skill(&s, &[]).unwrap();
        db.add_trial(&t).unwrap();
        assert!(skill_bit_eq(&s, &db.skill(&name).unwrap().unwrap()), "M={m} N={n}");
        let back = db.latest_trial(&name).unwrap().unwrap().trial;
        assert!(t.bit_eq(&back), "M={m} N={n}");
        let b =
            SkillBundle::from_json(&db.export(&name).unwrap().to_json_pretty().unwrap()).unwrap();
        assert!(skill_bit_eq(&s, &b.skill) && t.bit_eq(&b.trials[0]), "JSON M={m} N={n}");
    }
}
