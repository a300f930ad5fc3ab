//! The simulator's configuration: the resolved scenario (every key has a value).
//!
//! `qftr-scenarios` parses scenario files into this; the defaults are those of `paper-hall`.
//! Lengths in metres, speeds in m/s, angles in degrees, times in seconds.

use serde::{Deserialize, Serialize};

mod plan_keys;

use crate::error::SimError;
pub use crate::map::{Cell, MapRaster};
pub use plan_keys::{
    BuildingConfig, BuildingKind, MapConfig, RouteConfig, RouteEnd, WallConfig, WaypointConfig,
};
use qftr_core::scan::LaserMount;

/// Most free-standing clutter objects in one hall (placement is quadratic in their count).
pub const MAX_CLUTTER: usize = 5_000;
/// Most people (walking and standing) in one hall (social forces are quadratic in them).
pub const MAX_PEOPLE: u64 = 1_000;

/// Which room's clutter a hall gets (`[hall] clutter`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClutterStyle {
    /// None beyond `clutter_per_100m2` (the default).
    #[default]
    None,
    /// Desks with side chairs, bins, bags, coat stands.
    Office,
    /// IV poles, visitor chairs, bins, a railing, plant pots.
    Ward,
    /// Plant pots, benches, poles, railings, bins.
    Atrium,
    /// Queue stanchions in rows, bins, bags, railings, benches.
    Station,
    /// Small tables with stools and side chairs, bags, plant pots.
    Cafe,
}

