//! Recordings turned into the laser log every command reads.
//!
//! A bag or an MCAP file is first read into a [`Recording`] (the laser scans of every
//! `LaserScan` topic, the odometry of every odometry topic, every transform of `/tf` and
//! `/tf_static`), then [`assemble`]d the way the shared recording's CARMEN log was made
//! (`shared/data/real/leigh-moving-1/README.md`): the robot's pose at a scan's time is the
//! odometry interpolated linearly at the scan's header stamp, and the laser's pose is that pose
//! composed with the laser's mounting (the `tf` chain from the robot's base frame to the scan's
//! frame, as ROS' `tf` looks it up).
//!
//! - **Scan topic**: [`LogOptions::scan_topic`], or the only `LaserScan` topic (an error lists
//!   them when there are several); a comma-separated list reads a rig (laser 0, 1, ...).
//! - **Odometry**: [`LogOptions::odom_topic`], or the only `nav_msgs/Odometry` topic (a
//!   `foxglove.PoseInFrame` topic whose name says `odom` counts too: our own MCAP export's
//!   `/robot/odom_pose`), or else the `odom -> base` transforms of `/tf` (ROS REP 105 frames).
//!   A recording with neither reads as a CARMEN log without odometry: the robot stays at the
//!   origin.
//! - **Readings** keep their recorded values; REP 117 gives their meaning with the message's own
//!   `range_min` / `range_max` (NaN: error, `-inf` or below `range_min`: invalid, `+inf` or at or
//!   beyond `range_max`: no return), as [`qftr_core::scan::classify_range`] does for CARMEN;
//!   [`LogOptions::nan_is_no_return`] reads NaN as no return, for drivers older than REP 117.
//!
//! `LaserMessage::line` of a bag or an MCAP scan is the 1-based number of its message in the
//! file (the record errors name).

use std::collections::BTreeMap;

use qftr_core::scan::{LaserScan, Pose2, normalize_angle};

use crate::recordings::carmen::ReadOptions;
use crate::recordings::error::LogError;
use crate::recordings::log::{LaserLog, LaserMessage, OdomMessage};
use crate::recordings::recording::{
    RecordedPose, RecordedScan, RecordedTransform, Recording, frame_name,
};

/// What [`assemble`] and [`crate::recordings::read_any`] may be asked.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogOptions {
    /// The `LaserScan` topic to read (default: the only one); comma-separated topics are the
    /// lasers 0, 1, ... of a rig.
    pub scan_topic: Option<String>,
    /// The odometry topic (default: the only one, else `/tf`).
    pub odom_topic: Option<String>,
    /// Read NaN ranges as no return instead of REP 117's invalid reading (drivers written
    /// before REP 117 used NaN for "nothing in range"; the shared recording's CARMEN conversion
    /// read them so).
    pub nan_is_no_return: bool,
    /// Settings of the CARMEN reader (minimum ranges CARMEN logs do not record).
    pub carmen: ReadOptions,
}

/// Linear interpolation of poses at `t` (headings along the shorter arc), clamped to the first
/// and last sample; `series` is sorted by time.
pub fn interpolate(series: &[(f64, Pose2)], t: f64) -> Option<Pose2> {
    let (first, last) = (series.first()?, series.last()?);
    if t <= first.0 || t.is_nan() {
        return Some(first.1);
    }
    if t >= last.0 {
        return Some(last.1);
    }
    let k = series.partition_point(|s| s.0 <= t);
    let (a, b) = (&series[k - 1], &series[k]);
    let span = b.0 - a.0;
    let u = if span > 0.0 { (t - a.0) / span } else { 0.0 };
    Some(Pose2::new(
        a.1.x + u * (b.1.x - a.1.x),
        a.1.y + u * (b.1.y - a.1.y),
        normalize_angle(a.1.theta + u * normalize_angle(b.1.theta - a.1.theta)),
    ))
}

/// The tf tree: for each child frame, its parent and its transforms over time.
struct TfTree {
    edges: BTreeMap<String, (String, Vec<(f64, Pose2)>)>,
}

