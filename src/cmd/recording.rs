//! The options every command that reads a recording shares (`--scan-topic`, `--odom-topic`),
//! and the one reader they call: CARMEN logs, ROS 1 bags and MCAP files, chosen by content or
//! extension (`qftr_scenarios::recordings`).

use super::InputError;
use qftr_scenarios::recordings::LaserLog;
use qftr_scenarios::recordings::{LogOptions, read_any};
use std::path::Path;

/// How to read a ROS bag or an MCAP file (ignored for CARMEN logs).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct LogArgs {
    /// The `LaserScan` topic of a bag or an MCAP file (default: the only one); several,
    /// comma-separated, are the lasers 0, 1, ... of a rig.
    #[arg(long, value_name = "TOPIC")]
    pub scan_topic: Option<String>,
    /// The odometry topic (`nav_msgs/Odometry`; default: the only one, else `/tf` odom -> base).
    #[arg(long, value_name = "TOPIC")]
    pub odom_topic: Option<String>,
    /// Read NaN ranges as no return, not as REP 117's invalid readings (drivers older than
    /// REP 117; the shared recording's scans.clf was converted so).
    #[arg(long)]
    pub nan_is_no_return: bool,
}

impl LogArgs {
    /// The reader's options.
    pub fn options(&self) -> LogOptions {
        LogOptions {
            scan_topic: self.scan_topic.clone(),
            odom_topic: self.odom_topic.clone(),
            nan_is_no_return: self.nan_is_no_return,
            ..LogOptions::default()
        }
    }
}

/// Reads a recording; failures are input errors naming the file (and line or record).
pub fn read_log(path: &Path, args: &LogArgs) -> anyhow::Result<LaserLog> {
    let log = read_any(path, &args.options()).map_err(|e| InputError(e.to_string()))?;
    if log.lasers.is_empty() {
        return Err(InputError(format!(
            "{}: no laser scan (ROBOTLASERk lines, or LaserScan messages)",
            path.display()
        ))
        .into());
    }
    Ok(log)
}
