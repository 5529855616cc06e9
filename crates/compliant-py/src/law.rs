//! `compliant.Law`: an adaptation law (phase 2, Sec. III and IV-C) built by name from its
//! `[law]` config through the plugin registry the runner links (`type = "biomimetic"`,
//! `"fixed_impedance"`, any registered law), stepped one tick at a time (`step`) or over a whole
//! recorded trajectory (`run`: the law offline on logged data).
//!
//! `run` preallocates every output once, reads the inputs as borrowed rows (a C-contiguous
//! float64 array is not copied; anything else is converted once, on entry), and runs the loop
//! without the GIL. Per tick it copies the `M` values of each input row into the preallocated
//! vectors the law's [`LawInput`] borrows (the trait takes `&DVector`), steps the law into one
//! preallocated [`Impedance`] and writes row `k` of each output: no allocation in the loop.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::anyhow;
use compliant_adapt::{AdaptationLaw, AdaptationLawConfig, Impedance, LawContext, LawInput};
use compliant_basis::Basis;
use compliant_core::{BuildError, ControlSpace};
use compliant_runner::document::{ConfigError, Document, KeyPath, refine_path};
use nalgebra::DVector;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLikeDyn};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyInt, PyString};

use crate::arrays::{Rows, rows, shape_text};
use crate::errors::{self, IntoPy};
use crate::json::from_python;
use crate::skill::Skill;

/// The file name a config given as text or as a dict is reported under.
const ORIGIN: &str = "config";

/// A law config read from TOML text, a file or a dict: the `[law]` table, and where it came
/// from (for locating errors the way `compliant check` does).
struct LawDocument {
    /// The TOML document (text or file), for line numbers; `None` for a dict.
    doc: Option<Document>,
    /// The law table.
    table: toml::Table,
    /// Whether the document wraps the table in `[law]` (an experiment's section) or is the
    /// table itself.
    wrapped: bool,
    /// The file name in messages.
    file: PathBuf,
}

impl LawDocument {
    /// A located error at the law's key `path` (relative to the law table). The key is written
    /// as in an experiment config, `law.<path>`, like the CLI's messages.
    fn error(&self, path: &KeyPath, message: &str) -> ConfigError {
        let path = refine_path(&self.table, path, message);
        let full = KeyPath::parse("law").join(&path);
        let in_doc = if self.wrapped { full.clone() } else { path };
        let line = self.doc.as_ref().and_then(|d| d.locate(&in_doc)).map(|(l, _)| l);
        ConfigError {
            file: self.file.clone(),
            line,
            path: full.to_string(),
            message: message.to_string(),
        }
    }

    /// A [`BuildError`] of the law located as `compliant check` locates `law.<field>`.
    fn build_error(&self, e: &BuildError) -> ConfigError {
        let (field, message) = match e {
            BuildError::InvalidField { field, reason } => (Some(field.as_str()), reason.clone()),
            BuildError::DimensionMismatch { field, expected, found } => {
                (Some(field.as_str()), format!("expected {expected} values, got {found}"))
            }
            other => (None, other.to_string()),
        };
        let path = field.map(KeyPath::parse).unwrap_or_else(|| KeyPath::parse(""));
        self.error(&path, &message)
    }

    /// The typed config, through typetag (the registry of linked law plugins).
    fn config(&self) -> Result<Box<dyn AdaptationLawConfig>, ConfigError> {
        let de = toml::Value::Table(self.table.clone());
        serde_path_to_error::deserialize::<_, Box<dyn AdaptationLawConfig>>(de).map_err(|e| {
            let path = KeyPath::from(e.path());
            let message = e.inner().message().trim().to_string();
            self.error(&path, &message)
        })
    }
}

/// Split a parsed document into the law table (`wrapped` when it is a document with `[law]`).
fn law_table(mut table: toml::Table) -> (toml::Table, bool) {
    if table.len() == 1
        && let Some(toml::Value::Table(_)) = table.get("law")
        && let Some(toml::Value::Table(t)) = table.remove("law")
    {
        return (t, true);
    }
    (table, false)
}

