//! The fixed scenario keys: the scenario's name and seed, `[hall]`, `[crowd]`, `[[phase]]`,
//! `[laser]`, `[[rig]]`, `[odometry]`, `[physics]` and `[dataset]` (`qftr scenarios --keys`).

use crate::keys::kind::{KeyDoc, KeyKind, f, fpos, int, k, opt, opt_pos};
use crate::keys::limits::MAX_HALL_M;

/// The fixed keys (everything but `[perception]`), in `--keys` order.
pub fn fixed_keys() -> Vec<KeyDoc> {
    vec![
        k(
            "extends",
            KeyKind::Str { nonempty: true },
            "built-in scenario (or a .toml file, relative to this one) this file starts from; default paper-hall",
        ),
        k(
            "name",
            KeyKind::Str { nonempty: true },
            "the scenario's name, shown in reports",
        ),
        k(
            "description",
            KeyKind::Str { nonempty: false },
            "one line on what the scenario is for",
        ),
        k(
            "seed",
            int(0, i64::MAX),
            "default seed of every random choice (`--seed` overrides it)",
        ),
        k(
            "hall.length_m",
            f(4.0, MAX_HALL_M),
            "length of the hall along x, metres",
        ),
        k(
            "hall.width_m",
            f(2.0, MAX_HALL_M),
            "width of the hall along y, metres",
        ),
        k(
            "hall.opening_m",
            f(0.8, MAX_HALL_M),
            "width of the opening in each end wall where people enter and leave, metres (<= width_m)",
        ),
        k(
            "hall.clutter_per_100m2",
            f(0.0, 50.0),
            "static clutter (pillars, table and chair legs, bins) per 100 m^2 of floor",
        ),
        k(
            "hall.layout_seed",
            int(0, i64::MAX),
            "optional: the seed of the place (clutter, wall features, a generated plan, which surfaces are dark), the same in every run; absent: the run's seed",
        ),
        k(
            "hall.wall_features_per_10m",
            f(0.0, 10.0),
            "wall-mounted structure (door frames, pilasters, radiators, wall cabinets, fire extinguishers, 0.05-0.3 m deep) per 10 m of each long wall",
        ),
        k(
            "crowd.people",
            int(0, 10_000),
            "walking people in the hall at any time (those leaving are replaced)",
        ),
        k(
            "crowd.max_group_size",
            int(1, 12),
            "groups of 1..=max_group_size walk together",
        ),
        k(
            "crowd.standing",
            int(0, 10_000),
            "people standing still (static objects, by the paper's definition)",
        ),
        k(
            "crowd.speed_mean_mps",
            fpos(3.0),
            "mean desired walking speed, m/s",
        ),
        k(
            "crowd.speed_sd_mps",
            f(0.0, 1.0),
            "standard deviation of the desired walking speed, m/s",
        ),
        k(
            "phase[].duration_s",
            fpos(1.0e6),
            "how long the phase lasts, seconds ([[phase]] entries run one after another)",
        ),
        k(
            "phase[].robot_speed_mps",
            f(0.0, 3.0),
            "the robot's speed during the phase, m/s (0: still)",
        ),
        k(
            "phase[].motion",
            KeyKind::Enum(&["straight", "back-and-forth", "weave"]),
            "how the robot moves: straight ahead, back and forth along the hall, or back and forth weaving as a wheelchair does",
        ),
        k(
            "laser.resolution_deg",
            KeyKind::Float {
                min: 0.01,
                max: 45.0,
                min_open: false,
            },
            "angle between beams, degrees",
        ),
        k("laser.rate_hz", fpos(2000.0), "scans per second"),
        k(
            "laser.max_range_m",
            fpos(100.0),
            "maximum range, metres; a miss reads as this",
        ),
        k(
            "laser.min_range_m",
            f(0.0, 100.0),
            "minimum valid range, metres (< max_range_m)",
        ),
        k(
            "laser.range_noise_sd_m",
            f(0.0, 1.0),
            "standard deviation of the Gaussian range noise, metres",
        ),
        k(
            "rig[].name",
            KeyKind::Str { nonempty: true },
            "the laser's name (unique in the rig), e.g. front",
        ),
        k(
            "rig[].x_m",
            f(-2.0, 2.0),
            "forward offset of the laser on the robot, metres",
        ),
        k(
            "rig[].y_m",
            f(-2.0, 2.0),
            "leftward offset of the laser on the robot, metres",
        ),
        k(
            "rig[].yaw_deg",
            f(-360.0, 360.0),
            "heading of the laser relative to the robot, degrees",
        ),
        k(
            "rig[].height_m",
            fpos(3.0),
            "height of the scan plane above the floor, metres",
        ),
        k(
            "rig[].fov_deg",
            fpos(360.0),
            "field of view, first to last beam, degrees",
        ),
        k(
            "rig[].resolution_deg",
            KeyKind::OptFloat {
                min: 0.01,
                max: 45.0,
                min_open: false,
            },
            "overrides [laser] resolution_deg for this laser",
        ),
        k(
            "rig[].rate_hz",
            opt_pos(2000.0),
            "overrides [laser] rate_hz for this laser",
        ),
        k(
            "rig[].max_range_m",
            opt_pos(100.0),
            "overrides [laser] max_range_m for this laser",
        ),
        k(
            "rig[].min_range_m",
            opt(0.0, 100.0),
            "overrides [laser] min_range_m for this laser",
        ),
        k(
            "rig[].range_noise_sd_m",
            opt(0.0, 1.0),
            "overrides [laser] range_noise_sd_m for this laser",
        ),
        k(
            "odometry.drift",
            KeyKind::Bool,
            "whether odometry drifts at all (false: odometry equals the true pose)",
        ),
        k(
            "odometry.bias_distance",
            f(0.0, 0.5),
            "largest per-run bias in travelled distance, as a fraction (drawn within +-)",
        ),
        k(
            "odometry.bias_heading",
            f(0.0, 0.5),
            "largest per-run bias in heading change, as a fraction (drawn within +-)",
        ),
        k(
            "odometry.noise_distance",
            f(0.0, 0.5),
            "per-step noise sd as a fraction of the step's distance",
        ),
        k(
            "odometry.noise_heading",
            f(0.0, 0.5),
            "per-step noise sd as a fraction of the step's rotation",
        ),
        k(
            "odometry.bias_heading_per_m",
            f(0.0, 0.5),
            "largest per-run heading bias per metre travelled, radians per metre (drawn within +-)",
        ),
        k(
            "physics.rate_hz",
            f(5.0, 2000.0),
            "physics steps per second",
        ),
        k(
            "dataset.sample_every",
            int(1, 1_000_000),
            "scans (frames) between sampled scans: every scan updates the grid, only sampled ones give patterns",
        ),
        k(
            "dataset.moving_speed_mps",
            f(0.0, 10.0),
            "a pattern is a moving object when most of its beams hit legs of people faster than this, m/s",
        ),
        k(
            "dataset.target",
            KeyKind::Enum(&qftr_core::target::Target::NAMES),
            "what a positive pattern is: moving (most of its beams hit legs of people walking, the paper's) or people (anyone's legs, walking or standing; trolleys, cases and clutter are negative)",
        ),
    ]
}