impl TfTree {
    fn new(transforms: &[RecordedTransform]) -> Self {
        let mut edges: BTreeMap<String, (String, Vec<(f64, Pose2)>)> = BTreeMap::new();
        for t in transforms {
            let child = frame_name(&t.child);
            let parent = frame_name(&t.parent);
            let e = edges
                .entry(child)
                .or_insert_with(|| (parent.clone(), Vec::new()));
            // A frame with two parents is not a tree: the first parent wins, as tf warns.
            if e.0 == parent {
                e.1.push((
                    if t.is_static {
                        f64::NEG_INFINITY
                    } else {
                        t.stamp
                    },
                    t.pose,
                ));
            }
        }
        for e in edges.values_mut() {
            e.1.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        Self { edges }
    }

    /// `frame`, its parent, its parent's parent, ... (stops at a loop).
    fn ancestors(&self, frame: &str) -> Vec<String> {
        let mut chain = vec![frame.to_string()];
        while let Some((parent, _)) = self.edges.get(chain.last().map_or("", |s| s.as_str())) {
            if chain.contains(parent) {
                break;
            }
            chain.push(parent.clone());
        }
        chain
    }

    /// The pose of `chain[0]` in the frame `chain[k]` at time `t`.
    fn along(&self, chain: &[String], k: usize, t: f64) -> Pose2 {
        let mut pose = Pose2::default();
        for child in chain[..k].iter().rev() {
            if let Some(p) = self.edges.get(child).and_then(|(_, s)| interpolate(s, t)) {
                pose = pose.compose(&p);
            }
        }
        pose
    }
}

/// Picks a topic: the one asked for, or the only one; errors list what there is.
fn pick<'a>(
    file: &str,
    what: &str,
    flag: &str,
    asked: Option<&str>,
    have: impl Iterator<Item = &'a String>,
) -> Result<Option<String>, LogError> {
    let have: Vec<&String> = have.collect();
    let list = || {
        if have.is_empty() {
            "none".to_string()
        } else {
            have.iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    match asked {
        Some(t) => {
            if have.iter().any(|h| h.as_str() == t) {
                Ok(Some(t.to_string()))
            } else {
                Err(LogError::Content {
                    file: file.into(),
                    reason: format!("no {what} topic `{t}` (the file has: {})", list()),
                })
            }
        }
        None => match have.len() {
            0 => Ok(None),
            1 => Ok(Some(have[0].clone())),
            _ => Err(LogError::Content {
                file: file.into(),
                reason: format!("several {what} topics: {}; choose one with {flag}", list()),
            }),
        },
    }
}

/// The scan topics chosen (laser 0, 1, ...) and their scans as `(laser, scan)`.
pub type ChosenScans<'a> = (Vec<String>, Vec<(usize, &'a RecordedScan)>);

