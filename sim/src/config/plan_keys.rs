//! The floor-plan keys of the configuration: `[map]`, `[[wall]]`, `[[waypoint]]`, `[route]`
//! and `[building]` (what the crate's `plan` module builds the static world and the route from).

use serde::{Deserialize, Serialize};

/// `[map]`: a ROS map_server map as the static world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapConfig {
    /// The map's YAML file, relative to the scenario file ("" for none); `qftr-scenarios`
    /// reads it into [`SimConfig::occupancy`](crate::SimConfig::occupancy).
    pub file: String,
    /// Occupied specks (8-connected) smaller than this become free, m^2.
    pub speck_m2: f64,
    /// Free streaks narrower than this across occupied cells are closed, metres.
    pub close_m: f64,
}

impl Default for MapConfig {
    fn default() -> Self {
        Self {
            file: String::new(),
            speck_m2: 0.01,
            close_m: 0.1,
        }
    }
}

/// `[[wall]]`: a wall written by hand, a polyline with a thickness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WallConfig {
    /// The polyline's points, `[x, y]` metres in the map's frame (at least two).
    pub points: Vec<[f64; 2]>,
    /// The wall's thickness, metres.
    pub thickness_m: f64,
}

impl Default for WallConfig {
    fn default() -> Self {
        Self {
            points: Vec::new(),
            thickness_m: 0.15,
        }
    }
}

/// `[[waypoint]]`: a point of the robot's route, in the map's frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaypointConfig {
    /// x, metres.
    pub x_m: f64,
    /// y, metres.
    pub y_m: f64,
    /// Speed on the leg leaving this waypoint, m/s (default: the phase's `robot_speed_mps`).
    pub speed_mps: Option<f64>,
    /// Time the robot waits on reaching this waypoint, seconds.
    pub pause_s: f64,
}

impl Default for WaypointConfig {
    fn default() -> Self {
        Self {
            x_m: 0.0,
            y_m: 0.0,
            speed_mps: None,
            pause_s: 0.0,
        }
    }
}

/// What the robot does after the last waypoint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RouteEnd {
    /// Follows the waypoints back to the first, then forth again (the default).
    #[default]
    Back,
    /// Drives from the last waypoint to the first and round again.
    Loop,
    /// Stops at the last waypoint.
    Stop,
}

/// `[route]`: how the robot follows its waypoints: a differential-drive (wheelchair) base.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RouteConfig {
    /// After the last waypoint: back, loop or stop.
    pub then: RouteEnd,
    /// Largest linear acceleration (and braking), m/s^2.
    pub max_accel_mps2: f64,
    /// Largest turn rate, degrees/s.
    pub max_turn_rate_dps: f64,
    /// Largest angular acceleration, degrees/s^2.
    pub max_turn_accel_dps2: f64,
}

impl Default for RouteConfig {
    fn default() -> Self {
        Self {
            then: RouteEnd::Back,
            max_accel_mps2: 0.5,
            max_turn_rate_dps: 45.0,
            max_turn_accel_dps2: 90.0,
        }
    }
}

/// Which building the generator lays out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BuildingKind {
    /// No building: the hall (or a map, or `[[wall]]`s).
    #[default]
    None,
    /// A corridor with offices on both sides: doorways, desks and chairs.
    OfficeFloor,
    /// A wide corridor with wards: beds on legs, chairs, bins, benches in the corridor.
    HospitalWard,
    /// An open atrium: pillars, benches, plant pots, a cafe corner of tables and chairs.
    Atrium,
    /// A station concourse: rows of pillars, benches, bins, kiosks and side exits.
    StationConcourse,
    /// Domain randomisation: each seed draws its plan, crowd, robot and sensor settings
    /// (the simulator's `mix` module).
    Mix,
}

/// `[building]`: a generated building filling `hall.length_m` x `hall.width_m`, a new layout
/// per seed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BuildingConfig {
    /// The kind of building (`none`: the hall).
    pub kind: BuildingKind,
}
