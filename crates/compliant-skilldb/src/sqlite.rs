//! The SQLite skill store: schema, migrations, concurrency.

use std::path::{Path, PathBuf};
use std::time::Duration;

use compliant_adapt::LearnedProfiles;
use compliant_core::{CanonicalSystem, ControlSpace};
use compliant_encoder::{FitReport, MotionParams, ProfileParams};
use nalgebra::{DMatrix, DVector};
use rusqlite::{Connection, OpenFlags, OptionalExtension, TransactionBehavior, params};

use crate::array::{encode_f64_le, matrix_from_blob};
use crate::bundle::{validate_skill, validate_trial};
use crate::error::check_name;
use crate::store::{ImportReport, SkillQuery, SkillSummary, TrialOrder, TrialPolicy, TrialQuery};
use crate::{
    BUNDLE_FORMAT, BUNDLE_FORMAT_VERSION, Metric, Skill, SkillBundle, SkillDbError, SkillStore,
    Trial, TrialRecord, utc_now_rfc3339,
};

/// Schema version written by this build (`PRAGMA user_version`). Version history:
/// - 1: skills, skill_arrays, tags, trials, trial_arrays, trial_metrics, schema_history.
/// - 2: `trials.sweep` and its index (the trials of a sweep).
/// - 3: joint-space force metrics in N m: `force_rmse_<joint>_n` of trials of joint-space skills
///   renamed `force_rmse_<joint>_nm` (they were joint torques labelled N).
pub const SCHEMA_VERSION: i64 = 3;

/// `PRAGMA application_id` of a skill database (`"Cmpl"` in ASCII), so that the file can be
/// told apart from other SQLite files (`file(1)` shows it too).
pub const APPLICATION_ID: i32 = 0x436d_706c;

/// Schema version 1 (frozen: a migration may only add to it).
const SCHEMA_V1: &str = "
CREATE TABLE schema_history (
    version INTEGER PRIMARY KEY,
    applied TEXT NOT NULL
);
CREATE TABLE skills (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    task TEXT NOT NULL,
    robot TEXT NOT NULL,
    space TEXT NOT NULL CHECK (space IN ('task', 'joint')),
    dofs TEXT NOT NULL,
    n_dofs INTEGER NOT NULL CHECK (n_dofs > 0),
    n_basis INTEGER NOT NULL CHECK (n_basis >= 0),
    alpha_s REAL NOT NULL,
    basis TEXT NOT NULL,
    encoder TEXT NOT NULL,
    force_encoder TEXT NOT NULL,
    motion_encoder TEXT NOT NULL,
    duration REAL NOT NULL,
    fit_dofs TEXT NOT NULL,
    format_version INTEGER NOT NULL,
    created TEXT NOT NULL,
    source_hash TEXT NOT NULL,
    recorded TEXT NOT NULL
);
CREATE INDEX skills_by_task ON skills (task);
CREATE INDEX skills_by_robot ON skills (robot);
CREATE TABLE skill_arrays (
    skill_id INTEGER NOT NULL REFERENCES skills (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    rows INTEGER NOT NULL CHECK (rows >= 0),
    cols INTEGER NOT NULL CHECK (cols >= 0),
    data BLOB NOT NULL CHECK (length(data) = 8 * rows * cols),
    PRIMARY KEY (skill_id, name)
) WITHOUT ROWID;
CREATE TABLE tags (
    skill_id INTEGER NOT NULL REFERENCES skills (id) ON DELETE CASCADE,
    tag TEXT NOT NULL,
    PRIMARY KEY (skill_id, tag)
) WITHOUT ROWID;
CREATE INDEX tags_by_tag ON tags (tag);
CREATE TABLE trials (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    skill_id INTEGER NOT NULL REFERENCES skills (id) ON DELETE RESTRICT,
    condition TEXT NOT NULL,
    seed INTEGER NOT NULL,
    law TEXT,
    robot TEXT,
    output TEXT,
    started TEXT NOT NULL,
    finished TEXT NOT NULL,
    recorded TEXT NOT NULL
);
CREATE INDEX trials_by_skill ON trials (skill_id, id);
CREATE TABLE trial_arrays (
    trial_id INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    rows INTEGER NOT NULL CHECK (rows >= 0),
    cols INTEGER NOT NULL CHECK (cols >= 0),
    data BLOB NOT NULL CHECK (length(data) = 8 * rows * cols),
    PRIMARY KEY (trial_id, name)
) WITHOUT ROWID;
CREATE TABLE trial_metrics (
    trial_id INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    kind TEXT NOT NULL CHECK (kind IN ('number', 'bool')),
    value REAL,
    bits INTEGER NOT NULL,
    PRIMARY KEY (trial_id, name)
) WITHOUT ROWID;
";

/// Migrations: `MIGRATIONS[i]` takes version `i + 1` to `i + 2`.
const MIGRATIONS: &[&str] = &[
    "
ALTER TABLE trials ADD COLUMN sweep TEXT;
CREATE INDEX trials_by_sweep ON trials (sweep, id);
",
    "
UPDATE trial_metrics SET name = substr(name, 1, length(name) - 2) || '_nm'
WHERE name LIKE 'force\\_rmse\\_%\\_n' ESCAPE '\\'
  AND trial_id IN (SELECT t.id FROM trials t JOIN skills s ON s.id = t.skill_id
                   WHERE s.space = 'joint');
",
];

/// How hard a commit is pushed to disk.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Durability {
    /// `synchronous = NORMAL` (WAL): a committed trial survives a crash or SIGKILL of the
    /// process; after a power loss or OS crash the last commits may be rolled back (never
    /// torn). No fsync per commit, which keeps an insert well under a millisecond.
    #[default]
    Normal,
    /// `synchronous = FULL`: every commit is fsynced; survives power loss too; an insert costs
    /// one fsync of the disk.
    Full,
}

