//! Exit codes of `compliant`.
//!
//! An error that needs a code other than the default carries a [`Coded`] somewhere in its
//! `anyhow` chain (it may be wrapped in context afterwards); [`main`](crate::main) exits with
//! [`code_of`] the error.
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success |
//! | [`USAGE`] (2) | usage or config error (the default for any error) |
//! | [`INPUT`] (3) | input data error |
//! | [`TRIAL`] (4) | trials failed or did not complete (e.g. `merge` of missing or incomplete shards) |
//! | [`INTERRUPTED`] (130) | interrupted by SIGINT or SIGTERM (the finished trials are kept) |

/// Usage or config error: the default for any error.
pub const USAGE: i32 = 2;
/// Input data error.
pub const INPUT: i32 = 3;
/// Trials failed or did not complete.
pub const TRIAL: i32 = 4;
/// Interrupted by SIGINT or SIGTERM.
pub const INTERRUPTED: i32 = 130;

/// An error with its exit code.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct Coded {
    /// The process exit code.
    pub code: i32,
    /// What went wrong.
    pub message: String,
}

/// An error with exit code `code`.
pub fn coded(code: i32, message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(Coded { code, message: message.into() })
}

/// The exit code of an error: that of the first [`Coded`] in its chain, else [`USAGE`].
pub fn code_of(e: &anyhow::Error) -> i32 {
    e.chain().find_map(|c| c.downcast_ref::<Coded>()).map_or(USAGE, |c| c.code)
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn the_code_survives_context_and_defaults_to_usage() {
        let e = Err::<(), _>(coded(INTERRUPTED, "stopped")).context("running x").unwrap_err();
        assert_eq!(code_of(&e), INTERRUPTED);
        assert_eq!(format!("{e:#}"), "running x: stopped");
        assert_eq!(code_of(&anyhow::anyhow!("plain")), USAGE);
    }
}
