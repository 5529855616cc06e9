//! Writes `docs/benchmarks.md` and its figures from one sitting of `scripts/bench-all.sh`.
//!
//! Reads, under `--results DIR` (default `target/bench-all`): `criterion/` (criterion's output,
//! `CRITERION_HOME`), `meta.json` (commit, date, machine, load), `ir.json` (callgrind
//! instructions per iteration by bench id), `profile.json` (where the arm tick's instructions
//! go), `latency.json` (the latency harness), `sweep.json` (sweep wall times) and
//! `peers/*.json` (one JSON line per peer script, or `{"skipped": reason}`). Missing inputs
//! give "not measured" cells, never invented numbers.
//!
//! Usage: `bench_report [--results DIR] [--doc docs/benchmarks.md] [--figures docs/figures]`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use compliant_bench::stats::{linear_fit, power_law};
use compliant_runner::plots::{Figure, Line, Panel, save};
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
        labels: (format!("log10 {xlabel}"), format!("log10 {ylabel}")),
        lines: vec![
            Line { label: "measured".into(), xs: lx.clone(), ys: ly, reference: false },
            Line { label: "power-law fit".into(), xs: lx, ys: fit, reference: true },
        ],
        equal: false,
    };
    (panel, k, r2)
}

fn main() -> anyhow::Result<()> {
    let mut results = PathBuf::from("target/bench-all");
    let mut doc = PathBuf::from("docs/benchmarks.md");
    let mut figures = PathBuf::from("docs/figures");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--results" => results = args.next().context("--results DIR")?.into(),
            "--doc" => doc = args.next().context("--doc FILE")?.into(),
            "--figures" => figures = args.next().context("--figures DIR")?.into(),
            other => bail!("unknown argument {other:?} (see the file's docs)"),
        }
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
        crit: criterion(&results.join("criterion")),
        ir: read_json(&results.join("ir.json")).unwrap_or(Value::Null),
        profile: read_json(&results.join("profile.json")).unwrap_or(Value::Null),
        latency: read_json(&results.join("latency.json")).unwrap_or(Value::Null),
        sweep: read_json(&results.join("sweep.json")).unwrap_or(Value::Null),
        peers,
        meta: read_json(&results.join("meta.json")).unwrap_or(Value::Null),
    };
    if r.crit.is_empty() {
        bail!("no criterion results under {}", results.join("criterion").display());
    }
    std::fs::create_dir_all(&figures)?;
    let growth = growth_figure(&r, &figures.join("bench_growth"))?;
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
            panels.push(p);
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
    };
    if !fig.panels.is_empty() {
        save(&fig, stem)?;
    }
    Ok(g)
}

