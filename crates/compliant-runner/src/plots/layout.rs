//! Where everything of a figure goes, in pixels of the figure's [`StyleSpec`]: the axes grid,
//! the space for tick labels and axis labels, the legend below the axes, and the figure
//! height. Also the tick positions and labels, the text measurement and the files' physical
//! size (SVG `width`/`height` in mm, PNG `pHYs`).
//!
//! # Design
//! The layout is computed before anything is drawn, from measured text, so that the legend
//! never overlaps data: it gets its own band below the last row of axes, as wide as the figure,
//! with as many columns as its entries fit untruncated (one column, with entries truncated to
//! the width, when even that does not fit). Stacked axes of one grid column share the time
//! axis: only the lowest one carries x tick labels and the x label.

use plotters::style::{FontDesc, FontFamily, FontStyle};

use super::style::{MM_PER_PT, StyleSpec};
use super::{Figure, Panel};

/// A rectangle in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left.
    pub x: i32,
    /// Top.
    pub y: i32,
    /// Width.
    pub w: i32,
    /// Height.
    pub h: i32,
}

impl Rect {
    /// True when the two rectangles share interior points.
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }
}

/// One axes box of the grid.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The plotting area (inside the frame).
    pub plot: Rect,
    /// Width of the y tick-label and y-label band left of `plot`.
    pub y_area: i32,
    /// Height of the x tick-label and x-label band below `plot`.
    pub x_area: i32,
    /// Draw x tick labels and the x label (the lowest axes of a shared column, or every axes).
    pub show_x: bool,
    /// Data ranges.
    pub x_range: (f64, f64),
    /// Data ranges.
    pub y_range: (f64, f64),
    /// Tick positions.
    pub x_ticks: Vec<f64>,
    /// Tick positions.
    pub y_ticks: Vec<f64>,
}

/// One legend entry: the line sample starts at `(x, y)` (`y` is its centre line), the text
/// follows it.
#[derive(Debug, Clone)]
pub struct Item {
    /// Index into [`Figure::entries`].
    pub entry: usize,
    /// Left of the sample.
    pub x: i32,
    /// Centre line.
    pub y: i32,
    /// The (possibly truncated) text.
    pub text: String,
}

/// The whole figure.
#[derive(Debug, Clone)]
pub struct Layout {
    /// Size in pixels.
    pub size: (u32, u32),
    /// Cells, row-major like [`Figure::panels`] (`None` for an empty cell).
    pub cells: Vec<Option<Cell>>,
    /// The band the legend is drawn in (empty without entries).
    pub legend: Rect,
    /// Legend entries.
    pub items: Vec<Item>,
    /// Length of the legend's line samples.
    pub sample: i32,
    /// Top of the figure title, when drawn.
    pub title_y: Option<i32>,
}

/// A font of `pt` points of the figure's style.
pub fn font(spec: &StyleSpec, pt: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::SansSerif, spec.font(pt), FontStyle::Normal)
}

/// Width of `text` in pixels at `pt` points (an estimate from the glyph advances when the font
/// cannot measure it).
pub fn text_width(spec: &StyleSpec, pt: f64, text: &str) -> i32 {
    match font(spec, pt).box_size(text) {
        Ok((w, _)) => w as i32,
        Err(_) => (text.chars().count() as f64 * 0.6 * em(spec, pt)) as i32,
    }
}

/// One em of `pt` points in pixels.
pub fn em(spec: &StyleSpec, pt: f64) -> f64 {
    pt * MM_PER_PT * spec.px_per_mm()
}

/// `text` cut (with an ellipsis) to at most `max` pixels at `pt` points.
pub fn truncate(spec: &StyleSpec, pt: f64, text: &str, max: i32) -> String {
    if text_width(spec, pt, text) <= max {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    for n in (1..chars.len()).rev() {
        let s: String = chars[..n].iter().collect::<String>().trim_end().to_string() + "…";
        if text_width(spec, pt, &s) <= max {
            return s;
        }
    }
    "…".into()
}

/// About `n` round tick values in `[lo, hi]` (steps of 1, 2, 2.5 or 5 times a power of ten).
pub fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || span.is_infinite() {
        return vec![lo];
    }
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .map(|k| k as f64 * step)
        // Rounded to the step's decimals (3 x 0.1 is 0.30000000000000004).
        .map(|v| {
            let scale = 10f64.powi((-(step.log10().floor()) as i32 + 1).max(0));
            (v * scale).round() / scale
        })
        .map(|v| if v.abs() < step * 1e-9 { 0.0 } else { v })
        .collect()
}

