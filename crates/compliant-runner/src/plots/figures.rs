//! The standard figures of a run and the learning figure, built from the per-tick series.
//!
//! Every time-series figure has one axes per DOF (stacked, sharing the time axis), because
//! the DOFs' scales differ (a line along y hardly moves in x; joint 4's torque is ten times
//! joint 7's); the y labels carry the DOF and its unit (N and N/m in task space, N m and
//! N m/rad for joints). The legend names each condition with its description.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::anyhow;

use super::{Entry, Figure, FigureStyle, Line, Panel, save};
use crate::outputs::Series;
use crate::signal::moving_average;

/// How the standard figures are drawn.
#[derive(Debug, Clone, Copy)]
pub struct FigureOptions<'a> {
    /// Size, fonts and lines.
    pub style: FigureStyle,
    /// Moving-average window of the sensed force \[ticks\].
    pub force_window: usize,
    /// Which figures (`None`: `position`, `impedance`, `force`).
    pub which: Option<&'a [String]>,
    /// Condition descriptions, shown in the legends.
    pub descriptions: &'a BTreeMap<String, String>,
}

/// Units of a run's DOFs: task space (x, y, z) or joints.
struct Units {
    task: bool,
    position: &'static str,
    stiffness: &'static str,
    force: &'static str,
}

impl Units {
    fn of(dofs: &[String]) -> Self {
        let task = dofs.iter().all(|d| ["x", "y", "z"].contains(&d.as_str()));
        if task {
            Self { task, position: "m", stiffness: "N/m", force: "N" }
        } else {
            Self { task, position: "rad", stiffness: "N m/rad", force: "N m" }
        }
    }
}

/// Short axis names of the DOFs: `x`, `y`, `z`, or `j1`... for joints (the common prefix and
/// suffix of the joint names removed: `fer_joint1` -> `j1`, `right_j0` -> `j0`; long names
/// such as a UR's `shoulder_pan_joint` become their position `j1`...).
pub fn short_dofs(dofs: &[String]) -> Vec<String> {
    if Units::of(dofs).task || dofs.len() < 2 {
        return dofs.to_vec();
    }
    let chars: Vec<Vec<char>> = dofs.iter().map(|d| d.chars().collect()).collect();
    let min = chars.iter().map(Vec::len).min().unwrap_or(0);
    let pre = (0..min).take_while(|&i| chars.iter().all(|c| c[i] == chars[0][i])).count();
    let suf = (0..min - pre)
        .take_while(|&i| {
            chars.iter().all(|c| c[c.len() - 1 - i] == chars[0][chars[0].len() - 1 - i])
        })
        .count();
    let mid: Vec<String> =
        chars.iter().map(|c| c[pre..c.len() - suf].iter().collect::<String>()).collect();
    if mid.iter().all(|m| !m.is_empty() && m.chars().count() <= 3) {
        mid.iter().map(|m| format!("j{m}")).collect()
    } else {
        (1..=dofs.len()).map(|k| format!("j{k}")).collect()
    }
}

/// The legend text of a condition: `A: as demonstrated`, or the name alone.
fn label(name: &str, descriptions: &BTreeMap<String, String>) -> String {
    match descriptions.get(name) {
        Some(d) if !d.is_empty() => format!("{name}: {d}"),
        _ => name.to_string(),
    }
}

fn entry(label: impl Into<String>, reference: bool) -> Entry {
    Entry { label: label.into(), reference }
}

