//! The `compliant` binary on sweeps, each run its own process: determinism (issue 14.8: two runs,
//! `--jobs 1` against `--jobs 2`, shards plus `merge`, all bit-identical), interrupts and
//! `--resume` (issue 14.5), `merge` naming missing and incomplete shards, and the files of
//! `compliant sweep` run without SLURM (`local.sh`) and on a real SLURM (issue 18; skipped, with
//! a message, where no SLURM answers, unless `COMPLIANT_REQUIRE_SLURM=1`, which `.ci/run` sets
//! after starting one with `.ci/slurm up`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use compliant_skilldb::{SkillStore, SqliteStore};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_compliant"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn ok(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what}: {}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A small sweep on the simulated Panda catching a ball: two fixed stiffnesses and the adaptive
/// law, `seeds` seeds, `duration` seconds, with sensor noise so that the seed matters. (The
/// stiffnesses stay at most 1000 N/m: from 1500 up, fixed, the safety layer's joint-velocity
/// limit stops these trials when the ball lands, and a safe-stopped trial makes a run exit 4.)
fn config(dir: &Path, name: &str, seeds: &[u64], duration: f64) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    let base = root().join("examples/experiments/catch_ball.toml");
    std::fs::write(
        &p,
        format!(
            r#"extends = "{}"
name = "{name}"
duration = {duration}
seeds = {seeds:?}
conditions = []
[backend.sensor]
force_noise_std = 2.0
torque_noise_std = 0.2
[demo]
duration = {duration}
[[sweep]]
name = "sigma"
key = "law.k_s_init"
with = {{ law = {{ q_s = 0.0, q_d = 0.0, q_f = 0.0 }} }}
values = [[500.0, 500.0, 500.0, 500.0, 500.0, 250.0, 250.0], [1000.0, 1000.0, 1000.0, 1000.0, 1000.0, 500.0, 500.0]]
[[sweep]]
name = "adaptive"
key = "law.q_s"
values = [300.0]
"#,
            base.display()
        ),
    )
    .expect("write config");
    p
}

/// Every file of a run directory (relative path, bytes) except `timing.json` (wall times).
fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, d: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.expect("entry").path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).expect("inside").display().to_string();
                if rel != "timing.json" {
                    out.insert(rel, std::fs::read(&p).expect("read"));
                }
            }
        }
    }
    let mut m = BTreeMap::new();
    walk(dir, dir, &mut m);
    m
}

fn assert_same(a: &Path, b: &Path, what: &str) {
    let (x, y) = (contents(a), contents(b));
    let xk: Vec<&String> = x.keys().collect();
    let yk: Vec<&String> = y.keys().collect();
    assert_eq!(xk, yk, "{what}: the same files");
    for (k, v) in &x {
        assert!(v == &y[k], "{what}: {k} differs between {} and {}", a.display(), b.display());
    }
    assert!(
        x.keys().any(|k| k.starts_with("trials/") && k.ends_with(".csv")),
        "{what}: per-tick CSVs compared"
    );
    assert!(x.contains_key("summary.json"));
}

fn run(cfg: &Path, out: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("run")
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .arg("--db")
        .arg(out.with_extension("db"))
        .arg("--quiet")
        .args(extra)
        .output()
        .expect("run compliant")
}

/// The sweep used by the determinism, merge and cluster tests, and its unsharded reference run
/// (`--jobs 2`), made once per test binary.
struct Fixture {
    _tmp: tempfile::TempDir,
    dir: PathBuf,
    cfg: PathBuf,
    reference: PathBuf,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let tmp = tempfile::tempdir().expect("tempdir");
        let dir = tmp.path().to_path_buf();
        let cfg = config(&dir, "det_sweep", &[0, 1], 0.6);
        let reference = dir.join("reference");
        ok(&run(&cfg, &reference, &["--jobs", "2"]), "reference run");
        Fixture { _tmp: tmp, dir, cfg, reference }
    })
}

fn trial_csvs(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    contents(dir)
        .into_iter()
        .filter(|(k, _)| k.starts_with("trials/") && k.ends_with(".csv"))
        .collect()
}

