//! The perception pipeline: scans and odometry in, patterns out (issue 3).