impl ClutterStyle {
    /// The key's values, in `--keys` order.
    pub const NAMES: [&'static str; 6] = ["none", "office", "ward", "atrium", "station", "cafe"];

    /// Placement groups (a desk and its chairs count as one) per 100 m^2 of free floor.
    pub fn per_100m2(self) -> f64 {
        match self {
            ClutterStyle::None => 0.0,
            ClutterStyle::Office => 6.0,
            ClutterStyle::Ward => 6.0,
            ClutterStyle::Atrium => 5.0,
            ClutterStyle::Station => 6.0,
            ClutterStyle::Cafe => 8.0,
        }
    }
}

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
    /// Laser artefacts: materials, intermittent returns, invalid readings, timing.
    pub artefacts: crate::artefacts::ArtefactsConfig,
    /// A ROS map as the static world (`[map]`; see [`crate::map`]).
    pub map: MapConfig,
    /// Walls written by hand (`[[wall]]`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wall: Vec<WallConfig>,
    /// The robot's route through a plan (`[[waypoint]]`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub waypoint: Vec<WaypointConfig>,
    /// How the robot follows its route.
    pub route: RouteConfig,
    /// A generated building (`[building]`).
    pub building: BuildingConfig,
    /// The cells of `map.file`, read by `qftr-scenarios` (not part of the scenario's text).
    #[serde(skip)]
    pub occupancy: Option<crate::map::SharedGrid>,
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
    /// A narrow hall may not have room for all of it: [`crate::Scene::placement`] tells how
    /// many were placed.
    pub clutter_per_100m2: f64,
    /// Wall-mounted structure (door frames, pilasters, radiators, wall cabinets, fire
    /// extinguishers, protruding 0.05-0.3 m) per 10 m of each long wall (default 0). Each feature is a static object
    /// like clutter; [`crate::Scene::placement`] tells how many fitted.
    pub wall_features_per_10m: f64,
    /// A room type's leg-scale clutter added to the hall (chairs, stools, poles, plant pots,
    /// bags, railings, coat stands; [`crate::clutter`]); default none.
    pub clutter: ClutterStyle,
    /// The seed of the place itself: the hall's clutter and wall features (or a generated
    /// building's plan and, on a plan, the places walkers head for) and which of its
    /// surfaces are dark, drawn from this seed instead of the run's, so that every run shows
    /// the same place (a still scanner's one room) and only the people, the noise and the
    /// artefacts' moments change. Absent: the run's seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout_seed: Option<u64>,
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
    /// Share of people who are children (smaller legs closer together; their group walks
    /// slower). See [`crate::behaviour`] for these keys.
    pub children_share: f64,
    /// Share of adults in long coats or skirts (both legs one wide blob between hem and hip).
    pub coat_share: f64,
    /// Share of walkers alone who push a trolley or pull a case (moving objects).
    pub trolley_share: f64,
    /// Share of groups of 2 or more that stop once on their way to talk, standing in a ring.
    pub talk_share: f64,
    /// Shortest talk, seconds.
    pub talk_min_s: f64,
    /// Longest talk, seconds.
    pub talk_max_s: f64,
    /// Share of walkers alone who stop once, stand shifting their weight, turn and walk on.
    pub pause_share: f64,
    /// Shortest pause, seconds.
    pub pause_min_s: f64,
    /// Longest pause, seconds.
    pub pause_max_s: f64,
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
    /// Back and forth as a hand-driven wheelchair goes: the heading weaves around the hall's
    /// axis (`WEAVE_DEG`, period `WEAVE_PERIOD_S` in `robot.rs`), pulled back to the centre
    /// line, and the turns before the walls are slower (`WEAVE_TURN_DPS`). Calibrated against
    /// the turn rates of the shared recording's odometry (`qftr realism`, `turn_rate_dps`).
    Weave,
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
    /// Start of a blocked sector of the field of view (the robot's own body), degrees in
    /// the laser's frame; its beams read invalid (0) with `[artefacts] model = "physical"`.
    pub blocked_from_deg: Option<f64>,
    /// End of the blocked sector, degrees (>= `blocked_from_deg`).
    pub blocked_to_deg: Option<f64>,
    /// The scanner reports a beam that gets no echo (open space beyond its reach, a dark
    /// surface that dropped out) as an error value (0, below `min_range_m`) instead of its
    /// maximum range, as the Hokuyo UHG-08LX of leg_tracker's still recordings does (default
    /// false: a miss reads `max_range_m`).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub no_echo_error_value: bool,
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
    /// Largest per-run heading bias per metre travelled, radians per metre (drawn uniformly
    /// within +-): the slow turn of a robot whose wheels differ slightly.
    pub bias_heading_per_m: f64,
    /// Wheel-radius calibration error, as a fraction: travelled distance reads `1 + this`
    /// times the true one.
    pub wheel_radius_error: f64,
    /// Track-width calibration error, as a fraction: rotation reads `1 / (1 + this)` times
    /// the true one.
    pub track_width_error: f64,
    /// Wheel slip when accelerating: distance error sd per m/s of speed change, metres.
    pub slip_accel: f64,
    /// Wheel slip when turning: rotation error sd as a fraction of the rotation.
    pub slip_turn: f64,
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
                PhaseConfig {
                    duration_s: 45.0,
                    robot_speed_mps: 0.0,
                    motion: RobotMotion::Straight,
                },
                PhaseConfig {
                    duration_s: 22.0,
                    robot_speed_mps: 0.21,
                    motion: RobotMotion::Straight,
                },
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
            artefacts: crate::artefacts::ArtefactsConfig::default(),
            map: MapConfig::default(),
            wall: Vec::new(),
            waypoint: Vec::new(),
            route: RouteConfig::default(),
            building: BuildingConfig::default(),
            occupancy: None,
        }
    }
}

impl Default for HallConfig {
    fn default() -> Self {
        Self {
            length_m: 20.0,
            width_m: 10.0,
            opening_m: 3.0,
            clutter_per_100m2: 3.0,
            wall_features_per_10m: 0.0,
            clutter: ClutterStyle::None,
            layout_seed: None,
        }
    }
}

impl Default for CrowdConfig {
    fn default() -> Self {
        Self {
            people: 10,
            max_group_size: 6,
            standing: 0,
            speed_mean_mps: 1.3,
            speed_sd_mps: 0.2,
            children_share: 0.0,
            coat_share: 0.0,
            trolley_share: 0.0,
            talk_share: 0.0,
            talk_min_s: 3.0,
            talk_max_s: 30.0,
            pause_share: 0.0,
            pause_min_s: 2.0,
            pause_max_s: 10.0,
        }
    }
}