#[test]
fn the_seed_matters_in_the_determinism_sweep() {
    // Without this the determinism tests below could pass on a sweep where nothing varies.
    let f = fixture();
    let csv = trial_csvs(&f.reference);
    assert_eq!(csv.len(), 6, "3 conditions x 2 seeds: {:?}", csv.keys());
    let by_cond = |seed: &str| -> Vec<&Vec<u8>> {
        csv.iter().filter(|(k, _)| k.ends_with(&format!("-s{seed}.csv"))).map(|(_, v)| v).collect()
    };
    for (a, b) in by_cond("0").iter().zip(by_cond("1")) {
        assert_ne!(*a, b, "seeds 0 and 1 of one condition give different per-tick series");
    }
}

#[test]
fn determinism_two_runs_are_bit_identical() {
    let f = fixture();
    let again = f.dir.join("again");
    ok(&run(&f.cfg, &again, &["--jobs", "2"]), "second run");
    assert_same(&f.reference, &again, "two runs of one config and seeds");
}

#[test]
fn determinism_jobs_1_and_jobs_2_are_bit_identical() {
    let f = fixture();
    let one = f.dir.join("jobs1");
    ok(&run(&f.cfg, &one, &["--jobs", "1"]), "--jobs 1 run");
    assert_same(&f.reference, &one, "--jobs 1 against --jobs 2");
}

