//! Soak (issue 14.7): the writing task (`write.toml`: rapier Sawyer, compliant whiteboard, the
//! biomimetic law) cycling the six glyphs, each reproduction with its own random push, through
//! the runner (`sweep::run`, one path), storing every trial in a skill database.
//!
//! Checked: no trial error, no safe stop (the safety layer is on, with its defaults: a NaN, a
//! joint at its limit, a gain out of bounds or a torque-rate violation would stop the trial),
//! every summary value finite, the mean stiffness and damping inside the law's bounds, the
//! database's `PRAGMA integrity_check` is `ok` and holds every trial; resident memory is
//! sampled every second, so the report gives its peak over the first and over the last part of
//! the run (flat when nothing leaks).
//!
//! CI runs the one-minute version (5 reproductions of 12 s: 60 000 ticks). The one-hour run
//! (300 reproductions, 3.6 million ticks) is `soak_one_hour` (ignored; run it with
//! `cargo test --release --workspace --test tests soak_one_hour -- --ignored
//! --nocapture`); its figures are in docs/safety.md.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use compliant_testkit::mock::SplitMix;

use crate::common::root;

/// The glyphs of `write.toml` and their first points (the conditions' `backend.scene.start`).
const GLYPHS: [(&str, [f64; 3]); 6] = [
    ("shi", [0.6001, 0.25, 0.3569]),
    ("ba", [0.6265, 0.25, 0.3572]),
    ("b", [0.6161, 0.25, 0.3240]),
    ("w", [0.5985, 0.25, 0.3946]),
    ("2", [0.6205, 0.25, 0.3767]),
    ("8", [0.6397, 0.25, 0.4005]),
];

/// The soak config: `write.toml` with one tutor demonstration per glyph, no CSV or figures, and
/// `trials` conditions cycling the glyphs, each with a push of random start (0.5-11 s),
/// duration (0.1-0.5 s), direction and size (2-8 N) on the tool.
fn soak_config(trials: usize, seed: u64) -> String {
    let base = root().join("examples/experiments/write.toml");
    let mut s = format!(
        "extends = {:?}\nname = \"soak\"\n\n[demo]\ncount = 1\n\n[outputs]\ncsv = false\n\
         figures = false\ncsv_every = 1000\n",
        base.display().to_string()
    );
    let mut r = SplitMix(seed);
    let mut u = || 0.5 * (r.next_f64() + 1.0); // [0, 1)
    for k in 0..trials {
        let (g, start) = GLYPHS[k % GLYPHS.len()];
        let t0 = 0.5 + 10.5 * u();
        let dur = 0.1 + 0.4 * u();
        let (a, b) = (std::f64::consts::TAU * u(), (2.0 * u() - 1.0).acos());
        let mag = 2.0 + 6.0 * u();
        let f = [mag * b.sin() * a.cos(), mag * b.sin() * a.sin(), mag * b.cos()];
        s.push_str(&format!(
            "\n[[conditions]]\nname = \"{k:03}-{g}\"\ndemo = {{ path = {{ name = \"{g}\" }} }}\n\
             backend = {{ scene = {{ start = [{}, {}, {}] }}, pushes = [{{ start = {t0:.3}, \
             duration = {dur:.3}, force = [{:.3}, {:.3}, {:.3}] }}] }}\n",
            start[0], start[1], start[2], f[0], f[1], f[2]
        ));
    }
    s
}

/// Resident set size and its peak (`VmRSS`, `VmHWM`) of this process \[kB\].
fn rss_kb() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

/// What a soak measured.
#[derive(Debug)]
struct Soak {
    trials: usize,
    ticks: u64,
    wall_s: f64,
    /// `(seconds since start, VmRSS kB)` once a second.
    rss: Vec<(f64, u64)>,
    hwm_kb: u64,
    db_bytes: u64,
    k_s_range: (f64, f64),
    k_d_range: (f64, f64),
}

