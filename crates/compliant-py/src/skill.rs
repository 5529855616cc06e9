//! `compliant.fit` and `compliant.Skill`: phase 1 (Sec. IV-B) from Python, through the runner's
//! one implementation (`compliant_runner::skill::fit_skill`, what `compliant fit` calls), and
//! the skill document (`compliant fit --out`'s JSON) with its rollout.

use std::path::PathBuf;

use anyhow::{Context, anyhow};
use compliant_runner::document::ConfigError as RunnerConfigError;
use compliant_runner::skill::{SkillConfig, fit_skill, rebuild_skill};
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::arrays::rows;
use crate::demo::{Demonstration, to_numpy};
use crate::errors::{self, IntoPy};
use crate::json::{from_python, to_python};

/// A learned skill: the motion parameters ``theta_p`` with the demonstrated start, goal and
/// duration (eqs 24-30), the desired-force weights ``theta_Fd`` (eqs 31-33), the three component
/// configs they were fitted with, and the fit's accuracy. The same document as
/// ``compliant fit --out skill.json`` and the skill database store.
///
/// Make one with :func:`compliant.fit`, :meth:`Skill.load` / :meth:`Skill.from_json`, or
/// :meth:`SkillDB.load`.
#[pyclass(module = "compliant", frozen)]
#[derive(Clone)]
pub struct Skill {
    pub(crate) skill: compliant_skilldb::Skill,
    /// RMSE of the fitted desired force per DOF (N), known right after a fit.
    force_rmse: Option<Vec<f64>>,
}

impl Skill {
    /// A skill document, checked the way `compliant` checks a stored skill: it must rebuild
    /// (format version, component types linked, parameter sizes).
    pub(crate) fn checked(skill: compliant_skilldb::Skill, origin: &str) -> PyResult<Self> {
        rebuild_skill(&skill)
            .with_context(|| format!("{origin}: skill `{}`", skill.name))
            .py_err()?;
        Ok(Skill { skill, force_rmse: None })
    }

    fn parse(text: &str, origin: &str) -> PyResult<Self> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let skill: compliant_skilldb::Skill =
            serde_path_to_error::deserialize(de).map_err(|e| {
                let key = compliant_runner::document::KeyPath::from(e.path()).to_string();
                let inner = e.into_inner();
                let line = inner.line();
                errors::config_error(
                    format!("{origin}:{line}: `{key}`: {inner}"),
                    Some(origin.to_string()),
                    Some(line),
                    &key,
                )
            })?;
        Self::checked(skill, origin)
    }
}

/// A 1-D float vector as a NumPy array.
fn vec1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// An optional `(M,)` argument: the given values (their length checked), else `default`.
fn arg_or(
    a: Option<PyArrayLikeDyn<'_, f64, AllowTypeChange>>,
    what: &str,
    m: usize,
    default: &[f64],
) -> PyResult<Vec<f64>> {
    match a {
        None => Ok(default.to_vec()),
        Some(a) => {
            let r = rows(&a, what, Some(m))?;
            if r.batch.is_some() {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "{what} must have shape ({m},)"
                )));
            }
            Ok(r.flat().to_vec())
        }
    }
}

