//! `compliant.SkillDB`: the parametric skill database (`compliant-skilldb`'s SQLite store, the
//! file `compliant run`, `compliant fit --db` and `compliant skills` use).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, anyhow};
use compliant_skilldb::{
    SkillDbError, SkillQuery, SkillStore, SqliteStore, TrialOrder, TrialQuery,
};
use pyo3::prelude::*;

use crate::errors::{DatabaseError, IntoPy};
use crate::json::to_python;
use crate::skill::Skill;

/// A skill database (one SQLite file, shared with the ``compliant`` command line).
///
/// ``SkillDB(path)`` opens an existing database (``compliant.DatabaseError`` if there is none);
/// ``SkillDB(path, create=True)`` creates it when missing. Writes are atomic; several processes
/// may use the same file.
#[pyclass(module = "compliant", frozen)]
pub struct SkillDB {
    store: Mutex<SqliteStore>,
    path: PathBuf,
}

impl SkillDB {
    fn with<T>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut SqliteStore) -> Result<T, SkillDbError> + Send,
    ) -> PyResult<T>
    where
        T: Send,
    {
        let path = &self.path;
        let store = &self.store;
        py.detach(|| -> anyhow::Result<T> {
            let mut s = store.lock().map_err(|_| {
                anyhow!(
                    "{}: the database handle is poisoned (an earlier call panicked)",
                    path.display()
                )
            })?;
            f(&mut s).with_context(|| format!("skill database {}", path.display()))
        })
        .py_err()
    }
}

fn open(path: &Path, create: bool) -> anyhow::Result<SqliteStore> {
    let store = if create { SqliteStore::open(path) } else { SqliteStore::open_existing(path) };
    store.with_context(|| format!("opening skill database {}", path.display()))
}

#[pymethods]
impl SkillDB {
    /// Open the database at ``path``; ``create=True`` creates it if missing.
    #[new]
    #[pyo3(signature = (path, create=false))]
    fn new(py: Python<'_>, path: PathBuf, create: bool) -> PyResult<Self> {
        if !create && !path.exists() {
            return Err(DatabaseError::new_err(format!(
                "no skill database at {} (SkillDB(path, create=True) creates one)",
                path.display()
            )));
        }
        let store = py.detach(|| open(&path, create)).py_err()?;
        Ok(SkillDB { store: Mutex::new(store), path })
    }

    /// The database file.
    #[getter]
    fn path(&self) -> String {
        self.path.display().to_string()
    }

    /// The stored skills (optionally only those of a task, a robot, carrying a tag), sorted by
    /// name: one dict per skill with ``name``, ``task``, ``robot``, ``space``, ``dofs``,
    /// ``n_basis``, ``created``, ``tags`` and ``trials`` (the count), as
    /// ``compliant skills list --json`` prints them.
    #[pyo3(signature = (task=None, robot=None, tag=None))]
    fn list<'py>(
        &self,
        py: Python<'py>,
        task: Option<String>,
        robot: Option<String>,
        tag: Option<String>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = SkillQuery { name: None, task, robot, tag };
        let found = self.with(py, |s| s.find_skills(&q))?;
        to_python(py, &serde_json::to_value(&found).context("skill list").py_err()?)
    }

    /// The names of the stored skills, sorted.
    fn names(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        let found = self.with(py, |s| s.find_skills(&SkillQuery::default()))?;
        Ok(found.into_iter().map(|s| s.name).collect())
    }

    /// The skill ``name`` (``compliant.DatabaseError`` if it is not stored).
    fn load(&self, py: Python<'_>, name: &str) -> PyResult<Skill> {
        let found = self.with(py, |s| s.skill(name))?;
        let skill = found.ok_or_else(|| {
            DatabaseError::new_err(format!(
                "skill database {}: no skill named `{name}`",
                self.path.display()
            ))
        })?;
        Skill::checked(skill, &self.path.display().to_string())
    }

    /// Store ``skill`` with ``tags``. Returns ``True`` if it was stored, ``False`` if the same
    /// skill (same name and source hash: same demonstrations and config) is already there; a
    /// different skill of that name is refused (``compliant.DatabaseError``) and nothing is
    /// changed, as ``compliant fit --db`` does.
    #[pyo3(signature = (skill, tags=None))]
    fn add(&self, py: Python<'_>, skill: &Skill, tags: Option<Vec<String>>) -> PyResult<bool> {
        let tags = tags.unwrap_or_default();
        let record = skill.skill.clone();
        self.with(py, move |s| s.ensure_skill(&record, &tags))
    }

    /// Tags of skill ``name``, sorted.
    fn tags(&self, py: Python<'_>, name: &str) -> PyResult<Vec<String>> {
        self.with(py, |s| s.tags(name))
    }

    /// Trials (of a skill, of a sweep, under a condition; the latest ``limit``), oldest first:
    /// one dict per trial with ``id``, ``recorded`` and ``trial`` (``skill``, ``sweep``,
    /// ``condition``, ``seed``, ``law``, ``robot``, ``learned``, ``metrics``, ``output``,
    /// ``started``, ``finished``), as ``compliant skills trials --json`` gives them.
    #[pyo3(signature = (skill=None, sweep=None, condition=None, limit=None))]
    fn trials<'py>(
        &self,
        py: Python<'py>,
        skill: Option<String>,
        sweep: Option<String>,
        condition: Option<String>,
        limit: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        // The latest `limit`, returned oldest first (as `compliant skills trials --limit`).
        let order = if limit.is_some() { TrialOrder::NewestFirst } else { TrialOrder::OldestFirst };
        let q = TrialQuery { skill, sweep, condition, limit, order };
        let mut found = self.with(py, |s| s.trials(&q))?;
        if limit.is_some() {
            found.reverse();
        }
        to_python(py, &serde_json::to_value(&found).context("trial list").py_err()?)
    }

    fn __contains__(&self, py: Python<'_>, name: &str) -> PyResult<bool> {
        Ok(self.with(py, |s| s.skill(name))?.is_some())
    }

    fn __len__(&self, py: Python<'_>) -> PyResult<usize> {
        Ok(self.with(py, |s| s.find_skills(&SkillQuery::default()))?.len())
    }

    fn __repr__(&self) -> String {
        format!("SkillDB({:?})", self.path.display().to_string())
    }
}