/// How to open a [`SqliteStore`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OpenOptions {
    /// Create the database if the file does not exist (default `true`).
    pub create: bool,
    /// How long SQLite itself waits on a locked database before reporting it busy
    /// (default 5 s).
    pub busy_timeout: Duration,
    /// How many times a write (or the open) is retried after SQLite reported the database
    /// busy (default 20, with exponential backoff from 1 ms to 100 ms).
    pub retries: u32,
    /// Commit durability (default [`Durability::Normal`]).
    pub durability: Durability,
}

impl Default for OpenOptions {
    fn default() -> Self {
        Self {
            create: true,
            busy_timeout: Duration::from_secs(5),
            retries: 20,
            durability: Durability::Normal,
        }
    }
}

/// A skill database in one SQLite file (WAL mode, foreign keys on).
///
/// One `SqliteStore` per thread: the connection is `Send` but not shared. Any number of
/// processes and threads may open the same file; writes serialize on SQLite's write lock
/// (`BEGIN IMMEDIATE`, busy timeout, then retries with backoff).
#[derive(Debug)]
pub struct SqliteStore {
    conn: Connection,
    path: PathBuf,
    opts: OpenOptions,
}

fn is_busy(e: &SkillDbError) -> bool {
    matches!(
        e,
        SkillDbError::Sqlite {
            source: rusqlite::Error::SqliteFailure(f, _),
            ..
        } if matches!(
            f.code,
            rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked
        )
    )
}

/// Backoff before retry `attempt` (0-based): 1, 2, 4, ... ms capped at 100 ms, with jitter so
/// that writers that collided do not collide again.
fn backoff(attempt: u32) -> Duration {
    let base = 1u64 << attempt.min(7);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let jitter = u64::from(nanos % 1000) * base / 1000;
    Duration::from_millis((base + jitter).min(100))
}

impl SqliteStore {
    /// Open (creating it if needed) the database at `path` with default options.
    ///
    /// # Errors
    /// [`SkillDbError::NotADatabase`], [`SkillDbError::ForeignDatabase`],
    /// [`SkillDbError::NewerSchema`] (the file is left unchanged in all three cases), and
    /// SQLite or I/O errors.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, SkillDbError> {
        Self::open_with(path, &OpenOptions::default())
    }

    /// Open an existing database; [`SkillDbError::Missing`] if there is none.
    ///
    /// # Errors
    /// As [`SqliteStore::open`], plus [`SkillDbError::Missing`].
    pub fn open_existing(path: impl AsRef<Path>) -> Result<Self, SkillDbError> {
        Self::open_with(path, &OpenOptions { create: false, ..OpenOptions::default() })
    }

    /// Open with explicit options. Migrates an older schema to [`SCHEMA_VERSION`] in one
    /// transaction.
    ///
    /// # Errors
    /// As [`SqliteStore::open`].
    pub fn open_with(path: impl AsRef<Path>, opts: &OpenOptions) -> Result<Self, SkillDbError> {
        let path = path.as_ref().to_path_buf();
        let exists = check_header(&path)?;
        if !exists && !opts.create {
            return Err(SkillDbError::Missing { path });
        }
        if exists {
            // NOTE: inspect through a read-only connection first, so that a file we refuse
            // is never written (a read-write close could checkpoint a WAL into it).
            check_identity(&path, opts)?;
        }
        let conn = Connection::open_with_flags(
            &path,
            OpenFlags::SQLITE_OPEN_READ_WRITE
                | OpenFlags::SQLITE_OPEN_CREATE
                | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(SkillDbError::sqlite("opening the database"))?;
        conn.busy_timeout(opts.busy_timeout)
            .map_err(SkillDbError::sqlite("setting the busy timeout"))?;
        let mut store = Self { conn, path, opts: opts.clone() };
        store.with_retry("enabling WAL", |c| {
            let mode: String = c
                .query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0))
                .map_err(SkillDbError::sqlite("enabling WAL"))?;
            if !mode.eq_ignore_ascii_case("wal") {
                return Err(SkillDbError::Corrupt {
                    what: format!("could not switch to WAL journal mode (got {mode})"),
                });
            }
            Ok(())
        })?;
        let sync = match opts.durability {
            Durability::Normal => "NORMAL",
            Durability::Full => "FULL",
        };
        store
            .conn
            .pragma_update(None, "synchronous", sync)
            .map_err(SkillDbError::sqlite("setting synchronous"))?;
        store
            .conn
            .pragma_update(None, "foreign_keys", true)
            .map_err(SkillDbError::sqlite("enabling foreign keys"))?;
        let path = store.path.clone();
        store.with_retry("migrating the schema", |c| migrate(c, &path))?;
        Ok(store)
    }

    /// The file this store is on.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The schema version of the open database (equal to [`SCHEMA_VERSION`] after open).
    ///
    /// # Errors
    /// SQLite errors.
    pub fn schema_version(&self) -> Result<i64, SkillDbError> {
        self.conn
            .pragma_query_value(None, "user_version", |r| r.get(0))
            .map_err(SkillDbError::sqlite("reading user_version"))
    }

    /// `PRAGMA integrity_check` and `PRAGMA foreign_key_check`: an empty list means the
    /// database is sound; otherwise the problems SQLite reports.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn check_integrity(&self) -> Result<Vec<String>, SkillDbError> {
        let mut problems = Vec::new();
        let mut st = self
            .conn
            .prepare("PRAGMA integrity_check")
            .map_err(SkillDbError::sqlite("integrity_check"))?;
        let rows = st
            .query_map([], |r| r.get::<_, String>(0))
            .map_err(SkillDbError::sqlite("integrity_check"))?;
        for r in rows {
            let r = r.map_err(SkillDbError::sqlite("integrity_check"))?;
            if r != "ok" {
                problems.push(r);
            }
        }
        let mut st = self
            .conn
            .prepare("PRAGMA foreign_key_check")
            .map_err(SkillDbError::sqlite("foreign_key_check"))?;
        let rows = st
            .query_map([], |r| {
                Ok(format!(
                    "foreign key violation in {} row {:?}",
                    r.get::<_, String>(0)?,
                    r.get::<_, Option<i64>>(1)?
                ))
            })
            .map_err(SkillDbError::sqlite("foreign_key_check"))?;
        for r in rows {
            problems.push(r.map_err(SkillDbError::sqlite("foreign_key_check"))?);
        }
        Ok(problems)
    }

    /// Run `f`, retrying (with backoff) while SQLite reports the database busy or locked.
    fn with_retry<T>(
        &mut self,
        context: &'static str,
        mut f: impl FnMut(&mut Connection) -> Result<T, SkillDbError>,
    ) -> Result<T, SkillDbError> {
        let mut attempt = 0;
        loop {
            match f(&mut self.conn) {
                Err(e) if is_busy(&e) => {
                    if attempt >= self.opts.retries {
                        return Err(SkillDbError::Busy { context, attempts: attempt + 1 });
                    }
                    std::thread::sleep(backoff(attempt));
                    attempt += 1;
                }
                other => return other,
            }
        }
    }

    /// Run `f` in one `BEGIN IMMEDIATE` transaction (committed if `f` succeeds), retried
    /// while busy.
    fn write<T>(
        &mut self,
        context: &'static str,
        mut f: impl FnMut(&rusqlite::Transaction<'_>) -> Result<T, SkillDbError>,
    ) -> Result<T, SkillDbError> {
        self.with_retry(context, |c| {
            let tx = c
                .transaction_with_behavior(TransactionBehavior::Immediate)
                .map_err(SkillDbError::sqlite("beginning a write transaction"))?;
            let out = f(&tx)?;
            tx.commit().map_err(SkillDbError::sqlite("committing a write transaction"))?;
            Ok(out)
        })
    }

    /// Run `f` in one read transaction (a consistent snapshot).
    fn read<T>(
        &self,
        f: impl FnOnce(&Connection) -> Result<T, SkillDbError>,
    ) -> Result<T, SkillDbError> {
        let tx = self
            .conn
            .unchecked_transaction()
            .map_err(SkillDbError::sqlite("beginning a read transaction"))?;
        let out = f(&tx)?;
        tx.finish().map_err(SkillDbError::sqlite("ending a read transaction"))?;
        Ok(out)
    }
}

