//! The exit codes of `compliant` (documented in `README.md` and `docs/exit-codes.md`).
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | an error that is neither bad input nor a trial: an output could not be written (disk full, permissions), or a bug |
//! | 2 | usage or configuration: the command line, an experiment config, a skill config |
//! | 3 | input data: a demonstration CSV, a URDF, a skill JSON or bundle, a skill database file |
//! | 4 | the run finished and its outputs are written, but at least one trial failed or safe-stopped |
//! | 130 | interrupted (SIGINT or SIGTERM) |
//!
//! # Design
//! A command returns an `anyhow::Error`; [`code_of`] walks its chain of causes, outermost
//! first, and returns the code of the first cause that has one: an explicit [`Coded`] marker
//! (put there with [`with_code`] or [`ResultExt::exit_code`]), else the kind of a known error
//! type ([`crate::document::ConfigError`] is 2; `DataError`, `ModelError` and the database and
//! bundle errors of the skill store are 3). An error without either is 2: almost every error a
//! command reports is about what it was asked to do, so the sites that are not (writing an
//! output, a trial) mark theirs. Clap's own usage errors exit with 2 before a command runs.
//!
//! A site that knows better than the type (a `BuildError` about a file, say) marks its error;
//! the marker's message is the wrapped error's, so marking never changes what the user reads.

use std::fmt;

/// What went wrong, as the process's exit status (see the module docs for the table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ExitCode {
    /// 0: everything worked.
    Success,
    /// 1: not the user's input and not a trial (an output could not be written, or a bug).
    Failure,
    /// 2: the command line or a config file (experiment config, skill config) is wrong.
    Usage,
    /// 3: an input data file is unusable (demonstration CSV, URDF, skill JSON or bundle,
    /// skill database file).
    Data,
    /// 4: the run finished and wrote its outputs, but a trial failed or safe-stopped.
    TrialFailed,
    /// 130: interrupted by SIGINT or SIGTERM (128 + 2, the shell's convention for SIGINT).
    Interrupted,
}

impl ExitCode {
    /// The numeric status.
    pub const fn code(self) -> i32 {
        match self {
            ExitCode::Success => 0,
            ExitCode::Failure => 1,
            ExitCode::Usage => 2,
            ExitCode::Data => 3,
            ExitCode::TrialFailed => 4,
            ExitCode::Interrupted => 130,
        }
    }

    /// Every code, in numeric order (for the documentation test).
    pub const ALL: [ExitCode; 6] = [
        ExitCode::Success,
        ExitCode::Failure,
        ExitCode::Usage,
        ExitCode::Data,
        ExitCode::TrialFailed,
        ExitCode::Interrupted,
    ];
}

/// An error carrying its exit code. Displays exactly as the wrapped error (with its causes,
/// `{:#}`), so marking an error does not change its message.
#[derive(Debug)]
pub struct Coded {
    /// The exit code.
    pub code: ExitCode,
    /// The error.
    pub error: anyhow::Error,
}

impl fmt::Display for Coded {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:#}", self.error)
    }
}

impl std::error::Error for Coded {}

/// Mark `error` with `code`.
pub fn with_code(code: ExitCode, error: impl Into<anyhow::Error>) -> anyhow::Error {
    anyhow::Error::new(Coded { code, error: error.into() })
}

/// `.exit_code(ExitCode::Data)` on a `Result`: mark its error.
pub trait ResultExt<T> {
    /// Mark the error (if any) with `code`.
    ///
    /// # Errors
    /// The error of `self`, marked.
    fn exit_code(self, code: ExitCode) -> anyhow::Result<T>;
}

impl<T, E: Into<anyhow::Error>> ResultExt<T> for Result<T, E> {
    fn exit_code(self, code: ExitCode) -> anyhow::Result<T> {
        self.map_err(|e| with_code(code, e))
    }
}

/// The exit code of an error (see the module docs).
pub fn code_of(e: &anyhow::Error) -> ExitCode {
    use compliant_skilldb::SkillDbError as Db;
    for cause in e.chain() {
        if let Some(c) = cause.downcast_ref::<Coded>() {
            return c.code;
        }
        if cause.is::<crate::document::ConfigError>() {
            return ExitCode::Usage;
        }
        if cause.is::<compliant_core::DataError>() || cause.is::<compliant_dynamics::ModelError>() {
            return ExitCode::Data;
        }
        if let Some(db) = cause.downcast_ref::<Db>() {
            return match db {
                Db::NotADatabase { .. }
                | Db::ForeignDatabase { .. }
                | Db::NewerSchema { .. }
                | Db::Corrupt { .. }
                | Db::MalformedBundle { .. }
                | Db::BundleVersion { .. }
                | Db::Json { .. }
                | Db::NonFinite { .. }
                | Db::Shape { .. }
                | Db::Sqlite { .. } => ExitCode::Data,
                Db::Io { .. } | Db::Busy { .. } => ExitCode::Failure,
                _ => ExitCode::Usage,
            };
        }
    }
    ExitCode::Usage
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_distinct_and_match_the_table() {
        let codes: Vec<i32> = ExitCode::ALL.iter().map(|c| c.code()).collect();
        assert_eq!(codes, [0, 1, 2, 3, 4, 130]);
        let doc = include_str!("../../../docs/exit-codes.md");
        for c in ExitCode::ALL {
            assert!(doc.contains(&format!("| {} |", c.code())), "docs/exit-codes.md lacks {c:?}");
        }
    }

    #[test]
    fn a_marker_keeps_the_message_and_outer_context_wins() {
        let inner = anyhow::anyhow!("bad.csv:3: not a number");
        let e = with_code(ExitCode::Data, inner).context("compliant fit");
        assert_eq!(format!("{e:#}"), "compliant fit: bad.csv:3: not a number");
        assert_eq!(code_of(&e), ExitCode::Data);
        let outer = with_code(ExitCode::Usage, e);
        assert_eq!(code_of(&outer), ExitCode::Usage);
        assert_eq!(code_of(&anyhow::anyhow!("plain")), ExitCode::Usage);
    }

    #[test]
    fn known_types_have_their_codes() {
        let cfg = crate::document::ConfigError {
            file: "a.toml".into(),
            line: Some(3),
            path: "law.q_s".into(),
            message: "bad".into(),
        };
        assert_eq!(code_of(&anyhow::Error::new(cfg).context("x")), ExitCode::Usage);
        let data = compliant_core::DataError::MissingHeader { path: "d.csv".into() };
        assert_eq!(code_of(&anyhow::Error::new(data)), ExitCode::Data);
        let db = compliant_skilldb::SkillDbError::NotADatabase { path: "x.db".into() };
        assert_eq!(code_of(&anyhow::Error::new(db)), ExitCode::Data);
    }
}