#[test]
fn determinism_shards_merged_equal_the_unsharded_run_and_merge_names_missing_shards() {
    let f = fixture();
    let d = f.dir.join("shards");
    let shard = |i: usize| d.join(format!("shard-{i}-of-3"));
    for i in [0, 2] {
        ok(&run(&f.cfg, &shard(i), &["--shard", &format!("{i}/3"), "--jobs", "1"]), "shard");
    }
    // Shard 1 missing: merge names it and its trials, exits 4, writes nothing.
    let merged = d.join("merged");
    let merge = |extra: &[&str]| {
        bin()
            .arg("merge")
            .args((0..3).map(shard))
            .arg("--out")
            .arg(&merged)
            .args(extra)
            .output()
            .expect("merge")
    };
    let out = merge(&[]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{e}");
    assert!(e.contains("1 of 3 shards are missing or incomplete (4 of 6 trials present)"), "{e}");
    assert!(
        e.contains("shard 1/3: missing") && e.contains("shard-1-of-3 has no summary.json"),
        "{e}"
    );
    assert!(e.contains("trials 1, 4") && e.contains("--resume"), "{e}");
    assert!(!merged.exists(), "nothing written");

    // Shard 2 incomplete (as an interrupt leaves it: fewer trials, marked interrupted).
    let s2 = shard(2).join("summary.json");
    let mut j: serde_json::Value = serde_json::from_slice(&std::fs::read(&s2).unwrap()).unwrap();
    j["trials"].as_array_mut().unwrap().pop();
    j["interrupted"] = true.into();
    std::fs::write(&s2, serde_json::to_vec_pretty(&j).unwrap()).unwrap();
    ok(&run(&f.cfg, &shard(1), &["--shard", "1/3", "--jobs", "1", "--resume"]), "shard 1");
    let out = merge(&[]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{e}");
    assert!(e.contains("shard 2/3: incomplete") && e.contains("1 of 2 trials, interrupted"), "{e}");
    assert!(e.contains("missing trials 5"), "{e}");

    // --resume runs only the missing trial; then the set is complete and equals the unsharded run.
    ok(&run(&f.cfg, &shard(2), &["--shard", "2/3", "--jobs", "1", "--resume"]), "resume shard 2");
    let timing: serde_json::Value =
        serde_json::from_slice(&std::fs::read(shard(2).join("timing.json")).unwrap()).unwrap();
    assert_eq!(timing["trials_run"], 1, "only the missing trial ran: {timing}");
    ok(&merge(&[]), "merge");
    assert_same(&f.reference, &merged, "shards plus merge against the unsharded run");
}

fn wait_for(what: &str, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(t0.elapsed() < Duration::from_secs(300), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn staging_dirs(parent: &Path, name: &str) -> Vec<PathBuf> {
    std::fs::read_dir(parent)
        .expect("read dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            let f = p.file_name().expect("name").to_string_lossy().into_owned();
            f.starts_with(&format!(".{name}.partial-")) || f.starts_with(&format!(".{name}.old-"))
        })
        .collect()
}

#[test]
fn sigterm_keeps_the_finished_trials_and_the_database_and_resume_completes_the_run() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = tmp.path();
    let db = d.join("skills.db");
    // Trials stored before, by another experiment: they must survive.
    let prior = config(d, "prior", &[7], 0.3);
    ok(
        &bin()
            .arg("run")
            .arg(&prior)
            .arg("--out")
            .arg(d.join("prior"))
            .arg("--db")
            .arg(&db)
            .arg("--quiet")
            .output()
            .unwrap(),
        "prior run",
    );
    let prior_trials = SqliteStore::open_existing(&db).unwrap().sweep_trials_count_all();

    let cfg = config(d, "interrupted", &[0, 1, 2, 3], 1.0);
    let out = d.join("run");
    let child = bin()
        .arg("run")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .arg("--db")
        .arg(&db)
        .arg("--jobs")
        .arg("1")
        .arg("--no-figures")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let pid = child.id();
    let staging = d.join(format!(".run.partial-{pid}"));
    // Signal once the first trial's files are in the staging directory (trials run one at a
    // time, so later trials are still to run).
    wait_for("the first finished trial", || {
        std::fs::read_dir(staging.join("trials"))
            .map(|r| {
                r.filter_map(Result::ok).any(|e| e.file_name().to_string_lossy().ends_with(".csv"))
            })
            .unwrap_or(false)
    });
    let k = Command::new("kill").arg("-TERM").arg(pid.to_string()).status().expect("kill");
    assert!(k.success());
    let res = child.wait_with_output().expect("wait");
    let e = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(130), "exit code 130 on SIGTERM: {e}");
    assert!(
        e.contains("interrupted by SIGTERM") && e.contains("--resume"),
        "says how to resume: {e}"
    );
    assert!(
        staging_dirs(d, "run").is_empty(),
        "no staging directory is left: {:?}",
        staging_dirs(d, "run")
    );

    // The finished trials are a consistent run directory marked interrupted ...
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["interrupted"], true);
    let done = s["trials"].as_array().unwrap().len();
    assert!((1..12).contains(&done), "{done} of 12 trials finished before the stop");
    for t in s["trials"].as_array().unwrap() {
        assert!(out.join(t["csv"].as_str().unwrap()).is_file());
    }
    // ... and in the database, which is intact and still holds what it held.
    let store = SqliteStore::open_existing(&db).unwrap();
    assert_eq!(store.check_integrity().unwrap(), Vec::<String>::new(), "PRAGMA integrity_check");
    assert_eq!(store.sweep_trials_count_all(), prior_trials + done);
    drop(store);

    // --resume runs the rest; the result is the uninterrupted run's, bit for bit.
    let r = run_db(&cfg, &out, &db, &["--jobs", "2", "--no-figures", "--resume"]);
    ok(&r, "resume");
    let reference = d.join("reference");
    ok(&run(&cfg, &reference, &["--jobs", "2", "--no-figures"]), "reference");
    assert_same(&reference, &out, "interrupted then resumed against uninterrupted");
    let store = SqliteStore::open_existing(&db).unwrap();
    assert_eq!(store.check_integrity().unwrap(), Vec::<String>::new());
    let sweep = format!("interrupted-{}", s["config_hash"].as_str().unwrap());
    let recs = store.sweep_trials(&sweep).unwrap();
    let mut keys: Vec<(String, u64)> =
        recs.iter().map(|r| (r.trial.condition.clone(), r.trial.seed)).collect();
    keys.sort();
    keys.dedup();
    assert_eq!((recs.len(), keys.len()), (12, 12), "each trial stored once");
    assert_eq!(store.sweep_trials_count_all(), prior_trials + 12);

    // A complete run: --resume has nothing to do and touches nothing.
    let before = contents(&out);
    let r = run_db(&cfg, &out, &db, &["--resume"]);
    ok(&r, "resume of a complete run");
    assert!(String::from_utf8_lossy(&r.stdout).contains("nothing to run"));
    assert!(before == contents(&out));
}

fn run_db(cfg: &Path, out: &Path, db: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("run")
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .arg("--db")
        .arg(db)
        .arg("--quiet")
        .args(extra)
        .output()
        .expect("run compliant")
}

trait CountAll {
    fn sweep_trials_count_all(&self) -> usize;
}