/// A tick label: at most four significant digits, no trailing zeros, scientific notation
/// outside `[1e-3, 1e5)`.
pub fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.1e}");
        return s.replace(".0e", "e");
    }
    let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// The labels of an axis's ticks, with the decimals its step needs (`100.02`, `100.04`; one
/// more for steps of 2.5), scientific outside `[1e-3, 1e5)`.
pub fn tick_labels(ticks: &[f64]) -> Vec<String> {
    if ticks.len() < 2 {
        return ticks.iter().map(|v| tick_label(*v)).collect();
    }
    let step = (ticks[1] - ticks[0]).abs();
    let max = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let e = step.log10().floor();
    let extra = usize::from(((step / 10f64.powf(e)) - (step / 10f64.powf(e)).round()).abs() > 1e-6);
    let label = |s: String| {
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s
        }
    };
    if !(1e-3..1e5).contains(&max) {
        let d = ((max.log10().floor() - e) as usize + extra).min(4);
        return ticks
            .iter()
            .map(|v| if *v == 0.0 { "0".into() } else { format!("{v:.d$e}") })
            .collect();
    }
    let d = ((-e).max(0.0) as usize + extra).min(8);
    ticks.iter().map(|v| label(format!("{v:.d$}"))).collect()
}

/// Ticks for an axis of `room` pixels: the most (up to `most`) whose labels fit, each label
/// taking its extent (`extent(label)`) plus a gap.
fn fitting_ticks(
    lo: f64,
    hi: f64,
    most: usize,
    room: i32,
    extent: impl Fn(&str) -> i32,
) -> Vec<f64> {
    for n in (2..=most).rev() {
        let t = ticks(lo, hi, n);
        let need: i32 = tick_labels(&t).iter().map(|l| extent(l)).max().unwrap_or(0);
        if t.len() as i32 * need <= room {
            return t;
        }
    }
    ticks(lo, hi, 1)
}

/// `((x_min, x_max), (y_min, y_max))` of an axes.
pub type XyRange = ((f64, f64), (f64, f64));

/// Data range of a panel, padded by 5 % (equal-scale panels: a square around the data).
pub fn bounds(p: &Panel) -> XyRange {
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
    let fix = |r: (f64, f64), pad_frac: f64| {
        if !r.0.is_finite() {
            return (0.0, 1.0);
        }
        let span = r.1 - r.0;
        // A constant: 5 % of its value around it, or +-1 around zero (short tick labels).
        let pad = if span < 1e-9 {
            (r.0.abs() * 0.05).max(if r.0 == 0.0 { 1.0 } else { 1e-3 })
        } else {
            pad_frac * span
        };
        (r.0 - pad, r.1 + pad)
    };
    // Time axes (not equal-scale) are not padded: the data starts and ends at the frame.
    let (mut x, mut y) = (fix(x, if p.equal { 0.05 } else { 0.0 }), fix(y, 0.05));
    if p.equal {
        let w = (x.1 - x.0).max(y.1 - y.0);
        x = ((x.0 + x.1 - w) / 2.0, (x.0 + x.1 + w) / 2.0);
        y = ((y.0 + y.1 - w) / 2.0, (y.0 + y.1 + w) / 2.0);
    }
    (x, y)
}