/// Read `config`: TOML text, a path to a TOML file (`pathlib.Path`), or a dict.
fn read_config(config: &Bound<'_, PyAny>) -> PyResult<LawDocument> {
    let from_doc = |doc: Document| {
        let (table, wrapped) = law_table(doc.table.clone());
        let file = doc.path.clone();
        LawDocument { doc: Some(doc), table, wrapped, file }
    };
    if let Ok(s) = config.cast::<PyString>() {
        let doc = Document::parse(Path::new(ORIGIN), s.to_cow()?.into_owned()).py_err()?;
        return Ok(from_doc(doc));
    }
    if config.is_instance_of::<PyDict>() {
        let value = from_python(config, "config")?;
        let table = match toml::Value::try_from(&value) {
            Ok(toml::Value::Table(t)) => t,
            Ok(_) => return Err(PyTypeError::new_err("config must be a dict")),
            Err(e) => {
                let err = ConfigError {
                    file: PathBuf::from(ORIGIN),
                    line: None,
                    path: String::new(),
                    message: format!("not representable as TOML: {e}"),
                };
                return Err(errors::to_py(err.into()));
            }
        };
        let (table, wrapped) = law_table(table);
        return Ok(LawDocument { doc: None, table, wrapped, file: PathBuf::from(ORIGIN) });
    }
    if let Ok(p) = config.extract::<PathBuf>() {
        let doc = Document::load(&p).py_err()?;
        return Ok(from_doc(doc));
    }
    Err(PyTypeError::new_err(format!(
        "config must be TOML text (str), a path to a TOML file or a dict, not {}",
        config.get_type().name()?
    )))
}

/// The law's state: the built law, its context and the tick counter of `step`.
struct State {
    law: Box<dyn AdaptationLaw>,
    /// Ticks `step` has done since the last reset (its default `t` is `ticks * dt`).
    ticks: u64,
}

/// Preallocated inputs of one tick.
struct Tick {
    g: Vec<f64>,
    x: DVector<f64>,
    xd: DVector<f64>,
    x_r: DVector<f64>,
    xd_r: DVector<f64>,
    f_d: DVector<f64>,
    f_ext: DVector<f64>,
}

impl Tick {
    fn new(m: usize, n: usize) -> Self {
        let z = DVector::zeros(m);
        Self {
            g: vec![0.0; n],
            x: z.clone(),
            xd: z.clone(),
            x_r: z.clone(),
            xd_r: z.clone(),
            f_d: z.clone(),
            f_ext: z,
        }
    }
}

/// One of `run`'s / `step`'s array arguments: `(M,)` or `(T, M)` (or `None`: zeros).
struct Arg<'a> {
    name: &'static str,
    rows: Option<Rows<'a>>,
}

impl Arg<'_> {
    /// Row `k` into `dst` (a single row broadcasts; no argument: zeros). No allocation.
    #[inline]
    fn load(&self, k: usize, dst: &mut DVector<f64>) {
        match &self.rows {
            None => dst.fill(0.0),
            Some(r) => {
                let row = if r.batch.is_some() { r.row(k) } else { r.row(0) };
                dst.as_mut_slice().copy_from_slice(row);
            }
        }
    }
}

