//! Your own glyphs: pen strokes read from a stroke file, and short texts laid out from the
//! embedded Hershey fonts.
//!
//! # Stroke files ([`load_strokes`])
//! The format is recognised from the content:
//! - **Make Me a Hanzi** (`{` first): a per-character JSON file as `hanzi-writer-data` ships it
//!   (`{"strokes": [...], "medians": [[[x, y], ...], ...]}`), or `graphics.txt` (one such JSON
//!   object per line, each with its `"character"`; `char` picks the line). The stroke *medians*
//!   (centre lines, in stroke order) are the pen paths. Coordinates: the 1024-unit em box, y up.
//! - **Hershey** (a line starting with a 5-column glyph number and a 3-column vertex count, as in
//!   the `.jhf` fonts): a file of one glyph line, or a whole font whose lines are ASCII 32, 33, ...
//!   in order (`char` picks the line). `" R"` lifts the pen; the font's y axis points down and is
//!   flipped.
//!
//! Anything else is refused, naming the file. Errors inside a file name the 1-based line.
//!
//! The strokes returned are in the source's units with y up; [`crate::strokes::strokes_demo`]
//! scales and times them exactly like the embedded glyphs (same sizing, speed profile and pen
//! lifts).
//!
//! # Text ([`text_strokes`])
//! A short string in an embedded Hershey font (`rowmans`: Roman Simplex, `cursive`), characters
//! side by side with the font's own advance widths, `size` = the height of a capital letter or a
//! digit (21 font units), baseline at `v = 0`. Characters outside printable ASCII come from a
//! Make Me a Hanzi file (`graphics.txt` or a per-character file for a one-character text): the em
//! box is drawn `1.4 size` high and wide, its bottom `0.2 size` below the baseline.
//!
//! # Data (embedded)
//! `data/glyphs/rowmans.jhf`, `data/glyphs/cursive.jhf`: verbatim from the Debian package
//! `hershey-fonts-data` 0.1-1.1, with the Hershey notice (`data/glyphs/NOTICE`).

use std::path::Path;

use compliant_core::DataError;

/// Pen-down strokes, each a polyline of `(x, y)` points (y up).
pub type Strokes = Vec<Vec<[f64; 2]>>;

const ROWMANS_JHF: &str = include_str!("../data/glyphs/rowmans.jhf");
const CURSIVE_JHF: &str = include_str!("../data/glyphs/cursive.jhf");

/// The embedded Hershey fonts usable by [`text_strokes`].
pub const FONTS: [&str; 2] = ["rowmans", "cursive"];

fn invalid(path: &Path, reason: String) -> DataError {
    DataError::Invalid { path: path.to_path_buf(), reason }
}

/// Read the strokes of one glyph from a stroke file (module docs); `ch` picks the character in a
/// file of several (`graphics.txt`, a Hershey font).
///
/// # Errors
/// [`DataError::Io`] if the file cannot be read, [`DataError::Invalid`] naming the line for a
/// malformed file, an unknown format, a missing character or a glyph without strokes.
pub fn load_strokes(path: &Path, ch: Option<char>) -> Result<Strokes, DataError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| DataError::Io { path: path.to_path_buf(), source })?;
    parse_strokes(path, &text, ch)
}

/// [`load_strokes`] on text already read (`path` only names it in errors).
///
/// # Errors
/// As [`load_strokes`].
pub fn parse_strokes(path: &Path, text: &str, ch: Option<char>) -> Result<Strokes, DataError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    let strokes = if first.trim_start().starts_with('{') {
        hanzi(path, text, ch)?
    } else if is_hershey_line(first) {
        hershey(path, text, ch)?
    } else {
        return Err(invalid(
            path,
            "not a stroke file: expected Make Me a Hanzi JSON (`{\"medians\": ...}` or \
             graphics.txt lines) or Hershey glyph lines (`  699  1JZ`...)"
                .into(),
        ));
    };
    let points = strokes.iter().map(Vec::len).sum::<usize>();
    if strokes.is_empty() || points < 2 {
        return Err(invalid(path, "the glyph has no pen strokes".into()));
    }
    Ok(strokes)
}

/// Medians of a Make Me a Hanzi entry (per-character file or graphics.txt).
fn hanzi(path: &Path, text: &str, ch: Option<char>) -> Result<Strokes, DataError> {
    // A per-character file is one JSON object (possibly spread over lines).
    if let Ok(v) = serde_json::from_str::<serde_json::Value>(text) {
        if let Some(want) = ch
            && let Some(c) = v.get("character").and_then(|c| c.as_str())
            && !c.starts_with(want)
        {
            return Err(invalid(path, format!("the file holds `{c}`, not `{want}`")));
        }
        return medians(path, 1, &v);
    }
    // graphics.txt: one object per line.
    let Some(want) = ch else {
        return Err(invalid(
            path,
            "a file of several characters (graphics.txt): say which with `char`".into(),
        ));
    };
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v: serde_json::Value = serde_json::from_str(line)
            .map_err(|e| invalid(path, format!("line {}: not JSON: {e}", i + 1)))?;
        let c = v
            .get("character")
            .and_then(|c| c.as_str())
            .ok_or_else(|| invalid(path, format!("line {}: no string field `character`", i + 1)))?;
        if c.starts_with(want) && c.chars().count() == 1 {
            return medians(path, i + 1, &v);
        }
    }
    Err(invalid(path, format!("no character `{want}` (U+{:04X}) in the file", want as u32)))
}