/// Lay `fig` out in `spec`.
pub fn layout(fig: &Figure, spec: &StyleSpec) -> Layout {
    let cols = fig.cols.max(1);
    let rows = fig.panels.len().div_ceil(cols).max(1);
    let width = spec.mm(spec.width_mm);
    let margin = spec.mm(1.5);
    let gap = spec.mm(0.8);
    let tick_len = spec.mm(1.0);
    let (f, t) = (spec.font_pt, spec.tick_pt);
    let line_h = |pt: f64| (em(spec, pt) * 1.25).ceil() as i32;
    let title_h = if spec.title && !fig.title.is_empty() { line_h(f) + gap } else { 0 };

    // Ranges; shared time axes get the union of their column's ranges.
    let mut ranges: Vec<Option<XyRange>> =
        fig.panels.iter().map(|p| p.as_ref().map(bounds)).collect();
    if fig.shared_x {
        for c in 0..cols {
            let idx: Vec<usize> = (c..fig.panels.len()).step_by(cols).collect();
            let lo =
                idx.iter().filter_map(|&i| ranges[i].map(|r| r.0.0)).fold(f64::INFINITY, f64::min);
            let hi = idx
                .iter()
                .filter_map(|&i| ranges[i].map(|r| r.0.1))
                .fold(f64::NEG_INFINITY, f64::max);
            for &i in &idx {
                if let Some(r) = &mut ranges[i] {
                    r.0 = (lo, hi);
                }
            }
        }
    }
    let lowest: Vec<Option<usize>> = (0..cols)
        .map(|c| (c..fig.panels.len()).step_by(cols).rfind(|&i| fig.panels[i].is_some()))
        .collect();

    // Widths: per grid column, the widest y tick label and the y label's line.
    let y_ticks: Vec<Vec<f64>> = ranges
        .iter()
        .map(|r| r.map(|(_, (lo, hi))| ticks(lo, hi, 4)).unwrap_or_default())
        .collect();
    let mut y_area = vec![0; cols];
    for (i, p) in fig.panels.iter().enumerate() {
        let Some(p) = p else { continue };
        let widest =
            y_ticks[i].iter().map(|v| text_width(spec, t, &tick_label(*v))).max().unwrap_or(0);
        let label = if p.y_label.is_empty() { 0 } else { line_h(f) + gap };
        y_area[i % cols] = y_area[i % cols].max(tick_len + gap + widest + gap + label);
    }
    let hgap = spec.mm(3.0);
    let pad_right = spec.mm(2.5);
    let free =
        width - 2 * margin - pad_right - y_area.iter().sum::<i32>() - (cols as i32 - 1) * hgap;
    let pw = (free / cols as i32).max(spec.mm(10.0));

    // Heights: rows of equal-scale panels are square; others share the preset's height, shrunk
    // (to no less than the minimum, nor than the longest y label) when the figure would be
    // taller than the preset allows.
    let x_area_full = tick_len + gap + line_h(t) + gap + line_h(f);
    let x_area_none = spec.mm(2.5);
    let row_title: Vec<i32> = (0..rows)
        .map(|r| {
            let any = (0..cols)
                .filter_map(|c| fig.panels.get(r * cols + c).and_then(|p| p.as_ref()))
                .any(|p| !p.title.is_empty());
            if any {
                line_h(f) + gap
            } else if r == 0 {
                line_h(t) / 2
            } else {
                0
            }
        })
        .collect();
    let row_x_area: Vec<i32> = (0..rows)
        .map(|r| {
            let shows = (0..cols).any(|c| {
                let i = r * cols + c;
                i < fig.panels.len() && (!fig.shared_x || lowest[c] == Some(i))
            });
            if shows { x_area_full } else { x_area_none }
        })
        .collect();
    let row_equal: Vec<bool> = (0..rows)
        .map(|r| {
            (0..cols)
                .filter_map(|c| fig.panels.get(r * cols + c).and_then(|p| p.as_ref()))
                .any(|p| p.equal)
        })
        .collect();
    let longest_y = fig
        .panels
        .iter()
        .flatten()
        .map(|p| text_width(spec, f, &p.y_label) + spec.mm(2.0))
        .max()
        .unwrap_or(0);
    let legend_w = width - 2 * margin;
    let (items, legend_h, sample) = legend(fig, spec, legend_w);
    let fixed: i32 = title_h
        + row_title.iter().sum::<i32>()
        + row_x_area.iter().sum::<i32>()
        + row_equal.iter().filter(|e| **e).count() as i32 * pw
        + legend_h
        + 2 * margin;
    let free_rows = row_equal.iter().filter(|e| !**e).count() as i32;
    let mut ph = spec.mm(spec.axes_mm);
    if free_rows > 0 {
        let room = (spec.mm(spec.max_height_mm) - fixed) / free_rows;
        ph = ph.min(room).max(spec.mm(spec.min_axes_mm)).max(longest_y);
    }

    // Final y ticks: as many as fit the axes' height (square axes: their width).
    let y_ticks: Vec<Vec<f64>> = ranges
        .iter()
        .zip(&fig.panels)
        .map(|(r, p)| match (r, p) {
            (Some((_, (lo, hi))), Some(p)) => {
                let h = if p.equal { pw } else { ph };
                fitting_ticks(*lo, *hi, 5, h, |_| (f64::from(line_h(t)) * 1.6) as i32)
            }
            _ => Vec::new(),
        })
        .collect();
    let mut y_area = vec![0; cols];
    for (i, p) in fig.panels.iter().enumerate() {
        let Some(p) = p else { continue };
        let widest =
            tick_labels(&y_ticks[i]).iter().map(|l| text_width(spec, t, l)).max().unwrap_or(0);
        let label = if p.y_label.is_empty() { 0 } else { line_h(f) + gap };
        y_area[i % cols] = y_area[i % cols].max(tick_len + gap + widest + gap + label);
    }
    let free =
        width - 2 * margin - pad_right - y_area.iter().sum::<i32>() - (cols as i32 - 1) * hgap;
    let pw = (free / cols as i32).max(spec.mm(10.0));

    let mut cells = vec![None; fig.panels.len()];
    let mut y = margin + title_h;
    for r in 0..rows {
        y += row_title[r];
        let h = if row_equal[r] { pw } else { ph };
        let mut x = margin;
        for c in 0..cols {
            x += y_area[c];
            let i = r * cols + c;
            if let Some(Some(_)) = fig.panels.get(i) {
                let ((x0, x1), (y0, y1)) = ranges[i].expect("panel has a range");
                let show_x = !fig.shared_x || lowest[c] == Some(i);
                let x_ticks =
                    fitting_ticks(x0, x1, 6, pw, |l| text_width(spec, t, l) + spec.mm(2.0));
                cells[i] = Some(Cell {
                    plot: Rect { x, y, w: pw, h },
                    y_area: y_area[c],
                    x_area: if show_x { x_area_full } else { x_area_none },
                    show_x,
                    x_range: (x0, x1),
                    y_range: (y0, y1),
                    x_ticks,
                    y_ticks: y_ticks[i].clone(),
                });
            }
            x += pw + hgap;
        }
        y += h + row_x_area[r];
    }
    let legend_top = y + if items.is_empty() { 0 } else { gap };
    let legend = Rect { x: margin, y: legend_top, w: legend_w, h: legend_h };
    let items = items
        .into_iter()
        .map(|mut it| {
            it.x += legend.x;
            it.y += legend.y;
            it
        })
        .collect();
    let height = legend_top + legend_h + margin;
    Layout {
        size: (width as u32, height as u32),
        cells,
        legend,
        items,
        sample,
        title_y: (title_h > 0).then_some(margin),
    }
}

