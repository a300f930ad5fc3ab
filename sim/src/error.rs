//! The simulator's errors.

use thiserror::Error;

/// Why a world could not be built or run.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A configuration value is out of range; `field` is its scenario key (`crowd.people`,
    /// `rig[1].fov_deg`, ...).
    #[error("invalid scenario value {field}: {reason}")]
    Config {
        /// The scenario key, as written in a scenario file.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A laser scan could not be assembled (an internal inconsistency of the rig).
    #[error("laser scan: {0}")]
    Scan(#[from] qftr_core::scan::ScanError),
}

impl SimError {
    /// A [`SimError::Config`] for `field`.
    pub fn config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        SimError::Config {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