/// An adaptation law built by name from its config (``type = "biomimetic"``,
/// ``"fixed_impedance"``, or any law plugin linked into the package), the same law ``compliant
/// run`` steps every control tick, run here on given (e.g. recorded) states.
///
/// ``config`` is the experiment's ``[law]`` table: a dict (``{"type": "biomimetic", "q_s":
/// 40.0}``), TOML text (``'type = "biomimetic"\nq_s = 40.0'``, or the same under a ``[law]``
/// header) or a ``pathlib.Path`` to such a TOML file. Errors name the key as the CLI does
/// (``law.q_s``).
///
/// The law is built in the context ``compliant run`` gives it: ``dofs`` (a number ``M`` or the
/// DOF names), the control ``space`` (``"task"`` or ``"joint"``), the control period ``dt``
/// [s] (the law checks its gains against it), the skill's basis ``g(s)`` (``basis``: a basis
/// config dict, default the skill default ``{"type": "gaussian"}``), the controller's
/// ``alpha_track`` (default: the config's ``alpha_track`` if it has one, else the controller's
/// default) and the skill's start point ``start`` (the origin of the paper's state regressor;
/// default zeros). ``skill=`` takes the DOFs, space, basis and start from a :class:`Skill`.
///
/// Raises ``compliant.ConfigError`` (``file``, ``line``, ``key``) for an unknown law type, an
/// unknown or ill-typed key, or a value the law rejects; ``ValueError`` for wrong arguments.
#[pyclass(module = "compliant", frozen)]
pub struct Law {
    state: Mutex<State>,
    basis: Arc<dyn Basis>,
    ctx: LawContext,
    /// The law's config as JSON (read back by `config`).
    config: serde_json::Value,
}

/// `dofs=`: an int `M` (names `d0`, `d1`, ...) or a sequence of names.
fn dof_names(dofs: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    if dofs.is_instance_of::<PyInt>() {
        let m: usize = dofs.extract()?;
        if m == 0 {
            return Err(PyValueError::new_err("dofs must be at least 1"));
        }
        return Ok((0..m).map(|i| format!("d{i}")).collect());
    }
    if dofs.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err("dofs must be an int or a sequence of DOF names"));
    }
    let names: Vec<String> = dofs
        .extract()
        .map_err(|_| PyTypeError::new_err("dofs must be an int or a sequence of DOF names"))?;
    if names.is_empty() {
        return Err(PyValueError::new_err("dofs must name at least one DOF"));
    }
    Ok(names)
}

/// A finite positive `dt`.
fn check_dt(dt: f64) -> PyResult<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "dt must be a finite positive number of seconds, got {dt}"
        )))
    }
}

impl Law {
    fn m(&self) -> usize {
        self.ctx.dofs.len()
    }

    /// Borrow the eight inputs, checking shapes (each `(M,)` or `(T, M)`, `phase` `(T,)` or a
    /// scalar) and finiteness; returns the number of rows `T` (`None`: every input a single
    /// row).
    #[allow(clippy::too_many_arguments)]
    fn args<'a>(
        &self,
        x: &'a PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        xd: &'a PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        x_r: &'a PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        xd_r: &'a PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        f_d: Option<&'a PyArrayLikeDyn<'_, f64, AllowTypeChange>>,
        f_ext: Option<&'a PyArrayLikeDyn<'_, f64, AllowTypeChange>>,
    ) -> PyResult<(Vec<Arg<'a>>, Option<usize>)> {
        let m = Some(self.m());
        let args = vec![
            arg("x", Some(x), m)?,
            arg("xd", Some(xd), m)?,
            arg("x_r", Some(x_r), m)?,
            arg("xd_r", Some(xd_r), m)?,
            arg("f_d", f_d, m)?,
            arg("f_ext", f_ext, m)?,
        ];
        let mut batch: Option<(usize, &str)> = None;
        for a in &args {
            if let Some(t) = a.rows.as_ref().and_then(|r| r.batch) {
                match batch {
                    None => batch = Some((t, a.name)),
                    Some((t0, n0)) if t0 != t => {
                        return Err(PyValueError::new_err(format!(
                            "{} has {t} rows but {n0} has {t0}: every (T, M) input needs the \
                             same T",
                            a.name
                        )));
                    }
                    _ => {}
                }
            }
        }
        Ok((args, batch.map(|(t, _)| t)))
    }

    /// `(T,)` or scalar `phase`/`t` as a closure over `k`; `what` names it.
    fn series(
        a: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        what: &str,
        t: usize,
    ) -> PyResult<Vec<f64>> {
        let view = a.as_array();
        let shape = view.shape().to_vec();
        let ok = match shape.as_slice() {
            [] => true,
            [n] => *n == t || *n == 1,
            _ => false,
        };
        if !ok {
            return Err(PyValueError::new_err(format!(
                "{what} has shape {}, expected ({t},) or a scalar",
                shape_text(&shape)
            )));
        }
        let v: Vec<f64> = view.iter().copied().collect();
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!("{what}: value at index {i} is not finite")));
        }
        Ok(if v.len() == t { v } else { vec![v[0]; t] })
    }
}