impl Default for PhaseConfig {
    fn default() -> Self {
        Self {
            duration_s: 30.0,
            robot_speed_mps: 0.0,
            motion: RobotMotion::Straight,
        }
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
            blocked_from_deg: None,
            blocked_to_deg: None,
            no_echo_error_value: false,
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
            bias_heading_per_m: 0.01,
            wheel_radius_error: 0.0,
            track_width_error: 0.0,
            slip_accel: 0.0,
            slip_turn: 0.0,
        }
    }
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self { rate_hz: 50.0 }
    }
}

impl HallConfig {
    /// How many pieces of clutter the scene asks for: `clutter_per_100m2` over the floor,
    /// rounded.
    pub fn clutter_wanted(&self) -> usize {
        (self.clutter_per_100m2 * self.length_m * self.width_m / 100.0).round() as usize
    }

    /// How many wall features each long wall asks for: `wall_features_per_10m` over its
    /// length, rounded (the scene asks for twice this).
    pub fn wall_features_wanted_per_wall(&self) -> usize {
        (self.wall_features_per_10m * self.length_m / 10.0).round() as usize
    }
}

/// How much of the static structure a [`HallConfig`] asks for the generated scene holds
/// (placement gives up on an object after a number of tries: a narrow hall has no room for
/// clutter outside the robot's lane, a short wall no room for many features).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Placement {
    /// Clutter objects asked for ([`HallConfig::clutter_wanted`]).
    pub clutter_wanted: usize,
    /// Clutter objects placed.
    pub clutter_placed: usize,
    /// Wall features asked for, both long walls together.
    pub wall_features_wanted: usize,
    /// Wall features placed.
    pub wall_features_placed: usize,
}

impl Placement {
    /// Whether everything asked for was placed.
    pub fn is_complete(&self) -> bool {
        self.clutter_placed >= self.clutter_wanted
            && self.wall_features_placed >= self.wall_features_wanted
    }
}

impl std::fmt::Display for Placement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "clutter {} of {} placed, wall features {} of {} placed",
            self.clutter_placed,
            self.clutter_wanted,
            self.wall_features_placed,
            self.wall_features_wanted
        )
    }
}

impl SimConfig {
    /// Total simulated time: the sum of the phases' durations, seconds.
    pub fn duration_s(&self) -> f64 {
        self.phase.iter().map(|p| p.duration_s).sum()
    }
}

/// One laser of the rig with every setting resolved (the rig entry's overrides applied over
/// `[laser]`), angles in radians.
#[derive(Clone, Debug, PartialEq)]
pub struct LaserSpec {
    /// Name from the rig entry.
    pub name: String,
    /// Mounting on the robot.
    pub mount: LaserMount,
    /// Field of view, first to last beam, radians.
    pub fov: f64,
    /// Angle between beams, radians.
    pub increment: f64,
    /// Number of beams: `round(fov / increment) + 1`.
    pub beams: usize,
    /// Scans per second.
    pub rate_hz: f64,
    /// Maximum range, metres.
    pub max_range: f64,
    /// Minimum range, metres.
    pub min_range: f64,
    /// Range noise standard deviation, metres.
    pub noise_sd: f64,
    /// Blocked sector of bearings in the laser's frame, radians (`None`: none).
    pub blocked: Option<(f64, f64)>,
    /// A beam without an echo reads 0 (an error value), not `max_range`.
    pub no_echo_error_value: bool,
}

impl LaserSpec {
    /// Bearing of the first beam in the laser's frame: the field of view is centred on x.
    pub fn angle_min(&self) -> f64 {
        -self.fov / 2.0
    }
}

/// Most lasers a rig may carry (each needs its own collision-group layer).
pub const MAX_LASERS: usize = 30;

