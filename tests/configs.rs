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
