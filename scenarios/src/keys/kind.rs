//! The entries of the key tables: a key's TOML type and range ([`KeyKind`]) and its documented
//! entry ([`KeyDoc`]), with the short constructors every table writes its entries with.

/// The TOML type of a key and the range of its values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KeyKind {
    /// A finite float in `[min, max]` (`(min, max]` when `min_open`); integers are accepted.
    Float {
        /// Smallest value.
        min: f64,
        /// Largest value.
        max: f64,
        /// Whether `min` itself is excluded.
        min_open: bool,
    },
    /// Like `Float`, but may be absent (then inherited, see the doc).
    OptFloat {
        /// Smallest value.
        min: f64,
        /// Largest value.
        max: f64,
        /// Whether `min` itself is excluded.
        min_open: bool,
    },
    /// An integer in `[min, max]`.
    Int {
        /// Smallest value.
        min: i64,
        /// Largest value.
        max: i64,
    },
    /// `true` or `false`.
    Bool,
    /// A string (non-empty when `nonempty`).
    Str {
        /// Whether the empty string is rejected.
        nonempty: bool,
    },
    /// One of a few strings.
    Enum(&'static [&'static str]),
    /// A list of `[x, y]` points (finite numbers).
    Points,
}

impl KeyKind {
    /// A short human name of the type and range, e.g. `float in (0, 1000]`.
    pub fn describe(&self) -> String {
        fn range(min: f64, max: f64, open: bool) -> String {
            let lo = if open { "(" } else { "[" };
            if max.is_infinite() {
                format!("{lo}{min}, inf)")
            } else {
                format!("{lo}{min}, {max}]")
            }
        }
        match *self {
            KeyKind::Float { min, max, .. } if min == f64::MIN && max == f64::MAX => {
                "finite float".into()
            }
            KeyKind::Int {
                min: 0,
                max: i64::MAX,
            } => "integer >= 0".into(),
            KeyKind::Float { min, max, min_open } => {
                format!("float in {}", range(min, max, min_open))
            }
            KeyKind::OptFloat { min, max, min_open } => {
                format!("optional float in {}", range(min, max, min_open))
            }
            KeyKind::Int { min, max } => format!("integer in [{min}, {max}]"),
            KeyKind::Bool => "boolean".into(),
            KeyKind::Str { nonempty: true } => "non-empty string".into(),
            KeyKind::Str { nonempty: false } => "string".into(),
            KeyKind::Enum(v) => format!(
                "one of {}",
                v.iter()
                    .map(|s| format!("\"{s}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            KeyKind::Points => "list of [x, y] points".into(),
        }
    }

    /// The TOML type name this kind expects.
    pub fn expected(&self) -> &'static str {
        match self {
            KeyKind::Float { .. } | KeyKind::OptFloat { .. } => "a float",
            KeyKind::Int { .. } => "an integer",
            KeyKind::Bool => "a boolean",
            KeyKind::Str { .. } | KeyKind::Enum(_) => "a string",
            KeyKind::Points => "a list of [x, y] points",
        }
    }
}

/// Whether `v` is a list of `[x, y]` points of finite numbers (a [`KeyKind::Points`] value).
pub fn is_points(v: &toml::Value) -> bool {
    let num = |v: &toml::Value| match v {
        toml::Value::Float(x) => x.is_finite(),
        toml::Value::Integer(_) => true,
        _ => false,
    };
    match v {
        toml::Value::Array(items) => items
            .iter()
            .all(|p| matches!(p, toml::Value::Array(xy) if xy.len() == 2 && xy.iter().all(num))),
        _ => false,
    }
}

/// One documented key. List keys are written `phase[].duration_s`.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyDoc {
    /// The key path as written in a file: `hall.length_m`, `rig[].fov_deg`, `seed`.
    pub key: String,
    /// Type and range.
    pub kind: KeyKind,
    /// One line.
    pub doc: String,
}

/// A closed float range `[min, max]` .
pub(crate) const fn f(min: f64, max: f64) -> KeyKind {
    KeyKind::Float {
        min,
        max,
        min_open: false,
    }
}

/// One key's entry.
pub(crate) fn k(key: &str, kind: KeyKind, doc: &str) -> KeyDoc {
    KeyDoc {
        key: key.into(),
        kind,
        doc: doc.into(),
    }
}

/// A float range `(0, max]`.
pub(crate) const fn fpos(max: f64) -> KeyKind {
    KeyKind::Float {
        min: 0.0,
        max,
        min_open: true,
    }
}

/// An optional float range `(0, max]`.
pub(crate) const fn opt_pos(max: f64) -> KeyKind {
    KeyKind::OptFloat {
        min: 0.0,
        max,
        min_open: true,
    }
}

/// An optional closed float range `[min, max]`.
pub(crate) const fn opt(min: f64, max: f64) -> KeyKind {
    KeyKind::OptFloat {
        min,
        max,
        min_open: false,
    }
}

/// An integer range `[min, max]`.
pub(crate) const fn int(min: i64, max: i64) -> KeyKind {
    KeyKind::Int { min, max }
}