fn medians(path: &Path, line: usize, v: &serde_json::Value) -> Result<Strokes, DataError> {
    let bad = |what: String| invalid(path, format!("line {line}: `medians`: {what}"));
    let m = v
        .get("medians")
        .and_then(|m| m.as_array())
        .ok_or_else(|| invalid(path, format!("line {line}: no array field `medians`")))?;
    let mut out = Vec::with_capacity(m.len());
    for (s, stroke) in m.iter().enumerate() {
        let pts = stroke.as_array().ok_or_else(|| bad(format!("stroke {s} is not a list")))?;
        let mut poly = Vec::with_capacity(pts.len());
        for (k, p) in pts.iter().enumerate() {
            let xy = p.as_array().filter(|a| a.len() == 2).and_then(|a| {
                Some([a[0].as_f64()?, a[1].as_f64()?]).filter(|q| q.iter().all(|x| x.is_finite()))
            });
            poly.push(xy.ok_or_else(|| {
                bad(format!("stroke {s}, point {k}: expected [x, y] numbers, got {p}"))
            })?);
        }
        if poly.is_empty() {
            return Err(bad(format!("stroke {s} has no points")));
        }
        out.push(poly);
    }
    Ok(out)
}

/// Whether `line` starts like a Hershey glyph line: 5 columns of glyph number, 3 of count.
fn is_hershey_line(line: &str) -> bool {
    let b = line.as_bytes();
    b.len() >= 10
        && b[..8].iter().all(|c| c.is_ascii_digit() || *c == b' ')
        && b[..5].iter().any(u8::is_ascii_digit)
        && b[5..8].iter().any(u8::is_ascii_digit)
}

/// One Hershey glyph line: `(left, right, strokes)` in font units, y up.
fn hershey_glyph(
    path: &Path,
    line_no: usize,
    line: &str,
) -> Result<(f64, f64, Strokes), DataError> {
    let bad = |what: String| invalid(path, format!("line {line_no}: {what}"));
    let b = line.trim_end_matches(['\r', '\n']).as_bytes();
    if !is_hershey_line(line) {
        return Err(bad("not a Hershey glyph line (5-column number, 3-column count)".into()));
    }
    let count: usize = std::str::from_utf8(&b[5..8])
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .ok_or_else(|| bad("bad vertex count".into()))?;
    let data = &b[8..];
    if count == 0 || data.len() != 2 * count {
        return Err(bad(format!(
            "the count says {count} vertex pairs, the line has {} characters after it (expected {})",
            data.len(),
            2 * count
        )));
    }
    let coord = |c: u8| f64::from(c) - f64::from(b'R');
    let (left, right) = (coord(data[0]), coord(data[1]));
    let mut strokes: Strokes = vec![Vec::new()];
    for pair in data[2..].chunks(2) {
        if pair == b" R" {
            strokes.push(Vec::new());
        } else if pair.iter().all(|c| (b' '..=b'~').contains(c)) {
            strokes.last_mut().expect("non-empty").push([coord(pair[0]), -coord(pair[1])]);
        } else {
            return Err(bad("a coordinate is not a printable ASCII character".into()));
        }
    }
    strokes.retain(|s| !s.is_empty());
    Ok((left, right, strokes))
}

fn hershey(path: &Path, text: &str, ch: Option<char>) -> Result<Strokes, DataError> {
    let lines: Vec<(usize, &str)> =
        text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()).collect();
    let (no, line) = match ch {
        None if lines.len() == 1 => lines[0],
        None => {
            return Err(invalid(
                path,
                format!(
                    "{} glyph lines (a font): say which character with `char` (line k is ASCII \
                     31 + k)",
                    lines.len()
                ),
            ));
        }
        Some(c) => {
            let k = (c as u32).checked_sub(32).map(|k| k as usize);
            match k.and_then(|k| lines.get(k)) {
                Some(l) if c.is_ascii() => *l,
                _ => {
                    return Err(invalid(
                        path,
                        format!(
                            "no character `{c}`: the font's {} lines are ASCII 32..{}",
                            lines.len(),
                            31 + lines.len()
                        ),
                    ));
                }
            }
        }
    };
    Ok(hershey_glyph(path, no + 1, line)?.2)
}

