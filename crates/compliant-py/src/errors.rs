//! Python exceptions: one base class, `compliant.CompliantError`, and one subclass per kind of
//! error the Rust side reports. The message is the CLI's (`compliant ...` prints
//! `error: {message}`): the same file, line and key path.

use pyo3::PyErr;
use pyo3::Python;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::types::PyAnyMethods;

create_exception!(
    compliant,
    CompliantError,
    PyException,
    "Base class of every error raised by compliant; str(e) is the CLI's message."
);
create_exception!(
    compliant,
    ConfigError,
    CompliantError,
    "A config (TOML file, string or dict) is invalid: the message names the file, line and key."
);
create_exception!(
    compliant,
    DataError,
    CompliantError,
    "A data file or array (demonstration CSV, NumPy input) is unusable: the message names the \
     file, line and column, or the argument."
);
create_exception!(
    compliant,
    DatabaseError,
    CompliantError,
    "The skill database cannot be opened, read or written, or refuses a change (a name taken by \
     another skill, a skill with trials): the message names the database file."
);
create_exception!(
    compliant,
    ModelError,
    CompliantError,
    "A robot model (URDF) cannot be built or evaluated: the message names the file and element."
);

/// What [`to_py`] found in an error chain.
enum Kind {
    Config { file: Option<String>, line: Option<usize>, key: String },
    Data,
    Model,
    Database,
}

/// The first typed error in `e`'s chain, looking inside exit-code markers too.
fn kind(e: &anyhow::Error) -> Option<Kind> {
    for cause in e.chain() {
        if let Some(c) = cause.downcast_ref::<compliant_runner::exit::Coded>()
            && let Some(k) = kind(&c.error)
        {
            return Some(k);
        }
        if let Some(c) = cause.downcast_ref::<compliant_runner::document::ConfigError>() {
            let file = Some(c.file.display().to_string());
            return Some(Kind::Config { file, line: c.line, key: c.path.clone() });
        }
        if let Some(p) = cause.downcast_ref::<compliant_runner::skill::PartsError>() {
            let (key, _) = p.field_and_reason();
            return Some(Kind::Config { file: None, line: None, key });
        }
        if cause.is::<compliant_core::DataError>() {
            return Some(Kind::Data);
        }
        if cause.is::<compliant_dynamics::ModelError>()
            || cause.is::<compliant_dynamics::DynamicsError>()
        {
            return Some(Kind::Model);
        }
        if cause.is::<compliant_skilldb::SkillDbError>() {
            return Some(Kind::Database);
        }
    }
    None
}

/// The Python exception for a Rust error, its message exactly as the CLI prints it (`{e:#}`,
/// the whole context chain on one line). The class comes from the first typed error in the
/// chain (a config error, a data error, a model error, a database error), else from the CLI's
/// exit code of the error (3, input data: `DataError`), else `CompliantError`.
///
/// A [`ConfigError`] also carries the located field as attributes: `file` (str or None),
/// `line` (int or None) and `key` (the key path, `law.q_s`; `""` for the whole document).
pub fn to_py(e: anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    match kind(&e) {
        Some(Kind::Config { file, line, key }) => config_error(message, file, line, &key),
        Some(Kind::Data) => DataError::new_err(message),
        Some(Kind::Model) => ModelError::new_err(message),
        Some(Kind::Database) => DatabaseError::new_err(message),
        None => match compliant_runner::exit::code_of(&e) {
            compliant_runner::exit::ExitCode::Data => DataError::new_err(message),
            _ => CompliantError::new_err(message),
        },
    }
}

/// `Result<T, anyhow::Error>` to `PyResult<T>` through [`to_py`].
pub trait IntoPy<T> {
    /// Convert the error.
    fn py_err(self) -> pyo3::PyResult<T>;
}

impl<T, E: Into<anyhow::Error>> IntoPy<T> for Result<T, E> {
    fn py_err(self) -> pyo3::PyResult<T> {
        self.map_err(|e| to_py(e.into()))
    }
}

/// A `compliant.ConfigError` with its `file`, `line` and `key` attributes.
pub fn config_error(
    message: String,
    file: Option<String>,
    line: Option<usize>,
    key: &str,
) -> PyErr {
    let err = ConfigError::new_err(message);
    Python::attach(|py| {
        let v = err.value(py);
        // Setting attributes on a fresh exception instance cannot fail.
        let _ = v.setattr("file", file);
        let _ = v.setattr("line", line);
        let _ = v.setattr("key", key);
    });
    err
}