/// `Ok(true)` if `path` exists and is non-empty (to be inspected by SQLite), `Ok(false)` if it
/// does not exist or is empty (a new database), [`SkillDbError::NotADatabase`] for a directory.
///
/// NOTE: only `stat`, never `open`: closing any descriptor of the database file drops every
/// POSIX lock this process holds on it, including the locks of other threads' connections,
/// which lets another process write concurrently and corrupts the database ("How To Corrupt
/// An SQLite Database File", sec. 2.2). The header is checked by SQLite itself, read-only.
fn check_header(path: &Path) -> Result<bool, SkillDbError> {
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(false),
        Err(source) => {
            return Err(SkillDbError::Io { path: path.to_path_buf(), source });
        }
    };
    if !meta.is_file() {
        return Err(SkillDbError::NotADatabase { path: path.to_path_buf() });
    }
    Ok(meta.len() > 0)
}

/// Through a read-only connection: refuse another application's database and a newer schema.
fn check_identity(path: &Path, opts: &OpenOptions) -> Result<(), SkillDbError> {
    let ro = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(SkillDbError::sqlite("opening the database read-only"))?;
    ro.busy_timeout(opts.busy_timeout).map_err(SkillDbError::sqlite("setting the busy timeout"))?;
    let (app, version, tables) = identity(&ro).map_err(|e| match e {
        SkillDbError::Sqlite { source: rusqlite::Error::SqliteFailure(f, _), .. }
            if f.code == rusqlite::ErrorCode::NotADatabase =>
        {
            SkillDbError::NotADatabase { path: path.to_path_buf() }
        }
        other => other,
    })?;
    drop(ro);
    classify(path, app, version, tables)
}

/// `(application_id, user_version, number of tables and views)`.
fn identity(c: &Connection) -> Result<(i32, i64, i64), SkillDbError> {
    let app: i32 = c
        .pragma_query_value(None, "application_id", |r| r.get(0))
        .map_err(SkillDbError::sqlite("reading application_id"))?;
    let version: i64 = c
        .pragma_query_value(None, "user_version", |r| r.get(0))
        .map_err(SkillDbError::sqlite("reading user_version"))?;
    let tables: i64 = c
        .query_row("SELECT count(*) FROM sqlite_master WHERE type IN ('table', 'view')", [], |r| {
            r.get(0)
        })
        .map_err(SkillDbError::sqlite("listing tables"))?;
    Ok((app, version, tables))
}

