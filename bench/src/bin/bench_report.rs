//! Writes `docs/benchmarks.md` and its figures from one sitting of `scripts/bench-all.sh`.
//!
//! Reads, under `--results DIR` (default `target/bench-all`): `criterion/` (criterion's output,
//! `CRITERION_HOME`), `meta.json` (commit, date, machine, load), `ir.json` (callgrind
//! instructions per iteration by bench id), `profile.json` (where the arm tick's instructions
//! go), `latency.json` (the latency harness), `sweep.json` (sweep wall times) and
//! `peers/*.json` (one JSON line per peer script, or `{"skipped": reason}`). Missing inputs
//! give "not measured" cells, never invented numbers.
//!
//! Usage: `bench_report [--results DIR] [--doc docs/benchmarks.md] [--figures docs/figures]
//! [--sweep-only]`. `--sweep-only` reads only `sweep.json`, writes the sweep figure
//! (`bench_sweep.{png,svg}`) and prints the report's sweep section on stdout (a sweep measured
//! outside a full sitting, folded into the report by hand).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use compliant_bench::stats::{linear_fit, power_law};
use compliant_runner::plots::{Entry, Figure, FigureStyle, Line, Panel, save};
use serde_json::Value;

/// One criterion estimate: median and its 95 % confidence interval \[ns per iteration\].
#[derive(Debug, Clone, Copy)]
struct Est {
    median: f64,
    lo: f64,
    hi: f64,
}

/// Instruction-count baselines of issue 13's "Keep" (COORD.md 22:34, main at `ca7cbd0`).
const BASELINE_IR: [(&str, f64); 5] = [
    ("control/tick/point_mass_joint_nosafety/M3_N15", 3725.0),
    ("control/tick/point_mass_task_nosafety/M3_N15", 3893.0),
    ("adapt/step/projection_shared_g/M3_N15", 1800.0),
    ("adapt/step/paper_practical_shared_g/M3_N15", 2260.0),
    ("adapt/step/paper_exact_shared_g/M3_N15", 1801.0),
];

fn read_json(p: &Path) -> Option<Value> {
    let s = std::fs::read_to_string(p).ok()?;
    // Peer scripts print one JSON line (possibly after other output): take the last line that parses.
    serde_json::from_str(&s)
        .ok()
        .or_else(|| s.lines().rev().find_map(|l| serde_json::from_str(l.trim()).ok()))
}

/// The criterion results of a sitting: those under `results/criterion` (criterion's own
/// output, `CRITERION_HOME`), which are then also written to `results/criterion.json` (id ->
/// median and interval, all the report reads), so that a copy of the results directory without
/// criterion's tree (`bench/results/<date>/`) regenerates the report; else that file's.
fn criterion_results(results: &Path) -> anyhow::Result<BTreeMap<String, Est>> {
    let crit = criterion(&results.join("criterion"));
    let file = results.join("criterion.json");
    if !crit.is_empty() {
        let v: serde_json::Map<String, Value> = crit
            .iter()
            .map(|(k, e)| {
                (k.clone(), serde_json::json!({"median": e.median, "lo": e.lo, "hi": e.hi}))
            })
            .collect();
        std::fs::write(&file, serde_json::to_string_pretty(&v)?)
            .with_context(|| format!("cannot write {}", file.display()))?;
        return Ok(crit);
    }
    let Some(Value::Object(m)) = read_json(&file) else { return Ok(crit) };
    let mut out = BTreeMap::new();
    for (k, v) in m {
        let f = |n: &str| {
            v[n].as_f64()
                .with_context(|| format!("{}: `{k}`: field `{n}` is not a number", file.display()))
        };
        out.insert(k.clone(), Est { median: f("median")?, lo: f("lo")?, hi: f("hi")? });
    }
    Ok(out)
}

/// Every criterion result under `dir`, by full id.
fn criterion(dir: &Path) -> BTreeMap<String, Est> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else { continue };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n == "new") {
                    let (Some(b), Some(e)) = (
                        read_json(&p.join("benchmark.json")),
                        read_json(&p.join("estimates.json")),
                    ) else {
                        continue;
                    };
                    let Some(id) = b["full_id"].as_str() else { continue };
                    let m = &e["median"];
                    if let (Some(median), Some(lo), Some(hi)) = (
                        m["point_estimate"].as_f64(),
                        m["confidence_interval"]["lower_bound"].as_f64(),
                        m["confidence_interval"]["upper_bound"].as_f64(),
                    ) {
                        out.insert(id.to_string(), Est { median, lo, hi });
                    }
                } else {
                    stack.push(p);
                }
            }
        }
    }
    out
}

/// Time with a unit chosen for its size.
fn t(ns: f64) -> String {
    if !ns.is_finite() {
        "not measured".into()
    } else if ns < 1e3 {
        format!("{ns:.0} ns")
    } else if ns < 1e6 {
        format!("{:.2} µs", ns / 1e3)
    } else if ns < 1e9 {
        format!("{:.2} ms", ns / 1e6)
    } else {
        format!("{:.2} s", ns / 1e9)
    }
}

fn ir_fmt(v: f64) -> String {
    if v.is_finite() { format!("{:.0}", v) } else { "not measured".into() }
}

fn ratio(a: f64, b: f64) -> String {
    if a.is_finite() && b.is_finite() && b != 0.0 { format!("{:.2}", a / b) } else { "-".into() }
}

