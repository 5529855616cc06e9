//! TOML documents of an experiment: loading, `extends`, merging of partial configs, and
//! locating a key path in the source text for error messages.
//!
//! # Design
//! A condition is a *partial* config merged over the base at the `toml::Value` level, and only
//! the merged table is deserialized into typed configs. Deserialized values therefore carry no
//! spans; instead, every error's key path (from `serde_path_to_error`) is looked up in the
//! original documents' span tree ([`toml::de::DeTable`]) to find the line: first in the
//! condition's own table (the override wins), then in the base table, then in the file it
//! `extends`.
//!
//! Merge rule ([`merge`]): tables merge key by key, recursively; any other value (numbers,
//! strings, arrays) is replaced. A table whose tag (`type` of a plugin, `kind` of a tutor path
//! or scene, `source` of `[demo]`) differs from the base table's replaces it whole, because
//! the fields of one variant mean nothing to another.

use std::ops::Range;
use std::path::{Path, PathBuf};

use toml::de::{DeTable, DeValue};
use toml::{Table, Value};

/// One segment of a key path: a table key or an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// A key path such as `law.q_s` or `conditions[2].backend.board_offset`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct KeyPath(pub Vec<Seg>);

impl KeyPath {
    /// Parse a dotted path with optional `[i]` indices (`a.b[2].c`).
    pub fn parse(s: &str) -> Self {
        let mut out = Vec::new();
        for part in s.split('.') {
            let (key, rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if !key.is_empty() {
                out.push(Seg::Key(key.to_string()));
            }
            for idx in rest.split('[').filter(|x| !x.is_empty()) {
                if let Ok(i) = idx.trim_end_matches(']').parse() {
                    out.push(Seg::Index(i));
                }
            }
        }
        KeyPath(out)
    }

    /// This path followed by `other`.
    pub fn join(&self, other: &KeyPath) -> KeyPath {
        KeyPath(self.0.iter().chain(other.0.iter()).cloned().collect())
    }

    /// This path followed by one key.
    pub fn key(&self, k: &str) -> KeyPath {
        let mut v = self.0.clone();
        v.push(Seg::Key(k.to_string()));
        KeyPath(v)
    }

    /// True for the empty path (the document root).
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl std::fmt::Display for KeyPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut first = true;
        for s in &self.0 {
            match s {
                Seg::Key(k) => {
                    if !first {
                        f.write_str(".")?;
                    }
                    f.write_str(k)?;
                }
                Seg::Index(i) => write!(f, "[{i}]")?,
            }
            first = false;
        }
        Ok(())
    }
}

impl From<&serde_path_to_error::Path> for KeyPath {
    fn from(p: &serde_path_to_error::Path) -> Self {
        use serde_path_to_error::Segment;
        KeyPath(
            p.iter()
                .filter_map(|s| match s {
                    Segment::Map { key } => Some(Seg::Key(key.clone())),
                    Segment::Seq { index } => Some(Seg::Index(*index)),
                    Segment::Enum { .. } | Segment::Unknown => None,
                })
                .collect(),
        )
    }
}

/// A TOML file: its path, its text and its parsed table.
#[derive(Debug, Clone)]
pub struct Document {
    /// Where it was read from.
    pub path: PathBuf,
    /// Its text (kept for locating spans).
    pub text: String,
    /// The parsed table.
    pub table: Table,
}

/// An error in a config file: the file, the line where one is known, the key path and what is
/// wrong. Displayed as `file:line: key.path: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {}{message}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default(), if path.is_empty() { String::new() } else { format!("`{path}`: ") })]
pub struct ConfigError {
    /// The file.
    pub file: PathBuf,
    /// 1-based line, where the parser or the span lookup gives one.
    pub line: Option<usize>,
    /// Key path of the offending value (empty for the whole document).
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl Document {
    /// Read and parse a TOML file.
    ///
    /// # Errors
    /// [`ConfigError`] for an unreadable file or a TOML syntax error (with its line).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = compliant_core::read_text(path, 16 << 20).map_err(|e| ConfigError {
            file: path.to_path_buf(),
            line: None,
            path: String::new(),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(path, text)
    }

    /// A command-line override `KEY=VALUE` (`--set law.q_s=50`) as a one-line document named
    /// `--set KEY=VALUE`. `VALUE` is TOML; a value that does not parse as TOML is a string
    /// (`--set name=trial3`).
    ///
    /// # Errors
    /// [`ConfigError`] for a missing `=` or a key that is not a dotted key path.
    pub fn override_arg(arg: &str) -> Result<Self, ConfigError> {
        let path = PathBuf::from(format!("--set {arg}"));
        let bad = |message: String| ConfigError {
            file: path.clone(),
            line: None,
            path: String::new(),
            message,
        };
        let Some((key, value)) = arg.split_once('=') else {
            return Err(bad("expected KEY=VALUE (e.g. --set law.q_s=50)".into()));
        };
        let key = key.trim();
        let ok_key = !key.is_empty()
            && key.split('.').all(|p| {
                !p.is_empty()
                    && p.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
            });
        if !ok_key {
            return Err(bad(format!(
                "`{key}` is not a key path (dotted keys such as `law.q_s` or `backend.scene.hover`)"
            )));
        }
        let value = value.trim();
        let text = format!("{key} = {value}\n");
        match text.parse::<Table>() {
            Ok(table) => Ok(Self { path, text, table }),
            Err(_) => {
                let text = format!("{key} = {}\n", Value::String(value.to_string()));
                let table = text.parse::<Table>().map_err(|e| bad(e.message().trim().into()))?;
                Ok(Self { path, text, table })
            }
        }
    }

