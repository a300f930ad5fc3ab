//! People tracking (issue 13; the paper leaves it to future work): leg detections paired into
//! people, a constant-velocity Kalman filter per person in the odometry frame, global
//! nearest-neighbour association (Hungarian assignment on the Mahalanobis distance, gated),
//! M-of-N confirmation, deletion after misses, and leg_tracker's occupancy cue (Leigh et al.,
//! *Person Tracking and Following with 2D Laser Scanners*, ICRA 2015).
//!
//! - [`params`]: the settings and their check.
//! - [`kalman`]: the constant-velocity filter.
//! - [`associate`]: gated global assignment (`pathfinding`'s Kuhn-Munkres).
//! - [`occupancy`]: the long-occupied-cell cue on the occupancy grid.
//! - [`tracker`]: the tracker itself.

pub mod associate;
pub mod kalman;
pub mod occupancy;
pub mod params;
pub mod tracker;

pub use params::{TrackParamsError, TrackerParams};
pub use tracker::{LegDetection, PersonDetection, Track, TrackOut, Tracker, pair_legs};
