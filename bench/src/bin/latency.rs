//! Tick latency percentiles (issue 17.2): `ticks` (default 10^6) consecutive full arm ticks
//! (`compliant_bench::arm`), each timed alone with `Instant::now()` before and after, for each
//! configuration; beside them the same number of empty intervals (two `Instant::now()` calls
//! back to back), which measure what the timer and the machine (interrupts, preemption by other
//! processes, the hypervisor) add to any interval whatever the code does.
//!
//! Writes `<out>/latency.json` (percentiles, histogram counts, load averages) and the figure
//! `<out>/latency.{png,svg}`.
//!
//! Usage: `latency [--ticks N] [--out DIR] [--only panda_joint,sawyer_task,...]`
//! (built with the benches: `cargo bench --workspace --no-run`, then `target/release/latency`).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use compliant_bench::arm::{Arm, ArmTick, N};
use compliant_bench::stats::{log_histogram, quantile};
use compliant_control::SafetyConfig;
use compliant_core::ControlSpace;
use compliant_runner::plots::{Entry, Figure, FigureStyle, Line, Panel, save};
use serde_json::json;

const QUANTILES: [(&str, f64); 5] =
    [("p50", 0.5), ("p99", 0.99), ("p99_9", 0.999), ("p99_99", 0.9999), ("max", 1.0)];

fn loadavg() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(f64::NAN)
}

/// Percentiles and summary of `ns` (sorted in place) as JSON.
fn summary(ns: &mut [f64]) -> serde_json::Value {
    ns.sort_by(f64::total_cmp);
    let mut m = serde_json::Map::new();
    for (k, p) in QUANTILES {
        m.insert(format!("{k}_ns"), json!(quantile(ns, p)));
    }
    let mean = ns.iter().sum::<f64>() / ns.len() as f64;
    m.insert("mean_ns".into(), json!(mean));
    let med = quantile(ns, 0.5);
    m.insert("over_2x_median".into(), json!(ns.iter().filter(|v| **v > 2.0 * med).count()));
    m.insert("over_10us".into(), json!(ns.iter().filter(|v| **v > 1e4).count()));
    m.insert("over_100us".into(), json!(ns.iter().filter(|v| **v > 1e5).count()));
    serde_json::Value::Object(m)
}

fn main() -> anyhow::Result<()> {
    let mut ticks = 1_000_000usize;
    let mut out = PathBuf::from("target/bench-all");
    let mut only: Option<Vec<String>> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--ticks" => ticks = args.next().context("--ticks N")?.parse()?,
            "--out" => out = args.next().context("--out DIR")?.into(),
            "--only" => {
                only =
                    Some(args.next().context("--only LIST")?.split(',').map(String::from).collect())
            }
            other => bail!("unknown argument {other:?} (see the file's docs)"),
        }
    }
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let load_start = loadavg();
    let safety = SafetyConfig::default();
    let mut results = serde_json::Map::new();
    let mut panels = Vec::new();
    let mut null = vec![0.0f64; ticks];
    for arm in Arm::ALL {
        for (space, label) in [(ControlSpace::Joint, "joint"), (ControlSpace::Task, "task")] {
            let name = format!("{}_{label}", arm.name());
            if only.as_ref().is_some_and(|o| !o.contains(&name)) {
                continue;
            }
            let mut t = ArmTick::new(arm, space, N, &safety)?;
            for _ in 0..2 * compliant_bench::arm::TICKS {
                t.tick(); // warm caches and branch predictors
            }
            let mut ns = vec![0.0f64; ticks];
            let la = loadavg();
            for v in ns.iter_mut() {
                let t0 = Instant::now();
                black_box(&mut t).tick();
                *v = t0.elapsed().as_nanos() as f64;
            }
            // The empty interval right after, under the same machine conditions.
            for v in null.iter_mut() {
                let t0 = Instant::now();
                *v = black_box(t0).elapsed().as_nanos() as f64;
            }
            let lb = loadavg();
            let (centres, counts) = log_histogram(&ns, 10.0, 1e6, 140);
            let (_, null_counts) = log_histogram(&null, 10.0, 1e6, 140);
            let mut s = summary(&mut ns);
            s["empty_interval"] = summary(&mut null);
            s["loadavg_1m"] = json!([la, lb]);
            s["histogram"] = json!({"centres_ns": centres, "tick": counts, "empty": null_counts});
            eprintln!(
                "{name}: p50 {} p99 {} p99.9 {} p99.99 {} max {} ns (empty interval p50 {} p99.99 {} max {}), load {la:.2}-{lb:.2}",
                s["p50_ns"],
                s["p99_ns"],
                s["p99_9_ns"],
                s["p99_99_ns"],
                s["max_ns"],
                s["empty_interval"]["p50_ns"],
                s["empty_interval"]["p99_99_ns"],
                s["empty_interval"]["max_ns"]
            );
            let lines = [&counts, &null_counts]
                .into_iter()
                .enumerate()
                .map(|(entry, c)| {
                    let (xs, ys): (Vec<f64>, Vec<f64>) = centres
                        .iter()
                        .zip(c.iter())
                        .map(|(x, n)| {
                            (x.log10(), if *n > 0 { (*n as f64).log10() } else { f64::NAN })
                        })
                        .unzip();
                    Line { entry, xs, ys }
                })
                .collect();
            panels.push(Some(Panel {
                title: format!(
                    "{name}: p50 {:.0} / p99.99 {:.0} / max {:.0} ns",
                    s["p50_ns"].as_f64().unwrap_or(f64::NAN),
                    s["p99_99_ns"].as_f64().unwrap_or(f64::NAN),
                    s["max_ns"].as_f64().unwrap_or(f64::NAN)
                ),
                x_label: "log10 latency [ns]".into(),
                y_label: "log10 ticks per bin".into(),
                lines,
                equal: false,
            }));
            results.insert(name, s);
        }
    }
    let doc = json!({
        "ticks": ticks,
        "loadavg_1m_start": load_start,
        "loadavg_1m_end": loadavg(),
        "configs": results,
    });
    let path = out.join("latency.json");
    std::fs::write(&path, serde_json::to_string_pretty(&doc)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    let fig = Figure {
        title: format!(
            "Full 7-DOF arm tick latency, {ticks} ticks each (N = {N}); black: empty timed interval"
        ),
        cols: 2,
        panels,
        entries: vec![
            Entry { label: "tick".into(), reference: false },
            Entry { label: "empty interval".into(), reference: true },
        ],
        shared_x: false,
    };
    save(&fig, FigureStyle::Page, &out.join("latency"))?;
    Ok(())
}
