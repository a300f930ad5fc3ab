//! `qftr replay LOG --ros2`: a recording (CARMEN, ROS 1 bag, MCAP) published as ROS 2 topics
//! at its own timing (`--rate R` times as fast): each laser's scans as
//! `sensor_msgs/msg/LaserScan` (sensor-data QoS) and the robot's odometry as
//! `nav_msgs/msg/Odometry`, so `qftr live --ros2`, or any ROS 2 node, can be tried without a
//! robot.

use std::path::PathBuf;
use std::time::Duration;

use super::{CmdResult, InputError, Outcome};
use crate::live::log_source::pace;
use crate::live::messages::{LaserScan, Odometry};
use crate::live::{recording_frame, ros2, signal};
use ros2_client::Publisher;

/// How long a replay waits for the odometry's reader once the scans' reader is matched.
const ODOM_WAIT: Duration = Duration::from_secs(5);

/// Arguments of `qftr replay`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The recording.
    pub log: PathBuf,
    /// Publish to ROS 2 (the only output, for now; required).
    #[arg(long)]
    pub ros2: bool,
    /// Play it R times as fast (0: as fast as possible).
    #[arg(long, value_name = "R", default_value_t = 1.0)]
    pub rate: f64,
    /// The topic of laser k's scans, one per laser (default `/scan`, `/scan_1`, ...).
    #[arg(long, value_name = "TOPIC")]
    pub scan_topic: Vec<String>,
    /// The odometry topic (`none`: no odometry).
    #[arg(long, value_name = "TOPIC", default_value = "/odom")]
    pub odom_topic: String,
    /// The DDS domain (default: `ROS_DOMAIN_ID`, else 0).
    #[arg(long, value_name = "N")]
    pub domain_id: Option<u16>,
    /// Wait up to S seconds for a scan topic to have a subscriber before the first message (sensor data is best effort: what is sent before a subscriber is matched is
    /// lost); 0 starts at once.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub wait_s: f64,
}

/// Runs `qftr replay`.
pub fn run(args: Args) -> CmdResult {
    if !args.ros2 {
        return Err(InputError("give --ros2 (the output to publish to)".into()).into());
    }
    if !(args.rate >= 0.0 && args.rate.is_finite()) {
        return Err(InputError(format!("--rate {}: give 0 or more", args.rate)).into());
    }
    let log = super::recording::read_log(&args.log, &Default::default())?;
    let lasers = log.lasers.iter().map(|m| m.laser + 1).max().unwrap_or(0);
    let topic = |k: usize| {
        args.scan_topic.get(k).cloned().unwrap_or_else(|| {
            if k == 0 {
                "/scan".into()
            } else {
                format!("/scan_{k}")
            }
        })
    };
    let topics: Vec<String> = (0..lasers).map(topic).collect();
    let odom_topic = (args.odom_topic != "none").then(|| args.odom_topic.clone());
    let what = format!(
        "publishers on {}",
        topics
            .iter()
            .chain(&odom_topic)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ")
    );
    let (node, (scans, odom)) = ros2::node_with(
        "qftr_replay",
        ros2::domain_id(args.domain_id)?,
        &what,
        ros2::SETUP_DEADLINE,
        ros2::SETUP_ATTEMPTS,
        move |node| {
            let scans = topics
                .iter()
                .map(|t| {
                    ros2::publisher::<LaserScan>(
                        node,
                        t,
                        "sensor_msgs",
                        "LaserScan",
                        ros2::sensor_qos(),
                    )
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            let odom = match &odom_topic {
                None => None,
                Some(t) => Some(ros2::publisher::<Odometry>(
                    node,
                    t,
                    "nav_msgs",
                    "Odometry",
                    ros2::sensor_qos(),
                )?),
            };
            Ok((scans, odom))
        },
    )?;
    signal::install();
    if args.wait_s > 0.0 {
        let all: Vec<&Publisher<LaserScan>> = scans.iter().collect();
        let wait = Duration::from_secs_f64(args.wait_s.min(3600.0));
        if ros2::wait_for_subscribers(&node, &all, wait, signal::flag()) {
            // A node that reads the scans usually reads the odometry too, and its reader is
            // matched a moment after; a few seconds, not the whole wait, for one that does not.
            if let Some(o) = &odom {
                ros2::wait_for_subscribers(&node, &[o], wait.min(ODOM_WAIT), signal::flag());
            }
            // The subscriber's side of the match settles a moment later.
            std::thread::sleep(Duration::from_millis(2000));
        } else {
            eprintln!(
                "replay: no subscriber on the scan topics after {} s; publishing anyway",
                args.wait_s
            );
        }
    }
    let stamps: Vec<f64> = log.lasers.iter().map(|m| m.scan.timestamp).collect();
    let mut published = 0usize;
    let mut failed = 0usize;
    let done = pace(&stamps, args.rate, signal::flag(), |i| {
        let m = &log.lasers[i];
        if let Some(o) = &odom
            && o.publish(ros2::odometry_of(m.robot_pose, m.scan.timestamp))
                .is_err()
        {
            failed += 1;
        }
        let msg = ros2::message_of(&m.scan, &recording_frame(m.laser));
        match scans[m.laser].publish(msg) {
            Ok(()) => published += 1,
            Err(_) => failed += 1,
        }
    });
    eprintln!(
        "replay: {} of {} scans published{}{}",
        published,
        stamps.len(),
        if failed > 0 {
            format!(", {failed} messages failed")
        } else {
            String::new()
        },
        if done { "" } else { " (stopped)" }
    );
    // Let the last samples leave before the participant goes.
    std::thread::sleep(Duration::from_millis(200));
    Ok(Outcome::Ok)
}
