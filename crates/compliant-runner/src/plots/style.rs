//! Figure styles: physical size, font sizes and line widths, chosen per target medium.
//!
//! # Design
//! A figure is laid out in millimetres and points, not pixels, so that it can be placed in a
//! paper at 100 % scale: [`FigureStyle::Column`] is one column of a two-column paper (IEEE
//! `\columnwidth` is 88.9 mm, ACM/Elsevier ~85-90 mm), [`FigureStyle::Page`] the full text width
//! (~180 mm). Fonts are at least 7 pt at that printed size (the usual journal minimum); lines
//! are given in points. The drawing resolution is 300 dpi for the print presets (the PNG is
//! tagged with it, so LaTeX places it at its physical size) and 96 dpi for
//! [`FigureStyle::Screen`]. Colours are the Okabe-Ito palette (safe for the common colour
//! vision deficiencies) and every line also has its own dash pattern, so conditions stay
//! distinguishable in a grey-scale print.

use plotters::style::RGBColor;
use serde::{Deserialize, Serialize};

/// Millimetres per point (1 pt = 1/72 in).
pub const MM_PER_PT: f64 = 25.4 / 72.0;

/// Which medium figures are drawn for (`[outputs] figure_style`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FigureStyle {
    /// One column of a two-column paper: 88 mm wide, 8 pt text, 7 pt tick labels, 300 dpi.
    #[default]
    Column,
    /// The full text width of a paper: 180 mm wide, 9 pt text, 8 pt tick labels, 300 dpi.
    Page,
    /// Screens and slides: 250 mm wide at 96 dpi (~945 px), 10 pt text, with a figure title.
    Screen,
}

/// The numbers of a [`FigureStyle`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StyleSpec {
    /// Figure width \[mm\].
    pub width_mm: f64,
    /// Height of one axes box \[mm\] (shrunk down to `min_axes_mm` for figures with many rows).
    pub axes_mm: f64,
    /// Smallest height of one axes box \[mm\].
    pub min_axes_mm: f64,
    /// Largest figure height \[mm\] the rows are shrunk to fit (below `min_axes_mm` they are not).
    pub max_height_mm: f64,
    /// Axis labels, panel titles and legend \[pt\].
    pub font_pt: f64,
    /// Tick labels \[pt\].
    pub tick_pt: f64,
    /// Data lines \[pt\].
    pub line_pt: f64,
    /// Reference lines (demonstration, desired force) \[pt\].
    pub reference_pt: f64,
    /// Axes frame and ticks \[pt\].
    pub frame_pt: f64,
    /// Drawing resolution \[dots per inch\].
    pub dpi: f64,
    /// Draw the figure title above the axes (print figures leave it to the caption).
    pub title: bool,
}

impl FigureStyle {
    /// Every preset, for documentation and tests.
    pub const ALL: [FigureStyle; 3] = [FigureStyle::Column, FigureStyle::Page, FigureStyle::Screen];

    /// The preset's numbers.
    pub fn spec(self) -> StyleSpec {
        match self {
            FigureStyle::Column => StyleSpec {
                width_mm: 88.0,
                axes_mm: 26.0,
                min_axes_mm: 17.0,
                max_height_mm: 200.0,
                font_pt: 8.0,
                tick_pt: 7.0,
                line_pt: 0.9,
                reference_pt: 1.4,
                frame_pt: 0.5,
                dpi: 300.0,
                title: false,
            },
            FigureStyle::Page => StyleSpec {
                width_mm: 180.0,
                axes_mm: 30.0,
                min_axes_mm: 17.0,
                max_height_mm: 230.0,
                font_pt: 9.0,
                tick_pt: 8.0,
                line_pt: 1.0,
                reference_pt: 1.5,
                frame_pt: 0.5,
                dpi: 300.0,
                title: false,
            },
            FigureStyle::Screen => StyleSpec {
                width_mm: 250.0,
                axes_mm: 45.0,
                min_axes_mm: 25.0,
                max_height_mm: 400.0,
                font_pt: 10.0,
                tick_pt: 9.0,
                line_pt: 1.0,
                reference_pt: 1.8,
                frame_pt: 0.75,
                dpi: 96.0,
                title: true,
            },
        }
    }

    /// The name used in the config.
    pub fn name(self) -> &'static str {
        match self {
            FigureStyle::Column => "column",
            FigureStyle::Page => "page",
            FigureStyle::Screen => "screen",
        }
    }

    /// True for the default (not written to `summary.json`, so older summaries read the same).
    pub fn is_default(&self) -> bool {
        *self == FigureStyle::default()
    }
}

impl StyleSpec {
    /// Pixels per millimetre.
    pub fn px_per_mm(&self) -> f64 {
        self.dpi / 25.4
    }

    /// A length in millimetres as pixels.
    pub fn mm(&self, mm: f64) -> i32 {
        (mm * self.px_per_mm()).round() as i32
    }

    /// A font size for plotters: plotters' size is 1.24 em (its SVG backend writes
    /// `font-size = size / 1.24`), so a font of `pt` points has size `1.24 pt`.
    pub fn font(&self, pt: f64) -> f64 {
        1.24 * pt * MM_PER_PT * self.px_per_mm()
    }

    /// A line width in points as whole pixels (at least one).
    pub fn stroke(&self, pt: f64) -> u32 {
        ((pt * MM_PER_PT * self.px_per_mm()).round() as u32).max(1)
    }
}

/// Axes frames, axis lines and ticks: 85 % black, so that they are told from the (black)
/// reference lines in the SVG.
pub const FRAME: RGBColor = RGBColor(38, 38, 38);

/// Okabe & Ito (2008), "Color universal design", without black (kept for reference lines) and
/// with yellow last (it is faint on white).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(240, 228, 66),  // yellow
];

/// Dash patterns `(dash, gap)` in points; `None` is solid. The `i`-th data line gets colour
/// `i mod 7` and dash `i mod 4`, so the first 28 lines differ in colour or dash and the first
/// four in both.
pub const DASHES: [Option<(f64, f64)>; 4] =
    [None, Some((3.5, 1.5)), Some((1.0, 1.2)), Some((6.0, 1.5))];

/// How line `i` of a figure is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineStyle {
    /// Colour.
    pub color: RGBColor,
    /// Width \[pt\].
    pub width_pt: f64,
    /// Dash and gap \[pt\], `None` for solid.
    pub dash: Option<(f64, f64)>,
}

impl LineStyle {
    /// The `i`-th data line.
    pub fn data(spec: &StyleSpec, i: usize) -> Self {
        Self { color: PALETTE[i % PALETTE.len()], width_pt: spec.line_pt, dash: DASHES[i % 4] }
    }

    /// The `i`-th reference line: black, thicker; a second one dashed.
    pub fn reference(spec: &StyleSpec, i: usize) -> Self {
        Self { color: RGBColor(0, 0, 0), width_pt: spec.reference_pt, dash: DASHES[i % 4] }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn print_presets_keep_text_at_seven_points_or_more() {
        for s in FigureStyle::ALL {
            let p = s.spec();
            assert!(p.tick_pt >= 7.0 && p.font_pt >= p.tick_pt, "{s:?}");
        }
    }

    #[test]
    fn the_first_28_data_lines_differ_in_colour_or_dash() {
        let spec = FigureStyle::Column.spec();
        let styles: Vec<_> = (0..28).map(|i| LineStyle::data(&spec, i)).collect();
        for i in 0..28 {
            for j in 0..i {
                assert!(
                    styles[i].color != styles[j].color || styles[i].dash != styles[j].dash,
                    "{i} {j}"
                );
            }
        }
    }
}