struct Report {
    crit: BTreeMap<String, Est>,
    ir: Value,
    profile: Value,
    latency: Value,
    sweep: Value,
    /// Instructions per simulation step, ours and MuJoCo's (`sim_ir.json`, written by
    /// `scripts/bench-all.sh`'s callgrind step).
    sim_ir: Value,
    peers: BTreeMap<String, Value>,
    meta: Value,
}

impl Report {
    fn med(&self, id: &str) -> f64 {
        self.crit.get(id).map_or(f64::NAN, |e| e.median)
    }
    fn cell(&self, id: &str) -> String {
        match self.crit.get(id) {
            Some(e) => format!("{} [{}-{}]", t(e.median), t(e.lo), t(e.hi)),
            None => "not measured".into(),
        }
    }
    fn ir(&self, id: &str) -> f64 {
        self.ir[id].as_f64().unwrap_or(f64::NAN)
    }
    fn peer(&self, name: &str) -> &Value {
        self.peers.get(name).unwrap_or(&Value::Null)
    }
    /// Points `(x, median ns)` of the ids `<prefix><x>` for the given `xs`.
    fn series(&self, prefix: &str, xs: &[f64]) -> (Vec<f64>, Vec<f64>) {
        xs.iter()
            .filter_map(|x| {
                let m = self.med(&format!("{prefix}{x}"));
                m.is_finite().then_some((*x, m))
            })
            .unzip()
    }
}

/// A growth panel: the measured points (log10-log10) and the fitted power law; returns the
/// exponent and `r^2`.
fn growth_panel(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    x: &[f64],
    y: &[f64],
) -> (Panel, f64, f64) {
    let (k, r2) = power_law(x, y);
    let lx: Vec<f64> = x.iter().map(|v| v.log10()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.log10()).collect();
    let (a, b, _) = linear_fit(&lx, &ly);
    let fit: Vec<f64> = lx.iter().map(|v| a + b * v).collect();
    let panel = Panel {
        title: format!("{title}: slope {k:.2} (r2 {r2:.3})"),
        x_label: format!("log10 {xlabel}"),
        y_label: format!("log10 {ylabel}"),
        // Entries 0 and 1 of the growth figure: measured, power-law fit.
        lines: vec![Line { entry: 0, xs: lx.clone(), ys: ly }, Line { entry: 1, xs: lx, ys: fit }],
        equal: false,
    };
    (panel, k, r2)
}

fn main() -> anyhow::Result<()> {
    let mut results = PathBuf::from("target/bench-all");
    let mut doc = PathBuf::from("docs/benchmarks.md");
    let mut figures = PathBuf::from("docs/figures");
    let mut sweep_only = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--results" => results = args.next().context("--results DIR")?.into(),
            "--doc" => doc = args.next().context("--doc FILE")?.into(),
            "--figures" => figures = args.next().context("--figures DIR")?.into(),
            "--sweep-only" => sweep_only = true,
            other => bail!("unknown argument {other:?} (see the file's docs)"),
        }
    }
    if sweep_only {
        let sweep = read_json(&results.join("sweep.json"))
            .with_context(|| format!("no readable {}", results.join("sweep.json").display()))?;
        std::fs::create_dir_all(&figures)?;
        print!("{}", sweep_section(&sweep, &figures)?);
        return Ok(());
    }
    let mut peers = BTreeMap::new();
    if let Ok(rd) = std::fs::read_dir(results.join("peers")) {
        for e in rd.flatten() {
            let p = e.path();
            if let (Some(stem), Some(v)) = (p.file_stem(), read_json(&p)) {
                peers.insert(stem.to_string_lossy().into_owned(), v);
            }
        }
    }
    let r = Report {
        crit: criterion_results(&results)?,
        ir: read_json(&results.join("ir.json")).unwrap_or(Value::Null),
        profile: read_json(&results.join("profile.json")).unwrap_or(Value::Null),
        latency: read_json(&results.join("latency.json")).unwrap_or(Value::Null),
        sweep: read_json(&results.join("sweep.json")).unwrap_or(Value::Null),
        sim_ir: read_json(&results.join("sim_ir.json")).unwrap_or(Value::Null),
        peers,
        meta: read_json(&results.join("meta.json")).unwrap_or(Value::Null),
    };
    if r.crit.is_empty() {
        bail!(
            "no criterion results under {} nor in {}",
            results.join("criterion").display(),
            results.join("criterion.json").display()
        );
    }
    std::fs::create_dir_all(&figures)?;
    let mut growth = growth_figure(&r, &figures.join("bench_growth"))?;
    growth.sweep = sweep_section(&r.sweep, &figures)?;
    if results.join("latency.png").is_file() {
        for ext in ["png", "svg"] {
            std::fs::copy(
                results.join(format!("latency.{ext}")),
                figures.join(format!("bench_latency.{ext}")),
            )?;
        }
    }
    let md = markdown(&r, &growth);
    std::fs::write(&doc, md).with_context(|| format!("cannot write {}", doc.display()))?;
    eprintln!("wrote {} ({} criterion results)", doc.display(), r.crit.len());
    Ok(())
}

/// The growth rates, for the text.
#[derive(Default)]
struct Growth {
    rows: Vec<(String, String, String)>,
    /// The sweep-throughput section ([`sweep_section`]).
    sweep: String,
}

/// One mode of the sweep step (`sweep.json`, written by `scripts/bench-sweep.sh`).
struct SweepMode {
    label: String,
    /// `jobs` (one process, `--jobs W`) or `shards` (W concurrent `--shard I/W` processes and
    /// `compliant merge`).
    mode: String,
    workers: f64,
    /// Median and range of the repeats' wall times \[s\].
    wall: (f64, f64, f64),
    /// Median of the repeats' CPU seconds (user + system, every process of the mode).
    cpu: f64,
    /// Range of the 1-min load average read before and after each repeat.
    load: (f64, f64),
}

