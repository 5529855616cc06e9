//! The parametric skill database (paper Algorithm 1: "Create a parametric skill database",
//! "Add the learned parametric vectors/matrices to the skill database").
//!
//! A compliant skill is a set of parameters (eqs 22-23): [`Skill`] holds what phase 1 learns
//! offline (`theta_p` of the DMP, `theta_Fd` of the desired force); a [`Trial`] holds what
//! phase 2 learns online (`theta_KS`, `theta_KD`, `theta_F`, eq 34) with the metrics of the run.
//!
//! # Design
//! - [`SkillStore`] is the small storage trait; [`SqliteStore`] is the embedded default
//!   (bundled SQLite: nothing to install). Another backend implements the same trait.
//! - Parameters are stored as typed arrays (little-endian `f64`, column-major, with their
//!   `rows x cols` shape), never as text, so a round trip is bit-exact.
//! - The schema is versioned (`PRAGMA user_version`, [`SCHEMA_VERSION`]); older databases are
//!   migrated when opened, newer ones are refused without being touched.
//! - Every write is one transaction (`BEGIN IMMEDIATE`, retried while the database is busy), so
//!   parallel sweeps (processes and threads, one store each) never lose or tear rows.
//! - A skill moves between machines and robots as a [`SkillBundle`]: a self-describing JSON
//!   document with a format version.
//! - Nothing deletes a trial implicitly: removing a skill that has trials fails unless the caller
//!   asks for [`TrialPolicy::DeleteTrials`]; the schema enforces it with `ON DELETE RESTRICT`.
//!
//! See `docs/skilldb.md` for the schema, migrations, concurrency and the JSON format.
//!
//! # Example
//! ```
//! use compliant_skilldb::{SkillQuery, SkillStore, SqliteStore};
//! let dir = tempfile::tempdir().unwrap();
//! let store = SqliteStore::open(dir.path().join("skills.db")).unwrap();
//! assert!(store.find_skills(&SkillQuery::default()).unwrap().is_empty());
//! ```

#![warn(missing_docs)]

mod array;
mod bundle;
mod error;
mod skill;
mod sqlite;
mod store;
mod time;
mod trial;

pub use array::{decode_f64_le, encode_f64_le};
pub use bundle::{BUNDLE_FORMAT, BUNDLE_FORMAT_VERSION, SkillBundle};
pub use error::SkillDbError;
pub use skill::{SKILL_FORMAT_VERSION, Skill};
pub use sqlite::{APPLICATION_ID, Durability, OpenOptions, SCHEMA_VERSION, SqliteStore};
pub use store::{
    ImportReport, SkillQuery, SkillStore, SkillSummary, TrialOrder, TrialPolicy, TrialQuery,
};
pub use time::utc_now_rfc3339;
pub use trial::{Metric, Trial, TrialRecord};

use std::path::{Path, PathBuf};

/// Default database path, relative to the working directory: `./compliant.db`.
pub const DEFAULT_DB_PATH: &str = "compliant.db";

/// Environment variable that overrides [`DEFAULT_DB_PATH`] (a `--db` flag overrides both).
pub const DB_PATH_ENV: &str = "COMPLIANT_DB";

/// The database path to use: `flag` if given, else `$COMPLIANT_DB` if set and non-empty, else
/// `./compliant.db`.
pub fn resolve_db_path(flag: Option<&Path>) -> PathBuf {
    if let Some(p) = flag {
        return p.to_path_buf();
    }
    match std::env::var_os(DB_PATH_ENV) {
        Some(v) if !v.is_empty() => PathBuf::from(v),
        _ => PathBuf::from(DEFAULT_DB_PATH),
    }
}
