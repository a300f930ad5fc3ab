//! The ROS messages the detector reads, decoded once for both wire formats: ROS 1
//! serialisation (bags, `ros1` MCAP channels; [`crate::recordings::bag::Ros1`]) and ROS 2 CDR (`cdr` MCAP
//! channels; [`crate::recordings::mcap_in::Cdr`]). The two lay out `sensor_msgs/LaserScan`,
//! `nav_msgs/Odometry` and `tf2_msgs/TFMessage` field for field alike; they differ in the
//! header (ROS 1 has a sequence number and a `time` of two `uint32`, ROS 2 an `int32` and a
//! `uint32`), in alignment and in byte order, which each reader's [`Wire`] methods handle.
//! Every read is bounds-checked: a corrupted message is an error naming the field.

use qftr_core::scan::Pose2;

use crate::recordings::recording::{RecordedPose, RecordedScan, RecordedTransform, yaw_of};

/// A reader of one serialised message, field by field. Errors name the field.
pub(crate) trait Wire {
    /// The least bytes one `geometry_msgs/TransformStamped` takes: a transform count beyond
    /// what the message can hold is corruption (refused before any allocation).
    const MIN_TRANSFORM_BYTES: usize;
    /// A `uint32`.
    fn u32(&mut self, field: &str) -> Result<u32, String>;
    /// A `float32`.
    fn f32(&mut self, field: &str) -> Result<f32, String>;
    /// A `float64`.
    fn f64(&mut self, field: &str) -> Result<f64, String>;
    /// `n` `float64` skipped (a covariance, the rest of a twist).
    fn skip_f64s(&mut self, n: usize, field: &str) -> Result<(), String>;
    /// A `string`.
    fn string(&mut self, field: &str) -> Result<String, String>;
    /// A `float32[]`.
    fn f32s(&mut self, field: &str) -> Result<Vec<f32>, String>;
    /// A `std_msgs/Header`: `(stamp, frame_id)`.
    fn header(&mut self) -> Result<(f64, String), String>;
    /// A `geometry_msgs/Pose` (or a Transform: Vector3 + Quaternion) on the ground plane.
    fn pose(&mut self, prefix: &str) -> Result<Pose2, String> {
        // Errors name the group (`pose.pose`): no string is built per field read.
        let mut v = [0.0; 7];
        for x in &mut v {
            *x = self.f64(prefix)?;
        }
        Ok(Pose2::new(v[0], v[1], yaw_of(v[3], v[4], v[5], v[6])))
    }
}

/// Decodes a `sensor_msgs/LaserScan`.
pub(crate) fn laser_scan(
    mut r: impl Wire,
    log_time: f64,
    record: usize,
) -> Result<RecordedScan, String> {
    let (stamp, frame_id) = r.header()?;
    let angle_min = r.f32("angle_min")?;
    let _angle_max = r.f32("angle_max")?;
    let angle_increment = r.f32("angle_increment")?;
    r.f32("time_increment")?;
    r.f32("scan_time")?;
    let range_min = r.f32("range_min")?;
    let range_max = r.f32("range_max")?;
    let ranges = r.f32s("ranges")?;
    Ok(RecordedScan {
        stamp,
        frame_id,
        angle_min: f64::from(angle_min),
        angle_increment: f64::from(angle_increment),
        range_min,
        range_max,
        ranges,
        log_time,
        record,
    })
}

/// Decodes a `nav_msgs/Odometry`: the pose on the ground plane and the forward and turning
/// speeds.
pub(crate) fn odometry(mut r: impl Wire, record: usize) -> Result<RecordedPose, String> {
    let (stamp, _frame) = r.header()?;
    let child = r.string("child_frame_id")?;
    let pose = r.pose("pose.pose")?;
    r.skip_f64s(36, "pose.covariance")?;
    let tv = r.f64("twist.twist.linear.x")?;
    r.skip_f64s(4, "twist.twist")?;
    let rv = r.f64("twist.twist.angular.z")?;
    Ok(RecordedPose {
        stamp,
        pose,
        tv,
        rv,
        child_frame: Some(child),
        record,
    })
}

/// Decodes a `tf2_msgs/TFMessage` of `bytes` bytes.
pub(crate) fn tf_message<W: Wire>(
    mut r: W,
    bytes: usize,
    is_static: bool,
) -> Result<Vec<RecordedTransform>, String> {
    let n = r.u32("transforms")? as usize;
    if n > bytes / W::MIN_TRANSFORM_BYTES {
        return Err(format!(
            "field `transforms`: {n} transforms in a {bytes}-byte message"
        ));
    }
    (0..n)
        .map(|_| {
            let (stamp, parent) = r.header()?;
            let child = r.string("child_frame_id")?;
            let pose = r.pose("transform")?;
            Ok(RecordedTransform {
                stamp,
                parent,
                child,
                pose,
                is_static,
            })
        })
        .collect()
}