fn classify(path: &Path, app: i32, version: i64, tables: i64) -> Result<(), SkillDbError> {
    let ours = app == APPLICATION_ID;
    let blank = app == 0 && version == 0 && tables == 0;
    if !ours && !blank {
        return Err(SkillDbError::ForeignDatabase {
            path: path.to_path_buf(),
            application_id: app,
            tables,
        });
    }
    if version > SCHEMA_VERSION {
        return Err(SkillDbError::NewerSchema {
            path: path.to_path_buf(),
            found: version,
            supported: SCHEMA_VERSION,
        });
    }
    Ok(())
}

/// Bring the schema to [`SCHEMA_VERSION`] in one immediate transaction (checked again inside
/// it: another process may have migrated meanwhile).
fn migrate(c: &mut Connection, path: &Path) -> Result<(), SkillDbError> {
    let ctx = SkillDbError::sqlite("migrating the schema");
    let tx = c
        .transaction_with_behavior(TransactionBehavior::Immediate)
        .map_err(SkillDbError::sqlite("migrating the schema"))?;
    let (app, mut version, tables) = identity(&tx)?;
    classify(path, app, version, tables)?;
    if version == SCHEMA_VERSION {
        return Ok(()); // dropping `tx` rolls back the (empty) transaction
    }
    let now = utc_now_rfc3339();
    if version == 0 {
        tx.execute_batch(SCHEMA_V1).map_err(ctx)?;
        tx.pragma_update(None, "application_id", APPLICATION_ID)
            .map_err(SkillDbError::sqlite("setting application_id"))?;
        tx.execute("INSERT INTO schema_history (version, applied) VALUES (1, ?1)", params![now])
            .map_err(SkillDbError::sqlite("recording schema version 1"))?;
        version = 1;
    }
    while version < SCHEMA_VERSION {
        let step = MIGRATIONS[(version - 1) as usize];
        tx.execute_batch(step).map_err(SkillDbError::sqlite("applying a schema migration"))?;
        version += 1;
        tx.execute(
            "INSERT INTO schema_history (version, applied) VALUES (?1, ?2)",
            params![version, now],
        )
        .map_err(SkillDbError::sqlite("recording a schema migration"))?;
    }
    tx.pragma_update(None, "user_version", version)
        .map_err(SkillDbError::sqlite("setting user_version"))?;
    tx.commit().map_err(SkillDbError::sqlite("committing the migration"))
}

fn space_str(s: ControlSpace) -> &'static str {
    match s {
        ControlSpace::Task => "task",
        ControlSpace::Joint => "joint",
    }
}

fn space_parse(s: &str) -> Result<ControlSpace, SkillDbError> {
    match s {
        "task" => Ok(ControlSpace::Task),
        "joint" => Ok(ControlSpace::Joint),
        other => Err(SkillDbError::Corrupt { what: format!("unknown control space {other:?}") }),
    }
}

fn to_json<T: serde::Serialize>(what: &str, v: &T) -> Result<String, SkillDbError> {
    serde_json::to_string(v)
        .map_err(|source| SkillDbError::Json { context: format!("writing {what}"), source })
}

fn from_json<T: serde::de::DeserializeOwned>(what: &str, s: &str) -> Result<T, SkillDbError> {
    serde_json::from_str(s).map_err(|e| SkillDbError::Corrupt { what: format!("{what}: {e}") })
}

fn skill_id(c: &Connection, name: &str) -> Result<Option<(i64, usize)>, SkillDbError> {
    c.prepare_cached("SELECT id, n_dofs FROM skills WHERE name = ?1")
        .and_then(|mut st| {
            st.query_row(params![name], |r| Ok((r.get(0)?, r.get::<_, i64>(1)? as usize)))
                .optional()
        })
        .map_err(SkillDbError::sqlite("looking up a skill"))
}

fn require_skill(c: &Connection, name: &str) -> Result<(i64, usize), SkillDbError> {
    skill_id(c, name)?.ok_or_else(|| SkillDbError::SkillNotFound { name: name.to_string() })
}

fn put_array(
    c: &Connection,
    table_sql: &'static str,
    owner: i64,
    name: &str,
    m: &DMatrix<f64>,
) -> Result<(), SkillDbError> {
    c.prepare_cached(table_sql)
        .and_then(|mut st| {
            st.execute(params![
                owner,
                name,
                m.nrows() as i64,
                m.ncols() as i64,
                encode_f64_le(m.as_slice())
            ])
        })
        .map_err(SkillDbError::sqlite("storing an array"))?;
    Ok(())
}

const PUT_SKILL_ARRAY: &str =
    "INSERT INTO skill_arrays (skill_id, name, rows, cols, data) VALUES (?1, ?2, ?3, ?4, ?5)";
const PUT_TRIAL_ARRAY: &str =
    "INSERT INTO trial_arrays (trial_id, name, rows, cols, data) VALUES (?1, ?2, ?3, ?4, ?5)";

/// Arrays of one owner, by name.
fn get_arrays(
    c: &Connection,
    sql: &'static str,
    owner: i64,
    what: &str,
) -> Result<std::collections::HashMap<String, DMatrix<f64>>, SkillDbError> {
    let mut st = c.prepare_cached(sql).map_err(SkillDbError::sqlite("reading arrays"))?;
    let rows = st
        .query_map(params![owner], |r| {
            Ok((
                r.get::<_, String>(0)?,
                r.get::<_, i64>(1)?,
                r.get::<_, i64>(2)?,
                r.get::<_, Vec<u8>>(3)?,
            ))
        })
        .map_err(SkillDbError::sqlite("reading arrays"))?;
    let mut out = std::collections::HashMap::new();
    for row in rows {
        let (name, r, c, data) = row.map_err(SkillDbError::sqlite("reading arrays"))?;
        let m = matrix_from_blob(&format!("{what} {name}"), r, c, &data)?;
        out.insert(name, m);
    }
    Ok(out)
}

