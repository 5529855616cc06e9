//! Errors of the skill database.

use std::path::PathBuf;

/// Why a skill-database operation failed. Every failed write leaves the database unchanged.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SkillDbError {
    /// The file exists but is not an SQLite database (its header is not `SQLite format 3`).
    /// The file was not modified.
    #[error("{}: not a skill database (not an SQLite file); the file was left unchanged", path.display())]
    NotADatabase {
        /// The file.
        path: PathBuf,
    },
    /// The file is an SQLite database of another application. The file was not modified.
    #[error(
        "{}: an SQLite database of another application (application_id {application_id:#x}, {tables} tables), not a skill database; the file was left unchanged",
        path.display()
    )]
    ForeignDatabase {
        /// The file.
        path: PathBuf,
        /// Its `PRAGMA application_id`.
        application_id: i32,
        /// Number of tables and views it holds.
        tables: i64,
    },
    /// The database was written by a newer `compliant` (schema version `found` > `supported`).
    /// The file was not modified.
    #[error(
        "{}: skill database schema version {found} is newer than this build supports ({supported}); upgrade compliant; the file was left unchanged",
        path.display()
    )]
    NewerSchema {
        /// The file.
        path: PathBuf,
        /// Its schema version.
        found: i64,
        /// The newest version this build understands.
        supported: i64,
    },
    /// No database exists at `path` (and the caller asked not to create one).
    #[error("no skill database at {}", path.display())]
    Missing {
        /// The path.
        path: PathBuf,
    },
    /// An SQLite call failed.
    #[error("sqlite: {context}")]
    Sqlite {
        /// What was being done.
        context: &'static str,
        /// The SQLite error.
        #[source]
        source: rusqlite::Error,
    },
    /// The database stayed locked by other writers through every retry.
    #[error("database busy: gave up after {attempts} attempts ({context})")]
    Busy {
        /// What was being done.
        context: &'static str,
        /// Attempts made.
        attempts: u32,
    },
    /// A skill of that name is already stored.
    #[error("skill `{name}` already exists in the database")]
    SkillExists {
        /// The name.
        name: String,
    },
    /// No skill of that name.
    #[error("no skill named `{name}`")]
    SkillNotFound {
        /// The name.
        name: String,
    },
    /// Removing the skill would delete its trials, and the caller did not ask for that.
    #[error(
        "skill `{name}` has {trials} trials; refusing to delete them implicitly (ask explicitly to delete the trials too)"
    )]
    SkillHasTrials {
        /// The skill.
        name: String,
        /// Number of trials it has.
        trials: i64,
    },
    /// A name (skill, tag, metric, DOF) is empty or has leading/trailing white space or control
    /// characters.
    #[error(
        "invalid {what} {value:?}: must be non-empty, without control characters or surrounding spaces"
    )]
    InvalidName {
        /// Which kind of name.
        what: &'static str,
        /// The offending value.
        value: String,
    },
    /// A parameter is NaN or infinite (the database stores only finite parameters).
    #[error("{what}: non-finite value at index {index}")]
    NonFinite {
        /// Which parameter (e.g. `"trial 3 theta_ks"`).
        what: String,
        /// Column-major index of the first bad value.
        index: usize,
    },
    /// A parameter has the wrong shape.
    #[error("{what}: shape {rows}x{cols}, expected {expected_rows}x{expected_cols}")]
    Shape {
        /// Which parameter.
        what: String,
        /// Given rows.
        rows: usize,
        /// Given columns.
        cols: usize,
        /// Expected rows.
        expected_rows: usize,
        /// Expected columns.
        expected_cols: usize,
    },
    /// Stored data cannot be decoded (a damaged or hand-edited database).
    #[error("corrupt database: {what}")]
    Corrupt {
        /// What is wrong.
        what: String,
    },
    /// A bundle document is malformed (not JSON, missing or unknown fields, inconsistent).
    #[error("malformed skill bundle: {reason}")]
    MalformedBundle {
        /// What is wrong.
        reason: String,
    },
    /// A bundle document has a format version this build does not read.
    #[error(
        "skill bundle format version {found} is not supported (this build reads version {supported})"
    )]
    BundleVersion {
        /// Version in the document.
        found: i64,
        /// The version this build reads and writes.
        supported: i64,
    },
    /// A JSON value could not be written or read.
    #[error("json: {context}")]
    Json {
        /// What was being done.
        context: String,
        /// The serde_json error.
        #[source]
        source: serde_json::Error,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

impl SkillDbError {
    pub(crate) fn sqlite(context: &'static str) -> impl FnOnce(rusqlite::Error) -> Self {
        move |source| Self::Sqlite { context, source }
    }
}

/// Check a user-visible name: non-empty, no control characters, no surrounding white space.
pub(crate) fn check_name(what: &'static str, value: &str) -> Result<(), SkillDbError> {
    if value.is_empty() || value.trim() != value || value.chars().any(char::is_control) {
        return Err(SkillDbError::InvalidName { what, value: value.to_string() });
    }
    Ok(())
}
