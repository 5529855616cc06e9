//! Python exceptions: one base class, `compliant.CompliantError`, and one subclass per kind of
//! error the Rust side reports. The message is the CLI's (`compliant ...` prints
//! `error: {message}`): the same file, line and key path.

use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::PyException;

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
    ModelError,
    CompliantError,
    "A robot model (URDF) cannot be built or evaluated: the message names the file and element."
);

/// The Python exception for a Rust error: the class from the first typed error in the chain,
/// the message exactly as the CLI prints it (`{e:#}`, the whole context chain on one line).
pub fn to_py(e: anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    for cause in e.chain() {
        if cause.is::<compliant_runner::document::ConfigError>() {
            return ConfigError::new_err(message);
        }
        if cause.is::<compliant_core::DataError>() {
            return DataError::new_err(message);
        }
        if cause.is::<compliant_dynamics::ModelError>()
            || cause.is::<compliant_dynamics::DynamicsError>()
        {
            return ModelError::new_err(message);
        }
    }
    CompliantError::new_err(message)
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