impl CountAll for SqliteStore {
    fn sweep_trials_count_all(&self) -> usize {
        self.trials(&compliant_skilldb::TrialQuery::default()).expect("trials").len()
    }
}

/// A stop by `signal` before any trial finished writes nothing: no run directory, no staging
/// directory, no database.
fn stop_before_any_trial_finished_leaves_nothing(signal: &str) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = tmp.path();
    // 12 s of simulated time per trial: no trial can finish between the staging directory's
    // appearance and the signal 50 ms later (a 3 s trial once did on a fast CI machine).
    let cfg = config(d, "early", &[0], 12.0);
    let out = d.join("run");
    let db = d.join("skills.db");
    let child = bin()
        .arg("run")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .arg("--db")
        .arg(&db)
        .arg("--jobs")
        .arg("1")
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let pid = child.id();
    let staging = d.join(format!(".run.partial-{pid}"));
    wait_for("the staging directory", || staging.exists());
    std::thread::sleep(Duration::from_millis(50));
    Command::new("kill").arg(format!("-{signal}")).arg(pid.to_string()).status().expect("kill");
    let res = child.wait_with_output().expect("wait");
    let e = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(130), "{e}");
    assert!(
        e.contains(&format!(
            "interrupted by SIG{signal} before any trial finished: nothing was written"
        )),
        "{e}"
    );
    assert!(!out.exists() && staging_dirs(d, "run").is_empty(), "no run and no staging directory");
    assert!(!db.exists(), "no database was created");
}

#[test]
fn sigterm_before_any_trial_finished_leaves_nothing() {
    stop_before_any_trial_finished_leaves_nothing("TERM");
}

#[test]
fn sigint_before_any_trial_finished_leaves_nothing() {
    stop_before_any_trial_finished_leaves_nothing("INT");
}

/// A second signal while the first is being handled ends the process at once (for a stop that
/// hangs), with 130 and without the clean stop's message; what it leaves is what SIGKILL leaves
/// (the staging directory; the database is never half-written: one transaction per write).
#[test]
fn a_second_signal_exits_at_once() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = tmp.path();
    let cfg = config(d, "twice", &[0], 12.0);
    let out = d.join("run");
    let child = bin()
        .arg("run")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .arg("--no-db")
        .arg("--jobs")
        .arg("1")
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let pid = child.id();
    let staging = d.join(format!(".run.partial-{pid}"));
    wait_for("the staging directory", || staging.exists());
    std::thread::sleep(Duration::from_millis(200));
    // Two different signals from one shell, microseconds apart: both are delivered (two of one
    // kind could merge into one pending signal), the second while the first is handled.
    let k = Command::new("sh")
        .arg("-c")
        .arg("kill -INT \"$0\"; kill -TERM \"$0\"")
        .arg(pid.to_string())
        .status()
        .expect("kill");
    assert!(k.success());
    let res = child.wait_with_output().expect("wait");
    let e = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(130), "{e}");
    assert!(!e.contains("interrupted by"), "no clean stop ran: {e}");
    assert!(!out.exists(), "no run directory");
}