/// The output arrays of `run`, preallocated once.
struct Outputs {
    full: bool,
    t: Array1<f64>,
    k_s: Array2<f64>,
    k_d: Array2<f64>,
    k_s_full: Array3<f64>,
    k_d_full: Array3<f64>,
    f: Array2<f64>,
    x_r: Array2<f64>,
    xd_r: Array2<f64>,
    w: Array2<f64>,
    e: Array2<f64>,
    ed: Array2<f64>,
    /// The first tick with a non-zero off-diagonal gain (only looked for when not `full`).
    off_diagonal: Option<usize>,
}

impl Outputs {
    fn new(t: usize, m: usize, full: bool) -> Self {
        let mm = if full { (t, m, m) } else { (0, 0, 0) };
        let tm = (t, m);
        Self {
            full,
            t: Array1::zeros(t),
            k_s: Array2::zeros(if full { (0, 0) } else { tm }),
            k_d: Array2::zeros(if full { (0, 0) } else { tm }),
            k_s_full: Array3::zeros(mm),
            k_d_full: Array3::zeros(mm),
            f: Array2::zeros(tm),
            x_r: Array2::zeros(tm),
            xd_r: Array2::zeros(tm),
            w: Array2::zeros(tm),
            e: Array2::zeros(tm),
            ed: Array2::zeros(tm),
            off_diagonal: None,
        }
    }

    /// Row `k` from one tick's inputs and outputs. No allocation.
    #[inline]
    fn write(&mut self, k: usize, t: f64, tick: &Tick, out: &Impedance) {
        let m = out.f.len();
        self.t[k] = t;
        for i in 0..m {
            if self.full {
                for j in 0..m {
                    self.k_s_full[(k, i, j)] = out.k_s[(i, j)];
                    self.k_d_full[(k, i, j)] = out.k_d[(i, j)];
                }
            } else {
                self.k_s[(k, i)] = out.k_s[(i, i)];
                self.k_d[(k, i)] = out.k_d[(i, i)];
                if self.off_diagonal.is_none() {
                    for j in 0..m {
                        if i != j && (out.k_s[(i, j)] != 0.0 || out.k_d[(i, j)] != 0.0) {
                            self.off_diagonal = Some(k);
                        }
                    }
                }
            }
            self.f[(k, i)] = out.f[i];
            self.x_r[(k, i)] = out.x_r[i];
            self.xd_r[(k, i)] = out.xd_r[i];
            self.w[(k, i)] = out.w[i];
            self.e[(k, i)] = tick.x[i] - out.x_r[i];
            self.ed[(k, i)] = tick.xd[i] - out.xd_r[i];
        }
    }

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("t", self.t.into_pyarray(py))?;
        if self.full {
            d.set_item("k_s", self.k_s_full.into_pyarray(py))?;
            d.set_item("k_d", self.k_d_full.into_pyarray(py))?;
        } else {
            d.set_item("k_s", self.k_s.into_pyarray(py))?;
            d.set_item("k_d", self.k_d.into_pyarray(py))?;
        }
        d.set_item("f", self.f.into_pyarray(py))?;
        d.set_item("x_r", self.x_r.into_pyarray(py))?;
        d.set_item("xd_r", self.xd_r.into_pyarray(py))?;
        d.set_item("w", self.w.into_pyarray(py))?;
        d.set_item("e", self.e.into_pyarray(py))?;
        d.set_item("ed", self.ed.into_pyarray(py))?;
        Ok(d)
    }
}