fn take(
    arrays: &mut std::collections::HashMap<String, DMatrix<f64>>,
    what: &str,
    name: &str,
) -> Result<DMatrix<f64>, SkillDbError> {
    arrays
        .remove(name)
        .ok_or_else(|| SkillDbError::Corrupt { what: format!("{what}: array {name} is missing") })
}

fn column(m: DMatrix<f64>, what: &str) -> Result<DVector<f64>, SkillDbError> {
    if m.ncols() != 1 {
        return Err(SkillDbError::Corrupt {
            what: format!("{what}: expected a column, got {}x{}", m.nrows(), m.ncols()),
        });
    }
    Ok(DVector::from_column_slice(m.as_slice()))
}

fn insert_skill(c: &Connection, s: &Skill, tags: &[String]) -> Result<i64, SkillDbError> {
    if skill_id(c, &s.name)?.is_some() {
        return Err(SkillDbError::SkillExists { name: s.name.clone() });
    }
    let dofs = to_json("dofs", &s.dofs)?;
    let basis = to_json("basis", &s.basis)?;
    let encoder = to_json("encoder", &s.encoder)?;
    let force_encoder = to_json("force_encoder", &s.force_encoder)?;
    let fit_dofs = to_json("fit.dofs", &s.fit.dofs)?;
    c.prepare_cached(
        "INSERT INTO skills (name, task, robot, space, dofs, n_dofs, n_basis, alpha_s, basis,
             encoder, force_encoder, motion_encoder, duration, fit_dofs, format_version,
             created, source_hash, recorded)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18)",
    )
    .and_then(|mut st| {
        st.execute(params![
            s.name,
            s.task,
            s.robot,
            space_str(s.space),
            dofs,
            s.dofs.len() as i64,
            s.force.weights.ncols() as i64,
            s.phase.alpha_s,
            basis,
            encoder,
            force_encoder,
            s.motion.encoder,
            s.motion.duration,
            fit_dofs,
            i64::from(s.format_version),
            s.created,
            s.source_hash,
            utc_now_rfc3339(),
        ])
    })
    .map_err(SkillDbError::sqlite("storing a skill"))?;
    let id = c.last_insert_rowid();
    let m = s.dofs.len();
    put_array(c, PUT_SKILL_ARRAY, id, "theta_p", &s.motion.weights)?;
    put_array(
        c,
        PUT_SKILL_ARRAY,
        id,
        "start",
        &DMatrix::from_column_slice(m, 1, s.motion.start.as_slice()),
    )?;
    put_array(
        c,
        PUT_SKILL_ARRAY,
        id,
        "goal",
        &DMatrix::from_column_slice(m, 1, s.motion.goal.as_slice()),
    )?;
    put_array(c, PUT_SKILL_ARRAY, id, "theta_fd", &s.force.weights)?;
    put_array(
        c,
        PUT_SKILL_ARRAY,
        id,
        "fit_rmse",
        &DMatrix::from_column_slice(s.fit.rmse.len(), 1, &s.fit.rmse),
    )?;
    insert_tags(c, id, tags)?;
    Ok(id)
}

fn insert_tags(c: &Connection, skill: i64, tags: &[String]) -> Result<(), SkillDbError> {
    for t in tags {
        check_name("tag", t)?;
        c.prepare_cached("INSERT OR IGNORE INTO tags (skill_id, tag) VALUES (?1, ?2)")
            .and_then(|mut st| st.execute(params![skill, t]))
            .map_err(SkillDbError::sqlite("storing a tag"))?;
    }
    Ok(())
}

fn load_skill(c: &Connection, name: &str) -> Result<Option<Skill>, SkillDbError> {
    type Row = (
        i64,
        String,
        String,
        String,
        String,
        f64,
        String,
        String,
        String,
        String,
        f64,
        String,
        i64,
        String,
        String,
    );
    let row: Option<Row> = c
        .prepare_cached(
            "SELECT id, task, robot, space, dofs, alpha_s, basis, encoder, force_encoder,
                    motion_encoder, duration, fit_dofs, format_version, created, source_hash
             FROM skills WHERE name = ?1",
        )
        .and_then(|mut st| {
            st.query_row(params![name], |r| {
                Ok((
                    r.get(0)?,
                    r.get(1)?,
                    r.get(2)?,
                    r.get(3)?,
                    r.get(4)?,
                    r.get(5)?,
                    r.get(6)?,
                    r.get(7)?,
                    r.get(8)?,
                    r.get(9)?,
                    r.get(10)?,
                    r.get(11)?,
                    r.get(12)?,
                    r.get(13)?,
                    r.get(14)?,
                ))
            })
            .optional()
        })
        .map_err(SkillDbError::sqlite("reading a skill"))?;
    let Some((
        id,
        task,
        robot,
        space,
        dofs,
        alpha_s,
        basis,
        encoder,
        force_encoder,
        motion_encoder,
        duration,
        fit_dofs,
        format_version,
        created,
        source_hash,
    )) = row
    else {
        return Ok(None);
    };
    let what = format!("skill `{name}`");
    let mut arrays = get_arrays(
        c,
        "SELECT name, rows, cols, data FROM skill_arrays WHERE skill_id = ?1",
        id,
        &what,
    )?;
    let weights = take(&mut arrays, &what, "theta_p")?;
    let start = column(take(&mut arrays, &what, "start")?, &what)?;
    let goal = column(take(&mut arrays, &what, "goal")?, &what)?;
    let theta_fd = take(&mut arrays, &what, "theta_fd")?;
    let rmse = column(take(&mut arrays, &what, "fit_rmse")?, &what)?;
    Ok(Some(Skill {
        format_version: u32::try_from(format_version).map_err(|_| SkillDbError::Corrupt {
            what: format!("{what}: format_version {format_version}"),
        })?,
        name: name.to_string(),
        task,
        robot,
        space: space_parse(&space)?,
        dofs: from_json("dofs", &dofs)?,
        phase: CanonicalSystem { alpha_s },
        basis: from_json("basis", &basis)?,
        encoder: from_json("encoder", &encoder)?,
        force_encoder: from_json("force_encoder", &force_encoder)?,
        motion: MotionParams { encoder: motion_encoder, weights, start, goal, duration },
        force: ProfileParams { weights: theta_fd },
        fit: FitReport { dofs: from_json("fit_dofs", &fit_dofs)?, rmse: rmse.as_slice().to_vec() },
        created,
        source_hash,
    }))
}

