//! Glyph and line demonstrations: valid, sized, sampled at the control rate, starting and ending
//! at rest, with the speed profile slowing at corners.

use compliant_data::{GLYPHS, GlyphOptions, TimingOptions, glyph_demo, line_demo};

#[test]
fn each_glyph_is_a_valid_10_cm_demonstration_at_1_khz() {
    for name in GLYPHS {
        let d = glyph_demo(name, &GlyphOptions::default()).unwrap();
        d.validate().unwrap();
        assert_eq!(d.dofs, ["u", "v", "n"]);
        for k in 1..d.len() {
            assert!((d.t[k] - d.t[k - 1] - 1e-3).abs() < 1e-12);
        }
        let (u, v) = (d.position.column(0), d.position.column(1));
        let size = (u.max() - u.min()).max(v.max() - v.min());
        // Chaikin smoothing cuts corners slightly, so the drawn size is at most the glyph box.
        assert!(size <= 0.1 + 1e-12 && size > 0.09, "{name}: size {size}");
        // Starts and ends at rest (minimum-jerk segment ends).
        let speed = |k: usize| {
            (0..3)
                .map(|j| (d.position[(k + 1, j)] - d.position[(k, j)]).powi(2))
                .sum::<f64>()
                .sqrt()
                * 1e3
        };
        assert!(speed(0) < 1e-4 && speed(d.len() - 2) < 1e-4, "{name}");
        // Human-like durations: a few seconds for a 10 cm glyph.
        assert!(d.duration() > 1.0 && d.duration() < 10.0, "{name}: {} s", d.duration());
    }
}

#[test]
fn the_pen_stops_at_the_sharp_corners_of_w() {
    // Rowmans w is a zig-zag with three sharp corners: the speed must fall to ~0 three times
    // inside the movement.
    let d = glyph_demo("w", &GlyphOptions::default()).unwrap();
    let speed: Vec<f64> = (0..d.len() - 1)
        .map(|k| {
            (0..2)
                .map(|j| (d.position[(k + 1, j)] - d.position[(k, j)]).powi(2))
                .sum::<f64>()
                .sqrt()
                * 1e3
        })
        .collect();
    let peak = speed.iter().cloned().fold(0.0, f64::max);
    let mut stops = 0;
    let mut moving = false;
    for &v in &speed {
        if v > 0.5 * peak {
            moving = true;
        } else if moving && v < 0.01 * peak {
            stops += 1;
            moving = false;
        }
    }
    assert_eq!(stops, 4, "three corner stops and the final stop");
}

#[test]
fn line_is_straight_along_u_with_constant_pen_force() {
    let opt = GlyphOptions {
        timing: TimingOptions { rate_hz: 500.0, ..Default::default() },
        ..Default::default()
    };
    let d = line_demo(0.2, &opt).unwrap();
    d.validate().unwrap();
    assert!((d.position[(d.len() - 1, 0)] - 0.2).abs() < 1e-12);
    assert!(d.position.column(1).iter().chain(d.position.column(2).iter()).all(|v| *v == 0.0));
    assert!(d.force.as_ref().unwrap().column(2).iter().all(|f| *f == 5.0));
    assert!((d.duration() - 2.5).abs() < 1e-9, "0.2 m at 0.08 m/s");
    assert!(line_demo(-1.0, &opt).is_err());
    let no_force = GlyphOptions { pen_force: None, ..Default::default() };
    assert!(glyph_demo("8", &no_force).unwrap().force.is_none());
    assert!(glyph_demo("8", &GlyphOptions { size_m: 0.0, ..Default::default() }).is_err());
}
