//! Issue 15.2, 15.4, 15.5 through the binary: `compliant fit` reads another recorder's CSV through
//! `--column`/`--time-unit`/`--delimiter` into the same skill as the plain file; `[demo] columns`
//! in an experiment does the same for `check`/`run`; a sparse recording fits with an honest RMSE;
//! a bad fit warns; `--json`; `--set` is checked like the file; completions.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_compliant"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A 10 cm x 5 cm minimum-jerk reach over `dur` s, `n` samples: (t, x, y).
fn reach(n: usize, dur: f64, amp: f64) -> Vec<[f64; 3]> {
    (0..n)
        .map(|k| {
            let t = dur * k as f64 / (n - 1) as f64;
            let r = t / dur;
            let s = r * r * r * (10.0 - 15.0 * r + 6.0 * r * r);
            [t, amp * s, -0.5 * amp * s]
        })
        .collect()
}

fn plain(rows: &[[f64; 3]]) -> String {
    let mut s = String::from("t,x,y\n");
    for r in rows {
        // Times as exact decimals (ms resolution), as the ns stamps below.
        s += &format!("{:.9},{},{}\n", r[0], r[1], r[2]);
    }
    s
}

/// `rostopic echo -p` style: `%time` in epoch ns, `field.` prefixes, unmapped extra columns,
/// `;` as the delimiter and a BOM (all at once).
fn rostopic(rows: &[[f64; 3]]) -> String {
    let mut s = String::from(
        "\u{feff}%time;field.header.frame_id;field.pose.position.x;field.pose.position.y;field.pose.orientation.w\n",
    );
    for r in rows {
        let ns = 1_700_000_000_000_000_000u64 + (r[0] * 1e9).round() as u64;
        s += &format!("{ns};\"base; link\";{};{};1.0\n", r[1], r[2]);
    }
    s
}

fn fit_json(args: &[&str]) -> serde_json::Value {
    let o = bin().arg("fit").args(args).arg("--json").output().unwrap();
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out}"))
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn fit_reads_a_rostopic_file_through_a_column_map_into_the_plain_files_skill() {
    let dir = tempfile::tempdir().unwrap();
    let rows = reach(201, 1.0, 0.1); // t = k * 5 ms
    let (a, b) = (dir.path().join("plain.csv"), dir.path().join("rec.csv"));
    std::fs::write(&a, plain(&rows)).unwrap();
    std::fs::write(&b, rostopic(&rows)).unwrap();
    let (sa, sb) = (dir.path().join("a.json"), dir.path().join("b.json"));
    let ja = fit_json(&["--demo", p(&a), "--out", p(&sa), "--name", "s"]);
    let jb = fit_json(&[
        "--demo",
        p(&b),
        "--out",
        p(&sb),
        "--name",
        "s",
        "--column",
        "t=%time",
        "--column",
        "x=field.pose.position.x",
        "--column",
        "y=field.pose.position.y",
        "--time-unit",
        "ns",
        "--delimiter",
        ";",
    ]);
    assert_eq!(ja["samples"], 201);
    assert_eq!(jb["dofs"], serde_json::json!(["x", "y"]));
    let read = |f: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap()
    };
    let (ka, kb) = (read(&sa), read(&sb));
    // The same samples: the same fitted weights, start, goal and duration (to 1e-12).
    for key in ["motion", "fit"] {
        let (x, y) = (ka[key].to_string(), kb[key].to_string());
        let nums = |s: &str| -> Vec<f64> {
            s.split(|c: char| !(c.is_ascii_digit() || "-+.eE".contains(c)))
                .filter_map(|t| t.parse().ok())
                .collect()
        };
        let (nx, ny) = (nums(&x), nums(&y));
        assert_eq!(nx.len(), ny.len(), "{key}");
        for (u, v) in nx.iter().zip(&ny) {
            assert!((u - v).abs() <= 1e-12 * (1.0 + u.abs()), "{key}: {u} vs {v}");
        }
    }
    // A mapped column that is not there names the file, the header and the key.
    let o = bin()
        .args(["fit", "--demo", p(&b), "--out", p(&sb), "--delimiter", ";", "--time-unit", "ns"])
        .args(["--column", "t=%time", "--column", "x=field.pose.position.q"])
        .output()
        .unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("rec.csv") && err.contains("field.pose.position.q"), "{err}");
    let o = bin()
        .args(["fit", "--demo", p(&b), "--out", p(&sb), "--time-unit", "fortnights"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o).1);
    assert!(text(&o).1.contains("--time-unit"), "{}", text(&o).1);
}