fn load_tags(c: &Connection, skill: i64) -> Result<Vec<String>, SkillDbError> {
    let mut st = c
        .prepare_cached("SELECT tag FROM tags WHERE skill_id = ?1 ORDER BY tag")
        .map_err(SkillDbError::sqlite("reading tags"))?;
    let rows =
        st.query_map(params![skill], |r| r.get(0)).map_err(SkillDbError::sqlite("reading tags"))?;
    rows.collect::<Result<_, _>>().map_err(SkillDbError::sqlite("reading tags"))
}

fn insert_trial(c: &Connection, t: &Trial, index: usize) -> Result<i64, SkillDbError> {
    let (skill, m) = require_skill(c, &t.skill)?;
    validate_trial(t, m, index)?;
    c.prepare_cached(
        "INSERT INTO trials (skill_id, sweep, condition, seed, law, robot, output, started,
             finished, recorded)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
    )
    .and_then(|mut st| {
        st.execute(params![
            skill,
            t.sweep,
            t.condition,
            // Bit-exact: u64 seeds above i64::MAX come back as the same bits.
            t.seed as i64,
            t.law,
            t.robot,
            t.output,
            t.started,
            t.finished,
            utc_now_rfc3339(),
        ])
    })
    .map_err(SkillDbError::sqlite("storing a trial"))?;
    let id = c.last_insert_rowid();
    if let Some(l) = &t.learned {
        put_array(c, PUT_TRIAL_ARRAY, id, "theta_ks", &l.theta_ks)?;
        put_array(c, PUT_TRIAL_ARRAY, id, "theta_kd", &l.theta_kd)?;
        put_array(c, PUT_TRIAL_ARRAY, id, "theta_f", &l.theta_f)?;
    }
    let mut st = c
        .prepare_cached(
            "INSERT INTO trial_metrics (trial_id, name, kind, value, bits)
             VALUES (?1, ?2, ?3, ?4, ?5)",
        )
        .map_err(SkillDbError::sqlite("storing metrics"))?;
    for (name, v) in &t.metrics {
        // `value` is for SQL queries (SQLite turns NaN into NULL and -0.0 into 0); `bits`,
        // the IEEE 754 pattern, is what is read back, bit-exactly.
        let (kind, value, bits) = match *v {
            Metric::Number(x) => {
                ("number", if x.is_nan() { None } else { Some(x) }, x.to_bits() as i64)
            }
            Metric::Bool(b) => ("bool", Some(f64::from(u8::from(b))), i64::from(b)),
        };
        st.execute(params![id, name, kind, value, bits])
            .map_err(SkillDbError::sqlite("storing metrics"))?;
    }
    Ok(id)
}

fn load_trial_parts(
    c: &Connection,
    id: i64,
) -> Result<(Option<LearnedProfiles>, std::collections::BTreeMap<String, Metric>), SkillDbError> {
    let what = format!("trial {id}");
    let mut arrays = get_arrays(
        c,
        "SELECT name, rows, cols, data FROM trial_arrays WHERE trial_id = ?1",
        id,
        &what,
    )?;
    let learned = if arrays.is_empty() {
        None
    } else {
        Some(LearnedProfiles {
            theta_ks: take(&mut arrays, &what, "theta_ks")?,
            theta_kd: take(&mut arrays, &what, "theta_kd")?,
            theta_f: take(&mut arrays, &what, "theta_f")?,
        })
    };
    let mut st = c
        .prepare_cached("SELECT name, kind, bits FROM trial_metrics WHERE trial_id = ?1")
        .map_err(SkillDbError::sqlite("reading metrics"))?;
    let rows = st
        .query_map(params![id], |r| {
            Ok((r.get::<_, String>(0)?, r.get::<_, String>(1)?, r.get::<_, i64>(2)?))
        })
        .map_err(SkillDbError::sqlite("reading metrics"))?;
    let mut metrics = std::collections::BTreeMap::new();
    for row in rows {
        let (name, kind, bits) = row.map_err(SkillDbError::sqlite("reading metrics"))?;
        let m = match (kind.as_str(), bits) {
            ("number", b) => Metric::Number(f64::from_bits(b as u64)),
            ("bool", 0 | 1) => Metric::Bool(bits == 1),
            _ => {
                return Err(SkillDbError::Corrupt {
                    what: format!("{what}: metric {name} of kind {kind} with bits {bits}"),
                });
            }
        };
        metrics.insert(name, m);
    }
    Ok((learned, metrics))
}

