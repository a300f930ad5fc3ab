//! The errors of this crate. Every message that comes from a file names the file, the line
//! (where there is one) and the key or field.

use std::path::{Path, PathBuf};
use thiserror::Error;

use crate::recordings::CarmenError;

/// Where a scenario value came from: a file and a 1-based line, or a built-in.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file, or `<built-in NAME>`.
    pub file: String,
    /// 1-based line; 0 when there is none (a built-in, or a value inherited from one).
    pub line: usize,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line == 0 {
            write!(f, "{}", self.file)
        } else {
            write!(f, "{}:{}", self.file, self.line)
        }
    }
}

/// Why a scenario could not be resolved, a dataset built or read, or a file written.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// Neither a built-in scenario name nor an existing file.
    #[error("unknown scenario `{name}`: not a built-in ({known}) and no such file")]
    UnknownScenario {
        /// What was asked for.
        name: String,
        /// The built-in names, comma-separated.
        known: String,
    },
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A TOML syntax error.
    #[error("{at}: invalid TOML: {message}")]
    Syntax {
        /// Where.
        at: Location,
        /// The parser's message.
        message: String,
    },
    /// A key that no scenario has (typos must not pass silently).
    #[error("{at}: key `{key}`: unknown key{hint}")]
    UnknownKey {
        /// Where.
        at: Location,
        /// The full key, e.g. `crowd.peple`.
        key: String,
        /// ", did you mean ...?" or empty.
        hint: String,
    },
    /// A value of the wrong TOML type.
    #[error("{at}: key `{key}`: expected {expected}, found {found}")]
    WrongType {
        /// Where.
        at: Location,
        /// The full key.
        key: String,
        /// What the key takes.
        expected: String,
        /// What the file has.
        found: String,
    },
    /// A value outside its range, or values that do not fit together.
    #[error("{at}: key `{key}`: {reason}")]
    OutOfRange {
        /// Where.
        at: Location,
        /// The full key.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// `extends` names no built-in scenario, or files extend each other in a cycle.
    #[error("{at}: key `extends`: {reason}")]
    Extends {
        /// Where.
        at: Location,
        /// What is wrong.
        reason: String,
    },
    /// A CARMEN log could not be read.
    #[error(transparent)]
    Carmen(#[from] CarmenError),
    /// A dataset folder's file is missing or malformed.
    #[error("{file}{}: {reason}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    BadDataset {
        /// The file.
        file: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// What is wrong.
        reason: String,
    },
    /// The simulator rejected the configuration or failed.
    #[error("simulation: {0}")]
    Sim(#[from] qftr_sim::SimError),
    /// The perception pipeline rejected its parameters or a scan.
    #[error("perception: {0}")]
    Perception(#[from] qftr_core::perception::PerceptionError),
    /// Writing an output failed (disk full, permissions...).
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// An MCAP writer error.
    #[error("writing {}: {message}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The MCAP library's message.
        message: String,
    },
}

impl ScenarioError {
    /// Whether the error is the user's input (a bad scenario, a malformed file): the CLI exits 2.
    pub fn is_input(&self) -> bool {
        match self {
            ScenarioError::UnknownScenario { .. }
            | ScenarioError::Read { .. }
            | ScenarioError::Syntax { .. }
            | ScenarioError::UnknownKey { .. }
            | ScenarioError::WrongType { .. }
            | ScenarioError::OutOfRange { .. }
            | ScenarioError::Extends { .. }
            | ScenarioError::Carmen(_)
            | ScenarioError::BadDataset { .. } => true,
            ScenarioError::Sim(e) => matches!(e, qftr_sim::SimError::Config { .. }),
            ScenarioError::Perception(_) => true,
            ScenarioError::Write { .. } | ScenarioError::Mcap { .. } => false,
        }
    }
}

/// The [`ScenarioError::Write`] of an I/O error writing `path`, for `map_err`.
pub(crate) fn werr(path: &Path) -> impl Fn(std::io::Error) -> ScenarioError + '_ {
    move |source| ScenarioError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// A [`ScenarioError::BadDataset`]: dataset file `file` is missing or malformed (at `line`).
pub(crate) fn bad_dataset(
    file: &Path,
    line: Option<usize>,
    reason: impl Into<String>,
) -> ScenarioError {
    ScenarioError::BadDataset {
        file: file.display().to_string(),
        line,
        reason: reason.into(),
    }
}