/// Ctrl-C (SIGINT) while two threads run trials: both trials in flight are abandoned, the
/// finished ones are a consistent run directory and are in the database, nothing is left in
/// staging, and `--resume` completes the run.
#[test]
fn sigint_with_two_threads_keeps_the_finished_trials_and_resume_completes_the_run() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = tmp.path();
    let db = d.join("skills.db");
    let cfg = config(d, "ctrl_c", &[0, 1, 2, 3], 1.0);
    let out = d.join("run");
    let child = bin()
        .arg("run")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .arg("--db")
        .arg(&db)
        .arg("--jobs")
        .arg("2")
        .arg("--no-figures")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let pid = child.id();
    let staging = d.join(format!(".run.partial-{pid}"));
    wait_for("the first finished trial", || {
        std::fs::read_dir(staging.join("trials"))
            .map(|r| {
                r.filter_map(Result::ok).any(|e| e.file_name().to_string_lossy().ends_with(".csv"))
            })
            .unwrap_or(false)
    });
    Command::new("kill").arg("-INT").arg(pid.to_string()).status().expect("kill");
    let res = child.wait_with_output().expect("wait");
    let e = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(130), "exit code 130 on SIGINT: {e}");
    assert!(e.contains("interrupted by SIGINT") && e.contains("--resume"), "{e}");
    assert!(
        staging_dirs(d, "run").is_empty(),
        "no staging directory: {:?}",
        staging_dirs(d, "run")
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["interrupted"], true);
    let done = s["trials"].as_array().unwrap().len();
    assert!((1..12).contains(&done), "{done} of 12 trials finished before the stop");
    let csvs = trial_csvs(&out);
    assert_eq!(csvs.len(), done, "exactly the finished trials' CSVs: {:?}", csvs.keys());
    let store = SqliteStore::open_existing(&db).unwrap();
    assert_eq!(store.check_integrity().unwrap(), Vec::<String>::new(), "PRAGMA integrity_check");
    assert_eq!(store.sweep_trials_count_all(), done);
    drop(store);
    let r = run_db(&cfg, &out, &db, &["--jobs", "2", "--no-figures", "--resume"]);
    ok(&r, "resume");
    let timing: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("timing.json")).unwrap()).unwrap();
    assert_eq!(timing["trials_run"], 12 - done, "only the missing trials ran: {timing}");
    assert_eq!(trial_csvs(&out).len(), 12);
    // The trials that finished before the stop are kept as they were, byte for byte.
    for (k, v) in &csvs {
        assert!(trial_csvs(&out)[k] == *v, "{k} kept as it was");
    }
    let store = SqliteStore::open_existing(&db).unwrap();
    assert_eq!(store.check_integrity().unwrap(), Vec::<String>::new());
    assert_eq!(store.sweep_trials_count_all(), 12, "each trial stored once");
}

/// Store trials by (condition, seed), for comparing two databases' trials of one sweep.
fn db_trials(db: &Path) -> BTreeMap<(String, u64), compliant_skilldb::Trial> {
    let store = SqliteStore::open_existing(db).expect("open");
    assert_eq!(store.check_integrity().unwrap(), Vec::<String>::new());
    store
        .trials(&compliant_skilldb::TrialQuery::default())
        .expect("trials")
        .into_iter()
        .map(|r| ((r.trial.condition.clone(), r.trial.seed), r.trial))
        .collect()
}

/// The gathered database holds each trial once, with the unsharded run's metrics and learned
/// profiles bit for bit (only the output path and the times differ).
fn assert_same_db_trials(reference: &Path, gathered: &Path, merged_dir: &Path) {
    let a = db_trials(reference);
    let b = db_trials(gathered);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (k, x) in &a {
        let mut y = b[k].clone();
        assert!(
            y.output.as_deref().is_some_and(|o| o.starts_with(&merged_dir.display().to_string())),
            "{:?} points into the merged run",
            y.output
        );
        y.output.clone_from(&x.output);
        y.started.clone_from(&x.started);
        y.finished.clone_from(&x.finished);
        assert!(x.bit_eq(&y), "trial {k:?} differs:\n{x:?}\n{y:?}");
    }
}

/// `compliant sweep --slurm` for the fixture in 2 shards (with `extra` arguments); checks the
/// scripts; returns the sweep directory, the merged run directory, the database and the output.
fn sweep_files(f: &Fixture, name: &str, extra: &[&str]) -> (PathBuf, PathBuf, PathBuf, Output) {
    let dir = f.dir.join(format!("{name}.sweep"));
    let out = f.dir.join(format!("{name}-merged"));
    let db = f.dir.join(format!("{name}.db"));
    let o = bin()
        .arg("sweep")
        .arg(&f.cfg)
        .arg("--slurm")
        .args(["--shards", "2", "--cpus", "1"])
        .arg("--dir")
        .arg(&dir)
        .arg("--out")
        .arg(&out)
        .arg("--db")
        .arg(&db)
        .args(extra)
        .output()
        .expect("sweep");
    ok(&o, "compliant sweep");
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("6 trials in 2 shards; 2 to run (all)"), "{s}");
    let script = std::fs::read_to_string(dir.join("shards.sbatch")).unwrap();
    assert!(
        script.contains("#SBATCH --array=0-1") && script.contains("--shard \"$i/2\""),
        "{script}"
    );
    assert!(script.contains("--jobs \"${SLURM_CPUS_PER_TASK:-1}\" --resume"), "{script}");
    let submit = std::fs::read_to_string(dir.join("submit.sh")).unwrap();
    assert!(submit.contains("--dependency=afterok:\"$array\""), "{submit}");
    (dir, out, db, o)
}

