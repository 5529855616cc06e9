//! Error types shared by all crates.

use std::path::PathBuf;

/// A configuration could not be turned into a runtime object.
///
/// Returned by every `*Config::build`. `field` is the key path inside the component's table
/// (for example `"q_s"` or `"centers[3]"`); the runner prefixes it with the component's own
/// path in the experiment file (for example `law.q_s`) and the file name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// A field has a value outside its documented domain.
    #[error("`{field}`: {reason}")]
    InvalidField {
        /// Key path of the offending field.
        field: String,
        /// What is wrong, in words (for example "must be positive, got -3").
        reason: String,
    },
    /// A per-DOF or per-basis list has the wrong length.
    #[error("`{field}`: expected {expected} values, got {found}")]
    DimensionMismatch {
        /// Key path of the offending field.
        field: String,
        /// Number of values the context requires.
        expected: usize,
        /// Number of values given.
        found: usize,
    },
    /// A required input (file, model, frame) is missing or could not be used.
    #[error("{what}: {reason}")]
    Resource {
        /// What was being loaded (for example "URDF robots/panda/fer_arm.urdf").
        what: String,
        /// Why it failed.
        reason: String,
    },
}

impl BuildError {
    /// Shorthand for [`BuildError::InvalidField`].
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::InvalidField { field: field.into(), reason: reason.into() }
    }

    /// Shorthand for [`BuildError::DimensionMismatch`].
    pub fn dims(field: impl Into<String>, expected: usize, found: usize) -> Self {
        Self::DimensionMismatch { field: field.into(), expected, found }
    }

    /// Check that `value` is finite and strictly positive.
    pub fn check_positive(field: &str, value: f64) -> Result<(), Self> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(Self::invalid(field, format!("must be a finite positive number, got {value}")))
        }
    }

    /// Check that `value` is finite and not negative.
    pub fn check_non_negative(field: &str, value: f64) -> Result<(), Self> {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(Self::invalid(field, format!("must be a finite number >= 0, got {value}")))
        }
    }

    /// Check that `values` has `expected` entries.
    pub fn check_len(field: &str, expected: usize, found: usize) -> Result<(), Self> {
        if expected == found { Ok(()) } else { Err(Self::dims(field, expected, found)) }
    }
}

/// A data file (demonstration CSV, stroke data) is unusable.
///
/// Every variant names the file and, where it applies, the 1-based line and column, so that a
/// user can open the file at the right place.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The file is empty or has no header line.
    #[error("{path}: no header line (expected e.g. `t,x,y,z,fx,fy,fz`)")]
    MissingHeader {
        /// The file.
        path: PathBuf,
    },
    /// A header column is not a known name.
    #[error("{path}:{line}: column {column} `{name}`: {reason}")]
    BadHeader {
        /// The file.
        path: PathBuf,
        /// 1-based line of the header.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The header cell.
        name: String,
        /// Why it is not accepted.
        reason: String,
    },
    /// A column the column map asks for is not in the header.
    #[error("{path}:{line}: no column `{name}` in the header (`{key}` is mapped to it){hint}")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// 1-based line of the header.
        line: usize,
        /// The header name that was looked for.
        name: String,
        /// What it was to be read as (`t`, a DOF name, `f<dof>`).
        key: String,
        /// A suggestion (a similar header name), empty or starting with `; `.
        hint: String,
    },
    /// Fewer data rows than the documented minimum.
    #[error("{path}: {rows} data rows, at least {min} are needed")]
    TooFewRows {
        /// The file.
        path: PathBuf,
        /// Rows found.
        rows: usize,
        /// Minimum accepted.
        min: usize,
    },
    /// A row has a different number of cells than the header.
    #[error("{path}:{line}: {found} columns, the header has {expected}")]
    ColumnCount {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// Cells expected.
        expected: usize,
        /// Cells found.
        found: usize,
    },
    /// A cell is not a number.
    #[error("{path}:{line}: column {column} `{text}` is not a number")]
    NotANumber {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The cell.
        text: String,
    },
    /// A cell is NaN or infinite.
    #[error("{path}:{line}: column {column} is not finite ({value})")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The value.
        value: f64,
    },
    /// Time does not strictly increase.
    #[error("{path}:{line}: time {t} does not increase (previous {previous})")]
    TimeNotIncreasing {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// Time on this line.
        t: f64,
        /// Time on the previous line.
        previous: f64,
    },
    /// Anything else about the content (for example an unknown glyph name).
    #[error("{path}: {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}