fn markdown(r: &Report, growth: &Growth) -> String {
    let mut s = String::new();
    let m = &r.meta;
    let txt = |v: &Value| v.as_str().map(String::from).unwrap_or_else(|| v.to_string());
    let _ = writeln!(s, "# Benchmarks\n");
    let _ = writeln!(
        s,
        "One sitting of `scripts/bench-all.sh` (this file is its output, written by `bench/src/bin/bench_report.rs`): \
         commit `{}`, {} (UTC), {} ({} cores), rustc {}. Load average (1 min) {} at the start, {} at the end{}.\n",
        txt(&m["commit"]),
        txt(&m["date"]),
        txt(&m["cpu"]),
        txt(&m["cores"]),
        txt(&m["rustc"]),
        txt(&m["load_start"]),
        txt(&m["load_end"]),
        if m["shared"].as_bool().unwrap_or(true) {
            ": other sessions were building and testing on the same 2 cores, so wall-clock medians are inflated and noisy; instruction counts are not affected"
        } else {
            ""
        }
    );
    let _ = writeln!(
        s,
        "Times are criterion medians per iteration with criterion's 95 % interval in brackets; `Ir` is \
         instructions per iteration from callgrind (repeatable to a few instructions whatever the load). \
         Peers ran in the same sitting where their Python packages installed. Default portable build \
         (no `target-cpu`). Rerun: `bash scripts/bench-all.sh` (about 30-40 min; `--quick` for a shorter sitting).\n"
    );

    // Summary.
    let pin = r.peer("pinocchio_cpp");
    let pin_terms = |arm: &str| {
        let p = &pin[format!("{arm}_ns_median")];
        match (p["rnea"].as_f64(), p["crba"].as_f64(), p["jacobian_ee"].as_f64()) {
            (Some(a), Some(b), Some(c)) => a + b + c,
            _ => f64::NAN,
        }
    };
    let mj = r.peer("mujoco_panda");
    let mj_catch = mj["b_ball_in_cup_mj_step_only"]["steps_per_s"].as_f64().unwrap_or(f64::NAN);
    let ours_catch = 2000.0 / (r.med("robot/step/catch_ball_2s") * 1e-9);
    let _ = writeln!(s, "## Summary against the targets\n");
    let _ = writeln!(s, "| item | ours | peer (same sitting) | ratio ours/peer | target | met |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    let met = |ok: Option<bool>| match ok {
        Some(true) => "yes",
        Some(false) => "**no**",
        None => "-",
    };
    let cmp = |v: f64, lim: f64| v.is_finite().then_some(v < lim);
    let tick = r.med("control/tick/point_mass_joint/M3_N15");
    let _ = writeln!(
        s,
        "| point-mass tick, joint, M3 N15 (safety on) | {} | - | - | < 300 ns | {} |",
        t(tick),
        met(cmp(tick, 300.0))
    );
    for arm in ["panda", "sawyer"] {
        for (sp, mm) in [("joint", 7), ("task", 3)] {
            let v = r.med(&format!("control/arm_tick/{arm}_{sp}/M{mm}_N15"));
            let p = pin_terms(arm);
            let _ = writeln!(
                s,
                "| full {arm} tick, {sp} space (M {mm}, N 15) | {} | pinocchio C++ RNEA+CRBA+Jacobian {} | {} | < 2 µs (goal < 1.5 µs) | {} |",
                t(v),
                t(p),
                ratio(v, p),
                met(cmp(v, 2000.0))
            );
        }
    }
    for arm in ["panda", "sawyer"] {
        let v = r.med(&format!("control/arm_tick/{arm}_terms/7dof"));
        let p = pin_terms(arm);
        let _ = writeln!(
            s,
            "| {arm} model terms (M, C qd + g, g, J, Jdot qd, tool pose) | {} | pinocchio C++ RNEA+CRBA+Jacobian {} | {} | at or under pinocchio | {} |",
            t(v),
            t(p),
            ratio(v, p),
            met(if v.is_finite() && p.is_finite() { Some(v <= p) } else { None })
        );
    }
    let law = r.med("adapt/step/projection/M3_N15");
    let np = r.peer("biomimetic_numpy")["parametric_tick_dropped_denominator"]["median_s"]
        .as_f64()
        .map_or(f64::NAN, |v| v * 1e9);
    let _ = writeln!(
        s,
        "| parametric law tick with g(s), M3 N15 | {} | numpy {} | {} | < 150 ns | {} |",
        t(law),
        t(np),
        ratio(law, np),
        met(cmp(law, 150.0))
    );
    let _ = writeln!(
        s,
        "| catch scene, steps/s (rapier, controller included) | {} | MuJoCo `mj_step` {} | {} | ratio >= 1.0 (issue 17.4, rapier's) | {} |",
        if ours_catch.is_finite() { format!("{ours_catch:.0}") } else { "not measured".into() },
        if mj_catch.is_finite() { format!("{mj_catch:.0}") } else { "not measured".into() },
        ratio(ours_catch, mj_catch),
        met(if ours_catch.is_finite() && mj_catch.is_finite() {
            Some(ours_catch >= mj_catch)
        } else {
            None
        })
    );
    let dmp = r.med("encoder/dmp_fit/lwr/50") / 7.0;
    let mp = r.peer("dmp_fit")["movement_primitives_n50"]["fit_ms_per_demo"]
        .as_f64()
        .map_or(f64::NAN, |v| v * 1e6);
    let _ = writeln!(
        s,
        "| DMP fit per 2-D demo of 1000 samples, N 50 (LWR) | {} | movement_primitives {} | {} | - | - |\n",
        t(dmp),
        t(mp),
        ratio(dmp, mp)
    );

    // Keep.
    let _ = writeln!(
        s,
        "## Instruction counts against issue 13's baseline (main `ca7cbd0`, \"within 5 %\")\n"
    );
    let _ = writeln!(
        s,
        "The baseline had no safety layer: the comparable ids are `_nosafety`; the safety layer's own cost is the difference to the default ids.\n"
    );
    let _ = writeln!(s, "| id | Ir now | Ir at `ca7cbd0` | change | within 5 % |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for (id, base) in BASELINE_IR {
        let v = r.ir(id);
        let ch = (v / base - 1.0) * 100.0;
        let _ = writeln!(
            s,
            "| `{id}` | {} | {base:.0} | {} | {} |",
            ir_fmt(v),
            if v.is_finite() { format!("{ch:+.1} %") } else { "-".into() },
            met(v.is_finite().then_some(ch.abs() <= 5.0))
        );
    }
    for id in [
        "control/tick/point_mass_joint/M3_N15",
        "control/tick/point_mass_task/M3_N15",
        "control/tick/point_mass_joint_tank/M3_N15",
    ] {
        let _ =
            writeln!(s, "| `{id}` (safety defaults / tank) | {} | - | - | - |", ir_fmt(r.ir(id)));
    }
    let _ = writeln!(s);

    // Safety layer cost (issue 14's Keep; the `safety` helper's ids).
    let _ = writeln!(s, "## Safety layer cost (issue 14 Keep)\n");
    let _ = writeln!(
        s,
        "`control/tick` point-mass ids with `[safety]` off (`SafetyConfig::off()`), at its defaults (torque-rate, torque, velocity and position limits, gain bounds, safe stop), and with the energy tank and every optional check on.\n"
    );
    let _ = writeln!(
        s,
        "| space | off: median / Ir | defaults: median / Ir (+Ir) | tank + all checks: median / Ir (+Ir) |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for sp in ["joint", "task"] {
        let id = |v: &str| format!("control/tick/point_mass_{sp}{v}/M3_N15");
        let off = r.ir(&id("_nosafety"));
        let cell = |v: &str| {
            let ir = r.ir(&id(v));
            let plus = if v == "_nosafety" || !(ir.is_finite() && off.is_finite()) {
                String::new()
            } else {
                format!(" ({:+.0})", ir - off)
            };
            format!("{} / {}{plus}", t(r.med(&id(v))), ir_fmt(ir))
        };
        let _ = writeln!(s, "| {sp} | {} | {} | {} |", cell("_nosafety"), cell(""), cell("_tank"));
    }
    let _ = writeln!(s);

    // Ticks.
    let _ = writeln!(s, "## Control ticks\n");
    let _ = writeln!(s, "| id | median [95 % CI] | Ir |");
    let _ = writeln!(s, "|---|---|---|");
    for (id, _) in r.crit.iter().filter(|(k, _)| k.starts_with("control/")) {
        let _ = writeln!(s, "| `{id}` | {} | {} |", r.cell(id), ir_fmt(r.ir(id)));
    }
    let _ = writeln!(
        s,
        "\nThe arm tick (`bench/src/arm.rs`) is `ControlLoop::tick` with the plant's step: the plant replays a closed-loop movement recorded beforehand and recomputes `compute_all_terms`, the tool pose and twist for each state (what a robot driver does per sensor packet); there is no simulation in it. `_terms` ids time that step alone.\n"
    );
    if let Some(obj) = r.profile.as_object() {
        let _ =
            writeln!(s, "### Where the arm tick's time goes (callgrind, inclusive Ir per tick)\n");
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
            let _ = write!(s, "| {part} |");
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
    }

    // Latency.
    let _ = writeln!(s, "## Worst case: tick latency over {} ticks\n", txt(&r.latency["ticks"]));
    if let Some(cfgs) = r.latency["configs"].as_object() {
        let _ = writeln!(
            s,
            "`cargo run --release -p compliant-bench --bin latency`: each tick timed alone (`Instant::now()` before and after), 10^6 consecutive ticks per configuration; then as many empty timed intervals, which is what the timer and the machine add to any interval. Figure: `docs/figures/bench_latency.png`.\n"
        );
        let _ = writeln!(
            s,
            "| config | p50 | p99 | p99.9 | p99.99 | max | empty interval p50 / p99.99 / max | ticks > 10 µs (empty) | load |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
        for (k, v) in cfgs {
            let e = &v["empty_interval"];
            let f = |x: &Value| t(x.as_f64().unwrap_or(f64::NAN));
            let _ = writeln!(
                s,
                "| {k} | {} | {} | {} | {} | {} | {} / {} / {} | {} ({}) | {} |",
                f(&v["p50_ns"]),
                f(&v["p99_ns"]),
                f(&v["p99_9_ns"]),
                f(&v["p99_99_ns"]),
                f(&v["max_ns"]),
                f(&e["p50_ns"]),
                f(&e["p99_99_ns"]),
                f(&e["max_ns"]),
                v["over_10us"],
                e["over_10us"],
                v["loadavg_1m"]
            );
        }
        let _ = writeln!(s, "\n![latency](figures/bench_latency.png)\n");
    } else {
        let _ = writeln!(s, "Not measured in this sitting.\n");
    }

    // Growth.
    let _ = writeln!(s, "## How costs grow\n");
    let _ = writeln!(s, "| quantity | fitted exponent k of `cost ~ x^k` | expected |");
    let _ = writeln!(s, "|---|---|---|");
    for (a, b, c) in &growth.rows {
        let _ = writeln!(s, "| {a} | {b} | {c} |");
    }
    let _ = writeln!(s, "\n![growth](figures/bench_growth.png)\n");
    if let Some(runs) = r.sweep["runs"].as_array() {
        let _ = writeln!(
            s,
            "Sweep throughput ({} trials of `{}`, wall clock of the whole command):\n",
            txt(&r.sweep["trials"]),
            txt(&r.sweep["config"])
        );
        let _ = writeln!(s, "| command | wall | trials/s |");
        let _ = writeln!(s, "|---|---|---|");
        for run in runs {
            let w = run["wall_s"].as_f64().unwrap_or(f64::NAN);
            let n = r.sweep["trials"].as_f64().unwrap_or(f64::NAN);
            let _ = writeln!(s, "| `{}` | {:.2} s | {:.2} |", txt(&run["label"]), w, n / w);
        }
        let _ = writeln!(s);
    }

    // Per-area tables.
    let _ = writeln!(s, "## Components\n");
    let _ = writeln!(s, "| id | median [95 % CI] | Ir |");
    let _ = writeln!(s, "|---|---|---|");
    for (id, _) in r.crit.iter().filter(|(k, _)| {
        ["adapt/step/", "basis/", "encoder/dmp_step", "encoder/dmp_fit/", "encoder/rls", "skilldb/"]
            .iter()
            .any(|p| k.starts_with(p))
    }) {
        let _ = writeln!(s, "| `{id}` | {} | {} |", r.cell(id), ir_fmt(r.ir(id)));
    }
    let _ = writeln!(s, "\n## Dynamics against pinocchio (C++, -O3 -march=native; same sitting)\n");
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
    let _ = writeln!(
        s,
        "\n## Simulation (issue 17.4 is the `rapier` helper's; its figures are these ids)\n"
    );
    let _ = writeln!(s, "| id | steps/s | MuJoCo `mj_step` same scene |");
    let _ = writeln!(s, "|---|---|---|");
    for (id, e) in r.crit.iter().filter(|(k, _)| k.starts_with("robot/step")) {
        let peer = match id.as_str() {
            "robot/step/catch_ball_2s" => mj_catch,
            "robot/step/panda_alone_2s" => {
                mj["a_free_arm_mj_step_only"]["steps_per_s"].as_f64().unwrap_or(f64::NAN)
            }
            _ => f64::NAN,
        };
        let steps =
            if id.starts_with("robot/step/point") { f64::NAN } else { 2000.0 / (e.median * 1e-9) };
        let _ = writeln!(
            s,
            "| `{id}` | {} | {} |",
            if steps.is_finite() { format!("{steps:.0}") } else { t(e.median) },
            if peer.is_finite() { format!("{peer:.0}") } else { "-".into() }
        );
    }
    let _ = writeln!(s, "\n## Peers\n");
    for (k, v) in &r.peers {
        let status = if let Some(sk) = v["skipped"].as_str() {
            format!("skipped: {sk}")
        } else {
            "ran".into()
        };
        let _ = writeln!(s, "- `{k}`: {status}");
    }
    if let Ok(notes) = std::fs::read_to_string("bench/report_notes.md") {
        let _ = writeln!(s, "\n## Reading the figures (hand-written, `bench/report_notes.md`)\n");
        let _ = writeln!(s, "{}", notes.trim_end());
    }
    let _ = writeln!(s, "\n## Appendix: history\n");
    let _ = writeln!(
        s,
        "The round-by-round optimisation diary that this file replaced (945 lines, sessions 1-4: kernel, law and tick passes with before/after figures) is in git history: `git show 5f7c3eb:docs/benchmarks.md`."
    );
    s
}