#[pymethods]
impl Skill {
    /// Read a skill JSON file (``compliant fit --out``'s format).
    ///
    /// Raises ``compliant.ConfigError`` naming the file, line and field of a malformed document,
    /// ``compliant.CompliantError`` for one that does not rebuild (sizes, unknown component).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let origin = path.display().to_string();
        let text = compliant_core::read_text(&path, 1 << 30)
            .map_err(|e| anyhow!("{origin}: cannot read: {e}"))
            .py_err()?;
        Self::parse(&text, &origin)
    }

    /// Parse a skill from JSON text (what :meth:`to_json` gives).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Self::parse(text, "skill JSON")
    }

    /// The skill as JSON text, exactly what ``compliant fit --out`` writes (pretty-printed; every
    /// float in its shortest round-trip form, so :meth:`from_json` gives the same bits back).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.skill).context("serializing the skill").py_err()
    }

    /// Write the skill JSON to ``path`` atomically (a temporary file renamed over it: an
    /// existing file is replaced whole or not at all).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        let json = self.to_json()?;
        compliant_data::write_atomic(&path, json.as_bytes())
            .map_err(|e| anyhow!("{}: cannot write: {e}", path.display()))
            .py_err()
    }

    /// Skill name.
    #[getter]
    fn name(&self) -> &str {
        &self.skill.name
    }

    /// Task label.
    #[getter]
    fn task(&self) -> &str {
        &self.skill.task
    }

    /// Robot the demonstrations were recorded on.
    #[getter]
    fn robot(&self) -> &str {
        &self.skill.robot
    }

    /// Control space of the DOFs: ``"task"`` or ``"joint"``.
    #[getter]
    fn space(&self) -> PyResult<String> {
        Ok(serde_json::to_value(self.skill.space)
            .context("space")
            .py_err()?
            .as_str()
            .unwrap_or_default()
            .to_string())
    }

    /// DOF names (``M``).
    #[getter]
    fn dofs(&self) -> Vec<String> {
        self.skill.dofs.clone()
    }

    /// Number of basis functions ``N``.
    #[getter]
    fn n_basis(&self) -> usize {
        self.skill.motion.weights.ncols()
    }

    /// Motion weights ``theta_p``, shape ``(M, N)`` (row ``m`` is DOF ``m``).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.skill.motion.weights)
    }

    /// Desired-force weights ``theta_Fd``, shape ``(M, N)`` (zero when the demonstrations
    /// recorded no force).
    #[getter]
    fn force_weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.skill.force.weights)
    }

    /// Demonstrated start, shape ``(M,)``.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, self.skill.motion.start.as_slice())
    }

    /// Demonstrated goal, shape ``(M,)``.
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, self.skill.motion.goal.as_slice())
    }

    /// Demonstrated duration ``tau`` [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.skill.motion.duration
    }

    /// ``alpha_s`` of the canonical system ``s = exp(-alpha_s t / tau)`` (eq 26).
    #[getter]
    fn alpha_s(&self) -> f64 {
        self.skill.phase.alpha_s
    }

    /// Position RMSE of the fitted motion against the demonstrations, per DOF (the encoder's
    /// reproduction at the demonstrations' own samples).
    #[getter]
    fn fit_rmse<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.skill.fit.rmse)
    }

    /// RMSE of the fitted desired force against the demonstrated force, per DOF (N): known
    /// right after :func:`fit` (``None`` for a loaded skill or without recorded force).
    #[getter]
    fn force_rmse<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.force_rmse.as_ref().map(|v| vec1(py, v))
    }

    /// The basis config (``{"type": "gaussian", "n": 15, ...}``).
    #[getter]
    fn basis<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.skill.basis)
    }

    /// The trajectory-encoder config (``{"type": "dmp", ...}``).
    #[getter]
    fn encoder<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.skill.encoder)
    }

    /// The desired-force encoder config (``{"type": "force_profile", ...}``).
    #[getter]
    fn force_encoder<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.skill.force_encoder)
    }

    /// Creation time, RFC 3339 UTC.
    #[getter]
    fn created(&self) -> &str {
        &self.skill.created
    }

    /// Fingerprint of the demonstrations and configs (the same demonstrations and config give
    /// the same hash, as ``compliant fit`` does).
    #[getter]
    fn source_hash(&self) -> &str {
        &self.skill.source_hash
    }

    /// Roll the skill out (eqs 24-26; the desired force of eqs 31-33 along it): from ``start``
    /// to ``goal`` in ``duration`` seconds (each defaults to the demonstrated one: spatial and
    /// temporal scaling), stepped every ``dt`` seconds for ``t_end`` seconds (default the
    /// duration), with the rollout the controller uses every tick.
    ///
    /// Returns a dict of arrays with one row per step (the reference after step ``k``,
    /// ``t[k] = (k + 1) dt``): ``t`` ``(K,)``, ``phase`` ``(K,)``, ``x``, ``xd``, ``xdd`` and
    /// ``force`` (the desired force ``F_d``) ``(K, M)``, ``g`` (the basis values) ``(K, N)``.
    /// The loop runs without the GIL.
    ///
    /// Raises ``ValueError`` for a wrong shape or a non-finite value, ``compliant.CompliantError``
    /// for a non-positive duration or dt.
    #[pyo3(signature = (start=None, goal=None, duration=None, dt=0.001, t_end=None))]
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        start: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        goal: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
        duration: Option<f64>,
        dt: f64,
        t_end: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.skill;
        let m = s.dofs.len();
        let start = arg_or(start, "start", m, s.motion.start.as_slice())?;
        let goal = arg_or(goal, "goal", m, s.motion.goal.as_slice())?;
        let duration = duration.unwrap_or(s.motion.duration);
        if !(dt.is_finite() && dt > 0.0) {
            return Err(errors::CompliantError::new_err(format!(
                "rollout: `dt` must be a finite positive number of seconds, got {dt}"
            )));
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(errors::CompliantError::new_err(format!(
                "rollout: `duration` must be a finite positive number of seconds, got {duration}"
            )));
        }
        let t_end = t_end.unwrap_or(duration);
        if !(t_end.is_finite() && t_end >= dt) {
            return Err(errors::CompliantError::new_err(format!(
                "rollout: `t_end` must be finite and at least dt = {dt}, got {t_end}"
            )));
        }
        let steps = (t_end / dt).round() as usize;
        if steps > 50_000_000 / (3 * m + s.motion.weights.ncols() + 2).max(1) {
            return Err(errors::CompliantError::new_err(format!(
                "rollout: {steps} steps of {m} DOFs is too large (t_end / dt)"
            )));
        }
        let mut parts = rebuild_skill(s).py_err()?;
        parts
            .encoder
            .begin(&start, &goal, duration)
            .map_err(|e| anyhow!("rollout: {e}"))
            .py_err()?;
        let n = parts.basis.len();
        let mut t = vec![0.0; steps];
        let mut phase = vec![0.0; steps];
        let mut x = Array2::<f64>::zeros((steps, m));
        let mut xd = Array2::<f64>::zeros((steps, m));
        let mut xdd = Array2::<f64>::zeros((steps, m));
        let mut f = Array2::<f64>::zeros((steps, m));
        let mut g = Array2::<f64>::zeros((steps, n));
        py.detach(|| {
            let mut r = compliant_encoder::Reference::zeros(m, n);
            let mut out = vec![0.0; m];
            for k in 0..steps {
                parts.encoder.step(dt, &mut r);
                t[k] = r.t;
                phase[k] = r.phase;
                for j in 0..m {
                    x[(k, j)] = r.x[j];
                    xd[(k, j)] = r.xd[j];
                    xdd[(k, j)] = r.xdd[j];
                }
                for i in 0..n {
                    g[(k, i)] = r.g[i];
                }
                if let Some(p) = parts.force.as_mut() {
                    p.eval(r.phase, r.g.as_slice(), &mut out);
                    for j in 0..m {
                        f[(k, j)] = out[j];
                    }
                }
            }
        });
        let d = PyDict::new(py);
        d.set_item("t", t.into_pyarray(py))?;
        d.set_item("phase", phase.into_pyarray(py))?;
        d.set_item("x", x.into_pyarray(py))?;
        d.set_item("xd", xd.into_pyarray(py))?;
        d.set_item("xdd", xdd.into_pyarray(py))?;
        d.set_item("force", f.into_pyarray(py))?;
        d.set_item("g", g.into_pyarray(py))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let s = &self.skill;
        format!(
            "Skill(name={:?}, task={:?}, robot={:?}, dofs={:?}, n_basis={}, duration={})",
            s.name,
            s.task,
            s.robot,
            s.dofs,
            s.motion.weights.ncols(),
            s.motion.duration
        )
    }
}

