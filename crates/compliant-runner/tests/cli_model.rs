//! `compliant model`: the JSON output reproduces the pinocchio oracle (same keys), the text
//! output shows the summary, and bad input gives a clear error and its exit code (2 usage, 3 a
//! bad URDF).

use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_compliant"))
}

fn dynamics_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../compliant-dynamics")
}

fn oracle(name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(dynamics_dir().join("tests/data").join(name)).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn csv(v: &serde_json::Value) -> String {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| format!("{}", x.as_f64().unwrap()))
        .collect::<Vec<_>>()
        .join(",")
}

fn run(args: &[&str]) -> Output {
    bin().arg("model").args(args).output().unwrap()
}

/// Every number in `want` (nested arrays) equals `got` within 1e-9 (abs, or rel above 1).
fn assert_close(key: &str, got: &serde_json::Value, want: &serde_json::Value) {
    match (got, want) {
        (serde_json::Value::Array(g), serde_json::Value::Array(w)) => {
            assert_eq!(g.len(), w.len(), "{key} length");
            for (a, b) in g.iter().zip(w) {
                assert_close(key, a, b);
            }
        }
        _ => {
            let (a, b) = (got.as_f64().unwrap(), want.as_f64().unwrap());
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{key}: {a} vs {b}");
        }
    }
}

const KEYS: [&str; 8] = [
    "frame_position",
    "frame_rotation",
    "jacobian_world_aligned",
    "jdot_qd_classical",
    "mass_matrix",
    "gravity",
    "nonlinear_effects",
    "tau_rnea",
];

fn check_against_oracle(urdf: &str, extra: &[&str], file: &str) {
    let o = oracle(file);
    for s in o["samples"].as_array().unwrap().iter().take(3) {
        let (q, qd, qdd) = (csv(&s["q"]), csv(&s["qd"]), csv(&s["qdd"]));
        let mut args = vec![urdf, "--json", "--q", &q, "--qd", &qd, "--qdd", &qdd];
        args.extend_from_slice(extra);
        let out = run(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(got["frame"], o["frame"]);
        assert_eq!(got["joint_order"], o["joint_order"]);
        for k in KEYS {
            assert_close(k, &got[k], &s[k]);
        }
    }
}

#[test]
fn panda_json_reproduces_the_pinocchio_oracle() {
    check_against_oracle("panda", &[], "panda_dynamics.json");
}

#[test]
fn sawyer_file_with_all_joints_reproduces_the_oracle() {
    let path = dynamics_dir().join("robots/sawyer/sawyer_no_pedestal.urdf");
    check_against_oracle(
        path.to_str().unwrap(),
        &["--frame", "right_hand"],
        "sawyer_dynamics.json",
    );
    check_against_oracle("sawyer", &["--keep-all"], "sawyer_dynamics.json");
}

#[test]
fn text_output_has_summary_and_dynamics() {
    let out = run(&["panda", "--q", "0,-0.785,0,-2.356,0,1.571,0.785"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in
        ["fer_joint7", "total mass 16.18253", "mass matrix", "RNEA tau", "Jdot qd", "fer_link8"]
    {
        assert!(text.contains(needle), "missing '{needle}' in:\n{text}");
    }
    // Summary only, built-in Sawyer: head_pan locked by default.
    let out = run(&["sawyer"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("7 joints") && text.contains("locked: head_pan at 0"), "{text}");
}

#[test]
fn wrong_number_of_values_names_the_expected_count() {
    let out = run(&["panda", "--q", "0,0,0"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--q has 3 values") && err.contains("7 joints"), "{err}");
    let out = run(&["sawyer", "--q", "0,0,0,0,0,0,0", "--qd", "1,2"]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--qd has 2 values"), "{err}");
}

#[test]
fn bad_inputs_give_clear_errors() {
    // A missing or malformed URDF is input data: exit code 3 (docs/exit-codes.md).
    let out = run(&["/no/such.urdf", "--q", "0"]);
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("neither a file nor a built-in robot"), "{err}");
    let out = run(&["panda", "--frame", "hand", "--q", "0,0,0,0,0,0,0"]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("unknown frame 'hand'") && err.contains("fer_link8"), "{err}");
    let out = run(&["panda", "--q", "0,0,x,0,0,0,0"]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("'x' is not a number"), "{err}");
    let dir = std::env::temp_dir().join(format!("cli_model_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.urdf");
    std::fs::write(
        &bad,
        r#"<robot name="b"><link name="a"/><link name="c"/>
        <joint name="j" type="hinge"><parent link="a"/><child link="c"/></joint></robot>"#,
    )
    .unwrap();
    let out = run(&[bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("joint 'j' has unknown type 'hinge'"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
