//! Exit codes of `compliant`.
//!
//! A stand-in with the names of helper safety's scheme (issue 14.4: `ExitCode`, `Coded`,
//! `with_code`, `code_of`), holding only what interrupts and `merge` need; safety's module
//! replaces this file whole.
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success |
//! | 2 | usage or config (the default for an error) |
//! | 4 | trials failed or did not complete (`merge` of missing or incomplete shards) |
//! | 130 | interrupted (SIGINT or SIGTERM); the finished trials are kept |

use std::fmt;

/// What went wrong, as the process's exit status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ExitCode {
    /// 0.
    Success,
    /// 2: usage or config.
    Usage,
    /// 4: trials failed or did not complete.
    TrialFailed,
    /// 130: interrupted by SIGINT or SIGTERM.
    Interrupted,
}

impl ExitCode {
    /// The numeric status.
    pub const fn code(self) -> i32 {
        match self {
            ExitCode::Success => 0,
            ExitCode::Usage => 2,
            ExitCode::TrialFailed => 4,
            ExitCode::Interrupted => 130,
        }
    }
}

/// An error carrying its exit code; displays as the wrapped error.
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

/// The exit code of an error: that of the first [`Coded`] in its chain, else
/// [`ExitCode::Usage`].
pub fn code_of(e: &anyhow::Error) -> ExitCode {
    e.chain().find_map(|c| c.downcast_ref::<Coded>()).map_or(ExitCode::Usage, |c| c.code)
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn the_code_survives_context_and_defaults_to_usage() {
        let e = Err::<(), _>(with_code(ExitCode::Interrupted, anyhow::anyhow!("stopped")))
            .context("running x")
            .unwrap_err();
        assert_eq!(code_of(&e), ExitCode::Interrupted);
        assert_eq!(format!("{e:#}"), "running x: stopped");
        assert_eq!(code_of(&anyhow::anyhow!("plain")), ExitCode::Usage);
    }
}