/// Checks the behaviour keys of `[crowd]` (see [`crate::behaviour`]).
fn check_behaviour(c: &CrowdConfig) -> Result<(), SimError> {
    for (v, f) in [
        (c.children_share, "crowd.children_share"),
        (c.coat_share, "crowd.coat_share"),
        (c.trolley_share, "crowd.trolley_share"),
        (c.talk_share, "crowd.talk_share"),
        (c.pause_share, "crowd.pause_share"),
    ] {
        if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
            return Err(SimError::config(f, format!("must be in [0, 1], got {v}")));
        }
    }
    for (lo, hi, f) in [
        (c.talk_min_s, c.talk_max_s, "crowd.talk"),
        (c.pause_min_s, c.pause_max_s, "crowd.pause"),
    ] {
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi && hi <= 600.0) {
            return Err(SimError::config(
                format!("{f}_max_s"),
                format!(
                    "{f}_min_s and {f}_max_s must satisfy 0 < min <= max <= 600 s, got {lo} and {hi}"
                ),
            ));
        }
    }
    Ok(())
}

/// Checks the plan keys of `cfg`; the error names the key at fault.
fn check_plan(cfg: &SimConfig) -> Result<(), SimError> {
    let bad = |f: String, r: String| Err(SimError::config(f, r));
    if !cfg.map.file.is_empty() && cfg.occupancy.is_none() {
        return bad(
            "map.file".into(),
            format!(
                "`{}` was not read (qftr-scenarios reads map files)",
                cfg.map.file
            ),
        );
    }
    if !(cfg.map.speck_m2.is_finite() && (0.0..=100.0).contains(&cfg.map.speck_m2)) {
        return bad("map.speck_m2".into(), "must be in [0, 100] m^2".into());
    }
    if !(cfg.map.close_m.is_finite() && (0.0..=2.0).contains(&cfg.map.close_m)) {
        return bad("map.close_m".into(), "must be in [0, 2] m".into());
    }
    if let Some(g) = &cfg.occupancy
        && (g.cells.len() != g.width * g.height
            || g.width == 0
            || g.height == 0
            || !(g.resolution.is_finite() && g.resolution > 0.0))
    {
        return bad(
            "map.file".into(),
            "the map has no cells or a bad resolution".into(),
        );
    }
    for (i, w) in cfg.wall.iter().enumerate() {
        if w.points.len() < 2 {
            return bad(
                format!("wall[{i}].points"),
                format!("a wall needs at least 2 points, got {}", w.points.len()),
            );
        }
        if w.points
            .iter()
            .flatten()
            .any(|v| !v.is_finite() || v.abs() > 1.0e4)
        {
            return bad(
                format!("wall[{i}].points"),
                "points must be finite, within 10 km".into(),
            );
        }
        if !(w.thickness_m.is_finite() && w.thickness_m > 0.0 && w.thickness_m <= 5.0) {
            return bad(
                format!("wall[{i}].thickness_m"),
                format!("must be in (0, 5] m, got {}", w.thickness_m),
            );
        }
    }
    for (i, p) in cfg.waypoint.iter().enumerate() {
        if !(p.x_m.is_finite() && p.y_m.is_finite()) {
            return bad(format!("waypoint[{i}].x_m"), "must be finite".into());
        }
        if let Some(s) = p.speed_mps
            && !(s.is_finite() && s > 0.0 && s <= 3.0)
        {
            return bad(
                format!("waypoint[{i}].speed_mps"),
                format!("must be in (0, 3] m/s, got {s}"),
            );
        }
        if !(p.pause_s.is_finite() && (0.0..=1.0e4).contains(&p.pause_s)) {
            return bad(
                format!("waypoint[{i}].pause_s"),
                format!("must be in [0, 10000] s, got {}", p.pause_s),
            );
        }
    }
    if !cfg.waypoint.is_empty()
        && cfg.building.kind == BuildingKind::None
        && cfg.occupancy.is_none()
        && cfg.wall.is_empty()
    {
        return bad(
            "waypoint".into(),
            "a route needs a plan: [map] file, [[wall]]s or [building] kind".into(),
        );
    }
    let r = &cfg.route;
    for (v, f, max) in [
        (r.max_accel_mps2, "route.max_accel_mps2", 10.0),
        (r.max_turn_rate_dps, "route.max_turn_rate_dps", 720.0),
        (r.max_turn_accel_dps2, "route.max_turn_accel_dps2", 7200.0),
    ] {
        if !(v.is_finite() && v > 0.0 && v <= max) {
            return bad(f.into(), format!("must be in (0, {max}], got {v}"));
        }
    }
    Ok(())
}

