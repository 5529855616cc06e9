//! `compliant.Demonstration`: a demonstration from a CSV file (compliant-data's loader, the
//! CLI's messages) or from NumPy arrays.

use std::path::PathBuf;

use compliant_core::Demonstration as Demo;
use nalgebra::DMatrix;
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn};
use pyo3::prelude::*;

use crate::arrays::{rows, shape_text};
use crate::errors::{self, IntoPy};

/// One demonstration of a skill: sample times ``t`` (shape ``(T,)``, strictly increasing),
/// positions (``(T, M)``, one column per DOF) and, optionally, the measured force on the robot
/// (``(T, M)``).
///
/// Build it from a CSV file (``Demonstration.from_csv``, the format of ``docs/data-formats.md``:
/// ``t,x,y,z,fx,fy,fz``) or from arrays (``Demonstration(t, position, force=None, dofs=None)``).
#[pyclass(module = "compliant", frozen)]
#[derive(Clone)]
pub struct Demonstration {
    pub(crate) demo: Demo,
}

/// Default DOF names for `m` columns: `x, y, z` (task space) up to 3, else `q1..qm` (joints).
fn default_dofs(m: usize) -> Vec<String> {
    if m <= 3 {
        ["x", "y", "z"][..m].iter().map(|s| s.to_string()).collect()
    } else {
        (1..=m).map(|i| format!("q{i}")).collect()
    }
}

/// Row-major `(T, M)` values as a column-major nalgebra matrix.
fn matrix(t: usize, m: usize, flat: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(t, m, flat)
}

/// A `T x M` matrix as a NumPy `(T, M)` array.
pub fn to_numpy<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(r, c)| m[(r, c)]).into_pyarray(py)
}

#[pymethods]
impl Demonstration {
    /// A demonstration from arrays: ``t`` of shape ``(T,)``, ``position`` of shape ``(T, M)``
    /// (or ``(T,)`` for one DOF), ``force`` like ``position`` or ``None``; ``dofs`` names the
    /// columns (default ``x, y, z`` for up to three, else ``q1 .. qM``).
    ///
    /// Raises ``compliant.DataError`` when sizes disagree, a value is not finite, or time does
    /// not increase.
    #[new]
    #[pyo3(signature = (t, position, force=None, dofs=None, source=None))]
    fn new(
        t: PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        position: PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        force: Option<PyArrayLikeDyn<'_, f64, AllowTypeChange>>,
        dofs: Option<Vec<String>>,
        source: Option<String>,
    ) -> PyResult<Self> {
        let source = source.unwrap_or_else(|| "arrays".to_owned());
        let data_err = |msg: String| errors::DataError::new_err(format!("{source}: {msg}"));
        let t = rows(&t, "t", None)?;
        if t.batch.is_some() {
            return Err(data_err("t must be 1-D (T,)".into()));
        }
        let n = t.n;
        let p = rows(&position, "position", None)?;
        // (T,) is one DOF; (T, M) has M.
        let (pt, m) = match p.batch {
            None => (p.n, 1),
            Some(rows) => (rows, p.n),
        };
        if pt != n {
            return Err(data_err(format!("position has {pt} rows, t has {n} samples")));
        }
        let force = match &force {
            None => None,
            Some(f) => {
                let f = rows(f, "force", None)?;
                let (ft, fm) = match f.batch {
                    None => (f.n, 1),
                    Some(rows) => (rows, f.n),
                };
                if (ft, fm) != (n, m) {
                    return Err(data_err(format!(
                        "force has shape {}, position has ({n}, {m})",
                        shape_text(&[ft, fm])
                    )));
                }
                Some(matrix(n, m, f.flat()))
            }
        };
        let dofs = dofs.unwrap_or_else(|| default_dofs(m));
        if dofs.len() != m {
            return Err(data_err(format!("{} DOF names for {m} position columns", dofs.len())));
        }
        let demo =
            Demo { source, dofs, t: t.flat().to_vec(), position: matrix(n, m, p.flat()), force };
        demo.validate().map_err(errors::DataError::new_err)?;
        if demo.len() < compliant_data::MIN_ROWS {
            return Err(errors::DataError::new_err(format!(
                "{}: {} samples, at least {} are needed",
                demo.source,
                demo.len(),
                compliant_data::MIN_ROWS
            )));
        }
        Ok(Demonstration { demo })
    }

    /// Load a demonstration CSV file (``t,x,y,z,fx,fy,fz``, any subset of DOFs; see
    /// ``docs/data-formats.md``). ``columns`` keeps only these position DOFs, in this order
    /// (their force columns follow them).
    ///
    /// Raises ``compliant.DataError`` with the file, line and column, exactly as
    /// ``compliant fit --demo`` reports them.
    #[staticmethod]
    #[pyo3(signature = (path, columns=None))]
    fn from_csv(path: PathBuf, columns: Option<Vec<String>>) -> PyResult<Self> {
        let demo = compliant_data::load_demo(&path).py_err()?;
        let Some(columns) = columns else {
            return Ok(Demonstration { demo });
        };
        let mut idx = Vec::with_capacity(columns.len());
        for c in &columns {
            match demo.dofs.iter().position(|d| d == c) {
                Some(j) if !idx.contains(&j) => idx.push(j),
                Some(_) => {
                    return Err(errors::DataError::new_err(format!(
                        "{}: columns: `{c}` is named twice",
                        path.display()
                    )));
                }
                None => {
                    return Err(errors::DataError::new_err(format!(
                        "{}: columns: `{c}` is not a position column of this file (it has {})",
                        path.display(),
                        demo.dofs.join(", ")
                    )));
                }
            }
        }
        if idx.is_empty() {
            return Err(errors::DataError::new_err(format!(
                "{}: columns: at least one DOF is needed",
                path.display()
            )));
        }
        let pick = |m: &DMatrix<f64>| DMatrix::from_fn(m.nrows(), idx.len(), |r, c| m[(r, idx[c])]);
        let picked = Demo {
            source: demo.source.clone(),
            dofs: idx.iter().map(|&j| demo.dofs[j].clone()).collect(),
            t: demo.t.clone(),
            position: pick(&demo.position),
            force: demo.force.as_ref().map(pick),
        };
        Ok(Demonstration { demo: picked })
    }

    /// Write the demonstration as CSV (``t,<dofs>,f<dofs>``), losslessly (shortest round-trip
    /// numbers), atomically.
    fn to_csv(&self, path: PathBuf) -> PyResult<()> {
        compliant_data::write_demo(&path, &self.demo).py_err()
    }

    /// Sample times [s], shape ``(T,)``.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.demo.t)
    }

    /// Positions, shape ``(T, M)``.
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.demo.position)
    }

    /// Measured forces on the robot, shape ``(T, M)``, or ``None``.
    #[getter]
    fn force<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.demo.force.as_ref().map(|f| to_numpy(py, f))
    }

    /// DOF names, one per column.
    #[getter]
    fn dofs(&self) -> Vec<String> {
        self.demo.dofs.clone()
    }

    /// Where the demonstration came from (file path, ``arrays``, ...).
    #[getter]
    fn source(&self) -> String {
        self.demo.source.clone()
    }

    /// Duration ``t[-1] - t[0]`` [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.demo.duration()
    }

    fn __len__(&self) -> usize {
        self.demo.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Demonstration(source={:?}, samples={}, dofs={:?}, duration={}, force={})",
            self.demo.source,
            self.demo.len(),
            self.demo.dofs,
            self.demo.duration(),
            if self.demo.force.is_some() { "yes" } else { "no" }
        )
    }
}
