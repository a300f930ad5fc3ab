//! The calibratable scenario keys: for each, its group, the range the search explores, how a
//! point of the unit interval maps into it, and the raw-scan statistic it moves most (the one
//! whose KS the written scenario quotes beside it).
//!
//! Keys are the scenario files' (`qftr scenarios --keys`), except the two `robot.*` keys,
//! which set every moving `[[phase]]`: `robot.speed_mps` its speed, `robot.motion` how it
//! drives. The ranges lie inside the keys' own ranges and around what robots and halls are;
//! they were set from the keys' meaning, never from a score on a recording's annotations.

use qftr_scenarios::Scenario;
use qftr_sim::config::RobotMotion;

/// What part of the world a key describes; the groups the issue names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Group {
    /// The laser's artefacts: dropouts, materials, mixed pixels, error readings, noise.
    Laser,
    /// The odometry's errors and the laser-to-odometry lag.
    Odometry,
    /// How the robot drives.
    Motion,
    /// The people: how many, how fast, how many standing.
    Crowd,
    /// The hall: width, length, wall features, clutter.
    Structure,
}

impl Group {
    /// Every group, in report order.
    pub const ALL: [Group; 5] = [
        Group::Laser,
        Group::Odometry,
        Group::Motion,
        Group::Crowd,
        Group::Structure,
    ];

    /// The group's name in `--params` and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Group::Laser => "laser",
            Group::Odometry => "odometry",
            Group::Motion => "motion",
            Group::Crowd => "crowd",
            Group::Structure => "structure",
        }
    }

    /// Whether a recording shows this group: odometry errors and the robot's motion only
    /// when the robot moves.
    pub fn shown_by(self, moving: bool) -> bool {
        moving || !matches!(self, Group::Odometry | Group::Motion)
    }
}

/// How a point `u` in `[0, 1]` maps into a key's range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// `lo + u (hi - lo)`.
    Linear,
    /// `lo (hi / lo)^u`, for positive ranges spanning orders of magnitude.
    Log,
    /// `lo + u (hi - lo)` rounded to an integer.
    Int,
    /// One of a few choices: `floor(u n)` (the last for `u = 1`).
    Choice(&'static [&'static str]),
    /// One of `n` places, seeds `1..=n` (`1 + floor(u n)`): the sweep tries every one, and
    /// Nelder-Mead leaves it where the sweep put it (neighbouring seeds are unrelated places,
    /// so there is no slope to follow).
    Place(u32),
}

/// One calibratable key.
#[derive(Clone, Copy, Debug)]
pub struct Param {
    /// The scenario key (`artefacts.reach_scale`), or `robot.speed_mps` / `robot.motion`.
    pub key: &'static str,
    /// Its group.
    pub group: Group,
    /// Smallest value searched (the first choice's index, 0, for a choice).
    pub lo: f64,
    /// Largest value searched (the last choice's index for a choice).
    pub hi: f64,
    /// How the unit interval maps into `[lo, hi]`.
    pub scale: Scale,
    /// The statistic of `qftr realism` this key moves most.
    pub stat: &'static str,
    /// Whether the default search (no `--params`) fits it.
    pub default: bool,
}

const MOTIONS: &[&str] = &["straight", "back-and-forth", "weave"];

const fn p(
    key: &'static str,
    group: Group,
    lo: f64,
    hi: f64,
    scale: Scale,
    stat: &'static str,
    default: bool,
) -> Param {
    Param {
        key,
        group,
        lo,
        hi,
        scale,
        stat,
        default,
    }
}

use Group::{Crowd, Laser, Motion, Odometry, Structure};
use Scale::{Int, Linear, Log};