/// The scans [`assemble`] reads, as `(laser index, scan)` in its order (by header stamp, then
/// laser): of the topics [`LogOptions::scan_topic`] names (comma-separated: laser 0, 1, ... of
/// the rig, in that order), or of the only `LaserScan` topic.
pub fn chosen_scans<'a>(
    rec: &'a Recording,
    opts: &LogOptions,
) -> Result<ChosenScans<'a>, LogError> {
    let file = rec.file.as_str();
    let asked: Vec<Option<&str>> = match opts.scan_topic.as_deref() {
        Some(list) => list
            .split(',')
            .map(str::trim)
            .filter(|t| !t.is_empty())
            .map(Some)
            .collect(),
        None => vec![None],
    };
    let mut topics = Vec::new();
    for a in asked {
        let t = pick(file, "LaserScan", "--scan-topic", a, rec.scans.keys())?.ok_or_else(|| {
            LogError::Content {
                file: file.into(),
                reason: format!(
                    "no LaserScan topic (topics: {})",
                    if rec.topics.is_empty() {
                        "none".to_string()
                    } else {
                        rec.topics
                            .iter()
                            .map(|(t, (ty, _))| format!("{t} ({ty})"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    }
                ),
            }
        })?;
        if !topics.contains(&t) {
            topics.push(t);
        }
    }
    let mut scans: Vec<(usize, &RecordedScan)> = topics
        .iter()
        .enumerate()
        .flat_map(|(k, t)| rec.scans[t].iter().map(move |s| (k, s)))
        .collect();
    scans.sort_by(|a, b| a.1.stamp.total_cmp(&b.1.stamp).then(a.0.cmp(&b.0)));
    Ok((topics, scans))
}

/// Turns a recording into the log every command reads (see the module's opening comment).
pub fn assemble(rec: &Recording, opts: &LogOptions) -> Result<LaserLog, LogError> {
    let file = rec.file.as_str();
    let (topics, scans) = chosen_scans(rec, opts)?;
    let odom_topic = pick(
        file,
        "odometry",
        "--odom-topic",
        opts.odom_topic.as_deref(),
        rec.odometry.keys(),
    )?;
    // Poses must be finite, as CARMEN's are (a corrupted message must not steer the grid).
    let finite = |p: &Pose2| p.x.is_finite() && p.y.is_finite() && p.theta.is_finite();
    if let Some(t) = &odom_topic
        && let Some(o) = rec.odometry[t]
            .iter()
            .find(|o| !finite(&o.pose) || !o.stamp.is_finite())
    {
        return Err(LogError::Record {
            file: file.into(),
            record: format!("message {} on {t}", o.record),
            reason: format!("the pose is not finite: {:?} at {}", o.pose, o.stamp),
        });
    }
    if let Some(t) = rec.transforms.iter().find(|t| !finite(&t.pose)) {
        return Err(LogError::Content {
            file: file.into(),
            reason: format!(
                "the transform {} -> {} at {} is not finite: {:?}",
                t.parent, t.child, t.stamp, t.pose
            ),
        });
    }
    let tree = TfTree::new(&rec.transforms);

    let mut log = LaserLog::default();
    // Odometry samples, sorted by stamp.
    let mut odom: Vec<&RecordedPose> = odom_topic
        .as_ref()
        .map(|t| rec.odometry[t].iter().collect())
        .unwrap_or_default();
    odom.sort_by(|a, b| a.stamp.total_cmp(&b.stamp));
    let series: Vec<(f64, Pose2)> = odom.iter().map(|o| (o.stamp, o.pose)).collect();
    for o in &odom {
        log.odom.push(OdomMessage {
            pose: o.pose,
            tv: o.tv,
            rv: o.rv,
            accel: 0.0,
            timestamp: o.stamp,
            line: o.record,
        });
    }
    let base_of_topic = odom
        .iter()
        .find_map(|o| o.child_frame.as_deref().map(frame_name));

    for (laser, s) in scans {
        let laser_frame = frame_name(&s.frame_id);
        let chain = tree.ancestors(&laser_frame);
        // The base frame: the odometry's child frame, else the child of `odom` on the chain,
        // else a REP 105 base name, else the chain's root.
        let odom_at = chain.iter().position(|f| f == "odom");
        let base_at = base_of_topic
            .as_ref()
            .and_then(|b| chain.iter().position(|f| f == b))
            .or(odom_at.map(|k| k.saturating_sub(1)))
            .or_else(|| {
                chain
                    .iter()
                    .position(|f| f == "base_link" || f == "base_footprint")
            })
            .unwrap_or(chain.len() - 1);
        let mount = tree.along(&chain, base_at, s.stamp);
        let (robot, tv, rv) = if !series.is_empty() {
            let k = series
                .partition_point(|p| p.0 <= s.stamp)
                .min(odom.len() - 1);
            (
                interpolate(&series, s.stamp).unwrap_or_default(),
                odom[k].tv,
                odom[k].rv,
            )
        } else if let Some(o) = odom_at.filter(|&o| o > base_at) {
            // odom -> base from /tf: the pose of the base frame in the odom frame.
            let base_chain = &chain[base_at..];
            (tree.along(base_chain, o - base_at, s.stamp), 0.0, 0.0)
        } else {
            (Pose2::default(), 0.0, 0.0)
        };
        let scan = LaserScan {
            laser,
            timestamp: s.stamp,
            angle_min: s.angle_min,
            angle_increment: s.angle_increment,
            range_min: s.range_min,
            range_max: s.range_max,
            ranges: if opts.nan_is_no_return {
                s.ranges
                    .iter()
                    .map(|&r| if r.is_nan() { f32::INFINITY } else { r })
                    .collect()
            } else {
                s.ranges.clone()
            },
        };
        scan.validate().map_err(|e| LogError::Record {
            file: file.into(),
            record: format!("message {} on {}", s.record, topics[laser]),
            reason: e.to_string(),
        })?;
        log.lasers.push(LaserMessage {
            laser,
            scan,
            laser_pose: robot.compose(&mount),
            robot_pose: robot,
            tv,
            rv,
            line: s.record,
        });
    }
    // The TF-derived odometry has no messages of its own: write one ODOM per scan, so a
    // converted log carries the robot's path.
    if log.odom.is_empty() && odom_topic.is_none() {
        let moved = log.lasers.iter().any(|m| m.robot_pose != Pose2::default());
        if moved {
            log.odom = log
                .lasers
                .iter()
                .map(|m| OdomMessage {
                    pose: m.robot_pose,
                    tv: 0.0,
                    rv: 0.0,
                    accel: 0.0,
                    timestamp: m.scan.timestamp,
                    line: m.line,
                })
                .collect();
        }
    }
    Ok(log)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recordings::recording::yaw_of;

    #[test]
    fn interpolation_is_linear_and_takes_the_short_arc() {
        let pi = std::f64::consts::PI;
        let s = [
            (1.0, Pose2::new(0.0, 0.0, pi - 0.1)),
            (3.0, Pose2::new(2.0, -4.0, -pi + 0.1)),
        ];
        let p = interpolate(&s, 2.0).unwrap();
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y + 2.0).abs() < 1e-12);
        // Half-way from 179.9 to -179.9 degrees is 180, not 0.
        assert!((p.theta.abs() - pi).abs() < 1e-9, "{}", p.theta);
        assert_eq!(interpolate(&s, 0.0), Some(s[0].1));
        assert_eq!(interpolate(&s, 9.0), Some(s[1].1));
        assert_eq!(interpolate(&[], 1.0), None);
    }

    #[test]
    fn yaw_of_a_quaternion_about_z() {
        let a = 0.7f64;
        let (s, c) = (a / 2.0).sin_cos();
        assert!((yaw_of(0.0, 0.0, s, c) - a).abs() < 1e-12);
        assert!(yaw_of(0.0, 0.0, 0.0, 1.0).abs() < 1e-12);
    }

    fn scan(stamp: f64, frame: &str, record: usize) -> RecordedScan {
        RecordedScan {
            stamp,
            frame_id: frame.into(),
            angle_min: -1.0,
            angle_increment: 0.5,
            range_min: 0.1,
            range_max: 10.0,
            ranges: vec![1.0, f32::NAN, f32::INFINITY, 10.0, 0.05],
            log_time: stamp,
            record,
        }
    }

    fn tf(
        stamp: f64,
        parent: &str,
        child: &str,
        pose: Pose2,
        is_static: bool,
    ) -> RecordedTransform {
        RecordedTransform {
            stamp,
            parent: parent.into(),
            child: child.into(),
            pose,
            is_static,
        }
    }

    #[test]
    fn poses_come_from_tf_odometry_and_the_static_mount() {
        let mut rec = Recording {
            file: "r.bag".into(),
            ..Recording::default()
        };
        rec.scans.insert(
            "/scan".into(),
            vec![scan(2.0, "/laser", 7), scan(1.0, "laser", 3)],
        );
        let mount = Pose2::new(0.5, 0.2, 0.3);
        rec.transforms = vec![
            tf(0.0, "base_link", "laser", mount, true),
            tf(0.0, "/odom", "/base_link", Pose2::new(0.0, 0.0, 0.0), false),
            tf(4.0, "odom", "base_link", Pose2::new(4.0, 0.0, 0.4), false),
            tf(0.0, "map", "odom", Pose2::new(9.0, 9.0, 1.0), false),
        ];
        let log = assemble(&rec, &LogOptions::default()).unwrap();
        assert_eq!(log.lasers.len(), 2);
        // Sorted by stamp; the record numbers follow.
        assert_eq!(log.lasers[0].line, 3);
        let m = &log.lasers[1];
        let robot = Pose2::new(2.0, 0.0, 0.2);
        assert!((m.robot_pose.x - robot.x).abs() < 1e-12);
        assert!((m.robot_pose.theta - robot.theta).abs() < 1e-12);
        let want = robot.compose(&mount);
        assert!((m.laser_pose.x - want.x).abs() < 1e-12 && (m.laser_pose.y - want.y).abs() < 1e-12);
        // REP 117 readings are kept as recorded.
        use qftr_core::scan::Reading;
        let s = &m.scan;
        assert_eq!(s.reading(0), Reading::Hit(1.0));
        assert_eq!(s.reading(1), Reading::Invalid);
        assert_eq!(s.reading(2), Reading::NoReturn);
        assert_eq!(s.reading(3), Reading::NoReturn);
        assert_eq!(s.reading(4), Reading::Invalid);
        // The tf odometry is written as one ODOM per scan.
        assert_eq!(log.odom.len(), 2);
    }

    #[test]
    fn odometry_messages_win_over_tf_and_no_odometry_stays_at_the_origin() {
        let mut rec = Recording {
            file: "r.mcap".into(),
            ..Recording::default()
        };
        rec.scans
            .insert("/scan".into(), vec![scan(1.5, "laser", 1)]);
        let no_odom = assemble(&rec, &LogOptions::default()).unwrap();
        assert_eq!(no_odom.lasers[0].robot_pose, Pose2::default());
        assert!(no_odom.odom.is_empty());
        let pose = |stamp: f64, x: f64| RecordedPose {
            stamp,
            pose: Pose2::new(x, 0.0, 0.0),
            tv: 1.0,
            rv: 0.0,
            child_frame: Some("base_link".into()),
            record: 0,
        };
        rec.odometry
            .insert("/odom".into(), vec![pose(1.0, 1.0), pose(2.0, 2.0)]);
        let log = assemble(&rec, &LogOptions::default()).unwrap();
        assert!((log.lasers[0].robot_pose.x - 1.5).abs() < 1e-12);
        assert_eq!(log.odom.len(), 2);
    }

    #[test]
    fn topic_choice_errors_list_the_topics() {
        let mut rec = Recording {
            file: "r.bag".into(),
            ..Recording::default()
        };
        let none = assemble(&rec, &LogOptions::default())
            .unwrap_err()
            .to_string();
        assert!(none.starts_with("r.bag: no LaserScan topic"), "{none}");
        rec.scans.insert("/front".into(), vec![scan(1.0, "f", 1)]);
        rec.scans.insert("/rear".into(), vec![scan(1.0, "r", 2)]);
        let two = assemble(&rec, &LogOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            two.contains("/front, /rear") && two.contains("--scan-topic"),
            "{two}"
        );
        let opts = LogOptions {
            scan_topic: Some("/side".into()),
            ..LogOptions::default()
        };
        let missing = assemble(&rec, &opts).unwrap_err().to_string();
        assert!(missing.contains("no LaserScan topic `/side`"), "{missing}");
        let opts = LogOptions {
            scan_topic: Some("/rear".into()),
            ..LogOptions::default()
        };
        assert_eq!(assemble(&rec, &opts).unwrap().lasers[0].line, 2);
    }
}
