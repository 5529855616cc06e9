//! The written SVGs, parsed: physical size, font sizes at printed size, legend text and
//! placement, one axes per DOF, units.

use std::collections::BTreeMap;

use super::figures::FigureOptions;
use super::style::MM_PER_PT;
use super::*;
use crate::outputs::Series;

/// The attributes of every `<tag ...>` element, with the text up to the next `<`.
fn elements(svg: &str, tag: &str) -> Vec<(BTreeMap<String, String>, String)> {
    let open = format!("<{tag} ");
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find(&open) {
        rest = &rest[i + open.len()..];
        let end = rest.find('>').expect("closed tag");
        let mut attrs = BTreeMap::new();
        let mut a = &rest[..end];
        while let Some(eq) = a.find("=\"") {
            let key = a[..eq].trim().to_string();
            let v = &a[eq + 2..];
            let close = v.find('"').expect("quoted value");
            attrs.insert(key, v[..close].to_string());
            a = &v[close + 1..];
        }
        let body = &rest[end + 1..];
        let text = body[..body.find('<').unwrap_or(0)].trim().to_string();
        out.push((attrs, text));
    }
    out
}

fn num(a: &BTreeMap<String, String>, k: &str) -> f64 {
    a[k].trim_end_matches("mm").parse().unwrap_or_else(|_| panic!("{k} = {}", a[k]))
}

type Box2 = (f64, f64, f64, f64);

fn rects(svg: &str, class: &str) -> Vec<Box2> {
    elements(svg, "rect")
        .into_iter()
        .filter(|(a, _)| a.get("class").is_some_and(|c| c == class))
        .map(|(a, _)| (num(&a, "x"), num(&a, "y"), num(&a, "width"), num(&a, "height")))
        .collect()
}

fn overlaps(a: &Box2, b: &Box2) -> bool {
    a.0 < b.0 + b.2 && b.0 < a.0 + a.2 && a.1 < b.1 + b.3 && b.1 < a.1 + a.3
}

fn inside(p: (f64, f64), r: &Box2, tol: f64) -> bool {
    p.0 >= r.0 - tol && p.0 <= r.0 + r.2 + tol && p.1 >= r.1 - tol && p.1 <= r.1 + r.3 + tol
}

/// A synthetic trial: every column the standard figures read, for `dofs`.
fn trial(dofs: &[&str], phase: f64) -> Series {
    let mut columns = vec!["t".to_string(), "pen_down".into()];
    for a in ["x", "y", "z"] {
        columns.push(format!("tool_{a}"));
    }
    for d in dofs {
        for p in ["x", "x_r", "k_s", "f", "f_d", "f_ext"] {
            columns.push(format!("{p}_{d}"));
        }
    }
    let rows = (0..400)
        .map(|i| {
            let t = i as f64 * 0.005;
            (0..columns.len())
                .map(|c| match c {
                    0 => t,
                    1 => 1.0,
                    c => {
                        (c as f64)
                            * (t * (1.0 + c as f64 * 0.1) + phase).sin()
                            * 10f64.powi(c as i32 % 4 - 2)
                    }
                })
                .collect()
        })
        .collect();
    Series { columns, rows }
}

fn run_figures(
    dofs: &[&str],
    style: FigureStyle,
    which: &[&str],
) -> (tempfile::TempDir, Vec<String>) {
    let tmp = tempfile::tempdir().unwrap();
    let descriptions: BTreeMap<String, String> = [
        ("A", "as demonstrated"),
        ("B", "board raised by 5 cm"),
        ("E", "biomimetic adaptation (Q_K = 300, Q_D = 50, Q_F = 5, beta = 0.01, alpha = 50), a description too long for one column"),
    ]
    .into_iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    let trials: Vec<(String, Series, Series)> = ["A", "B", "E"]
        .iter()
        .enumerate()
        .map(|(i, c)| (c.to_string(), trial(dofs, i as f64), trial(dofs, 0.0)))
        .collect();
    let dofs: Vec<String> = dofs.iter().map(|d| d.to_string()).collect();
    let which: Vec<String> = which.iter().map(|w| w.to_string()).collect();
    let opts =
        FigureOptions { style, force_window: 5, which: Some(&which), descriptions: &descriptions };
    let written = standard_figures(tmp.path(), "test", &dofs, &trials, &opts).unwrap();
    (tmp, written)
}

fn read(dir: &tempfile::TempDir, name: &str) -> String {
    std::fs::read_to_string(dir.path().join(format!("{name}.svg"))).unwrap()
}

#[test]
fn svg_width_is_the_presets_and_png_is_tagged_with_its_resolution() {
    for style in FigureStyle::ALL {
        let (dir, _) = run_figures(&["x", "y", "z"], style, &["position"]);
        let svg = read(&dir, "position");
        let (root, _) = &elements(&svg, "svg")[0];
        let spec = style.spec();
        assert_eq!(root["width"], format!("{:.2}mm", spec.width_mm), "{style:?}");
        assert!(root["height"].ends_with("mm"), "{style:?}");
        let png = std::fs::read(dir.path().join("position.png")).unwrap();
        assert_eq!(&png[37..41], b"pHYs", "{style:?}");
        let ppm = u32::from_be_bytes(png[41..45].try_into().unwrap());
        assert_eq!(ppm, (spec.dpi / 0.0254).round() as u32);
        let px_w = u32::from_be_bytes(png[16..20].try_into().unwrap());
        assert!((f64::from(px_w) / spec.px_per_mm() - spec.width_mm).abs() < 0.1);
    }
}

