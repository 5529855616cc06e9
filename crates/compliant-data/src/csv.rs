//! The demonstration CSV format: `t,x,y,z,fx,fy,fz` (any subset of DOFs), loader and writer, and
//! the import of other recorders' files through a column map.
//!
//! See `docs/data-formats.md` for the user-facing description. In short:
//! - UTF-8 text (a leading byte-order mark is skipped), fields separated by `,` (or
//!   [`CsvOptions::delimiter`]), optionally quoted (`"1.5"`), surrounding spaces ignored; lines
//!   that are empty or start with `#` are ignored everywhere (comments);
//! - the first other line is the header;
//! - **without a column map** (the project's own format) the header is `t` first, then position
//!   columns named from [`KNOWN_DOFS`] (or the caller's DOF names, [`CsvOptions::dofs`]), then
//!   optional force columns `f<dof>` for DOFs that have a position column, in any order after
//!   `t`; each name once; any other name is an error (it catches typos such as `Fz`);
//! - **with a column map** ([`CsvOptions::columns`]: `t`, a DOF name or `f<dof>` -> a header
//!   name) only the mapped columns are read and every other column is ignored, whatever it
//!   holds (`rostopic echo -p` files: `%time`, `field.header.frame_id`, ...);
//! - each further line is one sample with exactly as many fields as the header, every read cell
//!   a finite decimal number, time strictly increasing, in [`CsvOptions::time_unit`] (default
//!   seconds);
//! - times are stored in seconds **relative to the first sample**, computed exactly from the
//!   decimal text before the unit is applied (so `%time` in epoch nanoseconds, 19 digits, loses
//!   nothing: f64 alone would round it to 256 ns);
//! - at least [`MIN_ROWS`] samples;
//! - positions in metres (or radians for joints), forces in newtons (or N m) *exerted on the robot
//!   by the environment*, in the same axes as the positions. A DOF without a force column has zero
//!   force when the file has any force column; a file without force columns has no force
//!   (`Demonstration::force = None`).
//! - With [`CsvOptions::dofs`] (the control space's DOF names, e.g. an arm's joint names) the
//!   demonstration has exactly those DOFs in that order, whatever the file's column order: a
//!   joint-space recording is matched to the arm's joints by name.

use std::path::{Path, PathBuf};

use compliant_core::{DataError, Demonstration};
use nalgebra::DMatrix;

/// Minimum number of data rows: the DMP fit takes second derivatives by central differences,
/// which need three samples.
pub const MIN_ROWS: usize = 3;

/// Accepted position-column names: task space `x, y, z`, board coordinates `u, v, n` (see
/// [`crate::strokes`]), joints `q1` .. `q16`.
pub const KNOWN_DOFS: [&str; 22] = [
    "x", "y", "z", "u", "v", "n", "q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9", "q10",
    "q11", "q12", "q13", "q14", "q15", "q16",
];

/// Header names taken as the time column when a column map does not say (in this order).
pub const TIME_NAMES: [&str; 3] = ["t", "time", "%time"];

fn is_known_dof(name: &str) -> bool {
    KNOWN_DOFS.contains(&name)
}

/// The unit of a file's time column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimeUnit {
    /// Seconds (the default).
    #[default]
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds (ROS stamps, `rostopic echo -p`'s `%time`).
    Ns,
}

impl TimeUnit {
    /// Every unit with its name, as written in configs and on the command line.
    pub const ALL: [(TimeUnit, &'static str); 4] =
        [(TimeUnit::S, "s"), (TimeUnit::Ms, "ms"), (TimeUnit::Us, "us"), (TimeUnit::Ns, "ns")];

    /// The unit's name (`s`, `ms`, `us`, `ns`).
    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(u, _)| *u == self).map(|(_, n)| *n).unwrap_or("s")
    }

    /// Power of ten of one unit in seconds (`ns`: -9).
    pub fn exponent(self) -> i32 {
        match self {
            TimeUnit::S => 0,
            TimeUnit::Ms => -3,
            TimeUnit::Us => -6,
            TimeUnit::Ns => -9,
        }
    }
}