fn need(ok: bool, field: impl Into<String>, reason: impl Into<String>) -> Result<(), SimError> {
    if ok {
        Ok(())
    } else {
        Err(SimError::config(field, reason))
    }
}

fn positive(v: f64, field: &str) -> Result<(), SimError> {
    need(
        v.is_finite() && v > 0.0,
        field,
        format!("must be a finite number > 0, got {v}"),
    )
}

fn non_negative(v: f64, field: &str) -> Result<(), SimError> {
    need(
        v.is_finite() && v >= 0.0,
        field,
        format!("must be a finite number >= 0, got {v}"),
    )
}

impl SimConfig {
    /// Checks every value; the error names the scenario key at fault.
    pub fn check(&self) -> Result<(), SimError> {
        let h = &self.hall;
        positive(h.length_m, "hall.length_m")?;
        need(
            h.length_m >= 4.0 && h.length_m <= 1000.0,
            "hall.length_m",
            format!("must be in [4, 1000] m, got {}", h.length_m),
        )?;
        positive(h.width_m, "hall.width_m")?;
        need(
            h.width_m >= 2.0 && h.width_m <= 1000.0,
            "hall.width_m",
            format!("must be in [2, 1000] m, got {}", h.width_m),
        )?;
        positive(h.opening_m, "hall.opening_m")?;
        need(
            h.opening_m >= 0.8,
            "hall.opening_m",
            format!(
                "must be at least 0.8 m so people can pass, got {}",
                h.opening_m
            ),
        )?;
        non_negative(h.clutter_per_100m2, "hall.clutter_per_100m2")?;
        need(
            h.clutter_per_100m2 <= 50.0,
            "hall.clutter_per_100m2",
            format!("must be at most 50, got {}", h.clutter_per_100m2),
        )?;
        // Placement checks each object against the others: past a few thousand objects a
        // hall takes minutes to build, so the total is bounded, not just the density.
        need(
            h.clutter_wanted() <= MAX_CLUTTER,
            "hall.clutter_per_100m2",
            format!(
                "{} objects in a {:.0} m^2 hall is more than the {MAX_CLUTTER} the simulator places",
                h.clutter_wanted(),
                h.length_m * h.width_m
            ),
        )?;
        non_negative(h.wall_features_per_10m, "hall.wall_features_per_10m")?;
        need(
            h.wall_features_per_10m <= 10.0,
            "hall.wall_features_per_10m",
            format!("must be at most 10, got {}", h.wall_features_per_10m),
        )?;

        let c = &self.crowd;
        let area = h.length_m * h.width_m;
        // A person needs about 1 m^2 to walk; standing people take room too.
        let capacity = (area / 1.5).floor() as u64;
        need(
            u64::from(c.people) + u64::from(c.standing) <= capacity,
            "crowd.people",
            format!(
                "{} walking and {} standing people do not fit a {:.0} m^2 hall (at most {capacity})",
                c.people, c.standing, area
            ),
        )?;
        // Social forces pair every person with every other person and obstacle each step.
        need(
            u64::from(c.people) + u64::from(c.standing) <= MAX_PEOPLE,
            "crowd.people",
            format!(
                "{} walking and {} standing people is more than the {MAX_PEOPLE} the simulator runs",
                c.people, c.standing
            ),
        )?;
        need(
            c.max_group_size >= 1,
            "crowd.max_group_size",
            "must be at least 1",
        )?;
        need(
            c.max_group_size <= 12,
            "crowd.max_group_size",
            format!("must be at most 12, got {}", c.max_group_size),
        )?;
        positive(c.speed_mean_mps, "crowd.speed_mean_mps")?;
        need(
            c.speed_mean_mps <= 3.0,
            "crowd.speed_mean_mps",
            format!("must be at most 3 m/s, got {}", c.speed_mean_mps),
        )?;
        non_negative(c.speed_sd_mps, "crowd.speed_sd_mps")?;
        need(
            c.speed_sd_mps <= 1.0,
            "crowd.speed_sd_mps",
            format!("must be at most 1 m/s, got {}", c.speed_sd_mps),
        )?;
        check_behaviour(c)?;

        need(!self.phase.is_empty(), "phase", "needs at least one phase")?;
        for (i, p) in self.phase.iter().enumerate() {
            positive(p.duration_s, &format!("phase[{i}].duration_s"))?;
            need(
                p.duration_s <= 1.0e6,
                format!("phase[{i}].duration_s"),
                "must be at most 1e6 s",
            )?;
            non_negative(p.robot_speed_mps, &format!("phase[{i}].robot_speed_mps"))?;
            need(
                p.robot_speed_mps <= 3.0,
                format!("phase[{i}].robot_speed_mps"),
                format!("must be at most 3 m/s, got {}", p.robot_speed_mps),
            )?;
        }

        let phys = self.physics.rate_hz;
        positive(phys, "physics.rate_hz")?;
        need(
            (5.0..=2000.0).contains(&phys),
            "physics.rate_hz",
            format!("must be in [5, 2000] Hz, got {phys}"),
        )?;

        need(!self.rig.is_empty(), "rig", "needs at least one laser")?;
        need(
            self.rig.len() <= MAX_LASERS,
            "rig",
            format!("at most {MAX_LASERS} lasers, got {}", self.rig.len()),
        )?;
        // Checks [laser] itself, then each resolved rig entry.
        self.check_laser_values(None)?;
        for i in 0..self.rig.len() {
            self.check_laser_values(Some(i))?;
        }

        let o = &self.odometry;
        for (v, f, max) in [
            (o.bias_distance, "odometry.bias_distance", 0.5),
            (o.bias_heading, "odometry.bias_heading", 0.5),
            (o.noise_distance, "odometry.noise_distance", 0.5),
            (o.noise_heading, "odometry.noise_heading", 0.5),
            (o.bias_heading_per_m, "odometry.bias_heading_per_m", 0.5),
        ] {
            non_negative(v, f)?;
            need(v <= max, f, format!("must be at most {max}, got {v}"))?;
        }
        for (v, f) in [
            (o.wheel_radius_error, "odometry.wheel_radius_error"),
            (o.track_width_error, "odometry.track_width_error"),
        ] {
            need(
                v.is_finite() && v.abs() <= 0.2,
                f,
                format!("must be in [-0.2, 0.2], got {v}"),
            )?;
        }
        for (v, f) in [
            (o.slip_accel, "odometry.slip_accel"),
            (o.slip_turn, "odometry.slip_turn"),
        ] {
            non_negative(v, f)?;
            need(v <= 1.0, f, format!("must be at most 1, got {v}"))?;
        }
        self.artefacts
            .check()
            .map_err(|(f, reason)| SimError::config(f, reason))?;
        check_plan(self)?;
        Ok(())
    }