/// Every calibratable key, in report order.
pub const PARAMS: [Param; 29] = [
    p(
        "artefacts.reach_scale",
        Laser,
        0.05,
        3.0,
        Log,
        "no_return",
        true,
    ),
    p(
        "artefacts.wall_dark",
        Laser,
        0.0,
        1.0,
        Linear,
        "structure_pnew",
        true,
    ),
    p(
        "artefacts.clutter_dark",
        Laser,
        0.0,
        1.0,
        Linear,
        "structure_pnew",
        true,
    ),
    p(
        "artefacts.patch_m",
        Laser,
        0.1,
        8.0,
        Log,
        "surface_gaps",
        true,
    ),
    p(
        "artefacts.dropout_persist_s",
        Laser,
        0.05,
        4.0,
        Log,
        "rehit_k4",
        true,
    ),
    p(
        "artefacts.dropout_correlation",
        Laser,
        0.0,
        1.0,
        Linear,
        "surface_gaps",
        true,
    ),
    p(
        "artefacts.dropout_spread",
        Laser,
        0.1,
        4.0,
        Log,
        "rehit_k1",
        false,
    ),
    p(
        "artefacts.mixed_pixel_prob",
        Laser,
        0.0,
        0.5,
        Linear,
        "blob_width_m",
        true,
    ),
    p(
        "artefacts.invalid_prob",
        Laser,
        0.0,
        0.02,
        Linear,
        "error_runs",
        true,
    ),
    p(
        "artefacts.clothes_dark",
        Laser,
        0.0,
        1.0,
        Linear,
        "blobs_per_scan",
        false,
    ),
    p(
        "rig[].range_noise_sd_m",
        Laser,
        0.0,
        0.05,
        Linear,
        "rehit_k1",
        false,
    ),
    p(
        "odometry.noise_heading",
        Odometry,
        0.0,
        0.5,
        Linear,
        "icp_heading_k5_deg",
        true,
    ),
    p(
        "odometry.bias_heading_per_m",
        Odometry,
        0.0,
        0.2,
        Linear,
        "icp_heading_k5_deg",
        false,
    ),
    p(
        "odometry.slip_accel",
        Odometry,
        0.0,
        0.5,
        Linear,
        "odom_error_k5_m",
        false,
    ),
    p(
        "odometry.slip_turn",
        Odometry,
        0.0,
        0.5,
        Linear,
        "icp_heading_k5_deg",
        true,
    ),
    p(
        "odometry.wheel_radius_error",
        Odometry,
        -0.05,
        0.05,
        Linear,
        "odom_error_k5_m",
        false,
    ),
    p(
        "odometry.track_width_error",
        Odometry,
        -0.1,
        0.1,
        Linear,
        "icp_heading_k5_deg",
        false,
    ),
    p(
        "artefacts.odometry_lag_s",
        Odometry,
        0.0,
        0.4,
        Linear,
        "odom_error_k5_m",
        true,
    ),
    p(
        "robot.motion",
        Motion,
        0.0,
        2.0,
        Scale::Choice(MOTIONS),
        "turn_rate_dps",
        true,
    ),
    p(
        "robot.speed_mps",
        Motion,
        0.1,
        2.0,
        Linear,
        "blob_new_1s",
        false,
    ),
    p(
        "crowd.people",
        Crowd,
        0.0,
        30.0,
        Int,
        "blobs_per_scan",
        true,
    ),
    p(
        "crowd.speed_mean_mps",
        Crowd,
        0.5,
        1.8,
        Linear,
        "mover_speed_mps",
        true,
    ),
    p(
        "crowd.speed_sd_mps",
        Crowd,
        0.0,
        0.8,
        Linear,
        "mover_speed_mps",
        true,
    ),
    p(
        "crowd.standing",
        Crowd,
        0.0,
        10.0,
        Int,
        "blobs_per_scan",
        true,
    ),
    p(
        "hall.width_m",
        Structure,
        3.0,
        16.0,
        Linear,
        "blob_range_m",
        true,
    ),
    p(
        "hall.length_m",
        Structure,
        10.0,
        60.0,
        Linear,
        "blob_range_m",
        true,
    ),
    p(
        "hall.wall_features_per_10m",
        Structure,
        0.0,
        8.0,
        Linear,
        "minimum_gap_m",
        true,
    ),
    p(
        "hall.clutter_per_100m2",
        Structure,
        0.0,
        8.0,
        Linear,
        "blobs_per_scan",
        true,
    ),
    p(
        "hall.layout_seed",
        Structure,
        1.0,
        PLACES as f64,
        Scale::Place(PLACES),
        "minimum_gap_m",
        true,
    ),
];

/// The places the sweep of `hall.layout_seed` tries: a recording shows one place, and the
/// fitted scenario keeps the one of these whose statistics come nearest, so that its every
/// run (the held-out seeds too) shows that place and differs only in people and noise.
pub const PLACES: u32 = 8;

/// The key named `key`.
pub fn find(key: &str) -> Option<&'static Param> {
    PARAMS.iter().find(|p| p.key == key)
}

