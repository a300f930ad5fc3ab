//! The perception pipeline: scans and odometry in, patterns out (issue 3).
//!
//! [`Perception`] is fed, in time order, the scans taken at one instant (one or several lasers
//! of any geometry) and the robot's odometry pose. Each [`Perception::update`]:
//! 1. validates the scans (REP 117 readings are classified, never rejected; a scan whose
//!    parameters are wrong is a typed error);
//! 2. optionally corrects the odometry pose by ICP ([`crate::icp`], `scan_matching`) against a
//!    key scan: the end points of an earlier instant whose cells were occupied over the whole
//!    history (static), replaced when the robot has moved `icp_keyframe_m` / `icp_keyframe_deg`
//!    from it; a correction beyond `icp_max_correction_*` keeps the odometry prediction;
//! 3. merges the scans into one histogram with end points in the odometry frame
//!    ([`crate::segment::Histogram`]);
//! 4. integrates the beams into the scrolling log-odds grid ([`crate::grid`]).
//!
//! [`Perception::patterns`] then segments the histogram into local minima and computes their
//! `P_new` blocks (Eq. 2, [`crate::pnew`]): only on the instants the caller samples.
//!
//! The settings ([`PerceptionParams`]) deserialise from a scenario's `[perception]` table with
//! defaults for every key; [`PerceptionParams::check`] names a bad one.
//!
//! The module holds one idea per file: [`PerceptionParams`] and [`PerceptionError`]
//! (`params`), the [`Perception`] pipeline (`pipeline`), the free-space model of a beam
//! (`free_space`) and the patterns of an update (`patterns`).
//!
//! # Example
//! ```
//! use qftr_core::perception::{Perception, PerceptionParams};
//! use qftr_core::scan::{LaserMount, LaserScan, Pose2};
//!
//! // One laser at the robot's centre: 361 beams over 180 degrees, 8 m range.
//! let rig = [LaserMount { x: 0.0, y: 0.0, yaw: 0.0, height: 0.4 }];
//! let scan = |ranges: Vec<f32>| LaserScan {
//!     laser: 0,
//!     timestamp: 0.0,
//!     angle_min: -std::f64::consts::FRAC_PI_2,
//!     angle_increment: 0.5f64.to_radians(),
//!     range_min: 0.02,
//!     range_max: 8.0,
//!     ranges,
//! };
//! let room = vec![3.0f32; 361]; // a round room 3 m around the laser
//! let robot = Pose2::default();
//! let mut p = Perception::new(PerceptionParams::default(), &rig)?;
//! for _ in 0..5 {
//!     p.update(&[scan(room.clone())], robot)?;
//! }
//! let mut legged = room.clone();
//! legged[178..=182].fill(1.5); // a leg appears in free space 1.5 m ahead
//! p.update(&[scan(legged)], robot)?;
//! let patterns = p.patterns();
//! let leg = patterns.iter().find(|q| (q.odom_xy[0] - 1.5).abs() < 0.1).expect("a minimum");
//! // P_new(t, t_b = 1, n_neighbors = 0) is high on every cell of the leg.
//! assert!(leg.view(0).row(1).iter().all(|&v| v > 0.5));
//! # Ok::<(), qftr_core::perception::PerceptionError>(())
//! ```

mod free_space;
mod params;
mod patterns;
mod pipeline;
#[cfg(test)]
pub(crate) mod synthetic;
#[cfg(test)]
mod tests;

pub use params::{MAX_GRID_SIDE_CELLS, PerceptionError, PerceptionParams};
pub use pipeline::Perception;
