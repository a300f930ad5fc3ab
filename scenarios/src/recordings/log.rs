//! The laser log every command reads, whatever the recording: laser scans with the robot's and
//! the laser's odometry poses, odometry and true poses, as CARMEN logs hold them
//! ([`crate::recordings::carmen`] reads those, [`crate::recordings::assemble()`] turns a ROS bag's
//! or an MCAP file's messages into one).

use std::collections::BTreeMap;

use qftr_core::scan::{LaserScan, Pose2};

/// One laser scan with its poses (a `ROBOTLASERk` line of a CARMEN log).
#[derive(Clone, Debug, PartialEq)]
pub struct LaserMessage {
    /// Laser index in the rig (`ROBOTLASERk`: `k - 1`).
    pub laser: usize,
    /// The scan; `scan.laser == laser`, `scan.timestamp` is the message's timestamp.
    pub scan: LaserScan,
    /// The laser's pose in the odometry frame.
    pub laser_pose: Pose2,
    /// The robot's pose in the odometry frame.
    pub robot_pose: Pose2,
    /// Translational and rotational velocity of the robot (m/s, rad/s).
    pub tv: f64,
    /// Rotational velocity, rad/s.
    pub rv: f64,
    /// 1-based line in the file.
    pub line: usize,
}

/// One odometry sample (an `ODOM` line).
#[derive(Clone, Debug, PartialEq)]
pub struct OdomMessage {
    /// The robot's odometry pose.
    pub pose: Pose2,
    /// Translational velocity, m/s.
    pub tv: f64,
    /// Rotational velocity, rad/s.
    pub rv: f64,
    /// Acceleration, m/s^2.
    pub accel: f64,
    /// Timestamp, seconds.
    pub timestamp: f64,
    /// 1-based line.
    pub line: usize,
}

/// One true pose with its odometry pose (a `TRUEPOS` line).
#[derive(Clone, Debug, PartialEq)]
pub struct TruePosMessage {
    /// The robot's true pose (world frame).
    pub true_pose: Pose2,
    /// Its odometry pose at the same time.
    pub odom_pose: Pose2,
    /// Timestamp, seconds.
    pub timestamp: f64,
    /// 1-based line.
    pub line: usize,
}

/// The scans of one instant: consecutive laser messages with the same timestamp.
#[derive(Clone, Debug, PartialEq)]
pub struct Instant {
    /// The scans (in log order).
    pub scans: Vec<LaserScan>,
    /// The robot's odometry pose (from the first message).
    pub odom: Pose2,
    /// Index in [`LaserLog::lasers`] of the first message.
    pub first_message: usize,
}

/// A laser log: the messages of a recording, in its order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LaserLog {
    /// Laser messages in log order.
    pub lasers: Vec<LaserMessage>,
    /// `ODOM` messages.
    pub odom: Vec<OdomMessage>,
    /// `TRUEPOS` messages.
    pub truepos: Vec<TruePosMessage>,
    /// Comment and blank lines.
    pub comments: usize,
    /// Lines of unknown message types, by type.
    pub skipped: BTreeMap<String, usize>,
}

impl LaserLog {
    /// Lines of unknown types skipped.
    pub fn skipped_total(&self) -> usize {
        self.skipped.values().sum()
    }

    /// One line saying what was skipped (`None` when nothing was), for a single report.
    pub fn skipped_summary(&self) -> Option<String> {
        if self.skipped.is_empty() {
            return None;
        }
        let kinds: Vec<String> = self
            .skipped
            .iter()
            .map(|(k, n)| format!("{k} x{n}"))
            .collect();
        Some(format!(
            "skipped {} line(s) of message types this reader does not use: {}",
            self.skipped_total(),
            kinds.join(", ")
        ))
    }

    /// The laser messages grouped into instants (consecutive messages sharing a timestamp).
    pub fn instants(&self) -> Vec<Instant> {
        let mut out: Vec<Instant> = Vec::new();
        for (i, m) in self.lasers.iter().enumerate() {
            match out.last_mut() {
                Some(last)
                    if last.scans.last().map(|s| s.timestamp) == Some(m.scan.timestamp)
                        && !last.scans.iter().any(|s| s.laser == m.laser) =>
                {
                    last.scans.push(m.scan.clone())
                }
                _ => out.push(Instant {
                    scans: vec![m.scan.clone()],
                    odom: m.robot_pose,
                    first_message: i,
                }),
            }
        }
        out
    }
}
