//! `compliant.run`: an experiment config through the runner's one path (`sweep::run`, what
//! `compliant run` calls), its summary and every trial's per-tick series back as NumPy arrays.

use std::path::PathBuf;

use anyhow::{Context, anyhow};
use compliant_runner::outputs::Series;
use compliant_runner::sweep::{RunOptions, run as sweep_run};
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::errors::IntoPy;
use crate::json::{from_python, to_python};

/// `set=` as the runner's `--set` arguments (`KEY=VALUE`, the value TOML): a dict maps each
/// key path to a Python value (bool, int, float, str, list, dict, NumPy scalar or array),
/// written as its TOML literal; a sequence of `"KEY=VALUE"` strings is passed as is.
fn set_args(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(set) = set else { return Ok(Vec::new()) };
    if set.is_none() {
        return Ok(Vec::new());
    }
    if let Ok(d) = set.cast::<PyDict>() {
        let mut out = Vec::with_capacity(d.len());
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err("set: keys must be key paths (str), e.g. \"law.q_s\"")
            })?;
            let what = format!("set[{key:?}]");
            let json = from_python(&v, &what)?;
            let value = toml::Value::try_from(&json)
                .map_err(|e| PyValueError::new_err(format!("{what}: not a TOML value ({e})")))?;
            out.push(format!("{key}={value}"));
        }
        return Ok(out);
    }
    let wrong = || {
        PyTypeError::new_err(
            "set must be a dict {key path: value} or a sequence of \"KEY=VALUE\" strings",
        )
    };
    if set.is_instance_of::<PyString>() {
        return Err(wrong());
    }
    let mut out = Vec::new();
    for item in set.try_iter().map_err(|_| wrong())? {
        out.push(item?.extract::<String>().map_err(|_| wrong())?);
    }
    Ok(out)
}

/// What the run left: its directory (kept or temporary), `summary.json` as written, and each
/// trial's series (in summary order; `None` where no CSV was written).
struct Ran {
    dir: PathBuf,
    summary: serde_json::Value,
    series: Vec<Option<Series>>,
    wall_s: f64,
}

fn read_run(dir: PathBuf, wall_s: f64) -> anyhow::Result<Ran> {
    let path = dir.join("summary.json");
    let text = compliant_core::read_text(&path, 1 << 30)
        .map_err(|e| anyhow!("{}: cannot read: {e}", path.display()))?;
    let summary: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a run summary", path.display()))?;
    let trials = summary["trials"].as_array().cloned().unwrap_or_default();
    let mut series = Vec::with_capacity(trials.len());
    for t in &trials {
        let Some(rel) = t["csv"].as_str() else {
            series.push(None);
            continue;
        };
        let p = dir.join(rel);
        let text = compliant_core::read_text(&p, 1 << 34)
            .map_err(|e| anyhow!("{}: cannot read: {e}", p.display()))?;
        let s = Series::from_csv(&text).map_err(|e| anyhow!("{}: {e}", p.display()))?;
        series.push(Some(s));
    }
    Ok(Ran { dir, summary, series, wall_s })
}

/// A series as a `(columns, T)` array: each column's values contiguous (row `i` is column `i`).
fn columns_array(s: &Series) -> Array2<f64> {
    let (c, t) = (s.columns.len(), s.rows.len());
    let mut a = Array2::<f64>::zeros((c, t));
    for (k, row) in s.rows.iter().enumerate() {
        for (i, v) in row.iter().enumerate() {
            a[(i, k)] = *v;
        }
    }
    a
}

/// The native half of `compliant.run` (the Python half wraps the result in `Results`).
///
/// Returns `(dir or None, summary dict, wall_s, [ (columns, array (C, T)) or None per trial ])`.
#[pyfunction]
#[pyo3(signature = (config, out=None, only=None, jobs=None, db=None, figures=false, force=false, set=None))]
pub fn _run<'py>(
    py: Python<'py>,
    config: PathBuf,
    out: Option<PathBuf>,
    only: Option<Vec<String>>,
    jobs: Option<usize>,
    db: Option<PathBuf>,
    figures: bool,
    force: bool,
    set: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let sets = set_args(set)?;
    let keep = out.is_some();
    let ran = py
        .detach(|| -> anyhow::Result<Ran> {
            // Without `out`, the run directory is temporary: the results come back in memory and
            // nothing is left on disk.
            let tmp = if keep {
                None
            } else {
                Some(
                    tempfile::Builder::new()
                        .prefix("compliant-run-")
                        .tempdir()
                        .context("cannot create a temporary run directory")?,
                )
            };
            let dir = match (&out, &tmp) {
                (Some(o), _) => o.clone(),
                (None, Some(t)) => t.path().join("run"),
                (None, None) => unreachable!("a temporary directory without `out`"),
            };
            let opts = RunOptions {
                out: Some(dir),
                force,
                jobs,
                only,
                no_figures: !figures,
                progress: Some(false),
                no_db: db.is_none(),
                db,
                sets,
                ..RunOptions::default()
            };
            let r = sweep_run(&config, &opts)?;
            read_run(r.dir, r.wall_s)
        })
        .py_err()?;
    let trials = PyList::empty(py);
    for s in &ran.series {
        match s {
            None => trials.append(py.None())?,
            Some(s) => {
                let cols = PyList::new(py, &s.columns)?;
                let a = columns_array(s).into_pyarray(py);
                trials.append(PyTuple::new(py, [cols.into_any(), a.into_any()])?)?;
            }
        }
    }
    let dir = if keep { Some(ran.dir.display().to_string()) } else { None };
    PyTuple::new(
        py,
        [
            dir.into_pyobject(py)?.into_any(),
            to_python(py, &ran.summary)?,
            ran.wall_s.into_pyobject(py)?.into_any(),
            trials.into_any(),
        ],
    )
}
