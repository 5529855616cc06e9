//! Every shipped config passes `check`; five broken configs fail with their message, naming the
//! file, the line and the key path.

use compliant_runner::experiment::Experiment;

use crate::common::{root, shipped_configs};

#[test]
fn every_shipped_config_passes_check() {
    let configs = shipped_configs();
    assert!(configs.len() >= 5, "expected the shipped experiments, found {configs:?}");
    for c in &configs {
        let exp = Experiment::load(c).unwrap_or_else(|e| panic!("{e}"));
        exp.check().unwrap_or_else(|e| panic!("{e}"));
    }
}

/// The error of a broken config, with the directory prefix removed.
fn error_of(name: &str) -> String {
    let p = root().join("tests/configs/broken").join(name);
    let e = match Experiment::load(&p) {
        Ok(exp) => exp.check().expect_err("a broken config must fail check").to_string(),
        Err(e) => e.to_string(),
    };
    e.replace(&format!("{}/", root().join("tests/configs/broken").display()), "")
}

#[test]
fn unknown_plugin_type_is_named_with_its_line() {
    let e = error_of("unknown_type.toml");
    assert!(e.starts_with("unknown_type.toml:5: `law.type`: unknown variant `biomimetc`"), "{e}");
    assert!(e.contains("biomimetic"), "the message lists the known types: {e}");
}

#[test]
fn unknown_option_value_is_named_with_its_key_and_line() {
    let e = error_of("unknown_option_value.toml");
    assert!(
        e.starts_with(
            "unknown_option_value.toml:5: `law.reference_force`: unknown variant `sensd`, \
             expected `model` or `sensed`"
        ),
        "{e}"
    );
}

#[test]
fn misspelt_key_is_named_with_its_line() {
    let e = error_of("misspelt_key.toml");
    assert!(e.starts_with("misspelt_key.toml:5: `law.q_ss`: unknown field `q_ss`"), "{e}");
}

#[test]
fn wrong_type_is_named_with_its_line() {
    let e = error_of("wrong_type.toml");
    assert!(
        e.starts_with("wrong_type.toml:3: `duration`: invalid type: string \"two seconds\""),
        "{e}"
    );
}

#[test]
fn negative_gain_is_caught_by_build_and_located_in_its_condition() {
    let e = error_of("negative_gain.toml");
    assert!(e.starts_with("negative_gain.toml:9: `law.q_s`:"), "{e}");
    assert!(e.contains("-300") && e.contains("condition `bad`"), "{e}");
}

#[test]
fn dimension_mismatch_is_caught_by_build() {
    let e = error_of("dimension_mismatch.toml");
    assert!(
        e.starts_with("dimension_mismatch.toml:5: `law.k_s_init`: expected 7 values, got 3"),
        "{e}"
    );
}

#[test]
fn alpha_track_written_twice_with_two_values_is_rejected_naming_both_keys() {
    let e = error_of("alpha_track_twice.toml");
    assert!(
        e.starts_with(
            "alpha_track_twice.toml:9: `law.alpha_track`: is 30 but `controller.alpha_track` is 20"
        ),
        "{e}"
    );
    assert!(e.contains("alpha_track_twice.toml:6)"), "the controller's key is located too: {e}");
    // `compliant run` refuses it too, before any trial (nothing is written).
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("run");
    let p = root().join("tests/configs/broken/alpha_track_twice.toml");
    let r = compliant_runner::sweep::run(&p, &crate::common::opts(&out));
    let e = format!("{:#}", r.expect_err("a run must refuse it"));
    assert!(e.contains("`law.alpha_track`") && e.contains("`controller.alpha_track`"), "{e}");
    assert!(!out.exists(), "no run directory");
    // The same value in both places is accepted (the shipped configs of before issue 13), and
    // a law.alpha_track that differs from the controller's default (30) is not.
    let same = dir.path().join("same.toml");
    let base = root().join("examples/experiments/quick_pointmass.toml");
    let with = |extra: &str| format!("extends = \"{}\"\n{extra}", base.display());
    std::fs::write(&same, with("[controller]\nalpha_track = 20.0\n[law]\nalpha_track = 20\n"))
        .expect("write");
    Experiment::load(&same).expect("equal values").check().expect("equal values");
    let no_ctl = dir.path().join("no_controller_alpha.toml");
    std::fs::write(
        &no_ctl,
        "duration = 1.0\n[backend]\ntype = \"point_mass\"\n[demo]\nsource = \"hold\"\n\
         duration = 1.0\n[skill.basis]\ntype = \"gaussian\"\n[skill.encoder]\ntype = \"dmp\"\n\
         [skill.force_encoder]\ntype = \"force_profile\"\n[law]\ntype = \"biomimetic\"\n\
         alpha_track = 50.0\n",
    )
    .expect("write");
    let e = Experiment::load(&no_ctl).expect_err("50 against the default 30").to_string();
    assert!(e.contains("is 50 but `controller.alpha_track` is 30 (its default)"), "{e}");
}