    /// Whether this document is a command-line override (`--set`), not a file.
    pub fn is_override(&self) -> bool {
        self.path.to_string_lossy().starts_with("--set ")
    }

    /// Parse TOML text that came from `path`.
    ///
    /// # Errors
    /// [`ConfigError`] for a TOML syntax error (with its line).
    pub fn parse(path: &Path, text: String) -> Result<Self, ConfigError> {
        match text.parse::<Table>() {
            Ok(table) => Ok(Self { path: path.to_path_buf(), text, table }),
            Err(e) => {
                let line = e.span().map(|s| line_of(&text, s.start));
                Err(ConfigError {
                    file: path.to_path_buf(),
                    line,
                    path: String::new(),
                    message: e.message().trim().to_string(),
                })
            }
        }
    }

    /// The 1-based line of the value at `path`, or of its deepest existing ancestor, with the
    /// number of segments matched. `None` if not even the first segment exists here.
    pub fn locate(&self, path: &KeyPath) -> Option<(usize, usize)> {
        let root = DeTable::parse(&self.text).ok()?;
        let mut best: Option<(Range<usize>, usize)> = None;
        let mut cur_table: Option<&DeTable<'_>> = Some(root.get_ref());
        let mut cur_array: Option<&[toml::Spanned<DeValue<'_>>]> = None;
        for (i, seg) in path.0.iter().enumerate() {
            let found = match (seg, cur_table, cur_array) {
                (Seg::Key(k), Some(t), _) => {
                    t.iter().find(|(key, _)| key.get_ref() == k).map(|(key, v)| {
                        // Point at the key for tables (their span may be the whole section),
                        // at the value otherwise.
                        let span = if v.get_ref().is_table() { key.span() } else { v.span() };
                        (span, v)
                    })
                }
                (Seg::Index(n), _, Some(a)) => a.get(*n).map(|v| (v.span(), v)),
                _ => None,
            };
            match found {
                Some((span, v)) => {
                    best = Some((span, i + 1));
                    cur_table = v.get_ref().as_table();
                    cur_array = v.get_ref().as_array().map(|a| &a[..]);
                }
                None => break,
            }
        }
        best.map(|(span, depth)| (line_of(&self.text, span.start), depth))
    }
}

/// 1-based line of byte offset `pos` in `text`.
pub fn line_of(text: &str, pos: usize) -> usize {
    text[..pos.min(text.len())].bytes().filter(|b| *b == b'\n').count() + 1
}

/// The key path an error is really about, when the deserializer lost part of it.
///
/// Inside a plugin table (`type = "..."`, typetag) and inside untagged values, serde buffers
/// the table and the error's path stops at the table (`backend` for `backend.scene.hovr`).
/// The message still names the key or the value: `unknown field `hovr``, `unknown variant
/// `sensd``, `invalid type: string "fast", expected ...`, `invalid value: integer `-3`, ...`.
/// This finds, below `path` in `table`, the first key with that name or holding that value
/// (depth first, in key order) and returns its full path; otherwise `path` unchanged.
pub fn refine_path(table: &Table, path: &KeyPath, message: &str) -> KeyPath {
    let mut cur = Value::Table(table.clone());
    for seg in &path.0 {
        let next = match (seg, &cur) {
            (Seg::Key(k), Value::Table(t)) => t.get(k).cloned(),
            (Seg::Index(i), Value::Array(a)) => a.get(*i).cloned(),
            _ => None,
        };
        match next {
            Some(v) => cur = v,
            None => return path.clone(),
        }
    }
    let quoted = |prefix: &str, open: char, close: char| -> Option<String> {
        let rest = message.split(prefix).nth(1)?;
        let rest = rest.strip_prefix(open)?;
        Some(rest[..rest.find(close)?].to_string())
    };
    // A key is found by name (the first); a value only when exactly one entry holds it.
    let found = if let Some(key) = quoted("unknown field ", '`', '`') {
        find_all(&cur, &|k, _| k == Some(key.as_str())).into_iter().next()
    } else {
        let unique = |hit: &dyn Fn(Option<&str>, &Value) -> bool| {
            let mut all = find_all(&cur, hit);
            if all.len() == 1 { all.pop() } else { None }
        };
        if let Some(v) = quoted("unknown variant ", '`', '`') {
            unique(&|_, val| val.as_str() == Some(v.as_str()))
        } else if let Some(s) = quoted(": string ", '"', '"') {
            unique(&|_, val| val.as_str() == Some(s.as_str()))
        } else if let Some(n) = ["integer ", "floating point ", "boolean "]
            .iter()
            .find_map(|p| quoted(&format!(": {p}"), '`', '`'))
        {
            unique(&|_, val| scalar_text(val).is_some_and(|t| t == n))
        } else {
            None
        }
    };
    match found {
        Some(rest) => path.join(&rest),
        None => path.clone(),
    }
}

/// The text serde uses for a scalar in `invalid type`/`invalid value` messages.
fn scalar_text(v: &Value) -> Option<String> {
    match v {
        Value::Integer(i) => Some(i.to_string()),
        Value::Float(f) => Some(f.to_string()),
        Value::Boolean(b) => Some(b.to_string()),
        _ => None,
    }
}

/// Depth-first search of `v` for the entries `(key, value)` accepted by `hit` (`key` is `None`
/// for array items); their paths relative to `v`, in key order.
fn find_all(v: &Value, hit: &dyn Fn(Option<&str>, &Value) -> bool) -> Vec<KeyPath> {
    let mut out = Vec::new();
    let mut walk = |seg: Seg, key: Option<&str>, val: &Value| {
        let here = KeyPath(vec![seg]);
        if hit(key, val) {
            out.push(here.clone());
        }
        out.extend(find_all(val, hit).into_iter().map(|rest| here.join(&rest)));
    };
    match v {
        Value::Table(t) => {
            for (k, val) in t {
                walk(Seg::Key(k.clone()), Some(k), val);
            }
        }
        Value::Array(a) => {
            for (i, val) in a.iter().enumerate() {
                walk(Seg::Index(i), None, val);
            }
        }
        _ => {}
    }
    out
}

/// Merge `over` into `base` (see the module docs for the rule).
pub fn merge(base: &mut Table, over: &Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => {
                let retyped = ["type", "kind", "source"].iter().any(
                    |tag| matches!((b.get(*tag), o.get(*tag)), (Some(bt), Some(ot)) if bt != ot),
                );
                if retyped {
                    base.insert(k.clone(), v.clone());
                } else {
                    merge(b, o);
                }
            }
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// Set the value at a dotted key path, creating tables on the way.
///
/// # Errors
/// A message when a segment on the way is not a table.
pub fn set_path(table: &mut Table, path: &KeyPath, value: Value) -> Result<(), String> {
    let Some((last, init)) = path.0.split_last() else {
        return Err("empty key".into());
    };
    let mut cur = table;
    for seg in init {
        let Seg::Key(k) = seg else { return Err(format!("index in key `{path}`")) };
        let next = cur.entry(k.clone()).or_insert_with(|| Value::Table(Table::new()));
        match next {
            Value::Table(t) => cur = t,
            _ => return Err(format!("`{k}` in `{path}` is not a table")),
        }
    }
    let Seg::Key(k) = last else { return Err(format!("index in key `{path}`")) };
    cur.insert(k.clone(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(text: &str) -> Document {
        Document::parse(Path::new("t.toml"), text.to_string()).unwrap()
    }

    #[test]
    fn merge_recurses_and_replaces_retyped_tables() {
        let mut base =
            doc("a = 1\n[law]\ntype = \"fixed\"\nk = 1\nd = 2\n[c]\nx = 1\ny = 2\n").table;
        let over = doc("[law]\ntype = \"biomimetic\"\nq = 3\n[c]\ny = 5\n").table;
        merge(&mut base, &over);
        let law = base["law"].as_table().unwrap();
        assert_eq!(law.len(), 2, "a retyped table is replaced whole: {law:?}");
        let c = base["c"].as_table().unwrap();
        assert_eq!((c["x"].as_integer(), c["y"].as_integer()), (Some(1), Some(5)));
    }

    #[test]
    fn locate_finds_nested_keys_and_array_items() {
        let d = doc(
            "name = \"x\"\n\n[law]\ntype = \"fixed\"\nk = 3\n\n[[conditions]]\nname = \"A\"\n\n[[conditions]]\nname = \"B\"\nlaw = { k = -1 }\n",
        );
        assert_eq!(d.locate(&KeyPath::parse("law.k")), Some((5, 2)));
        assert_eq!(d.locate(&KeyPath::parse("conditions[1].law.k")), Some((12, 4)));
        assert_eq!(d.locate(&KeyPath::parse("law.missing")), Some((3, 1)));
        assert_eq!(d.locate(&KeyPath::parse("nothing")), None);
    }

    #[test]
    fn syntax_errors_name_the_line() {
        let e = Document::parse(Path::new("f.toml"), "a = 1\nb = = 2\n".into()).unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        assert!(e.to_string().starts_with("f.toml:2: "), "{e}");
    }

    #[test]
    fn set_path_creates_tables() {
        let mut t = Table::new();
        set_path(&mut t, &KeyPath::parse("a.b.c"), Value::Integer(3)).unwrap();
        assert_eq!(t["a"]["b"]["c"].as_integer(), Some(3));
    }
}