impl SkillStore for SqliteStore {
    fn add_skill(&mut self, skill: &Skill, tags: &[String]) -> Result<(), SkillDbError> {
        validate_skill(skill)?;
        for t in tags {
            check_name("tag", t)?;
        }
        self.write("storing a skill", |tx| insert_skill(tx, skill, tags).map(|_| ()))
    }

    fn ensure_skill(&mut self, skill: &Skill, tags: &[String]) -> Result<bool, SkillDbError> {
        validate_skill(skill)?;
        for t in tags {
            check_name("tag", t)?;
        }
        // One immediate transaction: the check and the insert cannot interleave with another
        // writer's.
        self.write("storing a skill", |tx| {
            let stored: Option<String> = tx
                .query_row(
                    "SELECT source_hash FROM skills WHERE name = ?1",
                    params![skill.name],
                    |r| r.get(0),
                )
                .optional()
                .map_err(SkillDbError::sqlite("looking up a skill"))?;
            match stored {
                None => insert_skill(tx, skill, tags).map(|_| true),
                Some(h) if h == skill.source_hash => Ok(false),
                Some(_) => Err(SkillDbError::SkillExists { name: skill.name.clone() }),
            }
        })
    }

    fn skill(&self, name: &str) -> Result<Option<Skill>, SkillDbError> {
        self.read(|c| load_skill(c, name))
    }

    fn find_skills(&self, q: &SkillQuery) -> Result<Vec<SkillSummary>, SkillDbError> {
        self.read(|c| {
            let mut sql = String::from(
                "SELECT s.id, s.name, s.task, s.robot, s.space, s.dofs, s.n_basis, s.created,
                        (SELECT count(*) FROM trials t WHERE t.skill_id = s.id)
                 FROM skills s WHERE 1",
            );
            let mut args: Vec<&str> = Vec::new();
            for (col, v) in [("s.name", &q.name), ("s.task", &q.task), ("s.robot", &q.robot)] {
                if let Some(v) = v {
                    args.push(v);
                    sql.push_str(&format!(" AND {col} = ?{}", args.len()));
                }
            }
            if let Some(tag) = &q.tag {
                args.push(tag);
                sql.push_str(&format!(
                    " AND EXISTS (SELECT 1 FROM tags g WHERE g.skill_id = s.id AND g.tag = ?{})",
                    args.len()
                ));
            }
            sql.push_str(" ORDER BY s.name");
            let mut st = c.prepare(&sql).map_err(SkillDbError::sqlite("listing skills"))?;
            let rows = st
                .query_map(rusqlite::params_from_iter(args.iter()), |r| {
                    Ok((
                        r.get::<_, i64>(0)?,
                        r.get::<_, String>(1)?,
                        r.get::<_, String>(2)?,
                        r.get::<_, String>(3)?,
                        r.get::<_, String>(4)?,
                        r.get::<_, String>(5)?,
                        r.get::<_, i64>(6)?,
                        r.get::<_, String>(7)?,
                        r.get::<_, i64>(8)?,
                    ))
                })
                .map_err(SkillDbError::sqlite("listing skills"))?;
            let mut out = Vec::new();
            for row in rows {
                let (id, name, task, robot, space, dofs, n_basis, created, trials) =
                    row.map_err(SkillDbError::sqlite("listing skills"))?;
                out.push(SkillSummary {
                    tags: load_tags(c, id)?,
                    name,
                    task,
                    robot,
                    space: space_parse(&space)?,
                    dofs: from_json("dofs", &dofs)?,
                    n_basis: n_basis.max(0) as usize,
                    created,
                    trials,
                });
            }
            Ok(out)
        })
    }

    fn tags(&self, skill: &str) -> Result<Vec<String>, SkillDbError> {
        self.read(|c| {
            let (id, _) = require_skill(c, skill)?;
            load_tags(c, id)
        })
    }

    fn add_tags(&mut self, skill: &str, tags: &[String]) -> Result<(), SkillDbError> {
        self.write("tagging a skill", |tx| {
            let (id, _) = require_skill(tx, skill)?;
            insert_tags(tx, id, tags)
        })
    }

    fn remove_tags(&mut self, skill: &str, tags: &[String]) -> Result<(), SkillDbError> {
        self.write("untagging a skill", |tx| {
            let (id, _) = require_skill(tx, skill)?;
            for t in tags {
                tx.execute("DELETE FROM tags WHERE skill_id = ?1 AND tag = ?2", params![id, t])
                    .map_err(SkillDbError::sqlite("removing a tag"))?;
            }
            Ok(())
        })
    }

    fn add_trials(&mut self, trials: &[Trial]) -> Result<Vec<i64>, SkillDbError> {
        self.write("storing trials", |tx| {
            trials.iter().enumerate().map(|(i, t)| insert_trial(tx, t, i)).collect()
        })
    }

