//! Writing demonstrations from public stroke data: the glyphs of the paper's writing task
//! (Sec. V-C: 十 shi, 八 ba, b, w, 2, 8) and a straight line (Sec. V-B).
//!
//! # Data (embedded, so any binary works without files)
//! - `shi`, `ba`: stroke medians of Make Me a Hanzi / `hanzi-writer-data` 2.0.1, the
//!   per-character files verbatim (`data/hanzi/shi_U+5341.json`, `data/hanzi/ba_U+516B.json`,
//!   Arphic Public License, `data/hanzi/ARPHICPL.TXT`), read by the same reader as a user's
//!   stroke file ([`crate::glyphfile`]); 1024-unit em box, y up.
//! - `b`: Hershey *cursive* b (one stroke); `w`: Hershey *rowmans* w with its four strokes merged
//!   into one zig-zag; `2`, `8`: Hershey *rowmans* digits (one stroke each)
//!   (`data/glyphs/hershey_bw28.json`, Hershey font licence, `data/glyphs/NOTICE`: "The Hershey
//!   Fonts were originally created by Dr. A. V. Hershey while working at the U. S. National
//!   Bureau of Standards. The format of the Font data in this distribution was originally created
//!   by James Hurt, Cognition, Inc."). The font's y axis points down; it is flipped.
//!
//! These are font pen paths, not recorded human demonstrations; they stand in for the paper's
//! kinesthetic demonstrations, which are not published.
//!
//! # Board coordinates (the DOFs of a writing demonstration)
//! - `u` (m): along the board, to the writer's right;
//! - `v` (m): along the board, up;
//! - `n` (m): along the board normal, away from the board; `n = 0` is pen on the board.
//!
//! The glyph is scaled uniformly so that the larger side of its bounding box is
//! [`GlyphOptions::size_m`] (default 0.10 m) and translated so that the box's lower-left corner
//! is at `u = v = 0`. The writing scene maps `(u, v, n)` onto its board frame.
//!
//! # Pen-up transitions
//! Between two strokes the pen lifts along `+n`, travels parallel to the board and lowers: the
//! polyline `end -> end + lift n -> start' + lift n -> start'` (`lift` =
//! [`GlyphOptions::lift_m`], default 1 cm), smoothed into an arc by Chaikin corner cutting and
//! timed as one minimum-jerk segment (the pen is at rest when it leaves and touches the board).
//! See [`crate::path`] for the speed profile.
//!
//! # Force
//! With [`GlyphOptions::pen_force`] set (default 5 N), the demonstration records the board's
//! reaction on the pen along `+n`: `pen_force` while touching, fading to 0 by smoothstep over the
//! first 20 % of the lift, 0 in the air. A synthetic stand-in for a measured force.

use std::sync::OnceLock;

use compliant_core::{DataError, Demonstration};
use serde::Deserialize;

use crate::path::{Point, TimingOptions, demonstration_from_segments, split_at_corners};

const SHI_JSON: &str = include_str!("../data/hanzi/shi_U+5341.json");
const BA_JSON: &str = include_str!("../data/hanzi/ba_U+516B.json");
const HERSHEY_JSON: &str = include_str!("../data/glyphs/hershey_bw28.json");

/// The glyph names of the paper's writing task, in its order.
pub const GLYPHS: [&str; 6] = ["shi", "ba", "b", "w", "2", "8"];

/// How a glyph (or a line) becomes a demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct GlyphOptions {
    /// Larger side of the glyph's bounding box (m). Default 0.10 (the 10 cm).
    pub size_m: f64,
    /// Pen lift between strokes (m). Default 0.01.
    pub lift_m: f64,
    /// Pen contact force (N) recorded along `+n` while writing; `None` records no force.
    /// Default `Some(5.0)`.
    pub pen_force: Option<f64>,
    /// Sample rate and speed profile.
    pub timing: TimingOptions,
}

