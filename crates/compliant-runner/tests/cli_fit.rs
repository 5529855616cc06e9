//! `compliant fit`: the shipped demonstrations fit and give a skill JSON that rebuilds; bad input
//! exits with its documented code (2 config, 3 demonstration data) and a one-paragraph message
//! naming the file, never a panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_compliant")).arg("fit").args(args).output().unwrap()
}

fn demo(name: &str) -> String {
    root().join("examples/demos").join(name).display().to_string()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit code 2 (config), one `error:` paragraph containing `needle`, no panic or backtrace.
fn assert_bad_input(o: &Output, needle: &str) {
    assert_bad_input_code(o, needle, 2);
}

/// As [`assert_bad_input`] with exit code `code`.
fn assert_bad_input_code(o: &Output, needle: &str, code: i32) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {e}");
    assert!(e.starts_with("error: "), "{e}");
    assert!(e.contains(needle), "expected `{needle}` in: {e}");
    assert!(!e.contains("panicked") && !e.contains("RUST_BACKTRACE"), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "one paragraph: {e}");
}

#[test]
fn fit_shipped_glyph_writes_a_skill_and_prints_rmse() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("skill.json");
    let o = fit(&[
        "--demo",
        &demo("write_b.csv"),
        "--config",
        &demo("skill.toml"),
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}\n{}", text, stderr(&o));
    assert!(text.contains("position RMSE") && text.contains("wrote"), "{text}");
    let skill: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(skill["format_version"], 1);
    assert_eq!(skill["name"], "write_b");
    assert_eq!(skill["task"], "write");
    assert_eq!(skill["basis"]["type"], "gaussian");
    assert_eq!(skill["basis"]["n"], 50);
    assert_eq!(skill["encoder"]["type"], "dmp");
    assert_eq!(skill["force_encoder"]["type"], "force_profile");
    assert_eq!(skill["dofs"], serde_json::json!(["u", "v", "n"]));
    // Reproduction accuracy of the 10 cm glyph with N = 50: under 2 mm per DOF.
    for r in skill["fit"]["rmse"].as_array().unwrap() {
        assert!(r.as_f64().unwrap() < 2e-3, "{r}");
    }
    // Only the skill file is left (the temporary file was renamed).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn fit_line_with_defaults_and_two_demos() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("line.json");
    let o = fit(&[
        "--demo",
        &demo("draw_line.csv"),
        "--demo",
        &demo("draw_line.csv"),
        "--name",
        "line",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let skill: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(skill["name"], "line");
    assert_eq!(skill["basis"]["n"], 15, "empty config: the paper's N = 15");
}

#[test]
fn empty_config_file_works() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("empty.toml");
    std::fs::write(&cfg, "").unwrap();
    let out = dir.path().join("s.json");
    let o = fit(&[
        "--demo",
        &demo("draw_line.csv"),
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn bad_csv_exits_3_naming_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(dir.path(), "bad.csv", "t,x\n0,0\n1,oops\n2,2\n");
    let out = dir.path().join("s.json");
    let o = fit(&["--demo", &bad, "--out", out.to_str().unwrap()]);
    assert_bad_input_code(&o, "bad.csv:3: column 2 `oops` is not a number", 3);
    assert!(!out.exists(), "no output on error");
    let o =
        fit(&["--demo", &dir.path().join("missing.csv").display().to_string(), "--out", "x.json"]);
    assert_bad_input_code(&o, "missing.csv: cannot read", 3);
}

#[test]
fn bad_config_exits_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "skill.toml", "[basis]\ntype = \"gaussian\"\nn = 50\nwidht = 2\n");
    let o = fit(&["--demo", &demo("draw_line.csv"), "--config", &cfg, "--out", "x.json"]);
    assert_bad_input(&o, "widht");
    assert!(stderr(&o).contains("skill.toml"));
    let cfg = write(dir.path(), "zero.toml", "[basis]\ntype = \"gaussian\"\nn = 0\n");
    let o = fit(&["--demo", &demo("draw_line.csv"), "--config", &cfg, "--out", "x.json"]);
    assert_bad_input(&o, "zero.toml:3: `basis.n`");
}

#[test]
fn demos_with_different_dofs_exit_3() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.csv", "t,x\n0,0\n1,1\n2,2\n");
    let b = write(dir.path(), "b.csv", "t,y\n0,0\n1,1\n2,2\n");
    let o =
        fit(&["--demo", &a, "--demo", &b, "--out", dir.path().join("s.json").to_str().unwrap()]);
    assert_bad_input_code(&o, "different DOFs", 3);
}
