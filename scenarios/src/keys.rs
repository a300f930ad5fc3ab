//! The scenario keys: type, range and a one-line doc for each (`qftr scenarios --keys`).
//!
//! The table drives both the documentation and the validation of scenario files, so a key
//! cannot be accepted without being documented. `[perception]` keys come from
//! `PerceptionParams`' own serialisation (see [`perception_keys`]).

use qftr_core::perception::PerceptionParams;
use qftr_sim::config::SimConfig;

/// The TOML type of a key and the range of its values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KeyKind {
    /// A finite float in `[min, max]` (`(min, max]` when `min_open`); integers are accepted.
    Float {
        /// Smallest value.
        min: f64,
        /// Largest value.
        max: f64,
        /// Whether `min` itself is excluded.
        min_open: bool,
    },
    /// Like `Float`, but may be absent (then inherited, see the doc).
    OptFloat {
        /// Smallest value.
        min: f64,
        /// Largest value.
        max: f64,
        /// Whether `min` itself is excluded.
        min_open: bool,
    },
    /// An integer in `[min, max]`.
    Int {
        /// Smallest value.
        min: i64,
        /// Largest value.
        max: i64,
    },
    /// `true` or `false`.
    Bool,
    /// A string (non-empty when `nonempty`).
    Str {
        /// Whether the empty string is rejected.
        nonempty: bool,
    },
    /// One of a few strings.
    Enum(&'static [&'static str]),
    /// A list of `[x, y]` points (finite numbers).
    Points,
}

impl KeyKind {
    /// A short human name of the type and range, e.g. `float in (0, 1000]`.
    pub fn describe(&self) -> String {
        fn range(min: f64, max: f64, open: bool) -> String {
            let lo = if open { "(" } else { "[" };
            if max.is_infinite() {
                format!("{lo}{min}, inf)")
            } else {
                format!("{lo}{min}, {max}]")
            }
        }
        match *self {
            KeyKind::Float { min, max, .. } if min == f64::MIN && max == f64::MAX => {
                "finite float".into()
            }
            KeyKind::Int {
                min: 0,
                max: i64::MAX,
            } => "integer >= 0".into(),
            KeyKind::Float { min, max, min_open } => {
                format!("float in {}", range(min, max, min_open))
            }
            KeyKind::OptFloat { min, max, min_open } => {
                format!("optional float in {}", range(min, max, min_open))
            }
            KeyKind::Int { min, max } => format!("integer in [{min}, {max}]"),
            KeyKind::Bool => "boolean".into(),
            KeyKind::Str { nonempty: true } => "non-empty string".into(),
            KeyKind::Str { nonempty: false } => "string".into(),
            KeyKind::Enum(v) => format!(
                "one of {}",
                v.iter()
                    .map(|s| format!("\"{s}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            KeyKind::Points => "list of [x, y] points".into(),
        }
    }

    /// The TOML type name this kind expects.
    pub fn expected(&self) -> &'static str {
        match self {
            KeyKind::Float { .. } | KeyKind::OptFloat { .. } => "a float",
            KeyKind::Int { .. } => "an integer",
            KeyKind::Bool => "a boolean",
            KeyKind::Str { .. } | KeyKind::Enum(_) => "a string",
            KeyKind::Points => "a list of [x, y] points",
        }
    }
}

/// One documented key. List keys are written `phase[].duration_s`.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyDoc {
    /// The key path as written in a file: `hall.length_m`, `rig[].fov_deg`, `seed`.
    pub key: String,
    /// Type and range.
    pub kind: KeyKind,
    /// One line.
    pub doc: String,
}

/// A closed float range `[min, max]` (shared by the key tables of the other modules).
pub(crate) const fn f(min: f64, max: f64) -> KeyKind {
    KeyKind::Float {
        min,
        max,
        min_open: false,
    }
}

/// One key's entry.
pub(crate) fn k(key: &str, kind: KeyKind, doc: &str) -> KeyDoc {
    KeyDoc {
        key: key.into(),
        kind,
        doc: doc.into(),
    }
}
const fn fpos(max: f64) -> KeyKind {
    KeyKind::Float {
        min: 0.0,
        max,
        min_open: true,
    }
}
const fn opt_pos(max: f64) -> KeyKind {
    KeyKind::OptFloat {
        min: 0.0,
        max,
        min_open: true,
    }
}
const fn opt(min: f64, max: f64) -> KeyKind {
    KeyKind::OptFloat {
        min,
        max,
        min_open: false,
    }
}
const fn int(min: i64, max: i64) -> KeyKind {
    KeyKind::Int { min, max }
}

/// Largest hall side, metres: beyond it grids and worlds exhaust memory.
pub const MAX_HALL_M: f64 = 1000.0;
/// Most lasers a rig may carry.
pub const MAX_LASERS: usize = 30;
/// Largest number of beams one scan may have.
pub const MAX_BEAMS_PER_SCAN: usize = 20_001;
/// Largest number of laser scans a run may produce (about a day of two lasers at 10 Hz).
pub const MAX_SCANS: f64 = 2.0e6;
/// Floor area each person needs, m^2 (the simulator's own bound: about 1 m^2 to walk).
pub const FLOOR_PER_PERSON_M2: f64 = 1.5;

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
    ]
}

