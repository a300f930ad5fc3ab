//! Why a recording could not be read: a CARMEN log's error, an I/O error, a malformed record of
//! a bag or an MCAP file, or a recording that cannot be used as asked.

use thiserror::Error;

use crate::recordings::carmen::CarmenError;

/// Why a recording could not be read.
#[derive(Debug, Error)]
pub enum LogError {
    /// A CARMEN log's error (names the file, line and field).
    #[error(transparent)]
    Carmen(#[from] CarmenError),
    /// The file could not be opened or read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A record of a bag or an MCAP file is malformed or truncated.
    #[error("{file}: {record}: {reason}")]
    Record {
        /// The file.
        file: String,
        /// Which record (`message 12 on /scan (sensor_msgs/LaserScan)`, `chunk 3`, ...).
        record: String,
        /// What is wrong.
        reason: String,
    },
    /// The recording is well formed but cannot be used as asked (no scan topic, several, ...).
    #[error("{file}: {reason}")]
    Content {
        /// The file.
        file: String,
        /// What is wrong.
        reason: String,
    },
}