/// A short text laid out in an embedded Hershey font (module docs): the strokes in metres,
/// baseline at `v = 0`, the first character's left side bearing at `u = 0`. Characters outside
/// printable ASCII are read from the Make Me a Hanzi file `hanzi` (`(path, text)`).
///
/// # Errors
/// [`DataError::Invalid`] for an unknown font, an empty text, a non-positive size, or a
/// character that neither the font nor the hanzi file has.
pub fn text_strokes(
    chars: &str,
    font: &str,
    size: f64,
    hanzi: Option<(&Path, &str)>,
) -> Result<Strokes, DataError> {
    let src = Path::new("text");
    let jhf = match font {
        "rowmans" => ROWMANS_JHF,
        "cursive" => CURSIVE_JHF,
        _ => {
            return Err(invalid(
                src,
                format!("unknown font `{font}`; embedded fonts: {}", FONTS.join(", ")),
            ));
        }
    };
    if !(size.is_finite() && size > 0.0) {
        return Err(invalid(src, format!("size must be a positive length in metres, got {size}")));
    }
    if chars.trim().is_empty() {
        return Err(invalid(src, "`chars` is empty".into()));
    }
    let font_path = Path::new(font);
    let font_lines: Vec<(usize, &str)> =
        jhf.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()).collect();
    let unit = size / 21.0; // capital height: font y -12 (top) .. +9 (baseline)
    let mut out = Strokes::new();
    let mut cursor = 0.0;
    for c in chars.chars() {
        if (' '..='~').contains(&c) {
            let (no, line) = font_lines[c as usize - 32];
            let (left, right, strokes) = hershey_glyph(font_path, no + 1, line)?;
            for s in strokes {
                // Font y is up after the flip; the baseline is at font y = -9 (flipped +9).
                out.push(
                    s.iter()
                        .map(|p| [cursor + (p[0] - left) * unit, (p[1] + 9.0) * unit])
                        .collect(),
                );
            }
            cursor += (right - left) * unit;
        } else {
            let Some((hp, htext)) = hanzi else {
                return Err(invalid(
                    src,
                    format!(
                        "`{c}` is not in the `{font}` font (printable ASCII); give a Make Me a \
                         Hanzi `file` for it"
                    ),
                ));
            };
            let strokes = parse_strokes(hp, htext, Some(c))?;
            let em = 1.4 * size / 1024.0;
            for s in strokes {
                out.push(
                    s.iter()
                        .map(|p| [cursor + p[0] * em, (p[1] + 124.0) * em - 0.2 * size])
                        .collect(),
                );
            }
            cursor += 1024.0 * em;
        }
    }
    if out.iter().map(Vec::len).sum::<usize>() < 2 {
        return Err(invalid(src, format!("`{chars}` has no pen strokes")));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hershey_line_parses_bounds_pen_up_and_flips_y() {
        // Rowmans '!': a stem from (0,-12) to (0,2), pen up, a dot loop at the baseline.
        let s = parse_strokes(Path::new("x.jhf"), "  714  9MWRFRT RRYQZR[SZRY\n", None).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0], vec![[0.0, 12.0], [0.0, -2.0]]);
        assert_eq!(s[1][0], [0.0, -7.0]);
        let e =
            parse_strokes(Path::new("x.jhf"), "  714  8MWRFRT RRYQZR[SZRY\n", None).unwrap_err();
        assert!(e.to_string().contains("x.jhf: line 1: the count says 8"), "{e}");
    }

    #[test]
    fn the_embedded_fonts_have_every_printable_ascii_character() {
        for font in FONTS {
            let all: String = (' '..='~').collect();
            let s = text_strokes(&all, font, 0.1, None).unwrap();
            assert!(s.len() > 95, "{font}: {} strokes", s.len());
        }
        // 'H' in rowmans: capital height 21 units = size, baseline at 0.
        let h = text_strokes("H", "rowmans", 0.021, None).unwrap();
        let (lo, hi) = h
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), p| (l.min(p[1]), u.max(p[1])));
        assert!(lo.abs() < 1e-15 && (hi - 0.021).abs() < 1e-15, "{lo} {hi}");
    }

    #[test]
    fn bad_files_name_the_file_and_line() {
        let p = Path::new("g.txt");
        let e = parse_strokes(p, "hello\n", None).unwrap_err().to_string();
        assert!(e.starts_with("g.txt: not a stroke file"), "{e}");
        let two = "{\"character\":\"a\",\"medians\":[[[0,0],[1,1]]]}\n{\"character\":\"b\"}\n";
        let e = parse_strokes(p, two, Some('b')).unwrap_err().to_string();
        assert!(e.contains("g.txt: line 2: no array field `medians`"), "{e}");
        let e = parse_strokes(p, two, Some('c')).unwrap_err().to_string();
        assert!(e.contains("no character `c`"), "{e}");
        let e = parse_strokes(p, two, None).unwrap_err().to_string();
        assert!(e.contains("say which with `char`"), "{e}");
        let e = parse_strokes(p, "{\"medians\":[[[0,\"x\"]]]}", None).unwrap_err().to_string();
        assert!(e.contains("stroke 0, point 0: expected [x, y] numbers"), "{e}");
        assert!(parse_strokes(p, two, Some('a')).is_ok());
        let e = text_strokes("a永", "rowmans", 0.05, None).unwrap_err().to_string();
        assert!(e.contains("`永` is not in the `rowmans` font"), "{e}");
        assert!(text_strokes("a", "gothic", 0.05, None).is_err());
    }
}