fn soak(dir: &Path, trials: usize) -> Soak {
    let cfg = dir.join("soak.toml");
    std::fs::write(&cfg, soak_config(trials, 14)).unwrap();
    let db = dir.join("soak.db");
    let opts = compliant_runner::sweep::RunOptions {
        out: Some(dir.join("run")),
        jobs: Some(1),
        progress: Some(false),
        no_figures: true,
        db: Some(db.clone()),
        ..Default::default()
    };
    let stop = Arc::new(AtomicBool::new(false));
    let start = Instant::now();
    let sampler = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut v = Vec::new();
            while !stop.load(Ordering::Relaxed) {
                v.push((start.elapsed().as_secs_f64(), rss_kb().0));
                std::thread::sleep(Duration::from_millis(1000));
            }
            v
        })
    };
    let r = compliant_runner::sweep::run(&cfg, &opts).unwrap_or_else(|e| panic!("{e:#}"));
    stop.store(true, Ordering::Relaxed);
    let rss = sampler.join().unwrap();
    let wall_s = start.elapsed().as_secs_f64();
    let s = &r.summary;
    assert_eq!(s.trials.len(), trials);
    let (mut ks, mut kd) = ((f64::MAX, f64::MIN), (f64::MAX, f64::MIN));
    for t in &s.trials {
        assert_eq!(t.error, None, "{}", t.condition);
        assert_eq!(t.safe_stop, None, "{}", t.condition);
        let nums = t.rmse.iter().chain(&t.tool_rmse).chain(&t.force_rmse);
        assert!(nums.clone().all(|v| v.is_finite()), "{}: {:?}", t.condition, t);
        assert!(t.means.values().flatten().all(|v| v.is_finite()), "{}", t.condition);
        // The law's bounds of write.toml (defaults): K_S in [10, 5000] N/m, K_D >= 0.
        for k in &t.means["k_s"] {
            assert!((10.0..=5000.0).contains(k), "{}: mean K_S {k}", t.condition);
            ks = (ks.0.min(*k), ks.1.max(*k));
        }
        for d in &t.means["k_d"] {
            assert!(*d >= 0.0 && *d <= 1000.0, "{}: mean K_D {d}", t.condition);
            kd = (kd.0.min(*d), kd.1.max(*d));
        }
    }
    let c = rusqlite::Connection::open(&db).unwrap();
    let check: String = c.query_row("PRAGMA integrity_check", [], |row| row.get(0)).unwrap();
    assert_eq!(check, "ok");
    let stored: i64 = c.query_row("SELECT count(*) FROM trials", [], |row| row.get(0)).unwrap();
    assert_eq!(stored as usize, trials);
    drop(c);
    let ticks = (trials as u64) * 12_000;
    Soak {
        trials,
        ticks,
        wall_s,
        rss,
        hwm_kb: rss_kb().1,
        db_bytes: std::fs::metadata(&db).map(|m| m.len()).unwrap_or(0),
        k_s_range: ks,
        k_d_range: kd,
    }
}

/// Peak RSS over the first and the last `frac` of the samples \[kB\].
fn rss_ends(rss: &[(f64, u64)], frac: f64) -> (u64, u64) {
    let k = ((rss.len() as f64 * frac).ceil() as usize).clamp(1, rss.len().max(1));
    let peak = |s: &[(f64, u64)]| s.iter().map(|x| x.1).max().unwrap_or(0);
    (peak(&rss[..k.min(rss.len())]), peak(&rss[rss.len().saturating_sub(k)..]))
}

fn print(s: &Soak) {
    let (first, last) = rss_ends(&s.rss, 0.1);
    println!(
        "soak: {} reproductions, {} ticks ({:.0} s simulated) in {:.0} s wall; RSS peak first \
         10 % {first} kB, last 10 % {last} kB, VmHWM {} kB; K_S means [{:.1}, {:.1}] N/m, K_D \
         means [{:.2}, {:.2}] N s/m; database {} bytes, integrity ok",
        s.trials,
        s.ticks,
        s.ticks as f64 * 1e-3,
        s.wall_s,
        s.hwm_kb,
        s.k_s_range.0,
        s.k_s_range.1,
        s.k_d_range.0,
        s.k_d_range.1,
        s.db_bytes
    );
    // The resident-memory trace at each tenth of the run, so a reader can tell a leak (growth
    // in proportion to the reproductions) from allocator and cache warm-up (growth that stops).
    let n = s.rss.len();
    if n > 0 {
        let trace: Vec<String> = (0..=10)
            .map(|d| {
                let (t, kb) = s.rss[(d * (n - 1)) / 10];
                format!("{t:.0} s {kb} kB")
            })
            .collect();
        println!("soak: RSS at each tenth of the wall time: {}", trace.join(", "));
    }
}

/// The CI version: one simulated minute (5 reproductions of 12 s).
#[test]
fn soak_one_minute_of_writing_with_pushes() {
    let dir = tempfile::tempdir().unwrap();
    let s = soak(dir.path(), 5);
    print(&s);
    assert_eq!(s.ticks, 60_000);
}

/// The full soak: one simulated hour (300 reproductions of 12 s, 3.6 million ticks). Resident
/// memory must stay flat: the peak over the last 10 % of the run within 10 % (and 20 MB) of the
/// peak over the first 10 %.
#[test]
#[ignore = "one simulated hour (about an hour of wall time in release); run once, figures in docs/safety.md"]
fn soak_one_hour() {
    let dir = tempfile::tempdir().unwrap();
    // SOAK_REPRODUCTIONS=N runs N reproductions of 12 s instead (e.g. 900 for three simulated
    // hours, to see whether resident memory stops growing); the tick count is checked for N.
    let n: usize =
        std::env::var("SOAK_REPRODUCTIONS").ok().and_then(|v| v.parse().ok()).unwrap_or(300);
    let s = soak(dir.path(), n);
    print(&s);
    assert_eq!(s.ticks, 12_000 * n as u64);
    let (first, last) = rss_ends(&s.rss, 0.1);
    assert!(last <= first + (first / 10).max(20_000), "RSS grew: {first} -> {last} kB");
}
