//! Recordings as inputs: a CARMEN log, a ROS 1 bag or an MCAP file (ROS 2 CDR, Foxglove) read
//! into the same [`LaserLog`].
//!
//! The flow: the readers ([`carmen`] and [`carmen_stream`] for CARMEN logs, [`bag`] and
//! [`mcap_in`] for ROS recordings, their messages decoded once for both ROS wire formats in
//! `ros_messages`) give a [`LaserLog`] (`log`) or a [`Recording`] (`recording`);
//! [`assemble`] turns a recording into a laser log; [`read_any`] (`dispatch`) picks the reader
//! by the file's content. Errors are [`LogError`]s (`error`), a CARMEN log's [`CarmenError`]s
//! among them.

mod assemble;
pub mod bag;
pub mod carmen;
pub mod carmen_stream;
mod dispatch;
mod error;
mod log;
pub mod mcap_in;
mod recording;
mod ros_messages;

pub use assemble::{ChosenScans, LogOptions, assemble, chosen_scans, interpolate};
pub use carmen::{CarmenError, ReadOptions};
pub use dispatch::{LogFormat, format_of, read_any};
pub use error::LogError;
pub use log::{Instant, LaserLog, LaserMessage, OdomMessage, TruePosMessage};
pub use recording::{
    RecordedPerson, RecordedPose, RecordedScan, RecordedTransform, Recording, frame_name, yaw_of,
};
