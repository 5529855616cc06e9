//! Figures like the paper's Fig. 2, 5, 7, 8 and 9, drawn with plotters as PNG and SVG.
//!
//! Every figure is drawn from [`Series`] (the per-tick CSVs), so a merged sweep and an unsharded
//! run draw the same figures. Text uses the DejaVu Sans font shipped in `assets/` (its license
//! is beside it), so no system font is needed.

use std::path::Path;

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::outputs::Series;
use crate::signal::moving_average;

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub xs: Vec<f64>,
    /// Ordinates.
    pub ys: Vec<f64>,
    /// Reference lines (demonstration, desired force) are drawn thick and black.
    pub reference: bool,
}

/// One panel (subplot).
#[derive(Debug, Clone)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// Axis labels (x, y).
    pub labels: (String, String),
    /// Lines.
    pub lines: Vec<Line>,
    /// Equal axis scales (for written glyphs).
    pub equal: bool,
}

/// A figure: panels on a grid.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title.
    pub title: String,
    /// Columns of the grid.
    pub cols: usize,
    /// Panels, row-major.
    pub panels: Vec<Panel>,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Register the shipped font once.
fn init_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Draw `fig` to `<stem>.png` and `<stem>.svg` (atomically).
///
/// # Errors
/// Drawing or I/O errors.
pub fn save(fig: &Figure, stem: &Path) -> anyhow::Result<()> {
    init_font();
    let rows = fig.panels.len().div_ceil(fig.cols.max(1)).max(1);
    let size = (420 * fig.cols.max(1) as u32, 60 + 320 * rows as u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(fig, &root).map_err(|e| anyhow!("drawing {}: {e}", stem.display()))?;
        root.present().map_err(|e| anyhow!("drawing {}: {e}", stem.display()))?;
    }
    let svg_path = stem.with_extension("svg");
    compliant_data::write_atomic(&svg_path, svg.as_bytes())
        .with_context(|| format!("cannot write {}", svg_path.display()))?;
    // The bitmap backend encodes from the file extension: it draws into a temporary `.png`
    // beside the target, which then replaces it (atomic like every other output).
    let png = stem.with_extension("png");
    compliant_data::write_atomic_path(&png, ".png", |tmp| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        draw(fig, &root)
            .and_then(|()| root.present().map_err(|e| e.to_string()))
            .map_err(std::io::Error::other)
    })
    .map_err(|e| anyhow!("drawing {}: {e}", png.display()))
}

fn draw<DB: DrawingBackend>(fig: &Figure, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (top, body) = root.split_vertically(50);
    top.titled(&fig.title, ("sans-serif", 22)).map_err(|e| e.to_string())?;
    let rows = fig.panels.len().div_ceil(fig.cols.max(1)).max(1);
    let areas = body.split_evenly((rows, fig.cols.max(1)));
    for (p, area) in fig.panels.iter().zip(areas.iter()) {
        panel(p, area).map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn bounds(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for l in &p.lines {
        for (a, b) in l.xs.iter().zip(&l.ys) {
            if a.is_finite() && b.is_finite() {
                x = (x.0.min(*a), x.1.max(*a));
                y = (y.0.min(*b), y.1.max(*b));
            }
        }
    }
    let fix = |r: (f64, f64)| {
        if !r.0.is_finite() {
            return (0.0, 1.0);
        }
        let span = (r.1 - r.0).max(1e-9);
        let pad = if r.1 - r.0 < 1e-9 { (r.0.abs() * 0.05).max(1e-3) } else { 0.05 * span };
        (r.0 - pad, r.1 + pad)
    };
    let (mut x, mut y) = (fix(x), fix(y));
    if p.equal {
        let (wx, wy) = (x.1 - x.0, y.1 - y.0);
        let w = wx.max(wy);
        x = ((x.0 + x.1 - w) / 2.0, (x.0 + x.1 + w) / 2.0);
        y = ((y.0 + y.1 - w) / 2.0, (y.0 + y.1 + w) / 2.0);
    }
    (x, y)
}

fn panel<DB: DrawingBackend>(
    p: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let ((x0, x1), (y0, y1)) = bounds(p);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(p.labels.0.as_str())
        .y_desc(p.labels.1.as_str())
        .label_style(("sans-serif", 11))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    let mut color_i = 0;
    for l in &p.lines {
        let style = if l.reference {
            ShapeStyle { color: BLACK.to_rgba(), filled: false, stroke_width: 2 }
        } else {
            let c = PALETTE[color_i % PALETTE.len()];
            color_i += 1;
            ShapeStyle { color: c.to_rgba(), filled: false, stroke_width: 1 }
        };
        // Non-finite samples split a line (pen-up gaps of a written glyph).
        let runs = runs(&l.xs, &l.ys);
        let total: usize = runs.iter().map(|r| r.0.len()).sum::<usize>().max(1);
        for (i, (xs, ys)) in runs.iter().enumerate() {
            let pts = decimate(xs, ys, (1500 * xs.len()).div_ceil(total).max(2));
            let series = chart.draw_series(LineSeries::new(pts, style))?;
            if i == 0 && !l.label.is_empty() {
                series
                    .label(l.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
            }
        }
    }
    // Equal-scale panels (written glyphs) fill their square: a legend box would hide strokes,
    // so their figure title names the lines instead.
    if p.lines.len() > 1 && !p.equal {
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 10))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.3))
            .draw()?;
    }
    Ok(())
}

