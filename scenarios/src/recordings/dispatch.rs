//! One entry point for every recording a command reads: CARMEN logs, ROS 1 bags
//! ([`crate::recordings::bag`]) and MCAP files ([`crate::recordings::mcap_in`]), chosen by
//! content (the files' magic bytes) or else by extension, all turned into the same
//! [`LaserLog`].

use std::path::Path;

use crate::recordings::assemble::{LogOptions, assemble};
use crate::recordings::bag::{BAG_MAGIC, read_bag};
use crate::recordings::carmen;
use crate::recordings::error::LogError;
use crate::recordings::log::LaserLog;
use crate::recordings::mcap_in::{MCAP_MAGIC, read_mcap};

/// The formats [`read_any`] reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogFormat {
    /// A CARMEN log (text).
    Carmen,
    /// A ROS 1 bag (`#ROSBAG V2.0`).
    Bag,
    /// An MCAP file (ROS 2, Foxglove).
    Mcap,
}
/// The format of `path`: by its first bytes, else by its extension (`.bag`, `.mcap`), else CARMEN.
/// A pipe or other non-regular file (`/dev/stdin`) is not sniffed, since the bytes read could
/// not be read again: it goes by its extension, else CARMEN (bags and MCAP files need seeking).
pub fn format_of(path: &Path) -> Result<LogFormat, LogError> {
    use std::io::Read;
    let file = path.display().to_string();
    let io = |source| LogError::Io {
        file: file.clone(),
        source,
    };
    let mut head = Vec::with_capacity(16);
    if std::fs::metadata(path).map_err(io)?.is_file() {
        std::fs::File::open(path)
            .and_then(|f| f.take(16).read_to_end(&mut head))
            .map_err(io)?;
    }
    if head.starts_with(BAG_MAGIC) {
        return Ok(LogFormat::Bag);
    }
    if head.starts_with(MCAP_MAGIC) {
        return Ok(LogFormat::Mcap);
    }
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    Ok(match ext.as_deref() {
        Some("bag") => LogFormat::Bag,
        Some("mcap") => LogFormat::Mcap,
        _ => LogFormat::Carmen,
    })
}

/// Reads a CARMEN log, a ROS 1 bag or an MCAP file into a [`LaserLog`].
pub fn read_any(path: &Path, opts: &LogOptions) -> Result<LaserLog, LogError> {
    match format_of(path)? {
        LogFormat::Carmen => Ok(carmen::read_log_with(path, &opts.carmen)?),
        LogFormat::Bag => assemble(&read_bag(path)?, opts),
        LogFormat::Mcap => assemble(&read_mcap(path)?, opts),
    }
}