#[test]
fn every_text_is_at_least_seven_points_at_printed_size() {
    for style in [FigureStyle::Column, FigureStyle::Page] {
        let (dir, written) = run_figures(
            &["x", "y", "z"],
            style,
            &["position", "impedance", "force", "glyph", "profiles"],
        );
        assert_eq!(written.len(), 5);
        let spec = style.spec();
        for name in &written {
            let svg = read(&dir, name);
            let texts = elements(&svg, "text");
            assert!(texts.len() > 10, "{name}");
            for (a, t) in texts {
                // One user unit is one pixel of the style's resolution.
                let pt = num(&a, "font-size") / spec.px_per_mm() / MM_PER_PT;
                assert!(pt >= 7.0 - 1e-9, "{style:?} {name}: `{t}` is {pt:.2} pt");
            }
        }
    }
}

#[test]
fn legend_names_the_conditions_below_the_axes_and_data_stays_in_its_axes() {
    for style in FigureStyle::ALL {
        let (dir, written) =
            run_figures(&["x", "y", "z"], style, &["position", "impedance", "force", "profiles"]);
        for name in &written {
            let svg = read(&dir, name);
            let axes = rects(&svg, "axes");
            let legend = rects(&svg, "legend");
            assert_eq!(legend.len(), 1, "{name}");
            let legend = legend[0];
            for a in &axes {
                assert!(
                    !overlaps(a, &legend),
                    "{style:?} {name}: legend {legend:?} over axes {a:?}"
                );
                assert!(legend.1 >= a.1 + a.3, "{name}: the legend is below the axes");
            }
            let texts: Vec<String> = elements(&svg, "text")
                .into_iter()
                .filter(|(a, _)| inside((num(a, "x"), num(a, "y")), &legend, 0.0))
                .map(|(_, t)| t)
                .collect();
            if name != "profiles" {
                for want in
                    ["A: as demonstrated", "B: board raised by 5 cm", "E: biomimetic adaptation"]
                {
                    assert!(
                        texts.iter().any(|t| t.starts_with(want)),
                        "{style:?} {name}: {texts:?}"
                    );
                }
                // Too long for the width: cut with an ellipsis, not run off the figure.
                if style != FigureStyle::Screen {
                    assert!(
                        texts.iter().any(|t| t.starts_with("E: ") && t.ends_with('…')),
                        "{texts:?}"
                    );
                }
            }
            // Every drawn line (data and legend samples) lies within one axes or the legend.
            let c = style::FRAME;
            let frame = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
            let lines = elements(&svg, "polyline");
            assert!(lines.iter().any(|(a, _)| a["stroke"] != frame), "{name} has data lines");
            for (a, _) in lines.iter().filter(|(a, _)| a["stroke"] != frame) {
                let pts: Vec<(f64, f64)> = a["points"]
                    .split_whitespace()
                    .map(|p| {
                        let (x, y) = p.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect();
                let within = |r: &Box2| pts.iter().all(|p| inside(*p, r, 1.0));
                assert!(
                    within(&legend) || axes.iter().any(within),
                    "{style:?} {name}: a line outside"
                );
            }
        }
    }
}

#[test]
fn one_axes_per_dof_with_the_units_of_joints() {
    let joints = [
        "fer_joint1",
        "fer_joint2",
        "fer_joint3",
        "fer_joint4",
        "fer_joint5",
        "fer_joint6",
        "fer_joint7",
    ];
    let (dir, _) = run_figures(&joints, FigureStyle::Column, &["position", "impedance", "force"]);
    let force = read(&dir, "force");
    assert_eq!(rects(&force, "axes").len(), 7, "one axes per joint");
    let texts: Vec<String> = elements(&force, "text").into_iter().map(|(_, t)| t).collect();
    for j in 1..=7 {
        assert!(texts.contains(&format!("j{j} [N m]")), "{texts:?}");
    }
    let imp = read(&dir, "impedance");
    assert_eq!(rects(&imp, "axes").len(), 14);
    let texts: Vec<String> = elements(&imp, "text").into_iter().map(|(_, t)| t).collect();
    assert!(texts.contains(&"j4 [N m/rad]".to_string()) && texts.contains(&"j4 [N m]".to_string()));
    assert!(!texts.iter().any(|t| t.ends_with("[N]")), "no joint torque in N: {texts:?}");
    // Stacked axes share the time axis: one time label per grid column.
    assert_eq!(texts.iter().filter(|t| *t == "t [s]").count(), 2);
    let pos = read(&dir, "position");
    assert_eq!(rects(&pos, "axes").len(), 3, "x, y and z each on their own axes");
    // The task-space force figure is in N.
    let (dir, _) = run_figures(&["x", "y", "z"], FigureStyle::Column, &["force"]);
    let texts: Vec<String> =
        elements(&read(&dir, "force"), "text").into_iter().map(|(_, t)| t).collect();
    assert!(texts.contains(&"z [N]".to_string()), "{texts:?}");
}

#[test]
fn glyph_axes_are_square() {
    let (dir, _) = run_figures(&["x", "y", "z"], FigureStyle::Page, &["glyph"]);
    let axes = rects(&read(&dir, "glyph"), "axes");
    assert_eq!(axes.len(), 3);
    for a in axes {
        assert_eq!(a.2, a.3, "{a:?}");
    }
}

#[test]
fn joint_names_are_shortened() {
    let d = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(figures::short_dofs(&d(&["fer_joint1", "fer_joint2"])), ["j1", "j2"]);
    assert_eq!(figures::short_dofs(&d(&["right_j0", "right_j1"])), ["j0", "j1"]);
    assert_eq!(
        figures::short_dofs(&d(&["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"])),
        ["j1", "j2", "j3"]
    );
    assert_eq!(figures::short_dofs(&d(&["x", "y", "z"])), ["x", "y", "z"]);
}
