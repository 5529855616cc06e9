//! The `compliant` Python package's native module, `compliant._compliant` (built by maturin
//! from `pyproject.toml`; the Python part is `python/compliant/`).
//!
//! # Design
//! The bindings hold no logic of their own: models are loaded and evaluated by
//! `compliant-dynamics` through the runner's `compliant model` functions, demonstrations by
//! `compliant-data`, skills are fitted by the runner's phase 1 (`skill::fit_skill`, what
//! `compliant fit` runs), experiments run through `sweep::run` (what `compliant run` runs) and
//! the skill database is `compliant-skilldb`'s store, so Python gets the same numbers and the
//! same error messages as the CLI.
//! Every error becomes a `compliant.CompliantError` subclass whose message is the CLI's.
//!
//! NumPy arrays come in as borrowed contiguous float64 views (converted once on entry when they
//! are not), results are computed into Rust-owned buffers handed to NumPy without a copy, and
//! every batched call releases the GIL while it runs.

mod arrays;
mod db;
mod demo;
mod errors;
mod json;
mod law;
mod model;
mod run;
mod skill;

use pyo3::prelude::*;

/// The native module; `compliant/__init__.py` re-exports it.
#[pymodule]
fn _compliant(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("CompliantError", py.get_type::<errors::CompliantError>())?;
    m.add("ConfigError", py.get_type::<errors::ConfigError>())?;
    m.add("DataError", py.get_type::<errors::DataError>())?;
    m.add("ModelError", py.get_type::<errors::ModelError>())?;
    m.add("DatabaseError", py.get_type::<errors::DatabaseError>())?;
    m.add_class::<model::Model>()?;
    m.add_class::<demo::Demonstration>()?;
    m.add_class::<skill::Skill>()?;
    m.add_class::<db::SkillDB>()?;
    m.add_class::<law::Law>()?;
    m.add_function(wrap_pyfunction!(skill::fit, m)?)?;
    m.add_function(wrap_pyfunction!(run::_run, m)?)?;
    Ok(())
}
