//! Your own glyphs (issue 15.3): a stroke file gives the same demonstration as the embedded glyph
//! of the same character, every shipped stroke file loads, and a text is laid out left to right.

use std::path::{Path, PathBuf};

use compliant_data::{
    GlyphOptions, board_demo, glyph_demo, load_strokes, parse_strokes, strokes_demo, text_strokes,
};

fn glyphs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/glyphs")
}

/// The largest coordinate difference between two demonstrations of the same length.
fn max_diff(a: &compliant_core::Demonstration, b: &compliant_core::Demonstration) -> f64 {
    assert_eq!(a.len(), b.len(), "same number of samples");
    assert_eq!(a.t, b.t);
    let dp = (&a.position - &b.position).abs().max();
    let df = (a.force.as_ref().unwrap() - b.force.as_ref().unwrap()).abs().max();
    dp.max(df)
}

#[test]
fn shi_from_its_make_me_a_hanzi_file_is_the_embedded_shi() {
    let opt = GlyphOptions::default();
    let raw = load_strokes(&glyphs_dir().join("shi_U+5341.json"), None).unwrap();
    assert_eq!(raw.len(), 2, "two strokes");
    let from_file = strokes_demo("strokes:shi", &raw, &opt).unwrap();
    let embedded = glyph_demo("shi", &opt).unwrap();
    let d = max_diff(&from_file, &embedded);
    assert!(d < 1e-12, "largest difference {d} m");
    // Same in a graphics.txt-style file (one JSON object per line, `character` picks it).
    let one = std::fs::read_to_string(glyphs_dir().join("shi_U+5341.json")).unwrap();
    let yong = std::fs::read_to_string(glyphs_dir().join("yong_U+6C38.json")).unwrap();
    let line = |c: &str, j: &str| format!("{{\"character\":\"{c}\",{}\n", &j.trim()[1..]);
    let graphics = line("永", &yong) + &line("十", &one);
    let raw2 = parse_strokes(Path::new("graphics.txt"), &graphics, Some('十')).unwrap();
    assert_eq!(raw2, raw);
}

#[test]
fn every_shipped_stroke_file_is_a_valid_10_cm_demonstration() {
    for (file, strokes) in [("yong_U+6C38.json", 5), ("ren_U+4EBA.json", 2), ("shi_U+5341.json", 2)]
    {
        let raw = load_strokes(&glyphs_dir().join(file), None).unwrap();
        assert_eq!(raw.len(), strokes, "{file}");
        let d = strokes_demo(file, &raw, &GlyphOptions::default()).unwrap();
        d.validate().unwrap();
        let (u, v) = (d.position.column(0), d.position.column(1));
        let size = (u.max() - u.min()).max(v.max() - v.min());
        assert!(size <= 0.1 + 1e-12 && size > 0.09, "{file}: size {size}");
        // Pen lifts between strokes: strokes - 1 excursions to ~1 cm.
        let n = d.position.column(2);
        let lifts = (1..d.len()).filter(|&k| n[k] > 0.005 && n[k - 1] <= 0.005).count();
        assert_eq!(lifts, strokes - 1, "{file}");
    }
}

#[test]
fn a_text_is_laid_out_left_to_right_with_pen_lifts() {
    let s = text_strokes("hi", "rowmans", 0.05, None).unwrap();
    // rowmans h: 2 strokes, i: 2 (dot and stem).
    assert_eq!(s.len(), 4);
    let max_u = |k: usize| s[k].iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max);
    let min_u = |k: usize| s[k].iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
    assert!(min_u(2) > max_u(0) && min_u(3) > max_u(1), "i right of h");
    let d = board_demo("text:hi", &s, &GlyphOptions::default()).unwrap();
    d.validate().unwrap();
    // A hanzi in a text comes from the file.
    let yong = std::fs::read_to_string(glyphs_dir().join("yong_U+6C38.json")).unwrap();
    let t = text_strokes("a永", "rowmans", 0.05, Some((Path::new("yong.json"), &yong))).unwrap();
    assert_eq!(t.len(), 2 + 5);
}
