//! Figures like the paper's Fig. 2, 5, 7, 8 and 9, drawn with plotters as PNG and SVG.
//!
//! # Design
//! A [`Figure`] is a grid of axes ([`Panel`]) and a list of legend entries ([`Entry`]); every
//! [`Line`] names its entry, so one condition has the same colour and dash in every axes. The
//! [`style`] (`[outputs] figure_style`) fixes the physical size, fonts and line widths;
//! [`layout`] places the axes and a legend band below them from measured text; this module
//! draws. Standard figures of a run are built in [`figures`] from [`crate::outputs::Series`]
//! (the per-tick CSVs), so a merged sweep and an unsharded run draw the same figures. Text uses
//! the DejaVu Sans font shipped in `assets/` (its license is beside it), so no system font is
//! needed.

pub mod figures;
pub mod layout;
pub mod style;

use std::path::Path;

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

pub use figures::{learning_figure, standard_figures};
use layout::{Layout, font, tick_labels};
pub use style::FigureStyle;
use style::{LineStyle, StyleSpec};

/// One legend entry.
#[derive(Debug, Clone)]
pub struct Entry {
    /// The text (a condition's name and description).
    pub label: String,
    /// Reference lines (demonstration, desired force) are drawn thick and black.
    pub reference: bool,
}

/// One line of an axes.
#[derive(Debug, Clone)]
pub struct Line {
    /// Index into [`Figure::entries`]: its colour, dash and legend text.
    pub entry: usize,
    /// Abscissae; non-finite values split the line (pen-up gaps).
    pub xs: Vec<f64>,
    /// Ordinates.
    pub ys: Vec<f64>,
}

/// One axes box.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Title above the axes (`""`: none).
    pub title: String,
    /// x label, with its unit.
    pub x_label: String,
    /// y label, with its unit.
    pub y_label: String,
    /// Lines.
    pub lines: Vec<Line>,
    /// Equal axis scales in a square box (written glyphs).
    pub equal: bool,
}

/// A figure: axes on a grid and one legend for all of them.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title (drawn only by styles that draw titles; always the SVG's `<title>`).
    pub title: String,
    /// Columns of the grid.
    pub cols: usize,
    /// Axes, row-major; `None` leaves a cell empty.
    pub panels: Vec<Option<Panel>>,
    /// Legend entries, in legend order.
    pub entries: Vec<Entry>,
    /// The axes of a grid column share their x axis (time): only the lowest has x labels.
    pub shared_x: bool,
}

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Register the shipped font once.
fn init_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Draw `fig` in `style` to `<stem>.png` and `<stem>.svg` (atomically).
///
/// # Errors
/// Drawing or I/O errors.
pub fn save(fig: &Figure, style: FigureStyle, stem: &Path) -> anyhow::Result<()> {
    init_font();
    let spec = style.spec();
    let lay = layout::layout(fig, &spec);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, lay.size).into_drawing_area();
        draw(fig, &spec, &lay, &root).map_err(|e| anyhow!("drawing {}: {e}", stem.display()))?;
        root.present().map_err(|e| anyhow!("drawing {}: {e}", stem.display()))?;
    }
    let svg = layout::finish_svg(&svg, &spec, &lay, &fig.title);
    let svg_path = stem.with_extension("svg");
    compliant_data::write_atomic(&svg_path, svg.as_bytes())
        .with_context(|| format!("cannot write {}", svg_path.display()))?;
    // The bitmap backend encodes from the file extension: it draws into a temporary `.png`
    // beside the target, which then replaces it (atomic like every other output).
    let png = stem.with_extension("png");
    compliant_data::write_atomic_path(&png, ".png", |tmp| {
        {
            let root = BitMapBackend::new(tmp, lay.size).into_drawing_area();
            draw(fig, &spec, &lay, &root)
                .and_then(|()| root.present().map_err(|e| e.to_string()))
                .map_err(std::io::Error::other)?;
        }
        let bytes = std::fs::read(tmp)?;
        std::fs::write(tmp, layout::tag_png_dpi(&bytes, spec.dpi))
    })
    .map_err(|e| anyhow!("drawing {}: {e}", png.display()))
}

fn draw<DB: DrawingBackend>(
    fig: &Figure,
    spec: &StyleSpec,
    lay: &Layout,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let s = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(s)?;
    let styles = line_styles(fig, spec);
    if let Some(y) = lay.title_y {
        let t = TextStyle::from(font(spec, spec.font_pt)).color(&BLACK);
        root.draw(&Text::new(fig.title.clone(), (spec.mm(1.5), y), t)).map_err(s)?;
    }
    for (p, cell) in fig.panels.iter().zip(&lay.cells) {
        if let (Some(p), Some(cell)) = (p, cell) {
            axes(p, cell, spec, &styles, root).map_err(s)?;
        }
    }
    let text = TextStyle::from(font(spec, spec.font_pt))
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for it in &lay.items {
        let st = &styles[it.entry];
        stroke(root, vec![(it.x, it.y), (it.x + lay.sample, it.y)], st, spec).map_err(s)?;
        let x = it.x + lay.sample + spec.mm(1.2);
        root.draw(&Text::new(it.text.clone(), (x, it.y), text.clone())).map_err(s)?;
    }
    Ok(())
}

