//! 4 processes x 4 threads x 100 trials written concurrently to one database: 1,600 rows,
//! none lost or torn, and `PRAGMA integrity_check` passes.
//!
//! The child processes are this test binary again, running only [`child_writer`] with the
//! database path in `SKILLDB_CHILD_DB` (without it, `child_writer` does nothing).

use std::process::Command;

use compliant_skilldb::{SkillStore, SqliteStore, TrialQuery};

use crate::common::{skill, trial};

const PROCS: usize = 4;
const THREADS: usize = 4;
const PER_THREAD: usize = 100;

fn seed_of(p: usize, t: usize, i: usize) -> u64 {
    (p * 1_000_000 + t * 1_000 + i) as u64
}

/// The trial written as number `i` by thread `t` of process `p`, with fixed timestamps so
/// that the parent can regenerate it and compare bit for bit.
fn expected(p: usize, t: usize, i: usize) -> compliant_skilldb::Trial {
    let mut tr = trial("shared", 3, 15, seed_of(p, t, i));
    tr.condition = format!("p{p}-t{t}");
    tr.sweep = Some(format!("sweep-p{p}"));
    tr.started = "2026-12-13T14:00:00.000Z".into();
    tr.finished = "2026-12-13T14:00:01.000Z".into();
    tr
}

#[test]
fn child_writer() {
    let Ok(path) = std::env::var("SKILLDB_CHILD_DB") else {
        return; // not a child: nothing to do
    };
    let p: usize = std::env::var("SKILLDB_CHILD_ID").unwrap().parse().unwrap();
    std::thread::scope(|s| {
        for t in 0..THREADS {
            let path = path.clone();
            s.spawn(move || {
                // One store (connection) per thread, as documented; reopened every 10 trials,
                // because opening and closing is where lock handling goes wrong (closing a
                // descriptor of the file drops the process's POSIX locks on it).
                for chunk in 0..PER_THREAD / 10 {
                    let mut db = SqliteStore::open(&path).unwrap();
                    for i in chunk * 10..(chunk + 1) * 10 {
                        db.add_trial(&expected(p, t, i)).unwrap();
                    }
                }
            });
        }
    });
}

#[test]
fn four_processes_by_four_threads_lose_no_trial() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("shared.db");
    SqliteStore::open(&path).unwrap().add_skill(&skill("shared", 3, 15, 1), &[]).unwrap();
    let exe = std::env::current_exe().unwrap();
    let children: Vec<_> = (0..PROCS)
        .map(|p| {
            Command::new(&exe)
                .args(["--exact", "concurrency::child_writer", "--test-threads=1"])
                .env("SKILLDB_CHILD_DB", &path)
                .env("SKILLDB_CHILD_ID", p.to_string())
                .stdout(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        let out = c.wait().unwrap();
        assert!(out.success(), "a writer process failed: {out}");
    }
    let db = SqliteStore::open_existing(&path).unwrap();
    assert_eq!(db.check_integrity().unwrap(), Vec::<String>::new());
    let all = db.trials(&TrialQuery::default()).unwrap();
    assert_eq!(all.len(), PROCS * THREADS * PER_THREAD);
    let mut ids: Vec<i64> = all.iter().map(|r| r.id).collect();
    ids.dedup();
    assert_eq!(ids.len(), all.len(), "ids unique");
    // Every trial present once, complete and bit-exact.
    let mut by_seed = std::collections::HashMap::new();
    for r in &all {
        assert!(by_seed.insert(r.trial.seed, &r.trial).is_none(), "duplicate seed");
    }
    for p in 0..PROCS {
        assert_eq!(db.sweep_trials(&format!("sweep-p{p}")).unwrap().len(), THREADS * PER_THREAD);
        for t in 0..THREADS {
            for i in 0..PER_THREAD {
                let want = expected(p, t, i);
                let got = by_seed.get(&want.seed).expect("trial lost");
                assert!(want.bit_eq(got), "trial p{p} t{t} i{i} differs");
            }
        }
    }
    // Each thread's trials are in its own insertion order.
    for p in 0..PROCS {
        for t in 0..THREADS {
            let seq: Vec<u64> = all
                .iter()
                .filter(|r| r.trial.condition == format!("p{p}-t{t}"))
                .map(|r| r.trial.seed)
                .collect();
            assert!(seq.windows(2).all(|w| w[0] < w[1]));
        }
    }
}

#[test]
fn threads_racing_to_create_a_new_database_all_succeed() {
    // Eight stores open a file that does not exist yet: one creates the schema, the others
    // wait (busy timeout, retries) and find it migrated; each then registers the same skill
    // (ensure_skill: stored once) and adds a trial.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fresh.db");
    let stored: usize = std::thread::scope(|s| {
        let hs: Vec<_> = (0..8)
            .map(|i| {
                let path = &path;
                s.spawn(move || {
                    let mut db = SqliteStore::open(path).unwrap();
                    let first = db.ensure_skill(&skill("shared", 3, 15, 1), &[]).unwrap();
                    db.add_trial(&trial("shared", 3, 15, i)).unwrap();
                    usize::from(first)
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).sum()
    });
    assert_eq!(stored, 1, "the skill is stored exactly once");
    let db = SqliteStore::open_existing(&path).unwrap();
    assert_eq!(db.trial_count("shared").unwrap(), 8);
    assert!(db.check_integrity().unwrap().is_empty());
}
