//! qftr-sim: a rapier2d hallway with people walking as leg pairs, a robot with lasers,
//! odometry drift and ground truth for every beam. It knows nothing of QFTR.
#![warn(missing_docs)]

pub mod config;