/// Legend items relative to the legend band's top left, the band's height and the sample
/// length: as many columns as fit every entry whole, else one column of truncated entries.
fn legend(fig: &Figure, spec: &StyleSpec, width: i32) -> (Vec<Item>, i32, i32) {
    let n = fig.entries.len();
    if n == 0 {
        return (Vec::new(), 0, 0);
    }
    let f = spec.font_pt;
    let sample = spec.mm(6.0);
    let pad = spec.mm(1.2);
    let col_gap = spec.mm(3.0);
    let row_h = (em(spec, f) * 1.35).ceil() as i32;
    let need: Vec<i32> =
        fig.entries.iter().map(|e| sample + pad + text_width(spec, f, &e.label)).collect();
    let mut ncol = 1;
    for k in (1..=n.min(6)).rev() {
        let col_w = (width - (k as i32 - 1) * col_gap) / k as i32;
        if need.iter().all(|w| *w <= col_w) {
            ncol = k;
            break;
        }
    }
    // Fewer columns when that takes no more rows (shorter entries spread evenly).
    let nrow = n.div_ceil(ncol);
    while ncol > 1 && n.div_ceil(ncol - 1) == nrow {
        ncol -= 1;
    }
    let col_w = (width - (ncol as i32 - 1) * col_gap) / ncol as i32;
    let items = fig
        .entries
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let (r, c) = (i / ncol, i % ncol);
            Item {
                entry: i,
                x: c as i32 * (col_w + col_gap),
                y: r as i32 * row_h + row_h / 2,
                text: truncate(spec, f, &e.label, col_w - sample - pad),
            }
        })
        .collect();
    (items, nrow as i32 * row_h, sample)
}

