//! What a ROS bag or an MCAP file holds that the detector can use, as the readers decode it:
//! the scans, odometry, transforms and annotated people of every topic ([`Recording`]), before
//! [`crate::recordings::assemble()`] turns them into a laser log.

use std::collections::BTreeMap;

use qftr_core::scan::Pose2;

/// One laser scan as a recording holds it (the fields of ROS' `sensor_msgs/LaserScan`).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedScan {
    /// Header stamp, seconds.
    pub stamp: f64,
    /// The laser's frame.
    pub frame_id: String,
    /// Bearing of the first beam, radians.
    pub angle_min: f64,
    /// Angle between beams, radians.
    pub angle_increment: f64,
    /// Smallest valid range, metres.
    pub range_min: f32,
    /// Largest range, metres.
    pub range_max: f32,
    /// The ranges as recorded.
    pub ranges: Vec<f32>,
    /// When the recorder received it (the bag's or the MCAP's log time), seconds.
    pub log_time: f64,
    /// 1-based number of the message in the file.
    pub record: usize,
}

/// One odometry sample (a pose of the robot's base in the odometry frame).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedPose {
    /// Header stamp, seconds.
    pub stamp: f64,
    /// The base's pose in the odometry frame.
    pub pose: Pose2,
    /// Forward velocity, m/s (0 when the message has none).
    pub tv: f64,
    /// Turn rate, rad/s (0 when the message has none).
    pub rv: f64,
    /// The base frame the message names (`child_frame_id`), if any.
    pub child_frame: Option<String>,
    /// 1-based number of the message in the file.
    pub record: usize,
}

/// One transform of `/tf` or `/tf_static`, projected on the ground plane.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedTransform {
    /// Header stamp, seconds.
    pub stamp: f64,
    /// Parent frame.
    pub parent: String,
    /// Child frame.
    pub child: String,
    /// The child's pose in the parent's frame (x, y, yaw).
    pub pose: Pose2,
    /// From `/tf_static` (holds at every time).
    pub is_static: bool,
}

/// One annotated person of an annotation topic (`leg_tracker/Person`: a pose and an id).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedPerson {
    /// The message's log time, seconds (the message has no header).
    pub time: f64,
    /// The person's id.
    pub id: u32,
    /// Position, metres, in the frame the annotator used.
    pub x: f64,
    /// Position, metres.
    pub y: f64,
}

/// What a bag or an MCAP file holds that the detector can use.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// The file (for errors).
    pub file: String,
    /// Scans by topic, in file order.
    pub scans: BTreeMap<String, Vec<RecordedScan>>,
    /// Odometry by topic, in file order; `odom_types[topic]` is the message type.
    pub odometry: BTreeMap<String, Vec<RecordedPose>>,
    /// The message type of each odometry topic.
    pub odom_types: BTreeMap<String, String>,
    /// Every transform.
    pub transforms: Vec<RecordedTransform>,
    /// Annotated people by topic (`leg_tracker/Person` messages).
    pub people: BTreeMap<String, Vec<RecordedPerson>>,
    /// Every topic with its message type and message count.
    pub topics: BTreeMap<String, (String, usize)>,
}

/// A frame name as tf compares them (ROS 1 names may carry a leading `/`).
pub fn frame_name(s: &str) -> String {
    s.trim_start_matches('/').to_string()
}

/// The heading of a unit quaternion (rotation about z), radians.
pub fn yaw_of(x: f64, y: f64, z: f64, w: f64) -> f64 {
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}