/// The standard figures of a run: tool position against the demonstration (Fig. 2 top, Fig. 7),
/// stiffness and feedforward profiles (Fig. 2 bottom, Fig. 5), force against desired force,
/// and, when listed in `plots`, the written path against the demonstration (`glyph`, Fig. 8)
/// and per-condition position, stiffness and feedforward axes (`profiles`, Fig. 9).
///
/// `trials` are `(condition, series, demonstration)` of one seed; the position figure draws the
/// first trial's demonstration, the glyph figure each trial's own.
///
/// # Errors
/// Drawing or I/O errors.
pub fn standard_figures(
    dir: &Path,
    experiment: &str,
    dofs: &[String],
    trials: &[(String, Series, Series)],
    opts: &FigureOptions<'_>,
) -> anyhow::Result<Vec<String>> {
    let which = opts.which;
    let want = |name: &str| which.is_none_or(|w| w.iter().any(|x| x == name));
    let listed = |name: &str| which.is_some_and(|w| w.iter().any(|x| x == name));
    let mut written = Vec::new();
    let axes = ["x", "y", "z"];
    let Some((_, _, demo)) = trials.first() else { return Ok(written) };
    let units = Units::of(dofs);
    let short = short_dofs(dofs);
    // Entry 0 is the reference, then one per condition.
    let with_reference = |reference: &str| -> Vec<Entry> {
        std::iter::once(entry(reference, true))
            .chain(trials.iter().map(|(c, _, _)| entry(label(c, opts.descriptions), false)))
            .collect()
    };
    let t_label = || "t [s]".to_string();
    if want("position") {
        let panels = axes
            .iter()
            .map(|a| {
                let col = format!("tool_{a}");
                let mut lines = vec![Line { entry: 0, xs: demo.col("t"), ys: demo.col(&col) }];
                for (i, (_, s, _)) in trials.iter().enumerate() {
                    lines.push(Line { entry: i + 1, xs: s.col("t"), ys: s.col(&col) });
                }
                Some(Panel {
                    title: String::new(),
                    x_label: t_label(),
                    y_label: format!("tool {a} [m]"),
                    lines,
                    equal: false,
                })
            })
            .collect();
        let fig = Figure {
            title: format!("{experiment}: tool position"),
            cols: 1,
            panels,
            entries: with_reference("demonstration"),
            shared_x: true,
        };
        save(&fig, opts.style, &dir.join("position"))?;
        written.push("position".into());
    }
    let conditions: Vec<Entry> =
        trials.iter().map(|(c, _, _)| entry(label(c, opts.descriptions), false)).collect();
    if want("impedance") {
        let mut panels = Vec::new();
        for (d, sd) in dofs.iter().zip(&short) {
            for (prefix, unit) in [("k_s", units.stiffness), ("f", units.force)] {
                let col = format!("{prefix}_{d}");
                let lines = trials
                    .iter()
                    .enumerate()
                    .map(|(i, (_, s, _))| Line { entry: i, xs: s.col("t"), ys: s.col(&col) })
                    .collect();
                panels.push(Some(Panel {
                    title: String::new(),
                    x_label: t_label(),
                    y_label: format!("{sd} [{unit}]"),
                    lines,
                    equal: false,
                }));
            }
        }
        if let [Some(a), Some(b), ..] = &mut panels[..] {
            a.title = "stiffness K_S".into();
            b.title = "feedforward F".into();
        }
        let fig = Figure {
            title: format!("{experiment}: impedance and feedforward profiles"),
            cols: 2,
            panels,
            entries: conditions.clone(),
            shared_x: true,
        };
        save(&fig, opts.style, &dir.join("impedance"))?;
        written.push("impedance".into());
    }
    if want("force") {
        let mut panels = Vec::new();
        for (d, sd) in dofs.iter().zip(&short) {
            let mut lines = Vec::new();
            if let Some((_, s, _)) = trials.first() {
                lines.push(Line { entry: 0, xs: s.col("t"), ys: s.col(&format!("f_d_{d}")) });
            }
            for (i, (_, s, _)) in trials.iter().enumerate() {
                let f = moving_average(&s.col(&format!("f_ext_{d}")), opts.force_window);
                lines.push(Line { entry: i + 1, xs: s.col("t"), ys: f });
            }
            panels.push(Some(Panel {
                title: String::new(),
                x_label: t_label(),
                y_label: format!("{sd} [{}]", units.force),
                lines,
                equal: false,
            }));
        }
        let what = if units.task { "sensed force" } else { "sensed joint torque" };
        let fig = Figure {
            title: format!("{experiment}: {what}, {}-tick mean", opts.force_window),
            cols: 1,
            panels,
            entries: with_reference("desired F_d"),
            shared_x: true,
        };
        save(&fig, opts.style, &dir.join("force"))?;
        written.push("force".into());
    }
    if listed("glyph") {
        glyph_figure(dir, experiment, trials, opts)?;
        written.push("glyph".into());
    }
    if listed("profiles") {
        profiles_figure(dir, experiment, dofs, trials, opts)?;
        written.push("profiles".into());
    }
    Ok(written)
}