/// The message of a law's tick error at tick `k`.
fn tick_error(k: usize, t: f64, e: compliant_adapt::LawError) -> PyErr {
    errors::CompliantError::new_err(format!("law: tick {k} (t = {t} s): {e}"))
}

#[pymethods]
impl Law {
    #[new]
    #[pyo3(signature = (config, dofs=None, *, space=None, dt=0.001, basis=None, alpha_track=None, start=None, skill=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        config: &Bound<'_, PyAny>,
        dofs: Option<&Bound<'_, PyAny>>,
        space: Option<&str>,
        dt: f64,
        basis: Option<&Bound<'_, PyAny>>,
        alpha_track: Option<f64>,
        start: Option<PyArrayLikeDyn<'_, f64, AllowTypeChange>>,
        skill: Option<PyRef<'_, Skill>>,
    ) -> PyResult<Self> {
        check_dt(dt)?;
        let doc = read_config(config)?;
        let law_config = doc.config().py_err()?;
        let skill = skill.as_ref().map(|s| &s.skill);
        // DOFs: from the skill, or the argument (which must then agree with the skill).
        let names = match (dofs, skill) {
            (Some(d), s) => {
                let names = dof_names(d)?;
                if let Some(s) = s
                    && s.dofs != names
                {
                    return Err(PyValueError::new_err(format!(
                        "dofs {names:?} differ from the skill's {:?}",
                        s.dofs
                    )));
                }
                names
            }
            (None, Some(s)) => s.dofs.clone(),
            (None, None) => {
                return Err(PyTypeError::new_err(
                    "Law() needs dofs= (a number of DOFs or their names) or skill=",
                ));
            }
        };
        let m = names.len();
        let space = match (space, skill) {
            (Some(s), _) => {
                serde_json::from_value::<ControlSpace>(serde_json::json!(s)).map_err(|_| {
                    PyValueError::new_err(format!("space must be \"task\" or \"joint\", not {s:?}"))
                })?
            }
            (None, Some(s)) => s.space,
            (None, None) => ControlSpace::Task,
        };
        // The basis: the skill's, or built from a basis config (default: the skill default).
        let basis_arc: Arc<dyn Basis> = match (basis, skill) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err(
                    "give basis= or skill=, not both (the skill has its basis)",
                ));
            }
            (None, Some(s)) => compliant_runner::skill::rebuild_skill(s).py_err()?.basis,
            (b, None) => {
                let cfg = match b {
                    None => compliant_runner::skill::SkillConfig::default(),
                    Some(b) => {
                        let wrapped = PyDict::new(b.py());
                        wrapped.set_item("basis", b)?;
                        crate::skill::skill_config(Some(wrapped.as_any()))?
                    }
                };
                let (bc, ec, fc) = (
                    cfg.basis_config().py_err()?,
                    cfg.encoder_config().py_err()?,
                    cfg.force_config().py_err()?,
                );
                let comps = compliant_runner::skill::Components {
                    basis: bc.as_ref(),
                    encoder: ec.as_ref(),
                    force: fc.as_ref(),
                };
                compliant_runner::skill::contexts(comps, &names).py_err()?.basis
            }
        };
        let start = match (start, skill) {
            (Some(a), _) => {
                let r = rows(&a, "start", Some(m))?;
                if r.batch.is_some() {
                    return Err(PyValueError::new_err(format!("start must have shape ({m},)")));
                }
                DVector::from_column_slice(r.flat())
            }
            (None, Some(s)) => s.motion.start.clone(),
            (None, None) => DVector::zeros(m),
        };
        let alpha_track = match alpha_track {
            Some(a) => a,
            None => match doc.table.get("alpha_track") {
                Some(toml::Value::Float(a)) => *a,
                Some(toml::Value::Integer(a)) => *a as f64,
                _ => compliant_control_default_alpha(),
            },
        };
        let ctx =
            LawContext { dofs: names, space, dt, basis: basis_arc.clone(), alpha_track, start };
        let law = law_config.build(&ctx).map_err(|e| errors::to_py(doc.build_error(&e).into()))?;
        let config = serde_json::to_value(&law_config)
            .map_err(|e| anyhow!("serializing the law config: {e}"))
            .py_err()?;
        Ok(Law { state: Mutex::new(State { law, ticks: 0 }), basis: basis_arc, ctx, config })
    }

    /// The law's name (``"biomimetic"``, ``"fixed_impedance"``, ...).
    #[getter]
    fn name(&self) -> String {
        self.state.lock().map(|s| s.law.name().to_string()).unwrap_or_default()
    }

    /// DOF names (``M``).
    #[getter]
    fn dofs(&self) -> Vec<String> {
        self.ctx.dofs.clone()
    }

    /// Number of basis functions ``N`` of ``g(s)``.
    #[getter]
    fn n_basis(&self) -> usize {
        self.basis.len()
    }

    /// The control period ``dt`` [s] the law was built (and its gains checked) for.
    #[getter]
    fn dt(&self) -> f64 {
        self.ctx.dt
    }

    /// The controller's ``alpha_track`` of the law's context.
    #[getter]
    fn alpha_track(&self) -> f64 {
        self.ctx.alpha_track
    }

    /// The config as a dict, every default filled in (what ``compliant run`` records).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::json::to_python(py, &self.config)
    }

    /// Return the law to its initial values (the start of a new trial); ``step``'s tick counter
    /// restarts at 0.
    fn reset(&self) {
        if let Ok(mut s) = self.state.lock() {
            s.law.reset();
            s.ticks = 0;
        }
    }

    /// The learned parametric profiles ``theta_KS``, ``theta_KD``, ``theta_F`` (eq 34), each
    /// ``(M, N)``, as a dict; ``None`` for a law without profiles (a fixed impedance, the
    /// trajectory form).
    fn learned<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let learned = self.state.lock().map_err(|_| poisoned())?.law.learned();
        let Some(p) = learned else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("theta_ks", crate::demo::to_numpy(py, &p.theta_ks))?;
        d.set_item("theta_kd", crate::demo::to_numpy(py, &p.theta_kd))?;
        d.set_item("theta_f", crate::demo::to_numpy(py, &p.theta_f))?;
        Ok(Some(d))
    }

    /// One control tick of the law (what ``compliant run`` does each tick): the measured
    /// ``x``, ``xd``, the encoder's reference ``x_r``, ``xd_r``, the desired force ``f_d`` and
    /// the sensed force ``f_ext`` (each ``(M,)``; ``None``: zeros), the phase ``s`` (the basis
    /// ``g(s)`` is evaluated there) and the time ``t`` [s] (default: ``dt`` times the number of
    /// ``step`` calls since the last :meth:`reset`). The state carries over to the next call.
    ///
    /// Returns a dict: ``k_s``, ``k_d`` (``(M,)`` diagonals; ``(M, M)`` with ``full=True``),
    /// ``f`` (the feedforward ``F``), ``x_r``, ``xd_r`` (the adapted reference, eq 18), ``w``
    /// (the feedback force ``w = -F - K_S x~ - K_D xd~`` of eq 6 the controller adds to its
    /// tracking term), ``e = x - x_r``, ``ed = xd - xd_r`` (against the adapted reference), and
    /// ``t``.
    ///
    /// Raises ``ValueError`` naming the argument for a wrong shape or a non-finite value,
    /// ``compliant.CompliantError`` for a tick the law refuses.
    #[pyo3(signature = (x, xd, x_r, xd_r, f_d=None, f_ext=None, phase=1.0, t=None, full=false))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        x: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        xd: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        x_r: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        xd_r: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        f_d: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        f_ext: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        phase: f64,
        t: Option<f64>,
        full: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (args, batch) = self.args(&x, &xd, &x_r, &xd_r, f_d.as_ref(), f_ext.as_ref())?;
        if let Some(a) = args.iter().find(|a| a.rows.as_ref().is_some_and(|r| r.batch.is_some())) {
            let _ = batch;
            return Err(PyValueError::new_err(format!(
                "{} must have shape ({},) in step (use run for a (T, M) trajectory)",
                a.name,
                self.m()
            )));
        }
        if !phase.is_finite() {
            return Err(PyValueError::new_err(format!("phase: {phase} is not finite")));
        }
        if let Some(t) = t
            && !t.is_finite()
        {
            return Err(PyValueError::new_err(format!("t: {t} is not finite")));
        }
        let m = self.m();
        let mut tick = Tick::new(m, self.basis.len());
        let mut imp = Impedance::zeros(m);
        let mut state = self.state.lock().map_err(|_| poisoned())?;
        let st: &mut State = &mut state;
        let t = t.unwrap_or(st.ticks as f64 * self.ctx.dt);
        let mut outs = Outputs::new(1, m, full);
        fill(&args, 0, &mut tick);
        self.basis.eval(phase, &mut tick.g);
        if let Err(e) = st.law.step(&tick_input(&tick, t, self.ctx.dt, phase), &mut imp) {
            return Err(tick_error(st.ticks as usize, t, e));
        }
        st.ticks += 1;
        drop(state);
        outs.write(0, t, &tick, &imp);
        let d = outs.into_dict(py)?;
        // Single rows: drop the leading axis of every array.
        for key in ["k_s", "k_d", "f", "x_r", "xd_r", "w", "e", "ed"] {
            if let Some(v) = d.get_item(key)? {
                d.set_item(key, v.get_item(0)?)?;
            }
        }
        d.set_item("t", t)?;
        Ok(d)
    }

    /// The law over a whole trajectory (the law offline on logged data): row ``k`` of each
    /// ``(T, M)`` input is tick ``k`` (an ``(M,)`` input is the same every tick; ``f_d``,
    /// ``f_ext`` ``None``: zeros); ``phase`` is ``(T,)`` or a scalar (``None``: 1); the time of tick ``k`` is
    /// ``t[k]`` (default ``k dt``); ``dt`` defaults to (and must equal) the law's. With
    /// ``reset=True`` (the default) the law starts from its initial values, as a trial does;
    /// ``reset=False`` continues from the current state (after earlier ``step`` or ``run``
    /// calls). The result equals ``T`` calls of :meth:`step` on the same rows, bit for bit.
    ///
    /// Returns a dict of arrays, one row per tick: ``t`` ``(T,)``; ``k_s``, ``k_d`` ``(T, M)``
    /// (the diagonals; ``(T, M, M)`` with ``full=True``), ``f``, ``x_r``, ``xd_r``, ``w``,
    /// ``e``, ``ed`` ``(T, M)``, as :meth:`step`. A law whose gains have off-diagonal entries
    /// raises unless ``full=True``.
    ///
    /// Every output is allocated once before the loop, the inputs are read in place (C-order
    /// float64 arrays are not copied), and the loop runs without the GIL.
    ///
    /// Raises ``ValueError`` naming the argument for a wrong shape (every ``(T, M)`` input must
    /// have the same ``T``) or a non-finite value, ``compliant.CompliantError`` naming the tick
    /// for a tick the law refuses.
    #[pyo3(signature = (x, xd, x_r, xd_r, f_d=None, f_ext=None, phase=None, dt=None, *, t=None, reset=true, full=false))]
    #[allow(clippy::too_many_arguments)]
    fn run<'py>(
        &self,
        py: Python<'py>,
        x: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        xd: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        x_r: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        xd_r: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        f_d: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        f_ext: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        phase: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        dt: Option<f64>,
        t: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        reset: bool,
        full: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let law_dt = self.ctx.dt;
        if let Some(dt) = dt {
            check_dt(dt)?;
            if dt != law_dt {
                return Err(PyValueError::new_err(format!(
                    "dt = {dt} differs from the law's dt = {law_dt} (its gains are checked \
                     against it): build the Law with dt={dt}"
                )));
            }
        }
        let (args, batch) = self.args(&x, &xd, &x_r, &xd_r, f_d.as_ref(), f_ext.as_ref())?;
        let Some(steps) = batch else {
            return Err(PyValueError::new_err(format!(
                "run needs (T, {m}) inputs (x has shape (M,)); use step for one tick",
                m = self.m()
            )));
        };
        let phase = match &phase {
            Some(p) => Self::series(p, "phase", steps)?,
            None => vec![1.0; steps],
        };
        let times = match &t {
            Some(t) => Self::series(t, "t", steps)?,
            None => Vec::new(),
        };
        let m = self.m();
        if steps.saturating_mul(m).saturating_mul(if full { m } else { 1 }) > 100_000_000 {
            return Err(PyValueError::new_err(format!(
                "run: {steps} ticks of {m} DOFs is too large"
            )));
        }
        let mut tick = Tick::new(m, self.basis.len());
        let mut imp = Impedance::zeros(m);
        let mut outs = Outputs::new(steps, m, full);
        let mut state = self.state.lock().map_err(|_| poisoned())?;
        let st: &mut State = &mut state;
        let basis = self.basis.as_ref();
        let result = py.detach(|| {
            if reset {
                st.law.reset();
                st.ticks = 0;
            }
            for k in 0..steps {
                let t = if times.is_empty() { st.ticks as f64 * law_dt } else { times[k] };
                fill(&args, k, &mut tick);
                basis.eval(phase[k], &mut tick.g);
                if let Err(e) = st.law.step(&tick_input(&tick, t, law_dt, phase[k]), &mut imp) {
                    return Err((st.ticks as usize, t, e));
                }
                st.ticks += 1;
                outs.write(k, t, &tick, &imp);
            }
            Ok(())
        });
        drop(state);
        result.map_err(|(k, t, e)| tick_error(k, t, e))?;
        if let Some(k) = outs.off_diagonal {
            return Err(errors::CompliantError::new_err(format!(
                "law `{}`: K_S or K_D has off-diagonal entries (from tick {k}); pass full=True \
                 for (T, M, M) gains",
                self.name()
            )));
        }
        outs.into_dict(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Law(name={:?}, dofs={:?}, n_basis={}, dt={})",
            self.name(),
            self.ctx.dofs,
            self.basis.len(),
            self.ctx.dt
        )
    }
}