impl Default for GlyphOptions {
    fn default() -> Self {
        Self { size_m: 0.10, lift_m: 0.01, pen_force: Some(5.0), timing: TimingOptions::default() }
    }
}

#[derive(Deserialize)]
struct HersheyFile {
    fonts: std::collections::HashMap<String, HersheyFont>,
}
#[derive(Deserialize)]
struct HersheyFont {
    glyphs: std::collections::HashMap<String, HersheyGlyph>,
}
#[derive(Deserialize)]
struct HersheyGlyph {
    pen_path_merged: Vec<Vec<[f64; 2]>>,
}

fn hershey() -> &'static HersheyFile {
    static FILE: OnceLock<HersheyFile> = OnceLock::new();
    // The embedded file is part of the crate and checked by the tests: failing here is a
    // packaging bug, not bad input.
    FILE.get_or_init(|| {
        serde_json::from_str(HERSHEY_JSON).expect("embedded hershey_bw28.json parses")
    })
}

fn glyph_error(name: &str, reason: String) -> DataError {
    DataError::Invalid { path: format!("glyph:{name}").into(), reason }
}

/// The raw strokes of a glyph in its source units with y up (hanzi: em box units; Hershey:
/// font units).
fn raw_strokes(name: &str) -> Result<Vec<Vec<[f64; 2]>>, DataError> {
    match name {
        "shi" | "ba" => {
            let (file, text) = if name == "shi" {
                ("data/hanzi/shi_U+5341.json", SHI_JSON)
            } else {
                ("data/hanzi/ba_U+516B.json", BA_JSON)
            };
            crate::glyphfile::parse_strokes(std::path::Path::new(file), text, None)
        }
        "b" | "w" | "2" | "8" => {
            let font = if name == "b" { "cursive" } else { "rowmans" };
            let g =
                hershey().fonts.get(font).and_then(|f| f.glyphs.get(name)).ok_or_else(|| {
                    glyph_error(name, format!("missing from the embedded {font} font"))
                })?;
            Ok(g.pen_path_merged
                .iter()
                .map(|s| s.iter().map(|p| [p[0], -p[1]]).collect())
                .collect())
        }
        _ => {
            Err(glyph_error(name, format!("unknown glyph; known glyphs are {}", GLYPHS.join(", "))))
        }
    }
}

/// The pen-down strokes of a glyph on the board, `(u, v)` (m), scaled and placed as described in
/// the module docs, in writing order.
///
/// # Errors
/// [`DataError::Invalid`] for an unknown name or a non-positive size.
pub fn glyph_strokes(name: &str, size_m: f64) -> Result<Vec<Vec<[f64; 2]>>, DataError> {
    place_strokes(name, &raw_strokes(name)?, size_m)
}

