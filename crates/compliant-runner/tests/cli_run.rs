//! The `compliant` binary on experiment configs: `check` exit codes and messages, `run` refusing
//! to overwrite, `merge` input errors.

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_compliant"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn check_accepts_the_shipped_experiments() {
    let out = bin()
        .arg("check")
        .arg(root().join("examples/experiments/catch_ball.toml"))
        .arg(root().join("examples/experiments/draw_line.toml"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.contains("catch_ball.toml: ok (5 conditions, 5 trials)"), "{s}");
}

#[test]
fn check_fails_with_code_2_and_a_located_message() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    let base = root().join("examples/experiments/catch_ball.toml");
    std::fs::write(&p, format!("extends = \"{}\"\n\n[law]\nq_ss = 3.0\n", base.display())).unwrap();
    let out = bin().arg("check").arg(&p).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.starts_with("error: ") && e.contains("bad.toml:4: `law.q_ss`: unknown field `q_ss`"),
        "{e}"
    );
    assert!(!e.contains("panicked") && !e.contains("backtrace"), "{e}");
}

#[test]
fn merge_of_nothing_useful_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out =
        bin().arg("merge").arg(dir.path()).arg("--out").arg(dir.path().join("m")).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("summary.json"), "{e}");
}

#[test]
fn check_rejects_two_alphas_with_both_keys() {
    let p = root().join("tests/configs/broken/alpha_track_twice.toml");
    let out = bin().arg("check").arg(&p).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("`law.alpha_track`: is 30 but `controller.alpha_track` is 20"), "{e}");
}

#[test]
fn check_names_the_file_and_key_of_a_bad_figure_style() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("style.toml");
    let base = root().join("examples/experiments/draw_line.toml");
    std::fs::write(
        &p,
        format!("extends = \"{}\"\n\n[outputs]\nfigure_style = \"colum\"\n", base.display()),
    )
    .unwrap();
    let out = bin().arg("check").arg(&p).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("style.toml:4: `outputs.figure_style`: unknown variant `colum`")
            && e.contains("`column`, `page`, `screen`"),
        "{e}"
    );
}