fn sweep_modes(sweep: &Value) -> Vec<SweepMode> {
    let nums = |v: &Value| -> Vec<f64> {
        v.as_array().map(|a| a.iter().filter_map(Value::as_f64).collect()).unwrap_or_default()
    };
    let range = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        if v.is_empty() {
            (f64::NAN, f64::NAN, f64::NAN)
        } else {
            (compliant_bench::stats::quantile(&v, 0.5), v[0], v[v.len() - 1])
        }
    };
    sweep["runs"]
        .as_array()
        .map(|runs| {
            runs.iter()
                .map(|run| {
                    let mut loads = nums(&run["load_before"]);
                    loads.extend(nums(&run["load_after"]));
                    let (_, lo, hi) = range(loads);
                    SweepMode {
                        label: run["label"].as_str().unwrap_or("?").to_string(),
                        mode: run["mode"].as_str().unwrap_or("?").to_string(),
                        workers: run["workers"].as_f64().unwrap_or(f64::NAN),
                        wall: range(nums(&run["wall_s"])),
                        cpu: range(nums(&run["cpu_s"])).0,
                        load: (lo, hi),
                    }
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Sweep throughput against workers (issue 17.3): the table, the fitted scaling
/// `throughput ~ workers^k` per mode, and the figure `<figures>/bench_sweep.{png,svg}`
/// (log-log, like the growth figure; black: linear scaling from `--jobs 1`). Empty when
/// `sweep.json` is missing or holds no runs.
fn sweep_section(sweep: &Value, figures: &Path) -> anyhow::Result<String> {
    let modes = sweep_modes(sweep);
    let mut s = String::new();
    if modes.is_empty() {
        let _ = writeln!(s, "Sweep throughput: not measured in this sitting.\n");
        return Ok(s);
    }
    let trials = sweep["trials"].as_f64().unwrap_or(f64::NAN);
    let per_min = |wall: f64| 60.0 * trials / wall;
    let base = modes
        .iter()
        .find(|m| m.mode == "jobs" && m.workers == 1.0)
        .map_or(f64::NAN, |m| per_min(m.wall.0));
    let _ = writeln!(
        s,
        "**Sweep throughput** (issue 17.3): `{}`, {} trials, wall clock of the whole command \
         (start-up, every trial, outputs; for shards also `compliant merge`), median of {} \
         repeats; CPU: user + system seconds per trial of every process of the command (what the \
         work costs, whatever share of the cores the load left); the 1-min load average read \
         before and after each repeat. {}\n",
        sweep["config"].as_str().unwrap_or("?"),
        trials,
        sweep["repeats"],
        sweep["note"].as_str().unwrap_or("")
    );
    let _ = writeln!(
        s,
        "| command | workers | wall: median [min-max] | trials/min | vs `--jobs 1` | CPU s/trial | load |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for m in &modes {
        let _ = writeln!(
            s,
            "| `{}` | {} | {:.2} s [{:.2}-{:.2}] | {:.1} | x{:.2} | {:.3} | {:.1}-{:.1} |",
            m.label,
            m.workers,
            m.wall.0,
            m.wall.1,
            m.wall.2,
            per_min(m.wall.0),
            per_min(m.wall.0) / base,
            m.cpu / trials,
            m.load.0,
            m.load.1
        );
    }
    // Fitted scaling per mode: least squares of ln(trials/min) on ln(workers), with the
    // `--jobs 1` point as the one-worker point of the shards.
    let mut lines = Vec::new();
    let mut entries = Vec::new();
    let mut fits = Vec::new();
    for mode in ["jobs", "shards"] {
        let mut pts: Vec<(f64, f64)> = modes
            .iter()
            .filter(|m| m.mode == mode && m.wall.0.is_finite())
            .map(|m| (m.workers, per_min(m.wall.0)))
            .collect();
        if mode == "shards" && base.is_finite() && !pts.iter().any(|p| p.0 == 1.0) {
            pts.insert(0, (1.0, base));
        }
        if pts.len() < 2 {
            continue;
        }
        let (x, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        let (k, _) = power_law(&x, &y);
        fits.push(format!("`{mode}` k = {k:.2} ({} points)", x.len()));
        entries.push(Entry {
            label: format!("--{} (k {k:.2})", if mode == "jobs" { "jobs W" } else { "shard I/W" }),
            reference: false,
        });
        lines.push(Line {
            entry: entries.len() - 1,
            xs: x.iter().map(|v| v.log10()).collect(),
            ys: y.iter().map(|v| v.log10()).collect(),
        });
    }
    let wmax = modes.iter().map(|m| m.workers).fold(1.0, f64::max);
    if base.is_finite() {
        entries.push(Entry { label: "linear scaling from --jobs 1".into(), reference: true });
        lines.push(Line {
            entry: entries.len() - 1,
            xs: vec![0.0, wmax.log10()],
            ys: vec![base.log10(), (base * wmax).log10()],
        });
    }
    let _ = writeln!(
        s,
        "\nFitted scaling `trials/min ~ workers^k`: {} (k = 1 is linear scaling; with two workers \
         on two cores the ceiling is k = 1 only when both cores are free: the load column says how \
         much of them other processes took).\n",
        if fits.is_empty() { "not fitted".to_string() } else { fits.join(", ") }
    );
    let fig = Figure {
        title: "Sweep throughput (log-log)".into(),
        cols: 1,
        panels: vec![Some(Panel {
            title: format!("{} trials of {}", trials, sweep["config"].as_str().unwrap_or("?")),
            x_label: "log10 workers".into(),
            y_label: "log10 trials/min".into(),
            lines,
            equal: false,
        })],
        entries,
        shared_x: false,
    };
    save(&fig, FigureStyle::Column, &figures.join("bench_sweep"))?;
    let _ = writeln!(s, "![sweep](figures/bench_sweep.png)\n");
    Ok(s)
}

fn growth_figure(r: &Report, stem: &Path) -> anyhow::Result<Growth> {
    let mut panels = Vec::new();
    let mut g = Growth::default();
    let mut add = |title: &str,
                   xl: &str,
                   yl: &str,
                   x: Vec<f64>,
                   y: Vec<f64>,
                   expect: &str,
                   g: &mut Growth| {
        if x.len() >= 3 {
            let (p, k, r2) = growth_panel(title, xl, yl, &x, &y);
            panels.push(Some(p));
            let range = format!("{}-{}", x[0], x[x.len() - 1]);
            g.rows.push((
                format!("{title} ({xl} {range})"),
                format!("{k:.2} (r² {r2:.3})"),
                expect.to_string(),
            ));
        } else {
            g.rows.push((title.to_string(), "not measured".into(), expect.to_string()));
        }
    };
    let ns = [5.0, 10.0, 15.0, 25.0, 50.0, 100.0, 200.0];
    let (x, y) = r.series("adapt/growth_n/projection/N", &ns);
    add(
        "law tick vs N (M = 3)",
        "N",
        "ns",
        x,
        y,
        "between 0 and 1: theta.g is O(N), the update touches only the weights with g >= 1e-6",
        &mut g,
    );
    let ms: Vec<f64> = (1..=7).map(f64::from).collect();
    let (x, y) = r.series("adapt/growth_m/projection/M", &ms);
    add(
        "law tick vs M (N = 15)",
        "M",
        "ns",
        x,
        y,
        "1 (independent DOFs) plus a fixed part",
        &mut g,
    );
    let ss = [1e3, 1e4, 1e5, 1e6];
    let (x, y) = r.series("encoder/dmp_fit_samples/lwr_N15/", &ss);
    add(
        "DMP fit vs samples (N = 15)",
        "samples",
        "ns",
        x,
        y,
        "1: one pass over the samples per basis function",
        &mut g,
    );
    let (x, y) = r.series("encoder/dmp_fit_n/lwr_10k/", &ns);
    add(
        "DMP fit vs N (10^4 samples)",
        "N",
        "ns",
        x,
        y,
        "1 for LWR (N independent weighted regressions)",
        &mut g,
    );
    let dofs: Vec<f64> = (1..=7).map(f64::from).collect();
    let (x, y): (Vec<f64>, Vec<f64>) = {
        let (x, y) = r.series("robot/step_dofs/", &dofs);
        (x, y.iter().map(|v| 2000.0 / (v * 1e-9)).collect())
    };
    add(
        "sim steps/s vs arm DOFs",
        "DOFs",
        "steps/s",
        x,
        y,
        "-1 or flatter (rapier's multibody solver is O(n) per step plus fixed costs)",
        &mut g,
    );
    let fig = Figure {
        title: "How costs grow (log-log; black: fitted power law)".into(),
        cols: 3,
        panels,
        entries: vec![
            Entry { label: "measured".into(), reference: false },
            Entry { label: "power-law fit".into(), reference: true },
        ],
        shared_x: false,
    };
    if !fig.panels.is_empty() {
        save(&fig, FigureStyle::Page, stem)?;
    }
    Ok(g)
}

/// The sitting's noise: how much load inflated the wall-clock figures, from two measurements
/// of the same code taken in this sitting (see [`markdown`]'s "Noise" section).
struct Noise {
    /// Largest ratio, over the arm configurations, of criterion's median to the latency
    /// harness's median single tick (the timer's own cost, the empty interval's median,
    /// removed): `>= 1`, NaN when either is missing.
    inflation: f64,
    /// 1-min load average at the start and at the end of the sitting.
    load: (f64, f64),
}

impl Noise {
    fn new(r: &Report) -> Self {
        let mut inflation = f64::NAN;
        if let Some(cfgs) = r.latency["configs"].as_object() {
            for (k, v) in cfgs {
                let (Some(p50), Some(e50)) =
                    (v["p50_ns"].as_f64(), v["empty_interval"]["p50_ns"].as_f64())
                else {
                    continue;
                };
                let m = if k.ends_with("_joint") { 7 } else { 3 };
                let crit = r.med(&format!("control/arm_tick/{k}/M{m}_N15"));
                let f = crit / (p50 - e50);
                if f.is_finite() {
                    inflation = if inflation.is_finite() { inflation.max(f) } else { f };
                }
            }
        }
        let num = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
        Noise {
            inflation: inflation.max(1.0),
            load: (num(&r.meta["load_start"]), num(&r.meta["load_end"])),
        }
    }

    /// Verdict on "time < target" from a criterion estimate: "met" if the interval's upper end
    /// is below the target (load only ever adds time, so a quiet machine meets it too).
    /// Otherwise not decidable in this sitting: how much load inflated a given id is not known
    /// (the measured inflation is that of the arm ticks at one moment; other ids, measured at
    /// other moments, were inflated more or less), so no "not met" is drawn from times taken
    /// on a loaded machine.
    fn below(&self, e: Option<&Est>, target: f64) -> String {
        let Some(e) = e else { return "not measured".into() };
        if e.hi < target {
            "met".into()
        } else {
            format!(
                "not decidable in this sitting (load {:.1}-{:.1}; the arm ticks' medians were inflated x{:.1})",
                self.load.0, self.load.1, self.inflation
            )
        }
    }

    /// Verdict on "ours / peer <= limit" (or `>= limit` with `at_least`), both measured in this
    /// sitting: decided only where the ratio is beyond the limit by more than the inflation
    /// (the two were measured minutes apart, under whatever load each met).
    fn ratio(&self, ratio: f64, limit: f64, at_least: bool) -> String {
        if !ratio.is_finite() {
            return "not measured".into();
        }
        let f = if self.inflation.is_finite() { self.inflation } else { f64::INFINITY };
        let good = if at_least { ratio / limit } else { limit / ratio };
        if good > f {
            "met".into()
        } else if good < 1.0 / f {
            "**not met**".into()
        } else {
            format!(
                "not decidable in this sitting (ratio {ratio:.2} within the inflation x{:.1} of {limit})",
                self.inflation
            )
        }
    }
}

fn markdown(r: &Report, growth: &Growth) -> String {
    let mut s = String::new();
    let m = &r.meta;
    let noise = Noise::new(r);
    let txt = |v: &Value| v.as_str().map(String::from).unwrap_or_else(|| v.to_string());
    let num = |v: &Value| v.as_f64().map_or("?".into(), |x| format!("{x:.1}"));
    let _ = writeln!(s, "# Benchmarks\n");
    let _ = writeln!(
        s,
        "One sitting of `scripts/bench-all.sh`; this file is its output (`bench/src/bin/bench_report.rs`). \
         Commit `{}`, {} UTC, {} ({} cores), rustc {}, default portable build. 1-min load average {} at the start, \
         {} at the end{}. Criterion options `{}`. Rerun: `bash scripts/bench-all.sh` (30-40 min after the build).\n",
        txt(&m["commit"]),
        txt(&m["date"]),
        txt(&m["cpu"]),
        txt(&m["cores"]),
        txt(&m["rustc"]),
        num(&m["load_start"]),
        num(&m["load_end"]),
        if m["shared"].as_bool().unwrap_or(true) {
            " (other sessions were building and testing on the same 2 cores)"
        } else {
            ""
        },
        txt(&m["criterion_options"])
    );
    let _ = writeln!(
        s,
        "**How to read it.** `Ir` is instructions per iteration counted by callgrind: repeatable to a few \
         instructions whatever the load, the figure of record for our code. Times are criterion medians with \
         criterion's 95 % interval. Load only ever adds time, so a time target is **met** when the interval's \
         upper end is under it; otherwise, on a loaded machine, it is *not decidable in this sitting* (how much \
         the load inflated one id is not known: the inflation measured below is the arm ticks'). Ratios to a \
         peer, measured minutes apart in the same sitting, are decided only where they pass the limit by more \
         than that inflation.\n"
    );

    // Noise.
    let _ = writeln!(s, "## Noise of this sitting\n");
    if let Some(cfgs) = r.latency["configs"].as_object() {
        let _ = writeln!(
            s,
            "Inflation = criterion's median of an arm tick / the latency harness's median single tick of the same \
             configuration (timer cost removed): the same code, so the ratio is what the load did to a batch \
             median. Largest over the configurations: **x{:.2}**. The empty timed interval (two `Instant::now()` \
             back to back) is what the machine adds to any interval:\n",
            noise.inflation
        );
        let _ = writeln!(
            s,
            "| config | criterion median | single tick p50 | inflation | empty interval p50 / p99.99 / max | empty intervals > 10 µs | load |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        for (k, v) in cfgs {
            let e = &v["empty_interval"];
            let f = |x: &Value| t(x.as_f64().unwrap_or(f64::NAN));
            let mm = if k.ends_with("_joint") { 7 } else { 3 };
            let crit = r.med(&format!("control/arm_tick/{k}/M{mm}_N15"));
            let p50 =
                v["p50_ns"].as_f64().unwrap_or(f64::NAN) - e["p50_ns"].as_f64().unwrap_or(f64::NAN);
            let _ = writeln!(
                s,
                "| {k} | {} | {} | x{:.2} | {} / {} / {} | {} of {} | {} |",
                t(crit),
                t(p50),
                crit / p50,
                f(&e["p50_ns"]),
                f(&e["p99_99_ns"]),
                f(&e["max_ns"]),
                e["over_10us"],
                txt(&r.latency["ticks"]),
                v["loadavg_1m"]
            );
        }
        let _ = writeln!(s);
    } else {
        let _ = writeln!(s, "Not measured (no latency run): no wall-clock verdict is given.\n");
    }

    // Summary.
    let pin = r.peer("pinocchio_cpp");
    let pin_terms = |arm: &str| {
        let p = &pin[format!("{arm}_ns_median")];
        match (p["rnea"].as_f64(), p["crba"].as_f64(), p["jacobian_ee"].as_f64()) {
            (Some(a), Some(b), Some(c)) => a + b + c,
            _ => f64::NAN,
        }
    };
    let peer_cell = |name: &str, label: &str, v: f64| -> String {
        if v.is_finite() {
            format!("{label} {}", t(v))
        } else if let Some(why) = r.peer(name)["skipped"].as_str() {
            format!("{label}: not run ({why})")
        } else {
            format!("{label}: not run")
        }
    };
    let mj = r.peer("mujoco_panda");
    let mj_catch = mj["b_ball_in_cup_mj_step_only"]["steps_per_s"].as_f64().unwrap_or(f64::NAN);
    let ours_catch = 2000.0 / (r.med("robot/step/catch_ball_2s") * 1e-9);
    let _ = writeln!(s, "## Summary against the targets\n");
    let _ = writeln!(s, "| item | ours | peer (same sitting) | ours/peer | target | verdict |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    let id = "control/tick/point_mass_joint/M3_N15";
    let _ = writeln!(
        s,
        "| point-mass tick, joint, M3 N15, safety on | {} | - | - | < 300 ns | {} |",
        r.cell(id),
        noise.below(r.crit.get(id), 300.0)
    );
    for arm in ["panda", "sawyer"] {
        for (sp, mm) in [("joint", 7), ("task", 3)] {
            let id = format!("control/arm_tick/{arm}_{sp}/M{mm}_N15");
            let v = r.med(&id);
            let p = pin_terms(arm);
            let _ = writeln!(
                s,
                "| full {arm} tick, {sp} space (M {mm}, N 15), {} Ir | {} | {} | {} | < 2 µs (goal < 1.5 µs) | {} |",
                ir_fmt(r.ir(&id)),
                r.cell(&id),
                peer_cell("pinocchio_cpp", "pinocchio C++ RNEA+CRBA+Jacobian", p),
                ratio(v, p),
                noise.below(r.crit.get(&id), 2000.0)
            );
        }
    }
    for arm in ["panda", "sawyer"] {
        let id = format!("control/arm_tick/{arm}_terms/7dof");
        let v = r.med(&id);
        let p = pin_terms(arm);
        let _ = writeln!(
            s,
            "| {arm} model terms (M, C qd + g, g, J, Jdot qd, tool pose), {} Ir | {} | {} | {} | ours/peer <= 1 | {} |",
            ir_fmt(r.ir(&id)),
            r.cell(&id),
            peer_cell("pinocchio_cpp", "pinocchio C++ RNEA+CRBA+Jacobian", p),
            ratio(v, p),
            noise.ratio(v / p, 1.0, false)
        );
    }
    let id = "adapt/step/projection/M3_N15";
    let law = r.med(id);
    let np = r.peer("biomimetic_numpy")["parametric_tick_dropped_denominator"]["median_us"]
        .as_f64()
        .map_or(f64::NAN, |v| v * 1e3);
    let _ = writeln!(
        s,
        "| parametric law tick with g(s), M3 N15 | {} | {} | {} | < 150 ns | {} |",
        r.cell(id),
        peer_cell("biomimetic_numpy", "numpy", np),
        ratio(law, np),
        noise.below(r.crit.get(id), 150.0)
    );
    let _ = writeln!(
        s,
        "| catch scene, steps/s (rapier, controller included) | {} | {} | {} | ours/peer >= 1.0 (issue 17.4) | {} |",
        if ours_catch.is_finite() { format!("{ours_catch:.0}") } else { "not measured".into() },
        if mj_catch.is_finite() {
            format!("MuJoCo `mj_step` {mj_catch:.0}")
        } else {
            peer_cell("mujoco_panda", "MuJoCo", f64::NAN)
        },
        ratio(ours_catch, mj_catch),
        noise.ratio(ours_catch / mj_catch, 1.0, true)
    );
    let (ours_ir, mj_ir) =
        (r.sim_ir["ours_ir_per_step"].as_f64(), r.sim_ir["mujoco_ir_per_step"].as_f64());
    if let (Some(o), Some(m)) = (ours_ir, mj_ir) {
        // Instruction counts do not depend on the load: the verdict is decided.
        let _ = writeln!(
            s,
            "| catch scene, instructions per 1 ms step (callgrind; rate ratio = peer Ir / ours) | {o:.0} Ir | MuJoCo `mj_step` {m:.0} Ir | {:.3} | ours/peer >= 1.0 (issue 17.4) | {} |",
            m / o,
            if m / o >= 1.0 { "met" } else { "not met" }
        );
    }
    let dmp = r.med("encoder/dmp_fit/lwr/50") / 7.0;
    let mp = r.peer("dmp_fit")["movement_primitives_n50"]["fit_ms_per_demo"]
        .as_f64()
        .map_or(f64::NAN, |v| v * 1e6);
    let _ = writeln!(
        s,
        "| DMP fit per 2-D demo of 1000 samples, N 50 (LWR) | {} | {} | {} | - | - |\n",
        t(dmp),
        peer_cell("dmp_fit", "movement_primitives", mp),
        ratio(dmp, mp)
    );
    // The same fit from Python (`compliant.fit`, bench/peers/dmp_fit_compliant.py, issue 16.2).
    let py = r.peer("dmp_fit_compliant");
    for n in [15, 50] {
        let ms = |k: &str| py[k]["fit_ms_per_demo"].as_f64().map_or(f64::NAN, |v| v * 1e6);
        let (ours, peer) =
            (ms(&format!("compliant_n{n}")), ms(&format!("movement_primitives_n{n}")));
        let speedup = peer / ours;
        let _ = writeln!(
            s,
            "| DMP fit from Python (`compliant.fit`), per LASA WShape demo, N {n} | {} | {} | {} | peer/ours >= 10 (issue 16.2) | {} |",
            t(ours),
            peer_cell("dmp_fit_compliant", "movement_primitives", peer),
            ratio(ours, peer),
            if speedup.is_finite() {
                format!(
                    "{} (peer/ours {speedup:.1})",
                    if speedup >= 10.0 { "met" } else { "not met" }
                )
            } else {
                "-".into()
            }
        );
    }

    // The full arm tick.
    let _ = writeln!(s, "## Full 7-DOF arm tick (issue 17.1)\n");
    let _ = writeln!(
        s,
        "`control/arm_tick` (`bench/src/arm.rs`): `ControlLoop::tick` with the safety layer's defaults \
         (state read and mapping, DMP step with `g(s)`, force profile, biomimetic law, controller, limits, \
         record) and the plant's step, which replays a closed-loop movement recorded beforehand and, like a \
         robot driver after each sensor packet, runs `compute_all_terms` and the tool pose and twist (no \
         simulation). `_terms` is that step alone. Inclusive Ir per tick by part (callgrind):\n"
    );
    if let Some(obj) = r.profile.as_object() {
        let names: Vec<&String> = obj.keys().collect();
        let _ = write!(s, "| part |");
        for n in &names {
            let _ = write!(s, " {n} |");
        }
        let _ = write!(s, "\n|---|");
        for _ in &names {
            let _ = write!(s, "---|");
        }
        let _ = writeln!(s);
        let parts: Vec<String> = obj
            .values()
            .next()
            .and_then(|v| v["parts"].as_array())
            .map(|a| a.iter().filter_map(|p| p[0].as_str().map(String::from)).collect())
            .unwrap_or_default();
        for part in parts.iter().chain(std::iter::once(&"whole tick".to_string())) {
            let _ = write!(s, "| {} |", part.replace("  ", "&nbsp;&nbsp;"));
            for n in &names {
                let v = &obj[n.as_str()];
                let total = v["total"].as_f64().unwrap_or(f64::NAN);
                let ir = if part == "whole tick" {
                    total
                } else {
                    v["parts"]
                        .as_array()
                        .and_then(|a| a.iter().find(|p| p[0].as_str() == Some(part.as_str())))
                        .and_then(|p| p[1].as_f64())
                        .unwrap_or(f64::NAN)
                };
                let _ = write!(s, " {} ({:.0} %) |", ir_fmt(ir), 100.0 * ir / total);
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(s);
    } else {
        let _ = writeln!(s, "Not measured in this sitting.\n");
    }

    // Safety layer cost (issue 14's Keep).
    let _ = writeln!(s, "## Safety layer cost (issue 14 Keep: within 10 % with the checks on)\n");
    let _ = writeln!(
        s,
        "`control/tick` point-mass ids (`tests/tick_parts.rs`, M3 N15) with `[safety]` off (`SafetyConfig::off()`), \
         at its defaults (torque, torque-rate, velocity and position limits, gain bounds, safe stop), and with the \
         energy tank and every optional check on (`_tank`). Change against the same tick with safety off:\n"
    );
    let _ = writeln!(
        s,
        "| space | off: Ir / median | defaults: Ir (change) / median | within 10 % | tank + all checks: Ir (change) / median |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for sp in ["joint", "task"] {
        let id = |v: &str| format!("control/tick/point_mass_{sp}{v}/M3_N15");
        let off = r.ir(&id("_nosafety"));
        let cell = |v: &str| {
            let ir = r.ir(&id(v));
            let plus = if v == "_nosafety" || !(ir.is_finite() && off.is_finite()) {
                String::new()
            } else {
                format!(" ({:+.1} %)", 100.0 * (ir / off - 1.0))
            };
            format!("{}{plus} / {}", ir_fmt(r.ir(&id(v))), t(r.med(&id(v))))
        };
        let on = r.ir(&id(""));
        let within = if on.is_finite() && off.is_finite() {
            if on <= 1.1 * off { "yes" } else { "**no**" }
        } else {
            "-"
        };
        let _ = writeln!(
            s,
            "| {sp} | {} | {} | {within} | {} |",
            cell("_nosafety"),
            cell(""),
            cell("_tank")
        );
    }
    let _ = writeln!(s);

    // Keep.
    let _ = writeln!(
        s,
        "## Instruction counts against issue 13's baseline (main `ca7cbd0`, \"within 5 %\")\n"
    );
    let _ = writeln!(s, "| id | Ir now | Ir at `ca7cbd0` | change | within 5 % |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    let yes_no = |ok: Option<bool>| match ok {
        Some(true) => "yes",
        Some(false) => "**no**",
        None => "-",
    };
    for (id, base) in BASELINE_IR {
        let v = r.ir(id);
        let ch = (v / base - 1.0) * 100.0;
        let _ = writeln!(
            s,
            "| `{id}` | {} | {base:.0} | {} | {} |",
            ir_fmt(v),
            if v.is_finite() { format!("{ch:+.1} %") } else { "-".into() },
            yes_no(v.is_finite().then_some(ch.abs() <= 5.0))
        );
    }
    let _ = writeln!(s);

    // Latency.
    let _ = writeln!(
        s,
        "## Worst case: tick latency over {} ticks (issue 17.2)\n",
        txt(&r.latency["ticks"])
    );
    if let Some(cfgs) = r.latency["configs"].as_object() {
        let _ = writeln!(
            s,
            "`target/release/latency`: each full arm tick timed alone (`Instant::now()` before and after), \
             consecutive ticks per configuration, then as many empty intervals (the noise table above). \
             Figure: `docs/figures/bench_latency.png` (black: the empty interval).\n"
        );
        let _ =
            writeln!(s, "| config | p50 | p99 | p99.9 | p99.99 | max | ticks > 10 µs | > 100 µs |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
        for (k, v) in cfgs {
            let f = |x: &Value| t(x.as_f64().unwrap_or(f64::NAN));
            let _ = writeln!(
                s,
                "| {k} | {} | {} | {} | {} | {} | {} | {} |",
                f(&v["p50_ns"]),
                f(&v["p99_ns"]),
                f(&v["p99_9_ns"]),
                f(&v["p99_99_ns"]),
                f(&v["max_ns"]),
                v["over_10us"],
                v["over_100us"]
            );
        }
        let _ = writeln!(s, "\n![latency](figures/bench_latency.png)\n");
    } else {
        let _ = writeln!(s, "Not measured in this sitting.\n");
    }

    // Growth.
    let _ = writeln!(s, "## How costs grow (issue 17.3)\n");
    let _ = writeln!(s, "| quantity | fitted exponent k of `cost ~ x^k` | expected |");
    let _ = writeln!(s, "|---|---|---|");
    for (a, b, c) in &growth.rows {
        let _ = writeln!(s, "| {a} | {b} | {c} |");
    }
    let _ = writeln!(s, "\n![growth](figures/bench_growth.png)\n");
    s.push_str(&growth.sweep);

    // Dynamics.
    let _ = writeln!(s, "## Dynamics against pinocchio (C++, -O3 -march=native; same sitting)\n");
    let _ = writeln!(
        s,
        "| algorithm | Panda ours | Panda pinocchio | ratio | Sawyer ours | Sawyer pinocchio | ratio |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (ours, theirs) in [
        ("rnea", "rnea"),
        ("crba", "crba"),
        ("jacobian_end", "jacobian_ee"),
        ("frames_forward_kinematics", "fk_plus_frame_placement"),
        ("gravity", "gravity"),
        ("forward_dynamics", "aba"),
        ("compute_all_terms", ""),
    ] {
        let o = |arm: &str| r.med(&format!("dynamics/{ours}/{arm}"));
        let p = |arm: &str| pin[format!("{arm}_ns_median")][theirs].as_f64().unwrap_or(f64::NAN);
        let (a, b, c, d) = (o("panda"), p("panda"), o("sawyer"), p("sawyer"));
        let _ = writeln!(
            s,
            "| {ours} | {} | {} | {} | {} | {} | {} |",
            t(a),
            t(b),
            ratio(a, b),
            t(c),
            t(d),
            ratio(c, d)
        );
    }

    // Simulation.
    let _ = writeln!(s, "\n## Simulation (issue 17.4; details in `docs/benchmarks-sim.md`)\n");
    let _ = writeln!(s, "| id | median | steps/s | MuJoCo `mj_step`, same scene |");
    let _ = writeln!(s, "|---|---|---|---|");
    // (rapier's settings variants, `robot/catch_speed/*`: docs/benchmarks-sim.md.)
    for (id, e) in r.crit.iter().filter(|(k, _)| k.starts_with("robot/step/")) {
        let peer = match id.as_str() {
            "robot/step/catch_ball_2s" => mj_catch,
            "robot/step/panda_alone_2s" => {
                mj["a_free_arm_mj_step_only"]["steps_per_s"].as_f64().unwrap_or(f64::NAN)
            }
            _ => f64::NAN,
        };
        let steps = if id.ends_with("_2s") { 2000.0 / (e.median * 1e-9) } else { f64::NAN };
        let _ = writeln!(
            s,
            "| `{id}` | {} | {} | {} |",
            t(e.median),
            if steps.is_finite() { format!("{steps:.0}") } else { "-".into() },
            if peer.is_finite() { format!("{peer:.0}") } else { "-".into() }
        );
    }

    // Components, one row per function with its sizes.
    let _ = writeln!(s, "\n## Components (median per call; Ir where counted)\n");
    let _ = writeln!(s, "| function | size: median |");
    let _ = writeln!(s, "|---|---|");
    let mut rows: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (id, e) in r.crit.iter().filter(|(k, _)| {
        [
            "control/tick/point_mass_joint_fixed",
            "control/tick/point_mass_task_fixed",
            "adapt/step/",
            "basis/",
            "encoder/dmp_step",
            "encoder/dmp_fit/",
            "encoder/rls",
            "skilldb/",
        ]
        .iter()
        .any(|p| k.starts_with(p))
    }) {
        let (func, size) = id.rsplit_once('/').unwrap_or((id.as_str(), ""));
        let ir = r.ir(id);
        let ir = if ir.is_finite() { format!(" ({ir:.0} Ir)") } else { String::new() };
        rows.entry(func.to_string()).or_default().push(format!("{size}: {}{ir}", t(e.median)));
    }
    for (func, cells) in &rows {
        let _ = writeln!(s, "| `{func}` | {} |", cells.join("; "));
    }

    let _ = writeln!(s, "\n## Peers\n");
    let _ = writeln!(
        s,
        "Scripts in `bench/peers/` (copied into the project with their credits; packages from PyPI):\n"
    );
    for (k, v) in &r.peers {
        let status = if let Some(sk) = v["skipped"].as_str() {
            format!("not run: {sk}")
        } else {
            "ran in this sitting".into()
        };
        let _ = writeln!(s, "- `{k}`: {status}");
    }
    if r.peers.is_empty() {
        let _ = writeln!(s, "- none ran in this sitting (no peer directory, or `--no-peers`)");
    }
    if let Ok(notes) = std::fs::read_to_string("bench/report_notes.md") {
        let _ = writeln!(s, "\n## Reading the figures (hand-written, `bench/report_notes.md`)\n");
        let _ = writeln!(s, "{}", notes.trim_end());
    }
    let _ = writeln!(s, "\n## Appendix: history\n");
    let _ = writeln!(
        s,
        "The round-by-round optimisation diary this report replaced (945 lines, sessions 1-5: kernel, law and \
         tick passes with before/after figures, peers quoted from different days) is in git history: \
         `git show b47d057:docs/benchmarks.md`."
    );
    s
}