/// Keys of `[perception]`, read from `PerceptionParams::default()`'s serialisation (so they
/// follow the perception crate), with docs for the paper's settings. Their ranges are checked
/// by `PerceptionParams::check`.
pub fn perception_keys() -> Vec<KeyDoc> {
    let table = match toml::Table::try_from(PerceptionParams::default()) {
        Ok(t) => t,
        Err(_) => return Vec::new(),
    };
    let mut out = Vec::new();
    collect_perception(&table, "perception", &mut out);
    out
}

fn perception_doc(key: &str) -> &'static str {
    match key {
        "perception.cell_size_m" => "side of an occupancy-grid cell, metres",
        "perception.t_before" => "T_BEFORE: scans of history kept for P_new (t_b in 1..=t_before)",
        "perception.n_max" => "N_MAX: largest n_neighbors window of P_new (Eq. 2)",
        "perception.constant_velocity" => {
            "with scan matching, predict each pose by the last matched motion, not by odometry"
        }
        "perception.scan_matching" => {
            "correct odometry by scan matching (ICP) before updating the grid"
        }
        "perception.jump_m" => {
            "consecutive ranges further apart than this start a new run of the histogram, metres"
        }
        "perception.min_gap_m" => "smallest gap of a local minimum, metres",
        "perception.max_width_m" => "widest local minimum (first to last end point), metres",
        "perception.l_occ" => "log-odds added to a cell holding a beam's end point",
        "perception.l_free" => "log-odds added to a cell a beam crosses (negative)",
        "perception.grid_side_m" => {
            "side of the scrolling grid window, metres (0: twice the largest range plus 2 m)"
        }
        "perception.icp_max_iterations" => "ICP: most iterations",
        "perception.icp_max_correspondence_m" => "ICP: pairing distance of the first stage, metres",
        "perception.icp_final_correspondence_m" => {
            "ICP: pairing distance of the final stage, metres"
        }
        "perception.icp_min_correspondences" => {
            "ICP: fewest pairs for a correction (fewer keep the odometry)"
        }
        "perception.icp_prior_weight" => {
            "ICP: stiffness of the prior towards the odometry prediction"
        }
        "perception.icp_max_correction_m" => {
            "ICP: a correction moving the pose further than this is rejected, metres"
        }
        "perception.icp_max_correction_deg" => {
            "ICP: a correction turning the pose more than this is rejected, degrees"
        }
        "perception.icp_keyframe_m" => {
            "ICP: the key scan is replaced once the robot is this far from it, metres"
        }
        "perception.icp_keyframe_deg" => {
            "ICP: the key scan is replaced once the robot turned this much, degrees"
        }
        "perception.min_width_m" => "narrowest local minimum kept, metres (0: any)",
        "perception.max_range_m" => {
            "local minima farther than this from the laser give no pattern, metres (0: no limit)"
        }
        "perception.free_margin_m" => {
            "a hit clears free space up to this distance short of its end point, metres"
        }
        "perception.unseen_not_free" => {
            "a cell never observed t_b scans ago is not free (its P_new is 0), not P_occ 0.5"
        }
        "perception.no_return_free_m" => {
            "a no-return beam clears only its first metres (0: the whole max range)"
        }
        _ => "perception setting (see qftr_core::perception::PerceptionParams)",
    }
}

fn collect_perception(t: &toml::Table, prefix: &str, out: &mut Vec<KeyDoc>) {
    for (k, v) in t {
        let key = format!("{prefix}.{k}");
        let kind = match v {
            toml::Value::Float(_) => f(f64::MIN, f64::MAX),
            // Perception's counts are unsigned.
            toml::Value::Integer(_) => int(0, i64::MAX),
            toml::Value::Boolean(_) => KeyKind::Bool,
            toml::Value::String(_) => KeyKind::Str { nonempty: false },
            toml::Value::Table(inner) => {
                collect_perception(inner, &key, out);
                continue;
            }
            _ => continue,
        };
        let doc = perception_doc(&key).to_string();
        out.push(KeyDoc { key, kind, doc });
    }
}

/// Simulator keys that `SimConfig` serialises but the fixed table does not list (a setting
/// the simulator added later): accepted with the type of their default, checked by
/// `SimConfig::check`.
fn extra_sim_keys(fixed: &[KeyDoc]) -> Vec<KeyDoc> {
    let Ok(table) = toml::Table::try_from(SimConfig::default()) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut push = |key: String, v: &toml::Value| {
        if fixed.iter().any(|k| k.key == key) {
            return;
        }
        let kind = match v {
            toml::Value::Float(_) => f(f64::MIN, f64::MAX),
            toml::Value::Integer(_) => int(0, i64::MAX),
            toml::Value::Boolean(_) => KeyKind::Bool,
            toml::Value::String(_) => KeyKind::Str { nonempty: false },
            _ => return,
        };
        out.push(KeyDoc {
            key,
            kind,
            doc: "simulator setting (see qftr_sim::config)".into(),
        });
    };
    for (section, v) in &table {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    push(format!("{section}.{k}"), v);
                }
            }
            toml::Value::Array(items) => {
                if let Some(toml::Value::Table(t)) = items.first() {
                    for (k, v) in t {
                        push(format!("{section}[].{k}"), v);
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// Every key: the fixed ones, the simulator's extra ones, then `[perception]`.
pub fn all_keys() -> Vec<KeyDoc> {
    let mut keys = fixed_keys();
    keys.extend(crate::artefact_keys::keys());
    keys.extend(crate::behaviour_keys::keys());
    keys.extend(crate::plan_keys::keys());
    let extra = extra_sim_keys(&keys);
    keys.extend(extra);
    keys.extend(perception_keys());
    keys
}