/// Fig. 8: the written path against the demonstration, pen-down samples, one square axes per
/// condition in the board plane (the two axes along which the demonstration moves most).
fn glyph_figure(
    dir: &Path,
    experiment: &str,
    trials: &[(String, Series, Series)],
    opts: &FigureOptions<'_>,
) -> anyhow::Result<()> {
    let axes = ["x", "y", "z"];
    let demo = &trials[0].2;
    let mut span: Vec<(f64, usize)> = axes
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let v = demo.col(&format!("tool_{a}"));
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(*x), h.max(*x)));
            (hi - lo, i)
        })
        .collect();
    span.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut u, mut v) = (span[0].1, span[1].1);
    if u > v {
        std::mem::swap(&mut u, &mut v);
    }
    let (au, av) = (axes[u], axes[v]);
    // Pen-down samples only, so strokes are not joined by the pen-up moves.
    let down = |s: &Series, col: &str| -> Vec<f64> {
        let pen: Vec<f64> = s.col("pen_down");
        s.col(col)
            .iter()
            .zip(pen.iter().chain(std::iter::repeat(&1.0)))
            .map(|(x, p)| if *p > 0.5 { *x } else { f64::NAN })
            .collect()
    };
    let panels: Vec<Option<Panel>> = trials
        .iter()
        .map(|(c, s, demo)| {
            Some(Panel {
                title: label(c, opts.descriptions),
                x_label: format!("{au} [m]"),
                y_label: format!("{av} [m]"),
                lines: vec![
                    Line {
                        entry: 0,
                        xs: down(demo, &format!("tool_{au}")),
                        ys: down(demo, &format!("tool_{av}")),
                    },
                    Line {
                        entry: 1,
                        xs: down(s, &format!("tool_{au}")),
                        ys: down(s, &format!("tool_{av}")),
                    },
                ],
                equal: true,
            })
        })
        .collect();
    let fig = Figure {
        title: format!("{experiment}: written glyphs"),
        cols: panels.len().clamp(1, 3),
        panels,
        entries: vec![entry("demonstration (pen down)", true), entry("reproduction", false)],
        shared_x: false,
    };
    save(&fig, opts.style, &dir.join("glyph"))
}

/// Fig. 9: per condition (one row), the tool's displacement from its start against the
/// reference the controller followed (the DMP rollout plus the eq 18 offset), then the
/// stiffness and feedforward profiles, one line per DOF (same unit, comparable scales).
fn profiles_figure(
    dir: &Path,
    experiment: &str,
    dofs: &[String],
    trials: &[(String, Series, Series)],
    opts: &FigureOptions<'_>,
) -> anyhow::Result<()> {
    let units = Units::of(dofs);
    let short = short_dofs(dofs);
    let n = dofs.len();
    let mut entries: Vec<Entry> =
        short.iter().map(|d| entry(format!("reference x_r, {d}"), true)).collect();
    entries.extend(short.iter().map(|d| entry(d.clone(), false)));
    let mut panels = Vec::new();
    for (c, s, _) in trials {
        let t = s.col("t");
        let mut pos = Vec::new();
        for (k, d) in dofs.iter().enumerate() {
            let x = s.col(&format!("x_{d}"));
            let x0 = x.iter().copied().find(|v| v.is_finite()).unwrap_or(0.0);
            let rel = |v: Vec<f64>| v.into_iter().map(|y| y - x0).collect::<Vec<f64>>();
            pos.push(Line { entry: k, xs: t.clone(), ys: rel(s.col(&format!("x_r_{d}"))) });
            pos.push(Line { entry: n + k, xs: t.clone(), ys: rel(x) });
        }
        panels.push(Some(Panel {
            title: label(c, opts.descriptions),
            x_label: "t [s]".into(),
            y_label: format!("Δx [{}]", units.position),
            lines: pos,
            equal: false,
        }));
        for (prefix, what, unit) in [("k_s", "K_S", units.stiffness), ("f", "F", units.force)] {
            let lines = dofs
                .iter()
                .enumerate()
                .map(|(k, d)| Line {
                    entry: n + k,
                    xs: t.clone(),
                    ys: s.col(&format!("{prefix}_{d}")),
                })
                .collect();
            panels.push(Some(Panel {
                title: String::new(),
                x_label: "t [s]".into(),
                y_label: format!("{what} [{unit}]"),
                lines,
                equal: false,
            }));
        }
    }
    let fig = Figure {
        title: format!("{experiment}: position, stiffness and feedforward per condition"),
        cols: 3,
        panels,
        entries,
        shared_x: true,
    };
    save(&fig, opts.style, &dir.join("profiles"))
}