/// The skill config of `fit(config=...)`: None (the defaults), TOML text, a path to a TOML file,
/// or a dict with the same keys.
pub(crate) fn skill_config(config: Option<&Bound<'_, PyAny>>) -> PyResult<SkillConfig> {
    let Some(c) = config else {
        return Ok(SkillConfig::default());
    };
    if c.is_none() {
        return Ok(SkillConfig::default());
    }
    if let Ok(s) = c.cast::<PyString>() {
        return SkillConfig::from_toml(&s.to_cow()?, "config").py_err();
    }
    if c.is_instance_of::<PyDict>() {
        let value = from_python(c, "config")?;
        return serde_path_to_error::deserialize::<_, SkillConfig>(value).map_err(|e| {
            let key = compliant_runner::document::KeyPath::from(e.path()).to_string();
            let message = e.inner().to_string();
            errors::to_py(anyhow::Error::new(RunnerConfigError {
                file: PathBuf::from("config"),
                line: None,
                path: key,
                message,
            }))
        });
    }
    if let Ok(p) = c.extract::<PathBuf>() {
        return SkillConfig::load(&p).py_err();
    }
    Err(PyTypeError::new_err(format!(
        "config must be None, TOML text (str), a path to a TOML file or a dict, not {}",
        c.get_type().name()?
    )))
}

