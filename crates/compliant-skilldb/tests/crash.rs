//! A writer killed with SIGKILL in the middle of a transaction leaves a database that opens,
//! passes the integrity check, and holds every committed trial (and nothing of the open
//! transaction).
//!
//! The child (this test binary running only [`child_crasher`]) commits 50 trials through the
//! store, printing each id after its commit returned, then opens a large transaction whose
//! dirty pages spill into the WAL, prints `inside`, and waits to be killed.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

use compliant_skilldb::{SkillStore, SqliteStore, TrialQuery, encode_f64_le};

use crate::common::{skill, trial};

const COMMITTED: usize = 50;

fn committed_trial(i: usize) -> compliant_skilldb::Trial {
    let mut t = trial("k", 3, 15, i as u64);
    t.started = "2026-12-13T14:00:00.000Z".into();
    t.finished = "2026-12-13T14:00:01.000Z".into();
    t
}

#[test]
fn child_crasher() {
    let Ok(path) = std::env::var("SKILLDB_CRASH_DB") else {
        return;
    };
    let mut out = std::io::stdout().lock();
    let mut db = SqliteStore::open(&path).unwrap();
    for i in 0..COMMITTED {
        let id = db.add_trial(&committed_trial(i)).unwrap();
        writeln!(out, "committed {id}").unwrap();
        out.flush().unwrap();
    }
    // The uncommitted transaction: a small page cache makes SQLite spill its dirty pages
    // into the WAL before commit, so the WAL holds frames of a transaction that never ends.
    let c = rusqlite::Connection::open(&path).unwrap();
    c.pragma_update(None, "cache_size", 16).unwrap();
    c.execute_batch("BEGIN IMMEDIATE").unwrap();
    let blob = encode_f64_le(&vec![1.5; 3 * 15 * 20]);
    for i in 0..300 {
        c.execute(
            "INSERT INTO trials (skill_id, condition, seed, started, finished, recorded)
             VALUES (1, 'uncommitted', ?1, 'a', 'b', 'c')",
            [i],
        )
        .unwrap();
        let id = c.last_insert_rowid();
        c.execute(
            "INSERT INTO trial_arrays VALUES (?1, 'theta_ks', 3, 300, ?2)",
            rusqlite::params![id, blob],
        )
        .unwrap();
    }
    writeln!(out, "inside").unwrap();
    out.flush().unwrap();
    std::thread::sleep(std::time::Duration::from_secs(600));
}

#[test]
fn sigkill_mid_transaction_keeps_every_committed_trial() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("crash.db");
    SqliteStore::open(&path).unwrap().add_skill(&skill("k", 3, 15, 1), &[]).unwrap();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "crash::child_crasher", "--test-threads=1", "--nocapture"])
        .env("SKILLDB_CRASH_DB", &path)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut committed = Vec::new();
    let mut inside = false;
    for line in BufReader::new(child.stdout.take().unwrap()).lines() {
        let line = line.unwrap();
        // NOTE: libtest may print `test crash::child_crasher ... ` before the first line.
        if let Some((_, id)) = line.split_once("committed ") {
            committed.push(id.trim().parse::<i64>().unwrap());
        } else if line.ends_with("inside") {
            inside = true;
            break;
        }
    }
    // What the test claims to exercise: uncommitted frames are in the WAL when we kill.
    let wal = std::fs::metadata(dir.path().join("crash.db-wal")).map(|m| m.len()).unwrap_or(0);
    child.kill().unwrap(); // SIGKILL on Unix
    let status = child.wait().unwrap();
    assert!(inside, "the child died before opening its transaction: {status}");
    assert!(!status.success());
    assert!(wal > 1 << 20, "WAL only {wal} bytes: the open transaction did not spill");
    assert_eq!(committed.len(), COMMITTED);

    let db = SqliteStore::open_existing(&path).unwrap();
    assert_eq!(db.check_integrity().unwrap(), Vec::<String>::new());
    let all = db.trials(&TrialQuery::default()).unwrap();
    assert_eq!(all.iter().map(|r| r.id).collect::<Vec<_>>(), committed);
    for (i, r) in all.iter().enumerate() {
        assert!(committed_trial(i).bit_eq(&r.trial), "committed trial {i} damaged");
    }
    // And the database takes writes again.
    let mut db = db;
    db.add_trial(&committed_trial(99)).unwrap();
    assert_eq!(db.trial_count("k").unwrap(), COMMITTED as i64 + 1);
}

#[test]
fn child_streamer() {
    let Ok(path) = std::env::var("SKILLDB_STREAM_DB") else {
        return;
    };
    let mut out = std::io::stdout().lock();
    let mut db = SqliteStore::open(&path).unwrap();
    for i in 0.. {
        let id = db.add_trial(&committed_trial(i)).unwrap();
        writeln!(out, "committed {id}").unwrap();
        out.flush().unwrap();
    }
}

#[test]
fn sigkill_during_a_stream_of_store_writes_leaves_only_whole_trials() {
    // Killed at an arbitrary point of `add_trial` (row, arrays and metrics are separate
    // statements of one transaction): every trial in the database must be whole and equal to
    // what was written, and every trial reported committed must be there.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("stream.db");
    SqliteStore::open(&path).unwrap().add_skill(&skill("k", 3, 15, 1), &[]).unwrap();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "crash::child_streamer", "--test-threads=1", "--nocapture"])
        .env("SKILLDB_STREAM_DB", &path)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut committed = Vec::new();
    for line in BufReader::new(child.stdout.take().unwrap()).lines() {
        if let Some((_, id)) = line.unwrap().split_once("committed ") {
            committed.push(id.trim().parse::<i64>().unwrap());
            if committed.len() == 200 {
                break;
            }
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let db = SqliteStore::open_existing(&path).unwrap();
    assert_eq!(db.check_integrity().unwrap(), Vec::<String>::new());
    let all = db.trials(&TrialQuery::default()).unwrap();
    assert!(all.len() >= committed.len(), "{} < {}", all.len(), committed.len());
    for id in &committed {
        assert!(all.iter().any(|r| r.id == *id), "committed trial {id} lost");
    }
    for (i, r) in all.iter().enumerate() {
        assert!(committed_trial(i).bit_eq(&r.trial), "trial {} torn or changed", r.id);
    }
}