/// A key's value in a scenario, as a TOML value to write.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum Value {
    /// A float key.
    Float(f64),
    /// An integer key.
    Int(i64),
    /// A choice.
    Choice(String),
}

impl Value {
    /// The value as a TOML literal (floats with every digit, so they read back exactly).
    pub fn toml(&self) -> String {
        match self {
            Value::Float(x) => format!("{x:?}"),
            Value::Int(i) => i.to_string(),
            Value::Choice(s) => format!("\"{s}\""),
        }
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Float(x) => write!(f, "{}", fmt_short(*x)),
            Value::Int(i) => write!(f, "{i}"),
            Value::Choice(s) => f.write_str(s),
        }
    }
}

/// Significant digits of a searched float value: finer than any statistic can tell apart,
/// and short to read in the written scenario.
pub const SIGNIFICANT_DIGITS: i32 = 4;

/// `x` rounded to [`SIGNIFICANT_DIGITS`] significant digits (0 and non-finite values as
/// they are).
pub fn round_sig(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = SIGNIFICANT_DIGITS - 1 - x.abs().log10().floor() as i32;
    let r = if e >= 0 {
        let f = 10f64.powi(e);
        (x * f).round() / f
    } else {
        let f = 10f64.powi(-e);
        (x / f).round() * f
    };
    // `round / f` can leave a tail in the last bit; the shortest decimal text reads back
    // as the nearest float to the rounded decimal.
    format!("{r:.prec$}", prec = e.max(0) as usize)
        .parse()
        .unwrap_or(r)
}

/// A float with 3 significant decimals for people (0.304, 12.5, 0.0021).
pub fn fmt_short(x: f64) -> String {
    if x == 0.0 || x.abs() >= 0.1 {
        format!("{x:.3}")
    } else {
        format!("{x:.2e}")
    }
}

fn motion_name(m: RobotMotion) -> &'static str {
    match m {
        RobotMotion::Straight => "straight",
        RobotMotion::BackAndForth => "back-and-forth",
        RobotMotion::Weave => "weave",
    }
}

fn motion_of(name: &str) -> RobotMotion {
    match name {
        "back-and-forth" => RobotMotion::BackAndForth,
        "weave" => RobotMotion::Weave,
        _ => RobotMotion::Straight,
    }
}

impl Param {
    /// The value of `u` in `[0, 1]` (clamped; a float rounded to [`SIGNIFICANT_DIGITS`], so
    /// the value searched is the value written).
    pub fn value(&self, u: f64) -> Value {
        let u = if u.is_finite() {
            u.clamp(0.0, 1.0)
        } else {
            0.0
        };
        match self.scale {
            Scale::Linear => Value::Float(round_sig(self.lo + u * (self.hi - self.lo))),
            Scale::Log => Value::Float(round_sig(self.lo * (self.hi / self.lo).powf(u))),
            Scale::Int => Value::Int((self.lo + u * (self.hi - self.lo)).round() as i64),
            Scale::Choice(c) => {
                let i = ((u * c.len() as f64).floor() as usize).min(c.len() - 1);
                Value::Choice(c[i].to_string())
            }
            Scale::Place(n) => {
                let i = ((u * f64::from(n)).floor() as i64).min(i64::from(n) - 1);
                Value::Int(1 + i)
            }
        }
    }