/// The style of each entry: references black (dashed from the second on), the others through
/// the palette and dash patterns in legend order.
fn line_styles(fig: &Figure, spec: &StyleSpec) -> Vec<LineStyle> {
    let (mut r, mut d) = (0, 0);
    fig.entries
        .iter()
        .map(|e| {
            if e.reference {
                r += 1;
                LineStyle::reference(spec, r - 1)
            } else {
                d += 1;
                LineStyle::data(spec, d - 1)
            }
        })
        .collect()
}

/// Draw a polyline, dashed or solid.
fn stroke<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    pts: Vec<CT::From>,
    st: &LineStyle,
    spec: &StyleSpec,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    CT::From: Clone,
{
    let shape = ShapeStyle {
        color: st.color.to_rgba(),
        filled: false,
        stroke_width: spec.stroke(st.width_pt),
    };
    match st.dash {
        None => area.draw(&PathElement::new(pts, shape)),
        Some((on, off)) => {
            let px = |pt: f64| spec.mm(pt * style::MM_PER_PT).max(1);
            area.draw(&DashedPathElement::new(pts, px(on), px(off), shape))
        }
    }
}

fn axes<DB: DrawingBackend>(
    p: &Panel,
    cell: &layout::Cell,
    spec: &StyleSpec,
    styles: &[LineStyle],
    root: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let r = cell.plot;
    let area =
        root.clone().shrink((r.x - cell.y_area, r.y), (r.w + cell.y_area, r.h + cell.x_area));
    let (x0, x1) = cell.x_range;
    let (y0, y1) = cell.y_range;
    let mut chart = ChartBuilder::on(&area)
        .x_label_area_size(cell.x_area)
        .y_label_area_size(cell.y_area)
        .build_cartesian_2d(
            Ticked { range: x0..x1, ticks: cell.x_ticks.clone() },
            Ticked { range: y0..y1, ticks: cell.y_ticks.clone() },
        )?;
    let frame = ShapeStyle {
        color: style::FRAME.to_rgba(),
        filled: false,
        stroke_width: spec.stroke(spec.frame_pt),
    };
    let show_x = cell.show_x;
    let (xl, yl) = (tick_labels(&cell.x_ticks), tick_labels(&cell.y_ticks));
    let nearest = |ticks: &[f64], labels: &[String], v: f64| -> String {
        let i =
            (0..ticks.len()).min_by(|a, b| (ticks[*a] - v).abs().total_cmp(&(ticks[*b] - v).abs()));
        i.map(|i| labels[i].clone()).unwrap_or_default()
    };
    let x_fmt = |v: &f64| if show_x { nearest(&cell.x_ticks, &xl, *v) } else { String::new() };
    let y_fmt = |v: &f64| nearest(&cell.y_ticks, &yl, *v);
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh()
        .axis_style(frame)
        .set_all_tick_mark_size(spec.mm(1.0))
        .label_style(font(spec, spec.tick_pt))
        .axis_desc_style(font(spec, spec.font_pt))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .y_desc(p.y_label.as_str());
    if show_x {
        mesh.x_desc(p.x_label.as_str());
    }
    mesh.draw()?;
    let plot = chart.plotting_area();
    plot.draw(&Rectangle::new([(x0, y0), (x1, y1)], frame))?;
    let max_pts = (2 * r.w.max(1)) as usize;
    for l in &p.lines {
        let st = &styles[l.entry];
        let runs = runs(&l.xs, &l.ys);
        let total: usize = runs.iter().map(|r| r.0.len()).sum::<usize>().max(1);
        for (xs, ys) in &runs {
            let pts = decimate(xs, ys, (max_pts * xs.len()).div_ceil(total).max(2));
            stroke(plot, pts, st, spec)?;
        }
    }
    if !p.title.is_empty() {
        let t = TextStyle::from(font(spec, spec.font_pt))
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Bottom));
        // A title may use the row up to the figure's right margin, no further.
        let room = root.dim_in_pixel().0 as i32 - r.x - spec.mm(1.5);
        let title = layout::truncate(spec, spec.font_pt, &p.title, room);
        root.draw(&Text::new(title, (r.x, r.y - spec.mm(0.8)), t))?;
    }
    Ok(())
}

/// A linear `f64` axis with the layout's ticks (plotters' own `with_key_points` has no label
/// formatter for `f64` ranges).
struct Ticked {
    range: std::ops::Range<f64>,
    ticks: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        plotters::coord::types::RangedCoordf64::from(self.range.clone()).map(value, limit)
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() { Vec::new() } else { self.ticks.clone() }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.range.clone()
    }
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

#[cfg(test)]
mod tests;