/// The learning figure of one trial with several reproductions (`iterations > 1`; issue 12
/// item 4): per DOF (one row each), the stiffness `K_S` and the feedforward `F` each
/// reproduction applied, and the tool's error against the demonstration, against time on the
/// skill's clock (the phase is a function of it), one line per reproduction (at most eight,
/// evenly spaced, with the first and the last). Drawn from `trials/<stem>.iterations.csv`
/// ([`crate::trial::TrialOutcome::iterations`]) as `learning-<condition>.{png,svg}`.
///
/// # Errors
/// Missing columns and drawing errors.
pub fn learning_figure(
    dir: &Path,
    experiment: &str,
    condition: &str,
    dofs: &[String],
    it: &Series,
    style: FigureStyle,
) -> anyhow::Result<String> {
    let k = it.index("iteration").ok_or_else(|| anyhow!("no `iteration` column"))?;
    let n = it.rows.iter().map(|r| r[k]).fold(0.0, f64::max) as usize;
    let shown: Vec<usize> = if n <= 8 {
        (1..=n).collect()
    } else {
        let mut v: Vec<usize> = (0..8).map(|i| 1 + (i * (n - 1) + 3) / 7).collect();
        v.dedup();
        v
    };
    let units = Units::of(dofs);
    let short = short_dofs(dofs);
    let line = |col: usize, scale: f64| -> Vec<Line> {
        shown
            .iter()
            .enumerate()
            .map(|(e, &i)| {
                let pick: Vec<&Vec<f64>> = it.rows.iter().filter(|r| r[k] as usize == i).collect();
                Line {
                    entry: e,
                    xs: pick.iter().map(|r| r[1]).collect(),
                    ys: pick.iter().map(|r| r[col] * scale).collect(),
                }
            })
            .collect()
    };
    let column = |name: &str| it.index(name).ok_or_else(|| anyhow!("no `{name}` column"));
    let rows = dofs.len().max(3);
    let mut panels = Vec::new();
    for r in 0..rows {
        for (prefix, unit) in [("k_s", units.stiffness), ("f", units.force)] {
            panels.push(match dofs.get(r) {
                Some(d) => Some(Panel {
                    title: String::new(),
                    x_label: "t [s]".into(),
                    y_label: format!("{} [{unit}]", short[r]),
                    lines: line(column(&format!("{prefix}_{d}"))?, 1.0),
                    equal: false,
                }),
                None => None,
            });
        }
        panels.push(match ["x", "y", "z"].get(r) {
            Some(a) => Some(Panel {
                title: String::new(),
                x_label: "t [s]".into(),
                y_label: format!("tool {a} [mm]"),
                lines: line(column(&format!("e_{a}"))?, 1e3),
                equal: false,
            }),
            None => None,
        });
    }
    // The first row (always full: at least one DOF, and the x error) carries the titles.
    for (p, title) in
        panels.iter_mut().take(3).flatten().zip(["stiffness K_S", "feedforward F", "tool error"])
    {
        p.title = title.into();
    }
    let name = format!(
        "learning-{}",
        condition
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' })
            .collect::<String>()
    );
    let fig = Figure {
        title: format!("{experiment}, {condition}: profiles and error per reproduction"),
        cols: 3,
        panels,
        entries: shown.iter().map(|i| entry(format!("reproduction {i}"), false)).collect(),
        shared_x: true,
    };
    save(&fig, style, &dir.join(&name))?;
    Ok(name)
}
