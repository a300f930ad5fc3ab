//! `--odometry log|scan-matching` of `detect`, `eval` and `realism`: where the robot's
//! ego-motion comes from. A log without odometry (every laser message carries the same robot
//! pose: a still scanner, or a recording made without the base's odometry) would make every
//! wall of a moving robot look new, so unless told otherwise such a log is read with scan
//! matching (ICP, `qftr_core::icp`), and the program says so on stderr.

use qftr_core::perception::PerceptionParams;
use qftr_scenarios::recordings::LaserLog;

/// Where ego-motion comes from.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OdometryMode {
    /// The log's odometry (corrected by scan matching only if the perception settings ask).
    Log,
    /// Scan matching on top of the log's poses (a fixed pose when the log has no odometry).
    ScanMatching,
}

/// Whether the log has odometry: its laser messages' robot poses are not all the same.
pub fn has_odometry(log: &LaserLog) -> bool {
    let mut poses = log.lasers.iter().map(|m| m.robot_pose);
    let Some(first) = poses.next() else {
        return false;
    };
    poses.any(|p| p != first) || log.odom.iter().any(|o| o.pose != first)
}

/// Sets `params.scan_matching` for `mode` (`None`: scan matching when the log has no
/// odometry) and says on stderr what was chosen when it is not the log's odometry.
pub fn apply(
    mode: Option<OdometryMode>,
    log: &LaserLog,
    path: &std::path::Path,
    params: &mut PerceptionParams,
) {
    apply_known(mode, has_odometry(log), path, params);
}

/// [`apply`] for a log known to have odometry (`has`) or not, without holding it (a log read
/// as a stream).
pub fn apply_known(
    mode: Option<OdometryMode>,
    has: bool,
    path: &std::path::Path,
    params: &mut PerceptionParams,
) {
    let mode = mode.unwrap_or(if has {
        OdometryMode::Log
    } else {
        OdometryMode::ScanMatching
    });
    if mode == OdometryMode::ScanMatching {
        params.scan_matching = true;
        if !has {
            // No odometry: the prediction is the last matched motion (constant velocity), and
            // nothing should pull the match towards it.
            params.icp_prior_weight = 0.0;
            params.constant_velocity = true;
        }
        if has {
            eprintln!(
                "{}: ego-motion from the log's odometry corrected by scan matching",
                path.display()
            );
        } else {
            eprintln!(
                "{}: the log has no odometry (the pose is fixed): estimating ego-motion by scan matching alone",
                path.display()
            );
        }
    }
}