    fn trials(&self, q: &TrialQuery) -> Result<Vec<TrialRecord>, SkillDbError> {
        self.read(|c| {
            let mut sql = String::from(
                "SELECT t.id, s.name, t.sweep, t.condition, t.seed, t.law, t.robot, t.output,
                        t.started, t.finished, t.recorded
                 FROM trials t JOIN skills s ON s.id = t.skill_id WHERE 1",
            );
            let mut args: Vec<&str> = Vec::new();
            for (col, v) in
                [("s.name", &q.skill), ("t.sweep", &q.sweep), ("t.condition", &q.condition)]
            {
                if let Some(v) = v {
                    args.push(v);
                    sql.push_str(&format!(" AND {col} = ?{}", args.len()));
                }
            }
            sql.push_str(match q.order {
                TrialOrder::OldestFirst => " ORDER BY t.id ASC",
                TrialOrder::NewestFirst => " ORDER BY t.id DESC",
            });
            if let Some(n) = q.limit {
                sql.push_str(&format!(" LIMIT {n}"));
            }
            let mut st = c.prepare(&sql).map_err(SkillDbError::sqlite("listing trials"))?;
            let rows = st
                .query_map(rusqlite::params_from_iter(args.iter()), |r| {
                    Ok((
                        r.get::<_, i64>(0)?,
                        r.get::<_, String>(10)?,
                        Trial {
                            skill: r.get(1)?,
                            sweep: r.get(2)?,
                            condition: r.get(3)?,
                            seed: r.get::<_, i64>(4)? as u64,
                            law: r.get(5)?,
                            robot: r.get(6)?,
                            learned: None,
                            metrics: Default::default(),
                            output: r.get(7)?,
                            started: r.get(8)?,
                            finished: r.get(9)?,
                        },
                    ))
                })
                .map_err(SkillDbError::sqlite("listing trials"))?;
            let mut out = Vec::new();
            for row in rows {
                let (id, recorded, mut trial) =
                    row.map_err(SkillDbError::sqlite("listing trials"))?;
                let (learned, metrics) = load_trial_parts(c, id)?;
                trial.learned = learned;
                trial.metrics = metrics;
                out.push(TrialRecord { id, recorded, trial });
            }
            Ok(out)
        })
    }

    fn trial_count(&self, skill: &str) -> Result<i64, SkillDbError> {
        self.read(|c| {
            let (id, _) = require_skill(c, skill)?;
            c.query_row("SELECT count(*) FROM trials WHERE skill_id = ?1", params![id], |r| {
                r.get(0)
            })
            .map_err(SkillDbError::sqlite("counting trials"))
        })
    }

    fn remove_skill(&mut self, name: &str, policy: TrialPolicy) -> Result<i64, SkillDbError> {
        self.write("removing a skill", |tx| {
            let (id, _) = require_skill(tx, name)?;
            let trials: i64 = tx
                .query_row("SELECT count(*) FROM trials WHERE skill_id = ?1", params![id], |r| {
                    r.get(0)
                })
                .map_err(SkillDbError::sqlite("counting trials"))?;
            if trials > 0 && policy == TrialPolicy::Refuse {
                return Err(SkillDbError::SkillHasTrials { name: name.to_string(), trials });
            }
            // Explicitly requested: the trials go first (the schema's ON DELETE RESTRICT
            // refuses a skill delete that would orphan them).
            tx.execute("DELETE FROM trials WHERE skill_id = ?1", params![id])
                .map_err(SkillDbError::sqlite("deleting trials"))?;
            tx.execute("DELETE FROM skills WHERE id = ?1", params![id])
                .map_err(SkillDbError::sqlite("deleting a skill"))?;
            Ok(trials)
        })
    }

    fn import(
        &mut self,
        bundle: &SkillBundle,
        rename: Option<&str>,
    ) -> Result<ImportReport, SkillDbError> {
        if bundle.format != BUNDLE_FORMAT {
            return Err(SkillDbError::MalformedBundle {
                reason: format!("`format` is {:?}, expected {BUNDLE_FORMAT:?}", bundle.format),
            });
        }
        if bundle.format_version != BUNDLE_FORMAT_VERSION {
            return Err(SkillDbError::BundleVersion {
                found: i64::from(bundle.format_version),
                supported: i64::from(BUNDLE_FORMAT_VERSION),
            });
        }
        bundle.validate()?;
        let mut skill = bundle.skill.clone();
        let mut trials = bundle.trials.clone();
        if let Some(new) = rename {
            check_name("skill name", new)?;
            skill.name = new.to_string();
            for t in &mut trials {
                t.skill = new.to_string();
            }
        }
        self.write("importing a skill", |tx| {
            insert_skill(tx, &skill, &bundle.tags)?;
            for (i, t) in trials.iter().enumerate() {
                insert_trial(tx, t, i)?;
            }
            Ok(())
        })?;
        Ok(ImportReport { skill: skill.name, trials: trials.len(), tags: bundle.tags.len() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schema_v1_plus_migrations_reach_the_current_version() {
        assert_eq!(MIGRATIONS.len() as i64, SCHEMA_VERSION - 1);
        let mut c = Connection::open_in_memory().unwrap();
        migrate(&mut c, Path::new(":memory:")).unwrap();
        let v: i64 = c.pragma_query_value(None, "user_version", |r| r.get(0)).unwrap();
        assert_eq!(v, SCHEMA_VERSION);
        let n: i64 = c.query_row("SELECT count(*) FROM schema_history", [], |r| r.get(0)).unwrap();
        assert_eq!(n, SCHEMA_VERSION);
    }

    #[test]
    fn backoff_is_bounded() {
        for a in 0..40 {
            let d = backoff(a);
            assert!(d >= Duration::from_millis(1) && d <= Duration::from_millis(100));
        }
    }
}