/// Maximal runs of finite points.
fn runs(xs: &[f64], ys: &[f64]) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut out: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let mut cur = (Vec::new(), Vec::new());
    for (x, y) in xs.iter().zip(ys) {
        if x.is_finite() && y.is_finite() {
            cur.0.push(*x);
            cur.1.push(*y);
        } else if !cur.0.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.0.is_empty() {
        out.push(cur);
    }
    out
}

fn decimate(xs: &[f64], ys: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = xs.len().min(ys.len());
    let step = n.div_ceil(max).max(1);
    let mut v: Vec<(f64, f64)> = (0..n).step_by(step).map(|i| (xs[i], ys[i])).collect();
    if n > 0 && (n - 1) % step != 0 {
        v.push((xs[n - 1], ys[n - 1]));
    }
    v.retain(|(a, b)| a.is_finite() && b.is_finite());
    v
}

/// The standard figures of a run: tool position against the demonstration (Fig. 2 top, Fig. 7),
/// stiffness and feedforward profiles (Fig. 2 bottom, Fig. 5), force against desired force,
/// and, when listed in `plots`, the written path against the demonstration (`glyph`, Fig. 8)
/// and per-condition position, stiffness and feedforward panels (`profiles`, Fig. 9).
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
    force_window: usize,
    which: Option<&[String]>,
) -> anyhow::Result<Vec<String>> {
    let want = |name: &str| which.is_none_or(|w| w.iter().any(|x| x == name));
    let mut written = Vec::new();
    let axes = ["x", "y", "z"];
    let Some((_, _, demo)) = trials.first() else { return Ok(written) };
    if want("position") {
        let panels = axes
            .iter()
            .map(|a| {
                let col = format!("tool_{a}");
                let mut lines = vec![Line {
                    label: "demonstration".into(),
                    xs: demo.col("t"),
                    ys: demo.col(&col),
                    reference: true,
                }];
                for (c, s, _) in trials {
                    lines.push(Line {
                        label: c.clone(),
                        xs: s.col("t"),
                        ys: s.col(&col),
                        reference: false,
                    });
                }
                Panel {
                    title: format!("tool {a}"),
                    labels: ("t [s]".into(), format!("{a} [m]")),
                    lines,
                    equal: false,
                }
            })
            .collect();
        save(
            &Figure { title: format!("{experiment}: tool position"), cols: 3, panels },
            &dir.join("position"),
        )?;
        written.push("position".into());
    }
    if want("impedance") {
        let mut panels = Vec::new();
        // Task-space DOFs are x, y, z (N/m, N); anything else is a joint (N m/rad, N m).
        let task = dofs.iter().all(|d| ["x", "y", "z"].contains(&d.as_str()));
        let units = if task { ["N/m", "N"] } else { ["N m/rad", "N m"] };
        for (prefix, what, unit) in
            [("k_s", "stiffness K_S", units[0]), ("f", "feedforward F", units[1])]
        {
            for d in dofs {
                let col = format!("{prefix}_{d}");
                let lines = trials
                    .iter()
                    .map(|(c, s, _)| Line {
                        label: c.clone(),
                        xs: s.col("t"),
                        ys: s.col(&col),
                        reference: false,
                    })
                    .collect();
                panels.push(Panel {
                    title: format!("{what} {d}"),
                    labels: ("t [s]".into(), unit.into()),
                    lines,
                    equal: false,
                });
            }
        }
        let fig = Figure {
            title: format!("{experiment}: impedance and feedforward profiles"),
            cols: dofs.len(),
            panels,
        };
        save(&fig, &dir.join("impedance"))?;
        written.push("impedance".into());
    }
    if want("force") {
        let mut panels = Vec::new();
        // Task-space DOFs are x, y, z (forces, N); anything else is a joint (torques, N m).
        let unit =
            if dofs.iter().all(|d| ["x", "y", "z"].contains(&d.as_str())) { "N" } else { "N m" };
        for d in dofs {
            let mut lines = Vec::new();
            if let Some((_, s, _)) = trials.first() {
                lines.push(Line {
                    label: "desired F_d".into(),
                    xs: s.col("t"),
                    ys: s.col(&format!("f_d_{d}")),
                    reference: true,
                });
            }
            for (c, s, _) in trials {
                let f = moving_average(&s.col(&format!("f_ext_{d}")), force_window);
                lines.push(Line { label: c.clone(), xs: s.col("t"), ys: f, reference: false });
            }
            panels.push(Panel {
                title: format!("sensed force {d}"),
                labels: ("t [s]".into(), unit.into()),
                lines,
                equal: false,
            });
        }
        save(
            &Figure {
                title: format!("{experiment}: contact force"),
                cols: dofs.len().min(4),
                panels,
            },
            &dir.join("force"),
        )?;
        written.push("force".into());
    }
    if which.is_some_and(|w| w.iter().any(|x| x == "glyph")) {
        let demo = &trials[0].2;
        // The two axes along which the demonstration moves most: the board plane.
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
        let mut panels = Vec::new();
        for (c, s, demo) in trials {
            // Pen-down samples only, so strokes are not joined by the pen-up moves.
            let down = |s: &Series, xs: &str| -> Vec<f64> {
                let fd: Vec<f64> = s.col("pen_down");
                s.col(xs)
                    .iter()
                    .zip(fd.iter().chain(std::iter::repeat(&1.0)))
                    .map(|(x, p)| if *p > 0.5 { *x } else { f64::NAN })
                    .collect()
            };
            panels.push(Panel {
                title: c.clone(),
                labels: (format!("{au} [m]"), format!("{av} [m]")),
                lines: vec![
                    Line {
                        label: "demonstration".into(),
                        xs: down(demo, &format!("tool_{au}")),
                        ys: down(demo, &format!("tool_{av}")),
                        reference: true,
                    },
                    Line {
                        label: "reproduction".into(),
                        xs: down(s, &format!("tool_{au}")),
                        ys: down(s, &format!("tool_{av}")),
                        reference: false,
                    },
                ],
                equal: true,
            });
        }
        save(
            &Figure {
                title: format!(
                    "{experiment}: written glyphs, demonstration (black) and reproduction (blue)"
                ),
                cols: panels.len().clamp(1, 3),
                panels,
            },
            &dir.join("glyph"),
        )?;
        written.push("glyph".into());
    }
    if which.is_some_and(|w| w.iter().any(|x| x == "profiles")) {
        // Fig. 9: per condition, the tool position against the reference the controller
        // followed (the DMP rollout plus the eq 18 offset), then the stiffness and feedforward
        // profiles, one line per DOF.
        let task = dofs.iter().all(|d| ["x", "y", "z"].contains(&d.as_str()));
        let units = if task { ["m", "N/m", "N"] } else { ["rad", "N m/rad", "N m"] };
        let mut panels = Vec::new();
        for (c, s, _) in trials {
            let t = s.col("t");
            let mut lines: Vec<Line> = dofs
                .iter()
                .enumerate()
                .map(|(k, d)| Line {
                    label: if k == 0 { "reference x_r".into() } else { String::new() },
                    xs: t.clone(),
                    ys: s.col(&format!("x_r_{d}")),
                    reference: true,
                })
                .collect();
            lines.extend(dofs.iter().map(|d| Line {
                label: d.clone(),
                xs: t.clone(),
                ys: s.col(&format!("x_{d}")),
                reference: false,
            }));
            panels.push(Panel {
                title: format!("{c}: position"),
                labels: ("t [s]".into(), units[0].into()),
                lines,
                equal: false,
            });
            for (prefix, what, unit) in
                [("k_s", "stiffness K_S", units[1]), ("f", "feedforward F", units[2])]
            {
                let lines = dofs
                    .iter()
                    .map(|d| Line {
                        label: d.clone(),
                        xs: t.clone(),
                        ys: s.col(&format!("{prefix}_{d}")),
                        reference: false,
                    })
                    .collect();
                panels.push(Panel {
                    title: format!("{c}: {what}"),
                    labels: ("t [s]".into(), unit.into()),
                    lines,
                    equal: false,
                });
            }
        }
        save(
            &Figure {
                title: format!("{experiment}: position, stiffness and feedforward per condition"),
                cols: 3,
                panels,
            },
            &dir.join("profiles"),
        )?;
        written.push("profiles".into());
    }
    Ok(written)
}

