//! NumPy inputs as contiguous rows, and outputs built in Rust-owned buffers that become NumPy
//! arrays without a copy (`into_pyarray` hands the buffer over).
//!
//! An input is borrowed where it already is a C-contiguous float64 array; anything else (a list,
//! an int array, a strided view) is converted once, on entry, never inside a loop.

use numpy::ndarray::{CowArray, IxDyn};
use numpy::{AllowTypeChange, PyArrayLikeDyn};
use pyo3::PyResult;
use pyo3::exceptions::PyValueError;

/// A float input of shape `(n,)` (one row) or `(T, n)` (a batch of `T` rows), contiguous.
pub struct Rows<'a> {
    data: CowArray<'a, f64, IxDyn>,
    /// `Some(T)` for a `(T, n)` input, `None` for a single `(n,)` row.
    pub batch: Option<usize>,
    /// Row length.
    pub n: usize,
}

impl Rows<'_> {
    /// Row `k` as a slice.
    pub fn row(&self, k: usize) -> &[f64] {
        let s = self.data.as_slice().expect("standard layout");
        &s[k * self.n..(k + 1) * self.n]
    }

    /// All values, row-major.
    pub fn flat(&self) -> &[f64] {
        self.data.as_slice().expect("standard layout")
    }
}

/// Borrow `a` as rows of length `n` (`n = None`: any length); `what` names the argument in
/// errors. Non-finite values are rejected here, so the loops need not check.
pub fn rows<'a>(
    a: &'a PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    what: &str,
    n: Option<usize>,
) -> PyResult<Rows<'a>> {
    let view = a.as_array();
    let shape = view.shape().to_vec();
    let (batch, len) = match shape.as_slice() {
        [len] => (None, *len),
        [t, len] => (Some(*t), *len),
        _ => {
            return Err(PyValueError::new_err(format!(
                "{what} has shape {shape:?}, expected (n,) or (T, n)"
            )));
        }
    };
    if let Some(n) = n
        && len != n
    {
        return Err(PyValueError::new_err(format!(
            "{what} has shape {}, expected ({n},) or (T, {n})",
            shape_text(&shape)
        )));
    }
    let data: CowArray<'a, f64, IxDyn> = if view.is_standard_layout() {
        CowArray::from(view)
    } else {
        CowArray::from(view.as_standard_layout().into_owned())
    };
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: value at flat index {i} is not finite"
        )));
    }
    Ok(Rows { data, batch, n: len })
}

/// `(a, b)` as Python prints a shape tuple.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [a] => format!("({a},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// Check that batched inputs agree on `T` (single rows broadcast against a batch).
pub fn common_batch(inputs: &[(&str, &Rows<'_>)]) -> PyResult<Option<usize>> {
    let mut batch: Option<(usize, &str)> = None;
    for (name, r) in inputs {
        if let Some(t) = r.batch {
            match batch {
                None => batch = Some((t, name)),
                Some((t0, n0)) if t0 != t => {
                    return Err(PyValueError::new_err(format!(
                        "{name} has {t} rows, {n0} has {t0}: batched inputs need the same T"
                    )));
                }
                _ => {}
            }
        }
    }
    Ok(batch.map(|(t, _)| t))
}

/// Row `k` of `r`, or its only row when it is not batched (broadcast).
pub fn row_or_single<'r>(r: &'r Rows<'_>, k: usize) -> &'r [f64] {
    if r.batch.is_some() { r.row(k) } else { r.row(0) }
}