#[test]
fn sweep_files_run_without_slurm_give_the_unsharded_results() {
    let f = fixture();
    let (dir, out, db, _) = sweep_files(f, "local", &[]);
    let o = Command::new("bash").arg(dir.join("local.sh")).arg("2").output().expect("bash");
    ok(&o, "local.sh");
    assert_same(&f.reference, &out, "local.sh (shards and merge) against the unsharded run");
    assert_same_db_trials(&f.reference.with_extension("db"), &db, &out);
    // Again with --resume: nothing is missing, so the array is empty and only the merge runs.
    let o = bin()
        .arg("sweep")
        .arg(&f.cfg)
        .arg("--slurm")
        .args(["--shards", "2"])
        .arg("--dir")
        .arg(&dir)
        .arg("--out")
        .arg(&out)
        .arg("--db")
        .arg(&db)
        .arg("--resume")
        .output()
        .unwrap();
    ok(&o, "sweep --resume");
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("0 to run"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    ok(&Command::new("bash").arg(dir.join("local.sh")).output().unwrap(), "local.sh again");
    assert_eq!(db_trials(&db).len(), 6, "the merge stores each trial once, also when run twice");
}

/// Whether a SLURM controller answers (`sinfo` with `SLURM_CONF` or the default config), within
/// 30 s (`sinfo` retries for a minute when its config file is missing, and longer when no
/// controller answers).
fn slurm_available() -> Result<(), String> {
    if let Some(c) = std::env::var_os("SLURM_CONF")
        && !Path::new(&c).is_file()
    {
        return Err(format!("SLURM_CONF={} is not a file", Path::new(&c).display()));
    }
    let mut child = match Command::new("sinfo")
        .args(["-h", "-o", "%t"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
    {
        Err(e) => return Err(format!("no sinfo ({e})")),
        Ok(c) => c,
    };
    let t0 = Instant::now();
    while child.try_wait().map_err(|e| e.to_string())?.is_none() {
        if t0.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            let _ = child.wait();
            return Err("sinfo did not answer within 30 s".into());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let o = child.wait_with_output().map_err(|e| e.to_string())?;
    if !o.status.success() {
        return Err(format!("sinfo failed: {}", String::from_utf8_lossy(&o.stderr).trim()));
    }
    let s = String::from_utf8_lossy(&o.stdout).to_string();
    if s.lines().any(|l| l.trim() == "idle" || l.trim() == "mix") {
        Ok(())
    } else {
        Err(format!("no idle node (sinfo: {})", s.trim()))
    }
}

#[test]
fn slurm_job_array_and_afterok_merge_give_the_unsharded_results() {
    if !need_slurm("slurm_job_array_and_afterok_merge_give_the_unsharded_results") {
        return;
    }
    let f = fixture();
    // Written and submitted in one go: `--submit --wait` runs submit.sh, whose merge job is
    // submitted with `sbatch --wait` (and afterok on the array).
    let t0 = Instant::now();
    let (dir, out, db, o) = sweep_files(f, "slurm", &["--submit", "--wait"]);
    let logs = || -> String {
        std::fs::read_dir(dir.join("logs"))
            .map(|r| {
                r.filter_map(Result::ok)
                    .map(|e| {
                        format!(
                            "== {}\n{}",
                            e.path().display(),
                            std::fs::read_to_string(e.path()).unwrap_or_default()
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("\n")
            })
            .unwrap_or_default()
    };
    assert!(
        o.status.success(),
        "submit.sh --wait: {}\n{}\n{}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
        logs()
    );
    eprintln!("SLURM sweep (2 array tasks and the merge) took {:.1} s", t0.elapsed().as_secs_f64());
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("shards: job array") && s.contains("merge: job "), "{s}");
    for f in ["shard-0.out", "shard-1.out", "merge.out"] {
        assert!(dir.join("logs").join(f).is_file(), "log {f}: {}", logs());
    }
    assert!(logs().contains("6 trials merged into"), "{}", logs());
    assert_same(&f.reference, &out, "SLURM shards and merge against the unsharded run");
    assert_same_db_trials(&f.reference.with_extension("db"), &db, &out);
}

/// Skip (saying so on the real stderr) or, with `COMPLIANT_REQUIRE_SLURM=1`, fail when no SLURM
/// answers. `true`: SLURM is there.
fn need_slurm(test: &str) -> bool {
    let Err(why) = slurm_available() else { return true };
    if std::env::var_os("COMPLIANT_REQUIRE_SLURM").is_some_and(|v| v == "1") {
        panic!("COMPLIANT_REQUIRE_SLURM=1 but SLURM is not usable: {why}");
    }
    // Written to the process's stderr directly, not through `eprintln!`, which the test
    // harness captures and hides for a passing test: the skip must be seen.
    use std::io::Write as _;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: {why}. `.ci/run` starts a single-node SLURM (`.ci/slurm up DIR`) and runs it."
    );
    false
}

/// `compliant sweep --slurm` with `args`, in the fixture's directory.
fn sweep_cmd(f: &Fixture, name: &str, args: &[&str]) -> Output {
    bin()
        .arg("sweep")
        .arg(&f.cfg)
        .arg("--slurm")
        .args(["--shards", "2", "--cpus", "1"])
        .arg("--dir")
        .arg(f.dir.join(format!("{name}.sweep")))
        .arg("--out")
        .arg(f.dir.join(format!("{name}-merged")))
        .arg("--db")
        .arg(f.dir.join(format!("{name}.db")))
        .args(args)
        .output()
        .expect("sweep")
}

/// Issue 18.2 on a real SLURM: a shard task that fails makes SLURM cancel the afterok merge (no
/// merged run); `compliant sweep --resume --submit` then submits an array of only that shard and
/// the merge, which completes the set with the unsharded results.
#[test]
fn slurm_a_failed_shard_cancels_the_merge_and_resume_completes_the_set() {
    if !need_slurm("slurm_a_failed_shard_cancels_the_merge_and_resume_completes_the_set") {
        return;
    }
    let f = fixture();
    let name = "slurmfail";
    let dir = f.dir.join(format!("{name}.sweep"));
    let out = f.dir.join(format!("{name}-merged"));
    std::fs::create_dir_all(&dir).unwrap();
    // Shard 1 cannot write its run directory: a plain file is in its place.
    let blocker = dir.join("shard-1-of-2");
    std::fs::write(&blocker, "not a run directory").unwrap();
    let o = sweep_cmd(f, name, &["--submit", "--wait"]);
    let text =
        format!("{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    // `sbatch --wait` itself exits 0 for a job cancelled by its dependency; submit.sh asks
    // SLURM for the state and exits 4 (trials did not complete), naming the failed shard.
    assert_eq!(o.status.code(), Some(4), "the merge job must not succeed: {text}");
    assert!(
        text.contains("did not run to completion (CANCELLED)")
            && text.contains("shard 1: FAILED (exit code 2:0)")
            && text.contains("shard 0: COMPLETED"),
        "{text}"
    );
    assert!(!out.exists(), "no merged run: {text}");
    let log1 = std::fs::read_to_string(dir.join("logs/shard-1.out")).unwrap_or_default();
    assert!(log1.contains("holds no run"), "shard 1 failed for the blocker: {log1}");
    assert!(dir.join("shard-0-of-2/summary.json").is_file(), "shard 0 finished");
    assert!(!dir.join("logs/merge.out").exists(), "the merge never ran (cancelled by afterok)");

    std::fs::remove_file(&blocker).unwrap();
    let o = sweep_cmd(f, name, &["--resume", "--submit", "--wait"]);
    let text =
        format!("{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "resume: {text}");
    assert!(text.contains("6 trials in 2 shards; 1 to run (1)"), "{text}");
    let script = std::fs::read_to_string(dir.join("shards.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=1\n"), "{script}");
    assert_same(
        &f.reference,
        &out,
        "SLURM failed shard resumed, merged, against the unsharded run",
    );
    assert_same_db_trials(
        &f.reference.with_extension("db"),
        &f.dir.join(format!("{name}.db")),
        &out,
    );
}

/// The Kubernetes manifests, read as YAML (by Python's `yaml` where installed), and their
/// commands run as the pods would run them (in the volume's directory, `JOB_COMPLETION_INDEX`
/// set), giving the unsharded results. No Kubernetes cluster is involved.
#[test]
fn k8s_manifests_are_an_indexed_job_whose_commands_give_the_unsharded_results() {
    let f = fixture();
    let o = bin()
        .current_dir(&f.dir)
        .arg("sweep")
        .arg(f.cfg.file_name().unwrap())
        .arg("--k8s")
        .args(["--shards", "2", "--cpus", "1", "--image", "lab/compliant:1", "--pvc", "study"])
        .args(["--dir", "k8s.sweep", "--out", "k8s-merged", "--db", "k8s.db"])
        .arg("--bin")
        .arg(env!("CARGO_BIN_EXE_compliant"))
        .output()
        .expect("sweep --k8s");
    ok(&o, "compliant sweep --k8s");
    let dir = f.dir.join("k8s.sweep");
    let manifest = |name: &str| -> serde_json::Value {
        let p = dir.join(name);
        let py = Command::new("python3")
            .arg("-c")
            .arg("import json, sys, yaml; print(json.dumps(yaml.safe_load(open(sys.argv[1]))))")
            .arg(&p)
            .output();
        match py {
            Ok(out) if out.status.success() => serde_json::from_slice(&out.stdout).expect("json"),
            _ => {
                eprintln!(
                    "note: no python3 with yaml here; {name} checked as JSON-in-YAML text only"
                );
                let text = std::fs::read_to_string(&p).unwrap();
                assert!(
                    text.contains("completionMode: \"Indexed\"") || name != "job.yaml",
                    "{text}"
                );
                serde_json::Value::Null
            }
        }
    };
    let job = manifest("job.yaml");
    let merge = manifest("merge.yaml");
    let text = std::fs::read_to_string(dir.join("job.yaml")).unwrap();
    let shard_cmd = if job.is_null() {
        let line = text.lines().find(|l| l.contains("JOB_COMPLETION_INDEX;")).expect("command");
        serde_json::from_str::<String>(line.trim().trim_start_matches("- ")).unwrap()
    } else {
        assert_eq!(job["kind"], "Job");
        assert_eq!(job["spec"]["completionMode"], "Indexed");
        assert_eq!(job["spec"]["completions"], 2);
        let pod = &job["spec"]["template"]["spec"];
        assert_eq!(pod["restartPolicy"], "Never");
        let c = &pod["containers"][0];
        assert_eq!(c["image"], "lab/compliant:1");
        assert_eq!(c["workingDir"], "/data");
        assert_eq!(c["volumeMounts"][0]["mountPath"], "/data");
        assert_eq!(pod["volumes"][0]["persistentVolumeClaim"]["claimName"], "study");
        assert_eq!(c["resources"]["requests"]["cpu"], "1");
        assert_eq!(merge["spec"]["template"]["spec"]["containers"][0]["workingDir"], "/data");
        assert_eq!(c["command"][0], "sh");
        c["command"][2].as_str().unwrap().to_string()
    };
    assert!(
        shard_cmd.contains("--shard \"$i/2\"") && shard_cmd.contains("--resume"),
        "{shard_cmd}"
    );
    let merge_text = std::fs::read_to_string(dir.join("merge.yaml")).unwrap();
    let merge_cmd = if merge.is_null() {
        let line = merge_text.lines().find(|l| l.contains(" merge ")).expect("command");
        serde_json::from_str::<String>(line.trim().trim_start_matches("- ")).unwrap()
    } else {
        merge["spec"]["template"]["spec"]["containers"][0]["command"][2]
            .as_str()
            .unwrap()
            .to_string()
    };
    for i in 0..2 {
        let o = Command::new("sh")
            .current_dir(&f.dir)
            .env("JOB_COMPLETION_INDEX", i.to_string())
            .arg("-c")
            .arg(&shard_cmd)
            .output()
            .unwrap();
        ok(&o, "a pod's shard command");
    }
    ok(
        &Command::new("sh").current_dir(&f.dir).arg("-c").arg(&merge_cmd).output().unwrap(),
        "the merge command",
    );
    assert_same(
        &f.reference,
        &f.dir.join("k8s-merged"),
        "the k8s commands against the unsharded run",
    );
    let submit = std::fs::read_to_string(dir.join("submit-k8s.sh")).unwrap();
    assert!(submit.contains("kubectl wait --for=condition=complete"), "{submit}");
}
