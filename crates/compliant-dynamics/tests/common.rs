//! Shared helpers: loading the JSON oracles, comparing with the tolerance.

use std::path::PathBuf;

pub fn data_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

pub fn load_json(name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(data_path(name)).expect("oracle file");
    serde_json::from_str(&text).expect("oracle JSON")
}

pub fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

pub fn mat_of(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array().expect("rows").iter().map(vec_of).collect()
}

/// The tolerance: `tol` absolute, or relative for entries whose magnitude exceeds 1.
pub fn close(got: f64, want: f64, tol: f64) -> bool {
    (got - want).abs() <= tol * want.abs().max(1.0)
}

pub fn assert_close(what: &str, sample: usize, got: f64, want: f64, tol: f64) {
    assert!(
        close(got, want, tol),
        "{what} sample {sample}: got {got:.15e}, want {want:.15e} (diff {:.3e})",
        got - want
    );
}
