//! `compliant.Model`: a robot model from URDF (compliant-dynamics), loaded the way
//! `compliant model` loads it, with its kinematics and dynamics on NumPy arrays.

use std::collections::BTreeMap;
use std::path::PathBuf;

use compliant_dynamics::{
    Data, Reference, crba, frame_jacobian, frame_jdot_qd, frames_forward_kinematics,
    generalized_gravity, nonlinear_effects, rnea,
};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLikeDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{Rows, common_batch, row_or_single, rows};
use crate::errors::IntoPy;
use crate::json::to_python;

/// A robot model (URDF) with preallocated buffers: forward kinematics, Jacobians, RNEA, CRBA,
/// gravity and nonlinear effects, on one state or on a batch of states.
///
/// Every state argument is an array of shape ``(nv,)`` or ``(T, nv)``; with ``(T, nv)`` the
/// results gain a leading axis ``T`` and the loop over ``T`` runs in Rust without the GIL.
/// Conventions are pinocchio's (and ``compliant model --json``'s): joint order depth-first
/// from the root, world-aligned Jacobians with the linear rows first, ``gravity(q)`` the torque
/// that holds the arm, ``rnea(q, qd, qdd) = M qdd + C qd + g``.
#[pyclass(module = "compliant")]
pub struct Model {
    model: compliant_dynamics::Model,
    data: Data,
    default_frame: Option<&'static str>,
    frame: usize,
    frame_name: String,
}

impl Model {
    fn frame_id(&self, frame: Option<&str>) -> PyResult<(String, usize)> {
        match frame {
            None => Ok((self.frame_name.clone(), self.frame)),
            Some(f) => {
                compliant_runner::model::resolve_frame(&self.model, Some(f), self.default_frame)
                    .py_err()
            }
        }
    }

    fn state<'a>(
        &self,
        a: &'a PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        what: &str,
    ) -> PyResult<Rows<'a>> {
        rows(a, what, Some(self.model.nv()))
    }

    /// Evaluate `f(model, data, k, out)` for each of `batch` rows (1 when `None`) into a buffer
    /// of `per_row` shape, releasing the GIL for a batch; returns the array with a leading `T`
    /// axis for a batch.
    fn each<'py, F>(
        &mut self,
        py: Python<'py>,
        batch: Option<usize>,
        per_row: &[usize],
        mut f: F,
    ) -> Bound<'py, PyAny>
    where
        F: FnMut(&compliant_dynamics::Model, &mut Data, usize, &mut [f64]) + Send,
    {
        let t = batch.unwrap_or(1);
        let per: usize = per_row.iter().product();
        let mut buf = vec![0.0; t * per];
        let (model, data, out) = (&self.model, &mut self.data, &mut buf);
        let mut fill = move || {
            for (k, row) in out.chunks_exact_mut(per).enumerate() {
                f(model, data, k, row);
            }
        };
        if batch.is_some() {
            py.detach(fill)
        } else {
            fill()
        }
        let mut shape = Vec::with_capacity(per_row.len() + 1);
        shape.extend(batch);
        shape.extend_from_slice(per_row);
        ArrayD::from_shape_vec(IxDyn(&shape), buf)
            .expect("buffer sized from the shape")
            .into_pyarray(py)
            .into_any()
    }
}

/// Write a column-major nalgebra matrix into a row-major buffer.
fn rows_of<R: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, nalgebra::Dyn>>(
    m: &nalgebra::Matrix<f64, R, nalgebra::Dyn, S>,
    out: &mut [f64],
) {
    let nc = m.ncols();
    for r in 0..m.nrows() {
        for c in 0..nc {
            out[r * nc + c] = m[(r, c)];
        }
    }
}

