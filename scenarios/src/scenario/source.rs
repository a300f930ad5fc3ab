//! Key paths of a scenario file (`rig[1].fov_deg`) and where they are in its text: the file and
//! line every error names.

use std::ops::Range;

use toml::de::{DeTable, DeValue};

use crate::error::Location;

/// A segment of a key path.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Seg {
    /// A table key.
    Key(String),
    /// An index in a list of tables.
    Index(usize),
}

/// The path as a file writes it: `rig[1].fov_deg`.
pub(crate) fn path_string(path: &[Seg]) -> String {
    joined(path, |i| format!("[{i}]"))
}

/// The key-table name of a path: indices become `[]`.
pub(crate) fn schema_name(path: &[Seg]) -> String {
    joined(path, |_| "[]".to_string())
}

/// The keys of `path` joined with `.`, each index written as `index` spells it.
fn joined(path: &[Seg], index: impl Fn(usize) -> String) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&index(*i)),
        }
    }
    s
}

/// Line lookups in the file's text.
pub(crate) struct Source<'a> {
    /// The file's text (empty for a built-in or a manifest's scenario).
    pub(crate) text: &'a str,
    /// The file's name in errors.
    pub(crate) file: &'a str,
    /// The parsed file with spans, once parsed.
    pub(crate) doc: Option<DeTable<'a>>,
}

impl Source<'_> {
    /// The 1-based line of byte `offset`.
    pub(crate) fn line_of_offset(&self, offset: usize) -> usize {
        self.text.as_bytes()[..offset.min(self.text.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    /// Span of the key (or array entry) at `path` in the file, if the file has it.
    pub(crate) fn span(&self, path: &[Seg]) -> Option<Range<usize>> {
        let doc = self.doc.as_ref()?;
        let mut table: &DeTable<'_> = doc;
        let mut value: Option<&DeValue<'_>> = None;
        let mut span = None;
        for seg in path {
            match seg {
                Seg::Key(k) => {
                    if let Some(v) = value {
                        table = v.as_table()?;
                    }
                    let (key, v) = table.get_key_value(k.as_str())?;
                    span = Some(key.span());
                    value = Some(v.get_ref());
                }
                Seg::Index(i) => {
                    let arr = value?.as_array()?;
                    let item = arr.get(*i)?;
                    span = Some(item.span());
                    value = Some(item.get_ref());
                }
            }
        }
        span
    }

    /// The location of `path`, or of the first of `also` present in the file, else of the
    /// deepest prefix present; line 0 when the value is inherited.
    pub(crate) fn at(&self, path: &[Seg], also: &[Vec<Seg>]) -> Location {
        let line = std::iter::once(path.to_vec())
            .chain(also.iter().cloned())
            .find_map(|p| self.span(&p))
            .or_else(|| (1..path.len()).rev().find_map(|n| self.span(&path[..n])))
            .map(|s| self.line_of_offset(s.start))
            .unwrap_or(0);
        Location {
            file: self.file.to_string(),
            line,
        }
    }
}

/// A key segment.
pub(crate) fn key(k: &str) -> Seg {
    Seg::Key(k.into())
}

/// Parses a path as a file writes it (`rig[1].fov_deg`).
pub(crate) fn parse_path(p: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in p.split('.') {
        if let Some((name, rest)) = part.split_once('[') {
            out.push(key(name));
            if let Ok(i) = rest.trim_end_matches(']').parse() {
                out.push(Seg::Index(i));
            }
        } else {
            out.push(key(part));
        }
    }
    out
}

/// The TOML type of a value, as errors name it.
pub(crate) fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a datetime",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}