    /// The point of `[0, 1]` of `v` (clamped into the range; a choice's middle).
    pub fn unit(&self, v: &Value) -> f64 {
        let x = match (self.scale, v) {
            (Scale::Choice(c), Value::Choice(s)) => {
                let i = c.iter().position(|n| n == s).unwrap_or(0);
                return (i as f64 + 0.5) / c.len() as f64;
            }
            (Scale::Place(n), Value::Int(i)) => {
                let i = (*i - 1).clamp(0, i64::from(n) - 1);
                return (i as f64 + 0.5) / f64::from(n);
            }
            (_, Value::Float(x)) => *x,
            (_, Value::Int(i)) => *i as f64,
            (_, Value::Choice(_)) => self.lo,
        };
        let u = match self.scale {
            Scale::Log => (x.max(self.lo) / self.lo).ln() / (self.hi / self.lo).ln(),
            _ => (x - self.lo) / (self.hi - self.lo),
        };
        if u.is_finite() {
            u.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// The key's value in `s` (`robot.*`: of the first moving phase; `rig[]`: of the first
    /// laser).
    pub fn get(&self, s: &Scenario) -> Value {
        let sim = &s.sim;
        let a = &sim.artefacts;
        let o = &sim.odometry;
        let moving = sim.phase.iter().find(|ph| ph.robot_speed_mps > 0.0);
        let f = match self.key {
            "artefacts.reach_scale" => a.reach_scale,
            "artefacts.wall_dark" => a.wall_dark,
            "artefacts.clutter_dark" => a.clutter_dark,
            "artefacts.patch_m" => a.patch_m,
            "artefacts.dropout_persist_s" => a.dropout_persist_s,
            "artefacts.dropout_correlation" => a.dropout_correlation,
            "artefacts.dropout_spread" => a.dropout_spread,
            "artefacts.mixed_pixel_prob" => a.mixed_pixel_prob,
            "artefacts.invalid_prob" => a.invalid_prob,
            "artefacts.clothes_dark" => a.clothes_dark,
            "artefacts.odometry_lag_s" => a.odometry_lag_s,
            "rig[].range_noise_sd_m" => sim
                .rig
                .first()
                .and_then(|r| r.range_noise_sd_m)
                .unwrap_or(sim.laser.range_noise_sd_m),
            "odometry.noise_heading" => o.noise_heading,
            "odometry.bias_heading_per_m" => o.bias_heading_per_m,
            "odometry.slip_accel" => o.slip_accel,
            "odometry.slip_turn" => o.slip_turn,
            "odometry.wheel_radius_error" => o.wheel_radius_error,
            "odometry.track_width_error" => o.track_width_error,
            "robot.motion" => {
                let m = moving.map_or(RobotMotion::Straight, |ph| ph.motion);
                return Value::Choice(motion_name(m).to_string());
            }
            "robot.speed_mps" => moving.map_or(0.0, |ph| ph.robot_speed_mps),
            "crowd.people" => return Value::Int(i64::from(sim.crowd.people)),
            "crowd.standing" => return Value::Int(i64::from(sim.crowd.standing)),
            "crowd.speed_mean_mps" => sim.crowd.speed_mean_mps,
            "crowd.speed_sd_mps" => sim.crowd.speed_sd_mps,
            "hall.width_m" => sim.hall.width_m,
            "hall.length_m" => sim.hall.length_m,
            "hall.wall_features_per_10m" => sim.hall.wall_features_per_10m,
            "hall.clutter_per_100m2" => sim.hall.clutter_per_100m2,
            // Absent (every run its own place) reads as 0.
            "hall.layout_seed" => {
                let seed = sim.hall.layout_seed.unwrap_or(0);
                return Value::Int(i64::try_from(seed).unwrap_or(i64::MAX));
            }
            _ => 0.0,
        };
        Value::Float(f)
    }

    /// Sets the key in `s` to `v` (`robot.*`: in every moving phase; `rig[]`: in every laser).
    pub fn set(&self, s: &mut Scenario, v: &Value) {
        let x = match v {
            Value::Float(x) => *x,
            Value::Int(i) => *i as f64,
            Value::Choice(_) => 0.0,
        };
        let count = |x: f64| x.round().clamp(0.0, f64::from(u32::MAX)) as u32;
        let sim = &mut s.sim;
        let a = &mut sim.artefacts;
        let o = &mut sim.odometry;
        match self.key {
            "artefacts.reach_scale" => a.reach_scale = x,
            "artefacts.wall_dark" => a.wall_dark = x,
            "artefacts.clutter_dark" => a.clutter_dark = x,
            "artefacts.patch_m" => a.patch_m = x,
            "artefacts.dropout_persist_s" => a.dropout_persist_s = x,
            "artefacts.dropout_correlation" => a.dropout_correlation = x,
            "artefacts.dropout_spread" => a.dropout_spread = x,
            "artefacts.mixed_pixel_prob" => a.mixed_pixel_prob = x,
            "artefacts.invalid_prob" => a.invalid_prob = x,
            "artefacts.clothes_dark" => a.clothes_dark = x,
            "artefacts.odometry_lag_s" => a.odometry_lag_s = x,
            "rig[].range_noise_sd_m" => {
                for r in &mut sim.rig {
                    r.range_noise_sd_m = Some(x);
                }
            }
            "odometry.noise_heading" => o.noise_heading = x,
            "odometry.bias_heading_per_m" => o.bias_heading_per_m = x,
            "odometry.slip_accel" => o.slip_accel = x,
            "odometry.slip_turn" => o.slip_turn = x,
            "odometry.wheel_radius_error" => o.wheel_radius_error = x,
            "odometry.track_width_error" => o.track_width_error = x,
            "robot.motion" => {
                if let Value::Choice(name) = v {
                    for ph in sim.phase.iter_mut().filter(|ph| ph.robot_speed_mps > 0.0) {
                        ph.motion = motion_of(name);
                    }
                }
            }
            "robot.speed_mps" => {
                for ph in sim.phase.iter_mut().filter(|ph| ph.robot_speed_mps > 0.0) {
                    ph.robot_speed_mps = x;
                }
            }
            "crowd.people" => sim.crowd.people = count(x),
            "crowd.standing" => sim.crowd.standing = count(x),
            "crowd.speed_mean_mps" => sim.crowd.speed_mean_mps = x,
            "crowd.speed_sd_mps" => sim.crowd.speed_sd_mps = x,
            "hall.width_m" => {
                sim.hall.width_m = x;
                // The end walls' openings cannot be wider than the hall.
                sim.hall.opening_m = sim.hall.opening_m.min(x);
            }
            "hall.length_m" => sim.hall.length_m = x,
            "hall.wall_features_per_10m" => sim.hall.wall_features_per_10m = x,
            "hall.clutter_per_100m2" => sim.hall.clutter_per_100m2 = x,
            "hall.layout_seed" => {
                if let Value::Int(i) = v {
                    sim.hall.layout_seed = u64::try_from(*i).ok();
                }
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_gets_and_sets_what_it_names() {
        let base = qftr_scenarios::resolve("wheelchair").unwrap();
        for p in &PARAMS {
            let mut s = base.clone();
            let v = p.value(0.37);
            p.set(&mut s, &v);
            assert_eq!(p.get(&s), v, "{}", p.key);
            assert_ne!(s, base, "{} changed nothing", p.key);
            assert!((p.lo..=p.hi).contains(&match &v {
                Value::Float(x) => *x,
                Value::Int(i) => *i as f64,
                Value::Choice(_) => 1.0,
            }));
        }
    }

    #[test]
    fn units_map_by_hand() {
        let reach = find("artefacts.reach_scale").unwrap();
        // Log scale over [0.05, 3]: u = 0.5 is the geometric mean, sqrt(0.15).
        assert_eq!(reach.value(0.5), Value::Float(0.3873)); // sqrt(0.15) = 0.387298...
        assert!((reach.unit(&Value::Float(0.05 * 60f64.powf(0.25))) - 0.25).abs() < 1e-12);
        let people = find("crowd.people").unwrap();
        assert_eq!(people.value(0.51), Value::Int(15));
        assert_eq!(people.unit(&Value::Int(6)), 0.2);
        let motion = find("robot.motion").unwrap();
        assert_eq!(motion.value(1.0), Value::Choice("weave".into()));
        assert_eq!(motion.value(0.34), Value::Choice("back-and-forth".into()));
        assert_eq!(motion.unit(&Value::Choice("straight".into())), 0.5 / 3.0);
        // Out of range and non-finite points are clamped.
        assert_eq!(people.value(7.0), Value::Int(30));
        assert_eq!(people.value(f64::NAN), Value::Int(0));
        assert_eq!(Value::Float(4.0).toml(), "4.0");
    }

    #[test]
    fn floats_are_rounded_to_four_significant_digits() {
        assert_eq!(round_sig(1.0000000000000002), 1.0);
        assert_eq!(Value::Float(round_sig(0.6198763309037725)).toml(), "0.6199");
        assert_eq!(Value::Float(round_sig(13.77959364205122)).toml(), "13.78");
        assert_eq!(Value::Float(round_sig(0.00012345678)).toml(), "0.0001235");
        assert_eq!(round_sig(-0.04999999), -0.05);
        assert_eq!(round_sig(123456.0), 123500.0);
        assert_eq!(round_sig(0.0), 0.0);
        // Every searched float is already rounded.
        let patch = find("artefacts.patch_m").unwrap();
        for i in 0..=100 {
            let Value::Float(x) = patch.value(f64::from(i) / 100.0) else {
                panic!("a float key")
            };
            assert_eq!(round_sig(x), x);
            assert!(Value::Float(x).toml().len() <= 7, "{x:?}");
        }
    }
}