/// `demos` as a list: one `Demonstration` or a sequence of them.
pub(crate) fn demo_list(demos: &Bound<'_, PyAny>) -> PyResult<Vec<compliant_core::Demonstration>> {
    let wrong = || PyTypeError::new_err("demos must be a Demonstration or a sequence of them");
    if let Ok(d) = demos.cast::<Demonstration>() {
        return Ok(vec![d.get().demo.clone()]);
    }
    if demos.is_instance_of::<PyString>() {
        return Err(wrong());
    }
    let mut out = Vec::new();
    for item in demos.try_iter().map_err(|_| wrong())? {
        let item = item?;
        let d = item.cast::<Demonstration>().map_err(|_| wrong())?;
        out.push(d.get().demo.clone());
    }
    Ok(out)
}

/// Fit a skill to demonstrations: phase 1 of the paper (Sec. IV-B), the DMP of eqs 24-30 and the
/// desired force of eqs 31-33, exactly as ``compliant fit`` does (the same code, the same
/// numbers, the same messages).
///
/// ``demos`` is a :class:`Demonstration` or a sequence of them (same DOFs; time-normalized).
/// ``config`` is the skill config of ``compliant fit --config``: ``None`` (the defaults), TOML
/// text, a path to a TOML file (``pathlib.Path``), or a dict with the same keys, e.g.
/// ``{"basis": {"type": "gaussian", "n": 30}}``. ``name`` overrides the config's name (default:
/// the first demonstration's file stem).
///
/// Raises ``compliant.ConfigError`` naming the key (``basis.n``) for a bad config,
/// ``compliant.DataError`` for unusable demonstrations. Runs without the GIL.
#[pyfunction]
#[pyo3(signature = (demos, config=None, name=None))]
pub fn fit(
    py: Python<'_>,
    demos: &Bound<'_, PyAny>,
    config: Option<&Bound<'_, PyAny>>,
    name: Option<String>,
) -> PyResult<Skill> {
    let demos = demo_list(demos)?;
    let mut config = skill_config(config)?;
    if let Some(n) = name {
        config.name = Some(n);
    }
    let stem = demos
        .first()
        .and_then(|d| std::path::Path::new(&d.source).file_stem())
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "skill".into());
    let fitted = py.detach(|| fit_skill(&demos, &config, &stem)).py_err()?;
    Ok(Skill { skill: fitted.skill, force_rmse: fitted.force_rmse })
}