#[pymethods]
impl Model {
    /// Load a URDF file or a built-in robot (``"panda"``, ``"panda_hand"``, ``"panda_hand_sc"``,
    /// ``"sawyer"``), as ``compliant model`` does: the built-in Sawyer has ``head_pan`` locked at
    /// 0 unless ``keep_all``; ``lock`` maps joint names to the positions they are locked at.
    /// ``frame`` is the default frame of the pose, Jacobian and ``jdot_qd`` (default: the
    /// built-in's flange, else the last link).
    ///
    /// Raises ``compliant.ModelError`` (or ``compliant.CompliantError``) with the CLI's message.
    #[staticmethod]
    #[pyo3(signature = (path_or_name, frame=None, keep_all=false, lock=None))]
    fn from_urdf(
        path_or_name: PathBuf,
        frame: Option<&str>,
        keep_all: bool,
        lock: Option<BTreeMap<String, f64>>,
    ) -> PyResult<Model> {
        let urdf = path_or_name.to_string_lossy().into_owned();
        let lock: Vec<String> =
            lock.unwrap_or_default().iter().map(|(k, v)| format!("{k}={v:?}")).collect();
        let (model, default_frame) =
            compliant_runner::model::load_model(&urdf, keep_all, &lock).py_err()?;
        let (frame_name, frame) =
            compliant_runner::model::resolve_frame(&model, frame, default_frame).py_err()?;
        let data = Data::new(&model);
        Ok(Model { model, data, default_frame, frame, frame_name })
    }

    /// Model name (the URDF's ``<robot name>``).
    #[getter]
    fn name(&self) -> &str {
        self.model.name()
    }