    fn check_laser_values(&self, rig: Option<usize>) -> Result<(), SimError> {
        let l = &self.laser;
        let (prefix, res, rate, max, min, sd) = match rig {
            None => (
                "laser".to_string(),
                l.resolution_deg,
                l.rate_hz,
                l.max_range_m,
                l.min_range_m,
                l.range_noise_sd_m,
            ),
            Some(i) => {
                let r = &self.rig[i];
                (
                    format!("rig[{i}]"),
                    r.resolution_deg.unwrap_or(l.resolution_deg),
                    r.rate_hz.unwrap_or(l.rate_hz),
                    r.max_range_m.unwrap_or(l.max_range_m),
                    r.min_range_m.unwrap_or(l.min_range_m),
                    r.range_noise_sd_m.unwrap_or(l.range_noise_sd_m),
                )
            }
        };
        positive(res, &format!("{prefix}.resolution_deg"))?;
        need(
            res >= 0.01,
            format!("{prefix}.resolution_deg"),
            format!("must be at least 0.01 degrees, got {res}"),
        )?;
        positive(rate, &format!("{prefix}.rate_hz"))?;
        need(
            rate <= self.physics.rate_hz,
            format!("{prefix}.rate_hz"),
            format!(
                "must not exceed physics.rate_hz ({}), got {rate}",
                self.physics.rate_hz
            ),
        )?;
        positive(max, &format!("{prefix}.max_range_m"))?;
        need(
            max <= 100.0,
            format!("{prefix}.max_range_m"),
            format!("must be at most 100 m, got {max}"),
        )?;
        non_negative(min, &format!("{prefix}.min_range_m"))?;
        need(
            min < max,
            format!("{prefix}.min_range_m"),
            format!("must be below max_range_m ({max}), got {min}"),
        )?;
        non_negative(sd, &format!("{prefix}.range_noise_sd_m"))?;
        need(
            sd <= 1.0,
            format!("{prefix}.range_noise_sd_m"),
            format!("must be at most 1 m, got {sd}"),
        )?;
        if let Some(i) = rig {
            let r = &self.rig[i];
            positive(r.fov_deg, &format!("rig[{i}].fov_deg"))?;
            need(
                r.fov_deg <= 360.0,
                format!("rig[{i}].fov_deg"),
                format!("must be at most 360 degrees, got {}", r.fov_deg),
            )?;
            need(
                r.fov_deg / res <= 20_000.0,
                format!("rig[{i}].resolution_deg"),
                "gives more than 20000 beams",
            )?;
            positive(r.height_m, &format!("rig[{i}].height_m"))?;
            need(
                r.height_m <= 3.0,
                format!("rig[{i}].height_m"),
                format!("must be at most 3 m, got {}", r.height_m),
            )?;
            for (v, f) in [(r.x_m, "x_m"), (r.y_m, "y_m"), (r.yaw_deg, "yaw_deg")] {
                need(
                    v.is_finite(),
                    format!("rig[{i}].{f}"),
                    format!("must be finite, got {v}"),
                )?;
            }
            match (r.blocked_from_deg, r.blocked_to_deg) {
                (None, None) => {}
                (Some(a), Some(b)) => need(
                    a.is_finite() && b.is_finite() && a <= b && b - a <= 360.0,
                    format!("rig[{i}].blocked_to_deg"),
                    format!("the blocked sector [{a}, {b}] must be finite with from <= to"),
                )?,
                _ => need(
                    false,
                    format!("rig[{i}].blocked_from_deg"),
                    "blocked_from_deg and blocked_to_deg go together",
                )?,
            }
            need(
                r.x_m.abs() <= 2.0 && r.y_m.abs() <= 2.0,
                format!("rig[{i}].x_m"),
                "the laser must sit within 2 m of the robot's centre",
            )?;
        }
        Ok(())
    }