/// Fill the tick's input vectors from row `k` of the arguments.
#[inline]
fn fill(args: &[Arg<'_>], k: usize, tick: &mut Tick) {
    let dst =
        [&mut tick.x, &mut tick.xd, &mut tick.x_r, &mut tick.xd_r, &mut tick.f_d, &mut tick.f_ext];
    for (a, d) in args.iter().zip(dst) {
        a.load(k, d);
    }
}

/// The borrowed input of a tick.
fn tick_input(tick: &Tick, t: f64, dt: f64, phase: f64) -> LawInput<'_> {
    LawInput {
        t,
        dt,
        phase,
        g: &tick.g,
        x: &tick.x,
        xd: &tick.xd,
        x_r: &tick.x_r,
        xd_r: &tick.xd_r,
        f_d: &tick.f_d,
        f_ext: &tick.f_ext,
    }
}

/// One of the array arguments, borrowed as rows of `m` values (`None`: zeros).
fn arg<'a>(
    name: &'static str,
    a: Option<&'a PyArrayLikeDyn<'_, f64, AllowTypeChange>>,
    m: Option<usize>,
) -> PyResult<Arg<'a>> {
    Ok(Arg { name, rows: a.map(|a| rows(a, name, m)).transpose()? })
}

fn poisoned() -> PyErr {
    errors::CompliantError::new_err("the law's state is unusable (a previous call panicked)")
}

/// The controller's default `alpha_track` (`[controller] alpha_track`).
fn compliant_control_default_alpha() -> f64 {
    compliant_control::ControllerConfig::default().alpha_track
}