/// Scale `raw` strokes (any units, y up) uniformly so that the larger side of their bounding box
/// is `size_m` and move the box's lower-left corner to `u = v = 0` (module docs); `what` names
/// them in errors.
///
/// # Errors
/// [`DataError::Invalid`] for a non-positive size or strokes without extent.
pub fn place_strokes(
    what: &str,
    raw: &[Vec<[f64; 2]>],
    size_m: f64,
) -> Result<Vec<Vec<[f64; 2]>>, DataError> {
    if !(size_m.is_finite() && size_m > 0.0) {
        return Err(glyph_error(
            what,
            format!("size must be a positive length in metres, got {size_m}"),
        ));
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in raw.iter().flatten() {
        for i in 0..2 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    let side = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    if !(side.is_finite() && side > 0.0) {
        return Err(glyph_error(what, "the strokes have no extent (a single point)".into()));
    }
    let scale = size_m / side;
    Ok(raw
        .iter()
        .map(|s| s.iter().map(|p| [(p[0] - lo[0]) * scale, (p[1] - lo[1]) * scale]).collect())
        .collect())
}

/// Contact force along `+n` for a pen at height `n` (see the module docs).
fn pen_force_at(force: f64, lift: f64, n: f64) -> f64 {
    let r = (n / (0.2 * lift)).clamp(0.0, 1.0);
    force * (1.0 - r * r * (3.0 - 2.0 * r))
}

/// The motion segments of a set of board strokes with pen-up transitions.
fn stroke_segments(strokes: &[Vec<[f64; 2]>], opt: &GlyphOptions) -> Vec<Vec<Point>> {
    let sharp = opt.timing.sharp_corner_deg.to_radians();
    let mut segments = Vec::new();
    let mut last: Option<Point> = None;
    for s in strokes {
        let pts: Vec<Point> = s.iter().map(|p| [p[0], p[1], 0.0]).collect();
        if let Some(e) = last {
            let a = pts[0];
            segments.push(vec![e, [e[0], e[1], opt.lift_m], [a[0], a[1], opt.lift_m], a]);
        }
        segments.extend(split_at_corners(&pts, sharp));
        last = pts.last().copied();
    }
    segments
}

fn check_options(what: &str, opt: &GlyphOptions) -> Result<(), DataError> {
    let t = &opt.timing;
    let checks = [
        ("size_m", opt.size_m),
        ("lift_m", opt.lift_m),
        ("rate_hz", t.rate_hz),
        ("speed", t.speed),
        ("min_segment_s", t.min_segment_s),
        ("curvature_radius", t.curvature_radius),
        ("sharp_corner_deg", t.sharp_corner_deg),
    ];
    for (name, v) in checks {
        if !(v.is_finite() && v > 0.0) {
            return Err(glyph_error(
                what,
                format!("`{name}` must be a finite positive number, got {v}"),
            ));
        }
    }
    if let Some(f) = opt.pen_force
        && !f.is_finite()
    {
        return Err(glyph_error(what, format!("`pen_force` must be finite, got {f}")));
    }
    Ok(())
}

/// A writing demonstration of glyph `name` (one of [`GLYPHS`]): DOFs `u, v, n` (m), sampled at
/// `opt.timing.rate_hz`, with pen-up transitions and the recorded pen force (module docs).
///
/// # Errors
/// [`DataError::Invalid`] for an unknown glyph or invalid options.
pub fn glyph_demo(name: &str, opt: &GlyphOptions) -> Result<Demonstration, DataError> {
    check_options(name, opt)?;
    let strokes = glyph_strokes(name, opt.size_m)?;
    Ok(placed_demo(&format!("glyph:{name}"), &strokes, opt))
}

/// A writing demonstration of your own strokes (a stroke file, see [`crate::glyphfile`]): `raw`
/// in any units with y up, sized and timed exactly like [`glyph_demo`] (larger side of the box =
/// `opt.size_m`, same speed profile, pen lifts and force). `source` names the demonstration.
///
/// # Errors
/// [`DataError::Invalid`] for strokes without extent or invalid options.
pub fn strokes_demo(
    source: &str,
    raw: &[Vec<[f64; 2]>],
    opt: &GlyphOptions,
) -> Result<Demonstration, DataError> {
    check_options(source, opt)?;
    let strokes = place_strokes(source, raw, opt.size_m)?;
    Ok(placed_demo(source, &strokes, opt))
}

/// A writing demonstration of strokes already in metres on the board (a text laid out by
/// [`crate::glyphfile::text_strokes`]): not rescaled (`opt.size_m` is not used); timed like
/// [`glyph_demo`].
///
/// # Errors
/// [`DataError::Invalid`] for invalid options or no strokes.
pub fn board_demo(
    source: &str,
    strokes: &[Vec<[f64; 2]>],
    opt: &GlyphOptions,
) -> Result<Demonstration, DataError> {
    check_options(source, &GlyphOptions { size_m: 1.0, ..opt.clone() })?;
    if strokes.iter().map(Vec::len).sum::<usize>() < 2 {
        return Err(glyph_error(source, "no pen strokes".into()));
    }
    Ok(placed_demo(source, strokes, opt))
}

fn placed_demo(source: &str, strokes: &[Vec<[f64; 2]>], opt: &GlyphOptions) -> Demonstration {
    let strokes: Vec<Vec<[f64; 2]>> = strokes.iter().filter(|s| !s.is_empty()).cloned().collect();
    let segments = stroke_segments(&strokes, opt);
    let (force, lift) = (opt.pen_force, opt.lift_m);
    let f = move |n: f64| pen_force_at(force.unwrap_or(0.0), lift, n);
    let force_fn: Option<&dyn Fn(f64) -> f64> = if force.is_some() { Some(&f) } else { None };
    demonstration_from_segments(source, &segments, &opt.timing, force_fn)
}

/// A straight-line demonstration (the draw-a-line task, Sec. V-B): from `u = 0` to
/// `u = length_m` at `v = n = 0`, one minimum-jerk segment, with the pen force of `opt`.
/// `opt.size_m` and `opt.lift_m` are not used.
///
/// # Errors
/// [`DataError::Invalid`] for a non-positive length or invalid options.
pub fn line_demo(length_m: f64, opt: &GlyphOptions) -> Result<Demonstration, DataError> {
    check_options("line", opt)?;
    if !(length_m.is_finite() && length_m > 0.0) {
        return Err(glyph_error("line", format!("length must be positive, got {length_m}")));
    }
    let segments = vec![vec![[0.0, 0.0, 0.0], [length_m, 0.0, 0.0]]];
    let force = opt.pen_force;
    let f = move |_n: f64| force.unwrap_or(0.0);
    let force_fn: Option<&dyn Fn(f64) -> f64> = if force.is_some() { Some(&f) } else { None };
    Ok(demonstration_from_segments("line", &segments, &opt.timing, force_fn))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_glyph_loads_with_its_stroke_count() {
        let expect = [("shi", 2), ("ba", 2), ("b", 1), ("w", 1), ("2", 1), ("8", 1)];
        for (name, n) in expect {
            let s = glyph_strokes(name, 0.1).unwrap();
            assert_eq!(s.len(), n, "{name}");
            let max = s.iter().flatten().fold(0.0f64, |m, p| m.max(p[0]).max(p[1]));
            assert!((max - 0.1).abs() < 1e-12, "{name}: larger side {max}");
        }
        assert!(matches!(glyph_strokes("q", 0.1), Err(DataError::Invalid { .. })));
    }

    #[test]
    fn hershey_y_is_flipped_so_b_ascender_is_up() {
        // Cursive b: the ascender top (font y = -12) must be at the top of the box (v = 0.1).
        let s = glyph_strokes("b", 0.1).unwrap();
        let top = s[0].iter().cloned().fold([0.0, 0.0], |a, p| if p[1] > a[1] { p } else { a });
        assert!((top[1] - 0.1).abs() < 1e-12);
        // Start of the stroke (font y = +4) is below the top.
        assert!(s[0][0][1] < 0.06);
    }

    #[test]
    fn pen_up_transition_lifts_and_force_vanishes_in_air() {
        let d = glyph_demo("shi", &GlyphOptions::default()).unwrap();
        d.validate().unwrap();
        let n = d.position.column(2);
        let f = d.force.as_ref().unwrap().column(2);
        let n_max = n.max();
        assert!((n_max - 0.01).abs() < 2e-3, "lift reaches about 1 cm: {n_max}");
        for k in 0..d.len() {
            if n[k] > 0.002 {
                assert_eq!(f[k], 0.0);
            }
            if n[k] == 0.0 {
                assert_eq!(f[k], 5.0);
            }
        }
        assert_eq!(n[0], 0.0);
        assert_eq!(n[d.len() - 1], 0.0);
    }
}
