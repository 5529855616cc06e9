//! The demonstration CSV format: `t,x,y,z,fx,fy,fz` (any subset of DOFs), loader and writer.
//!
//! See `docs/data-formats.md` for the user-facing description. In short:
//! - UTF-8 text; lines that are empty or start with `#` are ignored everywhere (comments);
//! - the first other line is the header: `t` first, then position columns named from
//!   [`KNOWN_DOFS`], then optional force columns `f<dof>` for DOFs that have a position column,
//!   in any order after `t`; each name once;
//! - each further line is one sample with exactly as many comma-separated cells as the header,
//!   every cell a finite decimal number, time in seconds strictly increasing;
//! - at least [`MIN_ROWS`] samples;
//! - positions in metres (or radians for joints), forces in newtons (or N m) *exerted on the robot
//!   by the environment*, in the same axes as the positions. A DOF without a force column has zero
//!   force when the file has any force column; a file without force columns has no force
//!   (`Demonstration::force = None`).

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

fn is_known_dof(name: &str) -> bool {
    KNOWN_DOFS.contains(&name)
}

/// What a header column holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Col {
    Time,
    Position(usize),
    Force(usize),
}

/// Load a demonstration CSV file.
///
/// # Errors
/// [`DataError`] naming the file, and the 1-based line and column where they apply.
pub fn load_demo(path: impl AsRef<Path>) -> Result<Demonstration, DataError> {
    let path = path.as_ref();
    // At most 1 GiB (a 7-DOF demonstration of about ten hours at 1 kHz).
    let text = compliant_core::read_text(path, 1 << 30)
        .map_err(|source| DataError::Io { path: path.to_path_buf(), source })?;
    parse_demo(&text, path)
}

/// Parse demonstration CSV text; `path` is used in messages and as the demonstration's source.
///
/// # Errors
/// As [`load_demo`].
pub fn parse_demo(text: &str, path: impl AsRef<Path>) -> Result<Demonstration, DataError> {
    let path: PathBuf = path.as_ref().to_path_buf();
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(DataError::MissingHeader { path });
    };
    let bad = |column: usize, name: &str, reason: String| DataError::BadHeader {
        path: path.clone(),
        column,
        name: name.to_string(),
        reason,
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    // A header whose first cell is a number is data: the header is missing.
    if names[0].parse::<f64>().is_ok() {
        return Err(DataError::MissingHeader { path });
    }
    if names[0] != "t" {
        return Err(bad(1, names[0], "the first column must be `t` (time, s)".into()));
    }
    // Positions first (their order is the DOF order), then forces.
    let mut dofs: Vec<String> = Vec::new();
    for (c, name) in names.iter().enumerate().skip(1) {
        if names[..c].contains(name) {
            return Err(bad(c + 1, name, "duplicate column".into()));
        }
        if is_known_dof(name) {
            dofs.push(name.to_string());
        }
    }
    let mut cols = Vec::with_capacity(names.len());
    let mut has_force = false;
    for (c, name) in names.iter().enumerate() {
        if c == 0 {
            cols.push(Col::Time);
        } else if let Some(j) = dofs.iter().position(|d| d == name) {
            cols.push(Col::Position(j));
        } else if let Some(rest) = name.strip_prefix('f')
            && is_known_dof(rest)
        {
            match dofs.iter().position(|d| d == rest) {
                Some(j) => {
                    cols.push(Col::Force(j));
                    has_force = true;
                }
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
                    "unknown column; expected `t`, a position DOF ({}) or `f<dof>` for a force",
                    KNOWN_DOFS.join(", ")
                ),
            ));
        }
    }
    if dofs.is_empty() {
        return Err(bad(1, header, "no position column (e.g. `t,x,y,z`)".into()));
    }
    let _ = header_line;

    let m = dofs.len();
    let mut t: Vec<f64> = Vec::new();
    let mut pos: Vec<f64> = Vec::new();
    let mut force: Vec<f64> = Vec::new();
    let mut row_pos = vec![0.0; m];
    let mut row_force = vec![0.0; m];
    for (line, l) in lines {
        let cells: Vec<&str> = l.split(',').collect();
        if cells.len() != names.len() {
            return Err(DataError::ColumnCount {
                path,
                line,
                expected: names.len(),
                found: cells.len(),
            });
        }
        row_force.fill(0.0);
        let mut time = 0.0;
        for (c, cell) in cells.iter().enumerate() {
            let cell = cell.trim();
            let value: f64 = cell.parse().map_err(|_| DataError::NotANumber {
                path: path.clone(),
                line,
                column: c + 1,
                text: cell.to_string(),
            })?;
            if !value.is_finite() {
                return Err(DataError::NonFinite { path, line, column: c + 1, value });
            }
            match cols[c] {
                Col::Time => time = value,
                Col::Position(j) => row_pos[j] = value,
                Col::Force(j) => row_force[j] = value,
            }
        }
        if let Some(&previous) = t.last()
            && time <= previous
        {
            return Err(DataError::TimeNotIncreasing { path, line, t: time, previous });
        }
        t.push(time);
        pos.extend_from_slice(&row_pos);
        force.extend_from_slice(&row_force);
    }
    if t.len() < MIN_ROWS {
        return Err(DataError::TooFewRows { path, rows: t.len(), min: MIN_ROWS });
    }
    let rows = t.len();
    Ok(Demonstration {
        source: path.display().to_string(),
        dofs,
        t,
        position: DMatrix::from_row_slice(rows, m, &pos),
        force: has_force.then(|| DMatrix::from_row_slice(rows, m, &force)),
    })
}

/// Format a demonstration as CSV text (header `t,<dofs>,f<dofs>`; forces only if present).
///
/// Numbers are written with Rust's shortest round-trip representation, so
/// `parse_demo(&format_demo(d))` gives back exactly the same values.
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
