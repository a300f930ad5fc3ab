//! The simulator's configuration: the resolved scenario (every key has a value).
//!
//! `qftr-scenarios` parses scenario files into this; the defaults are those of `paper-hall`.
//! Lengths in metres, speeds in m/s, angles in degrees, times in seconds.

use serde::{Deserialize, Serialize};

/// Everything the simulator needs to build and run a world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// The hall: size, openings, clutter.
    pub hall: HallConfig,
    /// The people.
    pub crowd: CrowdConfig,
    /// The robot's motion, phase after phase; the run ends with the last phase.
    pub phase: Vec<PhaseConfig>,
    /// Settings shared by every laser of the rig.
    pub laser: LaserConfig,
    /// The lasers on the robot.
    pub rig: Vec<RigLaserConfig>,
    /// Odometry noise and drift.
    pub odometry: OdometryConfig,
    /// Physics.
    pub physics: PhysicsConfig,
}

/// The hall: a rectangle with openings at both short ends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HallConfig {
    /// Length along x, metres.
    pub length_m: f64,
    /// Width along y, metres.
    pub width_m: f64,
    /// Width of the opening in each end wall where people enter and leave, metres.
    pub opening_m: f64,
    /// Static clutter (pillars, table and chair legs, bins, benches) per 100 m^2 of floor.
    pub clutter_per_100m2: f64,
}

/// The crowd.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CrowdConfig {
    /// Walking people in the hall at any time (those leaving are replaced).
    pub people: u32,
    /// Groups of 1..=max_group_size walk together.
    pub max_group_size: u32,
    /// People standing still (static objects, by the paper's definition).
    pub standing: u32,
    /// Mean desired walking speed, m/s.
    pub speed_mean_mps: f64,
    /// Standard deviation of the desired walking speed, m/s.
    pub speed_sd_mps: f64,
}

/// How the robot moves during a phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RobotMotion {
    /// Straight ahead at `robot_speed_mps` (standing still when the speed is 0).
    #[default]
    Straight,
    /// Back and forth along the hall at `robot_speed_mps`, turning before the walls.
    BackAndForth,
}

/// One phase of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhaseConfig {
    /// How long the phase lasts, seconds.
    pub duration_s: f64,
    /// The robot's speed, m/s (0: still).
    pub robot_speed_mps: f64,
    /// How it moves.
    pub motion: RobotMotion,
}

/// Laser settings shared by the rig (each rig laser may override them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LaserConfig {
    /// Angle between beams, degrees.
    pub resolution_deg: f64,
    /// Scans per second.
    pub rate_hz: f64,
    /// Maximum range, metres; a miss reads as this.
    pub max_range_m: f64,
    /// Minimum valid range, metres.
    pub min_range_m: f64,
    /// Standard deviation of the Gaussian range noise, metres (clamped to [min, max]).
    pub range_noise_sd_m: f64,
}

/// One laser of the rig.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RigLaserConfig {
    /// Name (e.g. "front").
    pub name: String,
    /// Forward offset on the robot, metres.
    pub x_m: f64,
    /// Leftward offset, metres.
    pub y_m: f64,
    /// Heading relative to the robot, degrees.
    pub yaw_deg: f64,
    /// Height of the scan plane, metres.
    pub height_m: f64,
    /// Field of view, degrees (first to last beam).
    pub fov_deg: f64,
    /// Overrides `[laser] resolution_deg`.
    pub resolution_deg: Option<f64>,
    /// Overrides `[laser] rate_hz`.
    pub rate_hz: Option<f64>,
    /// Overrides `[laser] max_range_m`.
    pub max_range_m: Option<f64>,
    /// Overrides `[laser] min_range_m`.
    pub min_range_m: Option<f64>,
    /// Overrides `[laser] range_noise_sd_m`.
    pub range_noise_sd_m: Option<f64>,
}

/// Odometry: a per-run bias plus per-step noise on the true motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OdometryConfig {
    /// Whether odometry drifts at all (false: odometry equals the true pose).
    pub drift: bool,
    /// Largest per-run bias in travelled distance, as a fraction (drawn uniformly within +-).
    pub bias_distance: f64,
    /// Largest per-run bias in heading change, as a fraction (drawn uniformly within +-).
    pub bias_heading: f64,
    /// Per-step noise, standard deviation as a fraction of the step's distance.
    pub noise_distance: f64,
    /// Per-step noise, standard deviation as a fraction of the step's rotation, plus a
    /// small term proportional to distance.
    pub noise_heading: f64,
}

/// Physics stepping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsConfig {
    /// Physics steps per second.
    pub rate_hz: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            hall: HallConfig::default(),
            crowd: CrowdConfig::default(),
            phase: vec![
                PhaseConfig { duration_s: 45.0, robot_speed_mps: 0.0, motion: RobotMotion::Straight },
                PhaseConfig { duration_s: 22.0, robot_speed_mps: 0.21, motion: RobotMotion::Straight },
            ],
            laser: LaserConfig::default(),
            rig: vec![
                RigLaserConfig {
                    name: "front".into(),
                    x_m: 0.2,
                    yaw_deg: 0.0,
                    height_m: 0.40,
                    ..RigLaserConfig::default()
                },
                RigLaserConfig {
                    name: "rear".into(),
                    x_m: -0.2,
                    yaw_deg: 180.0,
                    height_m: 0.60,
                    ..RigLaserConfig::default()
                },
            ],
            odometry: OdometryConfig::default(),
            physics: PhysicsConfig::default(),
        }
    }
}

impl Default for HallConfig {
    fn default() -> Self {
        Self { length_m: 20.0, width_m: 10.0, opening_m: 3.0, clutter_per_100m2: 3.0 }
    }
}

impl Default for CrowdConfig {
    fn default() -> Self {
        Self { people: 10, max_group_size: 6, standing: 0, speed_mean_mps: 1.3, speed_sd_mps: 0.2 }
    }
}

impl Default for PhaseConfig {
    fn default() -> Self {
        Self { duration_s: 30.0, robot_speed_mps: 0.0, motion: RobotMotion::Straight }
    }
}

impl Default for LaserConfig {
    fn default() -> Self {
        Self {
            resolution_deg: 0.5,
            rate_hz: 10.0,
            max_range_m: 8.0,
            min_range_m: 0.02,
            range_noise_sd_m: 0.01,
        }
    }
}

impl Default for RigLaserConfig {
    fn default() -> Self {
        Self {
            name: "laser".into(),
            x_m: 0.0,
            y_m: 0.0,
            yaw_deg: 0.0,
            height_m: 0.40,
            fov_deg: 180.0,
            resolution_deg: None,
            rate_hz: None,
            max_range_m: None,
            min_range_m: None,
            range_noise_sd_m: None,
        }
    }
}

impl Default for OdometryConfig {
    fn default() -> Self {
        Self {
            drift: true,
            bias_distance: 0.015,
            bias_heading: 0.025,
            noise_distance: 0.01,
            noise_heading: 0.01,
        }
    }
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self { rate_hz: 50.0 }
    }
}

impl SimConfig {
    /// Total simulated time: the sum of the phases' durations, seconds.
    pub fn duration_s(&self) -> f64 {
        self.phase.iter().map(|p| p.duration_s).sum()
    }
}
