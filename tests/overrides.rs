//! `--set KEY=VALUE` (issue 15.5): an override gives the same run as the same value written in
//! the file (summary.json identical), is recorded in the run directory, and a wrong key or value
//! names the `--set` argument.

use compliant_runner::sweep::{RunOptions, run};

use crate::common::{opts, root};

#[test]
fn a_set_override_equals_the_same_value_written_in_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A copy of the shipped experiment and its demonstration, so that a file next to it that
    // extends it resolves the same relative paths.
    std::fs::create_dir_all(dir.path().join("experiments")).expect("dir");
    std::fs::create_dir_all(dir.path().join("demos")).expect("dir");
    let shipped = root().join("examples");
    for f in ["experiments/quick_pointmass.toml", "demos/line_xyz.csv"] {
        std::fs::copy(shipped.join(f), dir.path().join(f)).expect("copy");
    }
    let base = dir.path().join("experiments/quick_pointmass.toml");
    // The same experiment with q_s = 55 and duration = 0.2 written into a file (that extends
    // the shipped one, so everything else is the same).
    let in_file = dir.path().join("experiments/edited.toml");
    std::fs::write(
        &in_file,
        "extends = \"quick_pointmass.toml\"\nduration = 0.2\n[law]\nq_s = 55.0\n",
    )
    .expect("write");
    let a = dir.path().join("file");
    let b = dir.path().join("set");
    let ra = run(&in_file, &RunOptions { no_figures: true, ..opts(&a) }).expect("file run");
    let sets = vec!["law.q_s=55.0".to_string(), "duration=0.2".to_string()];
    let rb = run(&base, &RunOptions { no_figures: true, sets, ..opts(&b) }).expect("--set run");
    let sa = std::fs::read_to_string(a.join("summary.json")).expect("summary");
    let sb = std::fs::read_to_string(b.join("summary.json")).expect("summary");
    assert_eq!(sa, sb, "summary.json differs");
    assert_eq!(ra.summary.trials.len(), rb.summary.trials.len());
    // Without the override the law differs (the test can fail).
    let c = dir.path().join("plain");
    run(&base, &RunOptions { no_figures: true, sets: vec!["duration=0.2".into()], ..opts(&c) })
        .expect("plain run");
    let sc = std::fs::read_to_string(c.join("summary.json")).expect("summary");
    assert_ne!(sa, sc, "q_s = 55 changes the run");
    let rec = std::fs::read_to_string(b.join("config-set.toml")).expect("recorded overrides");
    assert!(rec.contains("law.q_s = 55.0") && rec.contains("duration = 0.2"), "{rec}");
    // A wrong key names itself and the argument.
    let bad =
        run(&base, &RunOptions { sets: vec!["law.q_z=1".into()], ..opts(&dir.path().join("x")) })
            .expect_err("unknown key");
    let m = format!("{bad:#}");
    assert!(m.contains("--set law.q_z=1") && m.contains("unknown field `q_z`"), "{m}");
}
