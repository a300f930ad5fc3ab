//! The scenario keys of floor plans (`[map]`, `[[wall]]`, `[building]`) and routes
//! (`[[waypoint]]`, `[route]`) (`qftr scenarios --keys`); the models are in `qftr_sim::plan`,
//! the generator's buildings in the simulator, ROS maps are read by [`crate::scenario::ros_map`].

use crate::keys::kind::{KeyDoc, KeyKind, f, k};

/// The plan and route keys, in `--keys` order.
pub fn keys() -> Vec<KeyDoc> {
    vec![
        k(
            "map.file",
            KeyKind::Str { nonempty: false },
            "a ROS map_server map (YAML + PGM/PNG), relative to this file, as the static world: occupied cells are walls, unknown cells are not walkable but beams pass them; \"\" for none",
        ),
        k(
            "map.speck_m2",
            f(0.0, 100.0),
            "SLAM noise: occupied specks smaller than this become free, m^2",
        ),
        k(
            "map.close_m",
            f(0.0, 2.0),
            "SLAM noise: free streaks narrower than this through occupied cells are closed, metres",
        ),
        k(
            "wall[].points",
            KeyKind::Points,
            "a wall written by hand: its polyline, [[x, y], ...] metres in the map's frame (at least 2 points)",
        ),
        k(
            "wall[].thickness_m",
            KeyKind::Float {
                min: 0.0,
                max: 5.0,
                min_open: true,
            },
            "the wall's thickness, metres",
        ),
        k(
            "building.kind",
            KeyKind::Enum(&[
                "none",
                "office-floor",
                "hospital-ward",
                "atrium",
                "station-concourse",
                "mix",
            ]),
            "a generated building filling hall.length_m x hall.width_m, a new layout per seed, with its own route (none: the hall; mix: each seed draws its plan, size, crowd, robot speed and base, sensor noise and heights)",
        ),
        k(
            "waypoint[].x_m",
            f(-1.0e4, 1.0e4),
            "a point of the robot's route, x in the map's frame, metres: the robot starts at the first facing the second",
        ),
        k(
            "waypoint[].y_m",
            f(-1.0e4, 1.0e4),
            "the route point's y, metres",
        ),
        k(
            "waypoint[].speed_mps",
            KeyKind::OptFloat {
                min: 0.0,
                max: 3.0,
                min_open: true,
            },
            "speed on the leg leaving this point, m/s (default: the phase's robot_speed_mps; a phase at 0 holds the robot)",
        ),
        k(
            "waypoint[].pause_s",
            f(0.0, 1.0e4),
            "time the robot waits on reaching this point, seconds",
        ),
        k(
            "route.then",
            KeyKind::Enum(&["back", "loop", "stop"]),
            "after the last waypoint: back (through them in reverse, and so on), loop (to the first and round again) or stop",
        ),
        k(
            "route.max_accel_mps2",
            KeyKind::Float {
                min: 0.0,
                max: 10.0,
                min_open: true,
            },
            "the base's largest acceleration and braking on its route, m/s^2",
        ),
        k(
            "route.max_turn_rate_dps",
            KeyKind::Float {
                min: 0.0,
                max: 720.0,
                min_open: true,
            },
            "the base's largest turn rate, degrees/s (it turns in place when the next point is over 45 degrees off)",
        ),
        k(
            "route.max_turn_accel_dps2",
            KeyKind::Float {
                min: 0.0,
                max: 7200.0,
                min_open: true,
            },
            "the base's largest angular acceleration, degrees/s^2",
        ),
    ]
}