impl std::str::FromStr for TimeUnit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL.iter().find(|(_, n)| *n == s).map(|(u, _)| *u).ok_or_else(|| {
            format!(
                "unknown time unit `{s}`; expected one of {}",
                Self::ALL.map(|(_, n)| n).join(", ")
            )
        })
    }
}

/// How to read a demonstration CSV file: the `[demo]` keys of a CSV source
/// (`columns`, `delimiter`, `time_unit`) and the flags of `compliant fit`. The default reads the
/// project's own format.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvOptions {
    /// Column map: `(key, header name)` with `key` one of `t`, a DOF name, or `f<dof>` (the
    /// force along a mapped DOF). Empty: the header names are the DOF names (strict format).
    /// With a map, only mapped columns are read; the time column defaults to the first of
    /// [`TIME_NAMES`] in the header, and with [`CsvOptions::dofs`] a DOF (or its force) that is
    /// not mapped is read from a column of its own name.
    pub columns: Vec<(String, String)>,
    /// Field delimiter, one ASCII character (not `"`, `#` or a line break). Default `,`.
    pub delimiter: u8,
    /// Unit of the time column. Default seconds.
    pub time_unit: TimeUnit,
    /// The DOFs the caller needs, in its order (a control space's DOF names): the demonstration
    /// then has exactly these, and the header (or map) may name them besides [`KNOWN_DOFS`].
    /// `None`: the DOFs are the file's (header order).
    pub dofs: Option<Vec<String>>,
}

impl Default for CsvOptions {
    fn default() -> Self {
        Self { columns: Vec::new(), delimiter: b',', time_unit: TimeUnit::S, dofs: None }
    }
}