    /// The rig with every laser's settings resolved. Call [`SimConfig::check`] first: the
    /// values are not checked here.
    pub fn laser_specs(&self) -> Vec<LaserSpec> {
        let l = &self.laser;
        self.rig
            .iter()
            .map(|r| {
                let inc = r.resolution_deg.unwrap_or(l.resolution_deg).to_radians();
                let fov = r.fov_deg.to_radians();
                LaserSpec {
                    name: r.name.clone(),
                    mount: LaserMount {
                        x: r.x_m,
                        y: r.y_m,
                        yaw: r.yaw_deg.to_radians(),
                        height: r.height_m,
                    },
                    fov,
                    increment: inc,
                    beams: (fov / inc).round() as usize + 1,
                    rate_hz: r.rate_hz.unwrap_or(l.rate_hz),
                    max_range: r.max_range_m.unwrap_or(l.max_range_m),
                    min_range: r.min_range_m.unwrap_or(l.min_range_m),
                    noise_sd: r.range_noise_sd_m.unwrap_or(l.range_noise_sd_m),
                    blocked: r
                        .blocked_from_deg
                        .zip(r.blocked_to_deg)
                        .map(|(a, b)| (a.to_radians(), b.to_radians())),
                    no_echo_error_value: r.no_echo_error_value,
                }
            })
            .collect()
    }
}