    /// Number of joints (degrees of freedom).
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// Joint names in the model's (pinocchio's) order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Names of every frame (one per URDF link, plus tool frames).
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.clone()).collect()
    }

    /// The default frame of ``frame_pose``, ``jacobian`` and ``jdot_qd``.
    #[getter]
    fn frame(&self) -> &str {
        &self.frame_name
    }

    /// Total mass [kg].
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// The model summary of ``compliant model --json`` (its ``"model"`` object) as a dict.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &compliant_runner::model::summary_json(&self.model, &self.frame_name))
    }

    /// Everything ``compliant model URDF --q ... --json`` prints at one state, as a dict with the
    /// same keys (``frame_position``, ``frame_rotation``, ``jacobian_world_aligned``,
    /// ``jdot_qd_classical``, ``mass_matrix``, ``gravity``, ``nonlinear_effects``, ``tau_rnea``,
    /// ``model``, ...), matrices as NumPy arrays. ``qd`` and ``qdd`` default to zero.
    #[pyo3(signature = (q, qd=None, qdd=None, frame=None))]
    fn state_dict<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        qd: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        qdd: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.nv();
        let zero = vec![0.0; n];
        let q = self.state(&q, "q")?;
        let qd = qd.as_ref().map(|a| self.state(a, "qd")).transpose()?;
        let qdd = qdd.as_ref().map(|a| self.state(a, "qdd")).transpose()?;
        for (name, r) in [("q", Some(&q)), ("qd", qd.as_ref()), ("qdd", qdd.as_ref())] {
            if r.is_some_and(|r| r.batch.is_some()) {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "state_dict takes one state: {name} must have shape ({n},)"
                )));
            }
        }
        let (frame_name, frame) = self.frame_id(frame)?;
        let mut out = compliant_runner::model::state_json(
            &self.model,
            &frame_name,
            frame,
            q.row(0),
            qd.as_ref().map_or(&zero[..], |r| r.row(0)),
            qdd.as_ref().map_or(&zero[..], |r| r.row(0)),
        );
        out["model"] = compliant_runner::model::summary_json(&self.model, &self.frame_name);
        let d = to_python(py, &out)?;
        // Matrices and vectors as arrays (the JSON gives nested lists).
        let np = py.import("numpy")?;
        let dict = d.cast::<PyDict>()?;
        for key in [
            "q",
            "qd",
            "qdd",
            "frame_position",
            "frame_rotation",
            "jacobian_world_aligned",
            "jdot_qd_classical",
            "mass_matrix",
            "gravity",
            "nonlinear_effects",
            "tau_rnea",
        ] {
            let v = dict.get_item(key)?.expect("state_json has every key");
            dict.set_item(key, np.call_method1("asarray", (v,))?)?;
        }
        Ok(d)
    }

    /// Inverse dynamics (RNEA): ``tau = M(q) qdd + C(q, qd) qd + g(q)``, shape ``(nv,)`` or
    /// ``(T, nv)``.
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        qd: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        qdd: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (q, qd, qdd) = (self.state(&q, "q")?, self.state(&qd, "qd")?, self.state(&qdd, "qdd")?);
        let batch = common_batch(&[("q", &q), ("qd", &qd), ("qdd", &qdd)])?;
        let n = self.model.nv();
        Ok(self.each(py, batch, &[n], |m, d, k, out| {
            let tau =
                rnea(m, d, row_or_single(&q, k), row_or_single(&qd, k), row_or_single(&qdd, k));
            out.copy_from_slice(tau.as_slice());
        }))
    }

    /// Joint-space mass matrix ``M(q)`` (CRBA), shape ``(nv, nv)`` or ``(T, nv, nv)``.
    fn mass_matrix<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = self.state(&q, "q")?;
        let n = self.model.nv();
        Ok(self.each(py, q.batch, &[n, n], |m, d, k, out| rows_of(crba(m, d, q.row(k)), out)))
    }

    /// Generalized gravity ``g(q)``: the torque that holds the arm, shape ``(nv,)`` or
    /// ``(T, nv)``.
    fn gravity<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = self.state(&q, "q")?;
        let n = self.model.nv();
        Ok(self.each(py, q.batch, &[n], |m, d, k, out| {
            out.copy_from_slice(generalized_gravity(m, d, q.row(k)).as_slice());
        }))
    }

    /// Nonlinear effects ``C(q, qd) qd + g(q)``, shape ``(nv,)`` or ``(T, nv)``.
    fn nonlinear_effects<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        qd: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (q, qd) = (self.state(&q, "q")?, self.state(&qd, "qd")?);
        let batch = common_batch(&[("q", &q), ("qd", &qd)])?;
        let n = self.model.nv();
        Ok(self.each(py, batch, &[n], |m, d, k, out| {
            let nle = nonlinear_effects(m, d, row_or_single(&q, k), row_or_single(&qd, k));
            out.copy_from_slice(nle.as_slice());
        }))
    }

    /// World-aligned Jacobian of ``frame`` (default: the model's frame), linear rows first:
    /// shape ``(6, nv)`` or ``(T, 6, nv)``.
    #[pyo3(signature = (q, frame=None))]
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = self.state(&q, "q")?;
        let (_, f) = self.frame_id(frame)?;
        let n = self.model.nv();
        Ok(self.each(py, q.batch, &[6, n], |m, d, k, out| {
            rows_of(frame_jacobian(m, d, q.row(k), f, Reference::WorldAligned), out);
        }))
    }

    /// ``Jdot(q, qd) qd`` of ``frame`` (classical acceleration of its origin at ``qdd = 0``,
    /// linear then angular, world axes): shape ``(6,)`` or ``(T, 6)``.
    #[pyo3(signature = (q, qd, frame=None))]
    fn jdot_qd<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        qd: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (q, qd) = (self.state(&q, "q")?, self.state(&qd, "qd")?);
        let batch = common_batch(&[("q", &q), ("qd", &qd)])?;
        let (_, f) = self.frame_id(frame)?;
        Ok(self.each(py, batch, &[6], |m, d, k, out| {
            let a = frame_jdot_qd(m, d, row_or_single(&q, k), row_or_single(&qd, k), f);
            out.copy_from_slice(a.as_slice());
        }))
    }

    /// Pose of ``frame`` in the root frame as a 4 x 4 homogeneous matrix ``[[R, p], [0, 1]]``:
    /// shape ``(4, 4)`` or ``(T, 4, 4)``.
    #[pyo3(signature = (q, frame=None))]
    fn frame_pose<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = self.state(&q, "q")?;
        let (_, f) = self.frame_id(frame)?;
        Ok(self.each(py, q.batch, &[4, 4], |m, d, k, out| {
            frames_forward_kinematics(m, d, q.row(k));
            let x = &d.frame_placements[f];
            for r in 0..3 {
                for c in 0..3 {
                    out[r * 4 + c] = x.rotation[(r, c)];
                }
                out[r * 4 + 3] = x.translation[r];
            }
            out[12..16].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
        }))
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(name={:?}, nv={}, frame={:?}, total_mass={:.6})",
            self.model.name(),
            self.model.nv(),
            self.frame_name,
            self.model.total_mass()
        )
    }
}