/// A bad [`CsvOptions`] value: which option (`columns.fx`, `delimiter`) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct OptionError {
    /// The option's key (`columns.<key>`, `delimiter`).
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl CsvOptions {
    /// Whether the file is read through a column map.
    pub fn is_mapped(&self) -> bool {
        !self.columns.is_empty()
    }

    /// Parse a delimiter as written in a config or on the command line: one ASCII character,
    /// or `tab` / `\t`.
    ///
    /// # Errors
    /// A message saying what is accepted.
    pub fn parse_delimiter(s: &str) -> Result<u8, String> {
        let c = match s {
            "tab" | "\\t" => b'\t',
            _ if s.len() == 1 && s.is_ascii() => s.as_bytes()[0],
            _ => return Err(format!("must be one ASCII character (or `tab`), got `{s}`")),
        };
        if matches!(c, b'"' | b'#' | b'\n' | b'\r' | b' ' | b'.' | b'-' | b'+')
            || c.is_ascii_alphanumeric()
        {
            return Err(format!(
                "`{}` cannot separate fields (it is part of numbers, quotes or comments)",
                s
            ));
        }
        Ok(c)
    }

    /// Check the options without a file: map keys and names, the delimiter.
    ///
    /// # Errors
    /// [`OptionError`] naming the option.
    pub fn validate(&self) -> Result<(), OptionError> {
        let bad = |field: String, reason: String| Err(OptionError { field, reason });
        let d = (self.delimiter as char).to_string();
        if let Err(reason) = Self::parse_delimiter(if d == "\t" { "tab" } else { &d }) {
            return bad("delimiter".into(), reason);
        }
        let keys: Vec<&str> = self.columns.iter().map(|(k, _)| k.as_str()).collect();
        for (i, (key, name)) in self.columns.iter().enumerate() {
            let field = format!("columns.{key}");
            if key.is_empty() || key.trim() != key {
                return bad(field, "a key must be `t`, a DOF name or `f<dof>`".into());
            }
            if keys[..i].contains(&key.as_str()) {
                return bad(field, "mapped twice".into());
            }
            if name.trim().is_empty() {
                return bad(field, "the header name is empty".into());
            }
            if let Some((other, _)) = self.columns[..i].iter().find(|(_, n)| n == name) {
                return bad(
                    field,
                    format!("column `{name}` is already mapped to `{other}` (one column, one use)"),
                );
            }
            match self.role(key, &keys) {
                Role::Force(dof) if self.dofs.is_none() && !keys.contains(&dof) => {
                    return bad(
                        field,
                        format!("the force along `{dof}`, but `{dof}` itself is not mapped"),
                    );
                }
                Role::Position if !self.is_dof(key) => {
                    return bad(field, format!("`{key}` is not a DOF of {}", self.dof_list()));
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn is_dof(&self, name: &str) -> bool {
        match &self.dofs {
            Some(d) => d.iter().any(|x| x == name),
            None => true,
        }
    }

    fn dof_list(&self) -> String {
        match &self.dofs {
            Some(d) => format!("this experiment ({})", d.join(", ")),
            None => "the file".into(),
        }
    }

    /// What a map key stands for: `t`, the force `f<dof>` of a DOF that is also a key (or one of
    /// [`CsvOptions::dofs`]), else a position DOF.
    fn role<'k>(&self, key: &'k str, keys: &[&str]) -> Role<'k> {
        if key == "t" {
            return Role::Time;
        }
        if let Some(rest) = key.strip_prefix('f')
            && !rest.is_empty()
        {
            let force = match &self.dofs {
                Some(d) => d.iter().any(|x| x == rest) && !d.iter().any(|x| x == key),
                None => keys.contains(&rest) || is_known_dof(rest),
            };
            if force {
                return Role::Force(rest);
            }
        }
        Role::Position
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Role<'a> {
    Time,
    Position,
    Force(&'a str),
}

/// Load a demonstration CSV file in the project's own format.
///
/// # Errors
/// [`DataError`] naming the file, and the 1-based line and column where they apply.
pub fn load_demo(path: impl AsRef<Path>) -> Result<Demonstration, DataError> {
    load_demo_with(path, &CsvOptions::default())
}

/// Load a demonstration CSV file with [`CsvOptions`] (a column map, delimiter, time unit, the
/// DOFs wanted).
///
/// # Errors
/// [`DataError`] naming the file, and the 1-based line and column where they apply; a bad
/// option is [`DataError::Invalid`] naming it.
pub fn load_demo_with(
    path: impl AsRef<Path>,
    opt: &CsvOptions,
) -> Result<Demonstration, DataError> {
    let path = path.as_ref();
    // At most 1 GiB (a 7-DOF demonstration of about ten hours at 1 kHz).
    let bytes = compliant_core::read_bytes(path, 1 << 30)
        .map_err(|source| DataError::Io { path: path.to_path_buf(), source })?;
    if bytes.starts_with(&[0xff, 0xfe]) || bytes.starts_with(&[0xfe, 0xff]) {
        return Err(DataError::Invalid {
            path: path.to_path_buf(),
            reason: "the file is UTF-16 text; save it as UTF-8 (e.g. \"CSV UTF-8\")".into(),
        });
    }
    let text = String::from_utf8(bytes).map_err(|e| DataError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        ),
    })?;
    parse_demo_with(&text, path, opt)
}

/// Parse demonstration CSV text in the project's own format; `path` is used in messages and as
/// the demonstration's source.
///
/// # Errors
/// As [`load_demo`].
pub fn parse_demo(text: &str, path: impl AsRef<Path>) -> Result<Demonstration, DataError> {
    parse_demo_with(text, path, &CsvOptions::default())
}

/// Where each value of a sample comes from (0-based field indices).
struct Layout {
    dofs: Vec<String>,
    time: usize,
    position: Vec<usize>,
    force: Vec<Option<usize>>,
}

/// Parse demonstration CSV text with [`CsvOptions`]; `path` is used in messages and as the
/// demonstration's source.
///
/// # Errors
/// As [`load_demo_with`].
pub fn parse_demo_with(
    text: &str,
    path: impl AsRef<Path>,
    opt: &CsvOptions,
) -> Result<Demonstration, DataError> {
    let path: PathBuf = path.as_ref().to_path_buf();
    opt.validate()
        .map_err(|e| DataError::Invalid { path: path.clone(), reason: format!("option {e}") })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .delimiter(opt.delimiter)
        .flexible(true)
        .trim(::csv::Trim::All)
        .from_reader(text.as_bytes());
    // 1-based line of a byte offset. Comments are skipped below, not by the csv crate's
    // `comment` option, which reports the line where skipping began as the record's.
    let line_starts: Vec<usize> = std::iter::once(0)
        .chain(text.bytes().enumerate().filter(|(_, b)| *b == b'\n').map(|(i, _)| i + 1))
        .collect();
    let line_of = |p: Option<&::csv::Position>| -> usize {
        p.map(|p| line_starts.partition_point(|&s| s <= p.byte() as usize)).unwrap_or(0)
    };
    let mut records = reader.records();
    let mut next = || -> Result<Option<(usize, ::csv::StringRecord)>, DataError> {
        for r in records.by_ref() {
            let r = r.map_err(|e| {
                let line = line_of(e.position());
                DataError::Invalid { path: path.clone(), reason: format!("line {line}: {e}") }
            })?;
            let line = line_of(r.position());
            // Blank (spaces only) lines and comments indented by spaces.
            if r.iter().all(str::is_empty) || r.get(0).is_some_and(|c| c.starts_with('#')) {
                continue;
            }
            return Ok(Some((line, r)));
        }
        Ok(None)
    };
    let Some((header_line, header)) = next()? else {
        return Err(DataError::MissingHeader { path });
    };
    let names: Vec<&str> = header.iter().collect();
    // A header whose first cell is a number is data: the header is missing.
    if names[0].parse::<f64>().is_ok() {
        return Err(DataError::MissingHeader { path });
    }
    let layout = if opt.is_mapped() {
        mapped_layout(&names, opt, &path, header_line)?
    } else {
        plain_layout(&names, opt, &path, header_line)?
    };

    let m = layout.dofs.len();
    let has_force = layout.force.iter().any(Option::is_some);
    let mut t: Vec<f64> = Vec::new();
    let mut pos: Vec<f64> = Vec::new();
    let mut force: Vec<f64> = Vec::new();
    let mut t0: Option<(f64, Option<Decimal>)> = None;
    let mut previous = f64::NEG_INFINITY;
    while let Some((line, r)) = next()? {
        if r.len() != names.len() {
            return Err(DataError::ColumnCount {
                path,
                line,
                expected: names.len(),
                found: r.len(),
            });
        }
        let cell = |c: usize| -> Result<f64, DataError> {
            let text = r.get(c).unwrap_or("");
            let value: f64 = text.parse().map_err(|_| DataError::NotANumber {
                path: path.clone(),
                line,
                column: c + 1,
                text: text.to_string(),
            })?;
            if !value.is_finite() {
                return Err(DataError::NonFinite {
                    path: path.clone(),
                    line,
                    column: c + 1,
                    value,
                });
            }
            Ok(value)
        };
        let time = cell(layout.time)?;
        if time <= previous {
            return Err(DataError::TimeNotIncreasing { path, line, t: time, previous });
        }
        previous = time;
        let dec = Decimal::parse(r.get(layout.time).unwrap_or(""));
        let (ft0, dt0) = *t0.get_or_insert((time, dec));
        let rel = match (dec, dt0) {
            (Some(a), Some(b)) => a.minus_to_f64(b, opt.time_unit.exponent()),
            _ => None,
        };
        t.push(rel.unwrap_or_else(|| (time - ft0) * 10f64.powi(opt.time_unit.exponent())));
        for j in 0..m {
            pos.push(cell(layout.position[j])?);
        }
        for j in 0..m {
            force.push(match layout.force[j] {
                Some(c) => cell(c)?,
                None => 0.0,
            });
        }
    }
    if t.len() < MIN_ROWS {
        return Err(DataError::TooFewRows { path, rows: t.len(), min: MIN_ROWS });
    }
    // Exact decimal differences are increasing when the cells are; the f64 fallback (more than
    // 36 digits) could round two close stamps together.
    if let Some(k) = (1..t.len()).find(|&k| t[k] <= t[k - 1]) {
        return Err(DataError::Invalid {
            path,
            reason: format!("sample {k}: times closer than the f64 resolution of the time column"),
        });
    }
    let rows = t.len();
    Ok(Demonstration {
        source: path.display().to_string(),
        dofs: layout.dofs,
        t,
        position: DMatrix::from_row_slice(rows, m, &pos),
        force: has_force.then(|| DMatrix::from_row_slice(rows, m, &force)),
    })
}

/// The project's own header: `t`, then DOF names and `f<dof>` force columns, nothing else.
fn plain_layout(
    names: &[&str],
    opt: &CsvOptions,
    path: &Path,
    line: usize,
) -> Result<Layout, DataError> {
    let bad = |column: usize, name: &str, reason: String| DataError::BadHeader {
        path: path.to_path_buf(),
        line,
        column,
        name: name.to_string(),
        reason,
    };
    if names[0] != "t" {
        return Err(bad(
            1,
            names[0],
            "the first column must be `t` (time, s); to read a file with another time column, \
             map it (`columns = { t = \"...\" }`, `compliant fit --column t=...`)"
                .into(),
        ));
    }
    let accepts = |name: &str| match &opt.dofs {
        Some(d) => d.iter().any(|x| x == name),
        None => is_known_dof(name),
    };
    let known = || match &opt.dofs {
        Some(d) => d.join(", "),
        None => KNOWN_DOFS.join(", "),
    };
    // Positions first (their order is the DOF order), then forces.
    let mut dofs: Vec<String> = Vec::new();
    let mut position = Vec::new();
    for (c, name) in names.iter().enumerate().skip(1) {
        if names[..c].contains(name) {
            return Err(bad(c + 1, name, "duplicate column".into()));
        }
        if accepts(name) {
            dofs.push(name.to_string());
            position.push(c);
        }
    }
    let mut force = vec![None; dofs.len()];
    for (c, name) in names.iter().enumerate().skip(1) {
        if accepts(name) {
            continue;
        }
        if let Some(rest) = name.strip_prefix('f')
            && accepts(rest)
        {
            match dofs.iter().position(|d| d == rest) {
                Some(j) => force[j] = Some(c),
                None => {
                    return Err(bad(
                        c + 1,
                        name,
                        format!("force column without its position column `{rest}`"),
                    ));
                }
            }
        } else {
            return Err(bad(
                c + 1,
                name,
                format!(
                    "unknown column; expected `t`, a position DOF ({}) or `f<dof>` for a force \
                     (to read a file with other columns, give a column map: only mapped \
                     columns are read)",
                    known()
                ),
            ));
        }
    }
    if dofs.is_empty() {
        return Err(bad(1, &names.join(","), "no position column (e.g. `t,x,y,z`)".into()));
    }
    let layout = Layout { dofs, time: 0, position, force };
    match &opt.dofs {
        Some(wanted) => reorder(layout, wanted, path, line),
        None => Ok(layout),
    }
}

/// The DOFs in the caller's order; a missing one is an error.
fn reorder(
    layout: Layout,
    wanted: &[String],
    path: &Path,
    line: usize,
) -> Result<Layout, DataError> {
    let mut out = Layout { dofs: Vec::new(), time: layout.time, position: vec![], force: vec![] };
    for w in wanted {
        let Some(j) = layout.dofs.iter().position(|d| d == w) else {
            return Err(DataError::MissingColumn {
                path: path.to_path_buf(),
                line,
                name: w.clone(),
                key: w.clone(),
                hint: format!(
                    "; the experiment's DOFs are {} and the file has {}",
                    wanted.join(", "),
                    layout.dofs.join(", ")
                ),
            });
        };
        out.dofs.push(w.clone());
        out.position.push(layout.position[j]);
        out.force.push(layout.force[j]);
    }
    Ok(out)
}

/// A header read through a column map.
fn mapped_layout(
    names: &[&str],
    opt: &CsvOptions,
    path: &Path,
    line: usize,
) -> Result<Layout, DataError> {
    let find = |key: &str, name: &str| -> Result<usize, DataError> {
        let hits: Vec<usize> = (0..names.len()).filter(|&c| names[c] == name).collect();
        match hits.as_slice() {
            [c] => Ok(*c),
            [] => {
                let similar = names.iter().find(|n| {
                    n.eq_ignore_ascii_case(name)
                        || n.rsplit('.').next() == name.rsplit('.').next() && n.contains('.')
                });
                Err(DataError::MissingColumn {
                    path: path.to_path_buf(),
                    line,
                    name: name.to_string(),
                    key: key.to_string(),
                    hint: similar.map(|s| format!("; did you mean `{s}`?")).unwrap_or_default(),
                })
            }
            [a, b, ..] => Err(DataError::BadHeader {
                path: path.to_path_buf(),
                line,
                column: b + 1,
                name: name.to_string(),
                reason: format!("the mapped name appears twice (also column {})", a + 1),
            }),
        }
    };
    let mapped = |key: &str| opt.columns.iter().find(|(k, _)| k == key).map(|(_, n)| n.as_str());
    let keys: Vec<&str> = opt.columns.iter().map(|(k, _)| k.as_str()).collect();
    let time = match mapped("t") {
        Some(n) => find("t", n)?,
        None => match TIME_NAMES.iter().find_map(|n| names.iter().position(|h| h == n)) {
            Some(c) => c,
            None => {
                return Err(DataError::MissingColumn {
                    path: path.to_path_buf(),
                    line,
                    name: TIME_NAMES.join("` or `"),
                    key: "t".into(),
                    hint: "; map the time column: `t = \"<header name>\"`".into(),
                });
            }
        },
    };
    // The DOFs: the caller's, or the map's position keys in the file's column order.
    let dofs: Vec<String> = match &opt.dofs {
        Some(d) => d.clone(),
        None => {
            let mut d: Vec<(usize, String)> = Vec::new();
            for (k, n) in &opt.columns {
                if opt.role(k, &keys) == Role::Position {
                    d.push((find(k, n)?, k.clone()));
                }
            }
            if d.is_empty() {
                return Err(DataError::Invalid {
                    path: path.to_path_buf(),
                    reason: "the column map has no position DOF (e.g. `x = \"...\"`)".into(),
                });
            }
            d.sort();
            d.into_iter().map(|(_, k)| k).collect()
        }
    };
    let mut position = Vec::with_capacity(dofs.len());
    let mut force = Vec::with_capacity(dofs.len());
    for d in &dofs {
        position.push(match mapped(d) {
            Some(n) => find(d, n)?,
            // With the caller's DOFs, an unmapped DOF is read from a column of its own name.
            None => find(d, d)?,
        });
        let fkey = format!("f{d}");
        force.push(match mapped(&fkey) {
            Some(n) => Some(find(&fkey, n)?),
            None if opt.dofs.is_some() => names.iter().position(|h| *h == fkey),
            None => None,
        });
    }
    Ok(Layout { dofs, time, position, force })
}

/// An exact decimal `mantissa * 10^exponent` (the text of a time cell), for differences that do
/// not round: ROS stamps have 19 significant digits.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Decimal {
    mantissa: i128,
    exponent: i32,
}

impl Decimal {
    /// Parse `[+-]digits[.digits][e[+-]digits]`; `None` for anything else or more than 36
    /// significant digits.
    fn parse(s: &str) -> Option<Self> {
        let (s, neg) = match s.as_bytes().first()? {
            b'-' => (&s[1..], true),
            b'+' => (&s[1..], false),
            _ => (s, false),
        };
        let (num, exp) = match s.find(['e', 'E']) {
            Some(i) => (&s[..i], s[i + 1..].parse::<i32>().ok()?),
            None => (s, 0),
        };
        let (int, frac) = match num.find('.') {
            Some(i) => (&num[..i], &num[i + 1..]),
            None => (num, ""),
        };
        if int.is_empty() && frac.is_empty() {
            return None;
        }
        let digits = format!("{int}{frac}");
        if !digits.bytes().all(|b| b.is_ascii_digit()) || digits.trim_start_matches('0').len() > 36
        {
            return None;
        }
        let mantissa: i128 = if digits.is_empty() { 0 } else { digits.parse().ok()? };
        let exponent = exp.checked_sub(i32::try_from(frac.len()).ok()?)?;
        Some(Self { mantissa: if neg { -mantissa } else { mantissa }, exponent })
    }

    /// `(self - other) * 10^shift` as the nearest f64 (`None` on overflow).
    fn minus_to_f64(self, other: Self, shift: i32) -> Option<f64> {
        let e = self.exponent.min(other.exponent);
        let scale = |d: Self| -> Option<i128> {
            let k = u32::try_from(d.exponent - e).ok()?;
            d.mantissa.checked_mul(10i128.checked_pow(k)?)
        };
        let diff = scale(self)?.checked_sub(scale(other)?)?;
        format!("{diff}e{}", e.checked_add(shift)?).parse().ok()
    }
}

/// Format a demonstration as CSV text (header `t,<dofs>,f<dofs>`; forces only if present).
///
/// Numbers are written with Rust's shortest round-trip representation, so
/// `parse_demo(&format_demo(d))` gives back exactly the same values (times relative to the
/// first sample, as the loader stores them).
pub fn format_demo(demo: &Demonstration) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    s.push('t');
    for d in &demo.dofs {
        s.push(',');
        s.push_str(d);
    }
    if demo.force.is_some() {
        for d in &demo.dofs {
            s.push_str(",f");
            s.push_str(d);
        }
    }
    s.push('\n');
    for k in 0..demo.len() {
        let _ = write!(s, "{}", demo.t[k]);
        for j in 0..demo.dof_count() {
            let _ = write!(s, ",{}", demo.position[(k, j)]);
        }
        if let Some(f) = &demo.force {
            for j in 0..demo.dof_count() {
                let _ = write!(s, ",{}", f[(k, j)]);
            }
        }
        s.push('\n');
    }
    s
}