/// Give the SVG its physical size (the viewBox stays in pixels, so one user unit is one pixel
/// of the style's resolution), a `<title>`, and a hidden `<g id="layout">` recording the
/// plotting areas (`class="axes"`) and the legend band (`class="legend"`) for tools and tests.
pub fn finish_svg(svg: &str, spec: &StyleSpec, lay: &Layout, title: &str) -> String {
    let (w, h) = lay.size;
    // The width is the preset's (the pixel width is it rounded to whole pixels).
    let height_mm = f64::from(h) / spec.px_per_mm();
    let mut out = svg.replacen(
        &format!("width=\"{w}\" height=\"{h}\""),
        &format!("width=\"{:.2}mm\" height=\"{height_mm:.2}mm\"", spec.width_mm),
        1,
    );
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    if let Some(end) = out.find('>') {
        out.insert_str(end + 1, &format!("\n<title>{}</title>", esc(title)));
    }
    let mut g = String::from("<g id=\"layout\" visibility=\"hidden\">\n");
    let rect = |class: &str, r: &Rect| {
        format!(
            "<rect class=\"{class}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\"/>\n",
            r.x, r.y, r.w, r.h
        )
    };
    for c in lay.cells.iter().flatten() {
        g.push_str(&rect("axes", &c.plot));
    }
    if !lay.items.is_empty() {
        g.push_str(&rect("legend", &lay.legend));
    }
    g.push_str("</g>\n");
    if let Some(pos) = out.rfind("</svg>") {
        out.insert_str(pos, &g);
    }
    out
}

/// Insert a `pHYs` chunk (the resolution) after the PNG's `IHDR`, so that a document placing
/// the image at its natural size prints it at the style's physical size.
pub fn tag_png_dpi(png: &[u8], dpi: f64) -> Vec<u8> {
    const IHDR_END: usize = 8 + 4 + 4 + 13 + 4;
    if png.len() < IHDR_END || &png[12..16] != b"IHDR" {
        return png.to_vec();
    }
    let ppm = (dpi / 0.0254).round() as u32;
    let mut chunk = b"pHYs".to_vec();
    chunk.extend_from_slice(&ppm.to_be_bytes());
    chunk.extend_from_slice(&ppm.to_be_bytes());
    chunk.push(1); // unit: metre
    let mut out = png[..IHDR_END].to_vec();
    out.extend_from_slice(&9u32.to_be_bytes());
    out.extend_from_slice(&chunk);
    out.extend_from_slice(&crc32(&chunk).to_be_bytes());
    out.extend_from_slice(&png[IHDR_END..]);
    out
}

/// CRC-32 (IEEE, as PNG uses), bitwise: it runs over 13 bytes once per figure.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for b in bytes {
        c ^= u32::from(*b);
        for _ in 0..8 {
            c = if c & 1 == 1 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        assert_eq!(ticks(0.0, 1.0, 4), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(ticks(-0.13, 0.42, 4), vec![0.0, 0.2, 0.4]);
        // 3 x 0.1 is 0.30000000000000004 unrounded.
        assert_eq!(ticks(0.0, 0.35, 6), vec![0.0, 0.1, 0.2, 0.3]);
        assert_eq!(ticks(1.0, 1.0, 4), vec![1.0]);
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(1500.0), "1500");
        assert_eq!(tick_label(-0.1), "-0.1");
        assert_eq!(tick_label(2e-4), "2e-4");
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_labels(&[100.0, 100.02, 100.04]), ["100.00", "100.02", "100.04"]);
        assert_eq!(tick_labels(&[0.0, 0.25, 0.5]), ["0.00", "0.25", "0.50"]);
        assert_eq!(tick_labels(&[-1.0, 0.0, 1.0]), ["-1", "0", "1"]);
        assert_eq!(tick_labels(&[-5e-4, 0.0, 5e-4]), ["-5e-4", "0", "5e-4"]);
        assert_eq!(tick_labels(&[0.0, 1e5, 2e5]), ["0", "1e5", "2e5"]);
    }

    #[test]
    fn crc_of_iend_is_the_known_one() {
        assert_eq!(crc32(b"IEND"), 0xae42_6082);
    }
}