#[test]
fn ten_samples_over_0_3_s_fit_with_an_rmse_close_to_the_dense_recordings() {
    // Issue 15.4: 10 samples over 0.3 s used to report an RMSE of metres (the Euler rollout at
    // the data's 33 ms period is unstable for dt > 0.066 tau). The fit now interpolates onto a
    // tau/100 grid; the RMSE at the recorded samples is the fit's, not the integrator's.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.json");
    let rmse = |rows: &[[f64; 3]], name: &str| -> f64 {
        let f = dir.path().join(name);
        std::fs::write(&f, plain(rows)).unwrap();
        let j = fit_json(&["--demo", p(&f), "--out", p(&out)]);
        assert_eq!(j["warnings"], serde_json::json!([]), "{j}");
        j["position_rmse_m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    // 10 cm reach: sparse 1.8 mm, the same movement at 1 kHz 1.1 mm (the DMP with N = 15).
    let sparse = rmse(&reach(10, 0.3, 0.1), "ten.csv");
    let dense = rmse(&reach(301, 0.3, 0.1), "dense.csv");
    assert!(sparse < 2e-3 && dense < 2e-3, "sparse {sparse}, dense {dense}");
    assert!((sparse - dense).abs() < 1e-3, "sparse {sparse}, dense {dense}");
    // 5 cm reach: under 1 mm.
    let small = rmse(&reach(10, 0.3, 0.05), "ten5.csv");
    assert!(small < 1e-3, "{small}");
}

#[test]
fn a_fit_far_from_the_demonstration_warns_with_the_dof_and_the_fraction() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("skill.toml");
    std::fs::write(&cfg, "[basis]\ntype = \"gaussian\"\nn = 2\n").unwrap();
    let demo = root().join("examples/demos/write_b.csv");
    let o = bin()
        .args(["fit", "--demo", p(&demo), "--config", p(&cfg), "--out"])
        .arg(dir.path().join("s.json"))
        .output()
        .unwrap();
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(
        err.contains("WARN")
            && err.contains("DOF `u`")
            && err.contains("% of the motion's amplitude"),
        "{err}"
    );
    // -q silences warnings.
    let o = bin()
        .args(["-q", "fit", "--demo", p(&demo), "--config", p(&cfg), "--out"])
        .arg(dir.path().join("s.json"))
        .output()
        .unwrap();
    assert!(o.status.success() && text(&o).1.is_empty(), "{}", text(&o).1);
}

/// An experiment whose demonstration is a rostopic-style file read through `[demo] columns`.
fn csv_experiment(dir: &Path, columns: &str) -> PathBuf {
    std::fs::write(dir.join("rec.csv"), rostopic(&reach(300, 0.3, 0.1))).unwrap();
    let base =
        std::fs::read_to_string(root().join("examples/experiments/quick_pointmass.toml")).unwrap();
    let base =
        base.replace("\"../demos/", &format!("\"{}/", root().join("examples/demos").display()));
    std::fs::write(dir.join("base.toml"), base).unwrap();
    let cfg = dir.join("exp.toml");
    std::fs::write(
        &cfg,
        format!(
            "extends = \"base.toml\"\n[demo]\nsource = \"csv\"\nfiles = [\"rec.csv\"]\ndelimiter = \";\"\n\
             time_unit = \"ns\"\ncolumns = {columns}\n"
        ),
    )
    .unwrap();
    cfg
}

#[test]
fn check_reads_a_demo_through_the_configs_column_map_and_names_a_wrong_one() {
    let dir = tempfile::tempdir().unwrap();
    let good = csv_experiment(
        dir.path(),
        "{ t = \"%time\", x = \"field.pose.position.x\", y = \"field.pose.position.y\", z = \"field.pose.orientation.w\" }",
    );
    let o = bin().args(["check", "--json"]).arg(&good).output().unwrap();
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(j["ok"], true);
    let bad = csv_experiment(dir.path(), "{ t = \"%time\", x = \"field.pose.position.xx\" }");
    let o = bin().arg("check").arg(&bad).output().unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("rec.csv")
            && err.contains("field.pose.position.xx")
            && err.contains("demo.files[0]"),
        "{err}"
    );
    let o =
        bin().arg("check").arg(&good).args(["--set", "demo.time_unit=\"weeks\""]).output().unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--set demo.time_unit") && err.contains("demo.time_unit"), "{err}");
}

#[test]
fn completions_are_printed_for_bash() {
    let o = bin().args(["completions", "bash"]).output().unwrap();
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("_compliant()") && s.contains("fit") && s.contains("--set"),
        "{}",
        &s[..200.min(s.len())]
    );
}