/// Write a demonstration as CSV to `path` atomically ([`crate::atomic`]: a failed write leaves
/// no partial file and the old one as it was).
///
/// # Errors
/// [`DataError::Io`] when the file cannot be written, [`DataError::Invalid`] when a DOF name is
/// not one the loader accepts (the file could not be read back).
pub fn write_demo(path: impl AsRef<Path>, demo: &Demonstration) -> Result<(), DataError> {
    let path = path.as_ref();
    if let Some(d) = demo.dofs.iter().find(|d| !is_known_dof(d)) {
        return Err(DataError::Invalid {
            path: path.to_path_buf(),
            reason: format!("DOF `{d}` is not a known column name ({})", KNOWN_DOFS.join(", ")),
        });
    }
    crate::atomic::write_atomic(path, format_demo(demo).as_bytes())
        .map_err(|source| DataError::Io { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_differences_are_exact() {
        let a = Decimal::parse("1700000000123456789").unwrap();
        let b = Decimal::parse("1700000000000000000").unwrap();
        assert_eq!(a.minus_to_f64(b, -9), Some(0.123456789));
        let a = Decimal::parse("10.001").unwrap();
        let b = Decimal::parse("10").unwrap();
        assert_eq!(a.minus_to_f64(b, 0), Some(0.001));
        assert_eq!(Decimal::parse("-2.5e-3"), Some(Decimal { mantissa: -25, exponent: -4 }));
        assert_eq!(Decimal::parse(".5"), Some(Decimal { mantissa: 5, exponent: -1 }));
        for bad in ["", ".", "1e", "NaN", "inf", "0x1", "1.2.3"] {
            assert_eq!(Decimal::parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn delimiters() {
        assert_eq!(CsvOptions::parse_delimiter(";"), Ok(b';'));
        assert_eq!(CsvOptions::parse_delimiter("tab"), Ok(b'\t'));
        for bad in ["", ";;", "\"", "#", "1", "e", ".", "-", " ", "é"] {
            assert!(CsvOptions::parse_delimiter(bad).is_err(), "{bad}");
        }
    }
}