/// The learning figure of one trial with several reproductions (`iterations > 1`; issue 12
/// item 4): per DOF, the stiffness `K_S` and the feedforward `F` each reproduction applied, and
/// the tool's error against the demonstration, against time on the skill's clock (the phase is
/// a function of it), one line per reproduction (at most eight, evenly spaced, with the first
/// and the last). Drawn from `trials/<stem>.iterations.csv`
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
    let task = dofs.iter().all(|d| ["x", "y", "z"].contains(&d.as_str()));
    let units = if task { ["N/m", "N"] } else { ["N m/rad", "N m"] };
    let errors: Vec<String> = ["x", "y", "z"].iter().map(|a| format!("e_{a}")).collect();
    let mut panels = Vec::new();
    let rows: [(Vec<String>, &str, &str); 3] = [
        (dofs.iter().map(|d| format!("k_s_{d}")).collect(), "stiffness K_S", units[0]),
        (dofs.iter().map(|d| format!("f_{d}")).collect(), "feedforward F", units[1]),
        (errors, "tool error", "m"),
    ];
    for (cols, what, unit) in &rows {
        for col in cols {
            let c = it.index(col).ok_or_else(|| anyhow!("no `{col}` column"))?;
            let lines = shown
                .iter()
                .map(|&i| {
                    let pick: Vec<&Vec<f64>> =
                        it.rows.iter().filter(|r| r[k] as usize == i).collect();
                    Line {
                        label: format!("trial {i}"),
                        xs: pick.iter().map(|r| r[1]).collect(),
                        ys: pick.iter().map(|r| r[c]).collect(),
                        reference: false,
                    }
                })
                .collect();
            let axis = col.rsplit('_').next().unwrap_or(col);
            panels.push(Panel {
                title: format!("{what} {axis}"),
                labels: ("t [s]".into(), (*unit).into()),
                lines,
                equal: false,
            });
        }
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
        cols: dofs.len().max(3),
        panels,
    };
    save(&fig, &dir.join(&name))?;
    Ok(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_are_written_as_png_and_svg() {
        let tmp = tempfile::tempdir().unwrap();
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let fig = Figure {
            title: "test".into(),
            cols: 1,
            panels: vec![Panel {
                title: "sin".into(),
                labels: ("t".into(), "y".into()),
                lines: vec![Line {
                    label: "a".into(),
                    ys: t.iter().map(|x| x.sin()).collect(),
                    xs: t,
                    reference: false,
                }],
                equal: false,
            }],
        };
        save(&fig, &tmp.path().join("f")).unwrap();
        let png = std::fs::read(tmp.path().join("f.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(tmp.path().join("f.svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("sin"));
    }
}
