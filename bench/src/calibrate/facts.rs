//! What a recording shows directly, which `qftr calibrate` sets rather than fits: the laser
//! (through [`crate::realism_sim::with_log_rig`], plus its minimum range, the sector its
//! robot's body blocks and whether its driver reports a missing echo as an error value),
//! whether, how long and how fast the robot drives (the run's phases), and for a still
//! scanner the room it stands in ([`Room`]: where the search over the hall starts).

use qftr_core::scan::{LaserMount, LaserScan, Reading, classify_range, normalize_angle};
use qftr_scenarios::Scenario;
use qftr_sim::config::PhaseConfig;
use serde::Serialize;

use super::params::{Param, Value};
use crate::realism::{ScanSequence, inner_error_runs, quantile};
use crate::realism_sim::{LogRig, with_log_rig};

/// Share of the scans in which a beam must read invalid to be taken for the robot's body.
pub const BLOCKED_SHARE: f64 = 0.95;
/// Error-value runs inside the field of view per scan from which the driver is taken to report
/// a missing echo as an error value (leigh-still-7's scanner: 21.9; the others: 0).
pub const ERROR_RUNS_PER_SCAN: f64 = 1.0;
/// Share of moving instants (as `qftr realism` counts them) from which the robot drives.
pub const MOVING_SHARE: f64 = 0.2;
/// Shortest still lead-in that becomes a phase of its own, seconds.
pub const LEAD_IN_MIN_S: f64 = 1.0;
/// Most scan periods an evaluation simulates. A longer recording's statistics are still read
/// from all of it, but each evaluation simulates this many periods of it (the samples of a
/// distribution need not be as many as the recording's): at 7.5 Hz 173 s, at 40 Hz 32.5 s. The
/// shared recordings are shorter (at most 1,265 scans), so this changes nothing for them.
pub const MAX_SIMULATED_PERIODS: f64 = 1_300.0;
/// Half-width of the sectors (ahead, left, right) a still scanner's room is read in, degrees.
pub const ROOM_SECTOR_DEG: f64 = 7.5;
/// Share of the scans in which a beam must hit something (neither an error value nor the
/// maximum range) for it to have a background; and share of a sector's beams that must have
/// one for the sector to see a wall.
pub const ROOM_SEEN_SHARE: f64 = 0.5;
/// The quantile of a beam's hits taken as its background: people pass in front of a wall and
/// shorten a beam's range, never lengthen it.
pub const BACKGROUND_QUANTILE: f64 = 0.9;

/// What a still scanner shows of its room: the static background straight ahead and to each
/// side of the robot, in metres from the robot's reference point (the laser's mount added).
/// A still robot stands in the middle of its simulated hall facing along it, so the hall's
/// length is twice the distance ahead and its width the two sides' sum (or twice the one
/// side seen). `None` where the sector sees no wall within the scanner's range.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Room {
    /// The wall straight ahead, metres.
    pub ahead_m: Option<f64>,
    /// The wall to the left, metres.
    pub left_m: Option<f64>,
    /// The wall to the right, metres.
    pub right_m: Option<f64>,
}

impl Room {
    /// The hall's length and width the room suggests, each when its walls are seen.
    pub fn hall(&self) -> (Option<f64>, Option<f64>) {
        let width = match (self.left_m, self.right_m) {
            (Some(l), Some(r)) => Some(l + r),
            (Some(d), None) | (None, Some(d)) => Some(2.0 * d),
            (None, None) => None,
        };
        (self.ahead_m.map(|a| 2.0 * a), width)
    }
}

/// Whether a beam at `angle` (radians, in the robot's frame) lies in the sector of
/// [`ROOM_SECTOR_DEG`] either side of `centre`.
fn in_sector(angle: f64, centre: f64) -> bool {
    normalize_angle(angle - centre).abs() <= ROOM_SECTOR_DEG.to_radians()
}

/// How far the end of a beam at `angle` and range `r` lies from the robot's reference point
/// along the axis at `centre` (the laser's mount added), metres.
fn along(mount: &LaserMount, angle: f64, r: f64, centre: f64) -> f64 {
    let (x, y) = (mount.x + r * angle.cos(), mount.y + r * angle.sin());
    x * centre.cos() + y * centre.sin()
}

/// The room around a still scanner (see [`Room`]) from its scans: each beam's background is
/// the [`BACKGROUND_QUANTILE`] of its hits when it hits in at least [`ROOM_SEEN_SHARE`] of the
/// scans; a sector's wall is the median background of its beams when at least that share of
/// them have one.
pub fn room(scans: &[&LaserScan], mount: &LaserMount) -> Room {
    let Some(first) = scans.first() else {
        return Room::default();
    };
    let beams = first.ranges.len();
    let mut hits: Vec<Vec<f64>> = vec![Vec::new(); beams];
    for sc in scans {
        for (i, &r) in sc.ranges.iter().enumerate().take(beams) {
            if matches!(
                classify_range(r, sc.range_min, sc.range_max),
                Reading::Hit(_)
            ) {
                hits[i].push(r as f64);
            }
        }
    }
    let background: Vec<Option<f64>> = hits
        .iter()
        .map(|h| {
            (h.len() as f64 >= ROOM_SEEN_SHARE * scans.len() as f64)
                .then(|| quantile(h, BACKGROUND_QUANTILE))
        })
        .collect();
    // A sector around `centre` (radians, in the robot's frame): the median background along
    // the robot's axis of that direction, from the robot's reference point.
    let sector = |centre: f64| -> Option<f64> {
        let (mut seen, mut total) = (Vec::new(), 0usize);
        for (i, b) in background.iter().enumerate() {
            let a = first.angle_min + first.angle_increment * i as f64 + mount.yaw;
            if !in_sector(a, centre) {
                continue;
            }
            total += 1;
            if let Some(r) = b {
                seen.push(along(mount, a, *r, centre));
            }
        }
        (total > 0 && seen.len() as f64 >= ROOM_SEEN_SHARE * total as f64)
            .then(|| quantile(&seen, 0.5))
    };
    let half = std::f64::consts::FRAC_PI_2;
    Room {
        ahead_m: sector(0.0),
        left_m: sector(half),
        right_m: sector(-half),
    }
}

/// The corridor a driving robot shows: the clearance to its left and right (see [`Room`]; no
/// wall ahead, since it drives along). In each scan a side's clearance is the median, along
/// the robot's axis of that side, of the hits in the side's sector when at least
/// [`ROOM_SEEN_SHARE`] of the sector's beams hit; the side's wall is the median clearance over
/// the scans, when at least that share of them see it. A simulated robot drives on its hall's
/// centre line, so the hall this suggests is as wide as twice the clearance: a robot that
/// keeps a metre from the wall it passes is simulated in a hall a few metres wide, not in a
/// wide one whose walls its scanner rarely reaches.
pub fn corridor(scans: &[&LaserScan], mount: &LaserMount) -> Room {
    let side = |centre: f64| -> Option<f64> {
        let mut per_scan = Vec::new();
        for sc in scans {
            let (mut seen, mut total) = (Vec::new(), 0usize);
            for (i, &r) in sc.ranges.iter().enumerate() {
                let a = sc.angle_min + sc.angle_increment * i as f64 + mount.yaw;
                if !in_sector(a, centre) {
                    continue;
                }
                total += 1;
                if let Reading::Hit(r) = classify_range(r, sc.range_min, sc.range_max) {
                    seen.push(along(mount, a, f64::from(r), centre));
                }
            }
            if total > 0 && seen.len() as f64 >= ROOM_SEEN_SHARE * total as f64 {
                per_scan.push(quantile(&seen, 0.5));
            }
        }
        (!scans.is_empty() && per_scan.len() as f64 >= ROOM_SEEN_SHARE * scans.len() as f64)
            .then(|| quantile(&per_scan, 0.5))
    };
    let half = std::f64::consts::FRAC_PI_2;
    Room {
        ahead_m: None,
        left_m: side(half),
        right_m: side(-half),
    }
}

/// What the recording shows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogFacts {
    /// Laser 0's rig.
    #[serde(skip)]
    pub rig: LogRig,
    /// The scanner's minimum range, metres.
    pub min_range_m: f64,
    /// The blocked sector, degrees in the laser's frame (beams reading invalid in at least
    /// [`BLOCKED_SHARE`] of the scans from one end of the field of view).
    pub blocked_deg: Option<[f64; 2]>,
    /// Whether the driver reports a missing echo as an error value.
    pub no_echo_error_value: bool,
    /// Whether the robot drives (at least [`MOVING_SHARE`] of the instants move).
    pub moving: bool,
    /// The recording's length, seconds.
    pub duration_s: f64,
    /// How long an evaluation simulates: the recording's length, at most
    /// [`MAX_SIMULATED_PERIODS`] scan periods, seconds.
    pub simulated_s: f64,
    /// How long it stands still before it first moves, seconds.
    pub lead_in_s: f64,
    /// Its median speed while moving, m/s (odometry).
    pub speed_mps: Option<f64>,
    /// The scan period, seconds.
    pub period_s: f64,
    /// The room: a still scanner's ([`room`]) or a driving robot's corridor ([`corridor`]).
    pub room: Option<Room>,
}

/// Reads the facts off the recording (its poses as `qftr realism` uses them).
pub fn log_facts(real: &ScanSequence, rig: LogRig) -> LogFacts {
    let n = real.instants.len();
    let time = |k: usize| real.instants[k].0.first().map_or(0.0, |s| s.timestamp);
    let duration_s = if n > 1 { time(n - 1) - time(0) } else { 0.0 };
    let period_s = if n > 1 && duration_s > 0.0 {
        duration_s / (n - 1) as f64
    } else {
        0.1
    };
    // Moving instants as `realism::statistics` counts them.
    let speeds: Vec<(usize, f64, bool)> = (1..n)
        .map(|k| {
            let d = real.instants[k - 1]
                .1
                .inverse()
                .compose(&real.instants[k].1);
            let v = d.x.hypot(d.y) / period_s;
            (
                k,
                v,
                v > 0.1 || d.theta.abs() / period_s > 3f64.to_radians(),
            )
        })
        .collect();
    let moving_count = speeds.iter().filter(|s| s.2).count();
    let moving = n > 1 && moving_count as f64 >= MOVING_SHARE * (n - 1) as f64;
    let lead_in_s = speeds
        .iter()
        .find(|s| s.2)
        .map_or(duration_s, |s| time(s.0 - 1) - time(0));
    let mut v: Vec<f64> = speeds.iter().filter(|s| s.2).map(|s| s.1).collect();
    v.sort_by(f64::total_cmp);
    let speed_mps = (moving && !v.is_empty()).then(|| v[v.len() / 2]);

    let scans: Vec<_> = real
        .instants
        .iter()
        .filter_map(|(s, _)| s.iter().find(|s| s.laser == 0))
        .collect();
    let beams = scans.first().map_or(0, |s| s.ranges.len());
    let mut invalid = vec![0usize; beams];
    let mut runs = 0usize;
    for sc in &scans {
        for (i, &r) in sc.ranges.iter().enumerate().take(beams) {
            if matches!(
                classify_range(r, sc.range_min, sc.range_max),
                Reading::Invalid
            ) {
                invalid[i] += 1;
            }
        }
        runs += inner_error_runs(&sc.ranges, sc.range_min, sc.range_max).0;
    }
    let blocked_beam = |i: usize| invalid[i] as f64 >= BLOCKED_SHARE * scans.len() as f64;
    let lead = (0..beams).take_while(|&i| blocked_beam(i)).count();
    let trail = (0..beams).rev().take_while(|&i| blocked_beam(i)).count();
    let blocked_deg = scans.first().and_then(|sc| {
        let inc = sc.angle_increment.to_degrees();
        let a0 = sc.angle_min.to_degrees();
        let a_end = a0 + inc * (beams.max(1) - 1) as f64;
        if lead == 0 && trail == 0 || lead == beams {
            None
        } else if lead >= trail {
            Some([a0, a0 + inc * (lead as f64 - 0.5)])
        } else {
            Some([a_end - inc * (trail as f64 - 0.5), a_end])
        }
    });
    let room = Some(if moving {
        corridor(&scans, &rig.mount)
    } else {
        room(&scans, &rig.mount)
    });
    LogFacts {
        min_range_m: rig.range_min_m,
        rig,
        blocked_deg,
        no_echo_error_value: !scans.is_empty()
            && runs as f64 >= ERROR_RUNS_PER_SCAN * scans.len() as f64,
        moving,
        duration_s,
        simulated_s: duration_s
            .max(period_s)
            .min(MAX_SIMULATED_PERIODS * period_s),
        lead_in_s,
        speed_mps,
        period_s,
        room,
    }
}

impl LogFacts {
    /// Lays the facts on `s`: the rig, the laser's minimum range, blocked sector and error
    /// values, and the phases (still for the lead-in, then driving at the recording's speed
    /// as the base's first moving phase drives; or still throughout).
    pub fn apply(&self, s: &mut Scenario) {
        with_log_rig(s, &self.rig);
        if let Some(laser) = s.sim.rig.first_mut() {
            if self.min_range_m > 0.0 && self.min_range_m < self.rig.range_max_m {
                laser.min_range_m = Some(self.min_range_m);
            }
            laser.blocked_from_deg = self.blocked_deg.map(|b| b[0]);
            laser.blocked_to_deg = self.blocked_deg.map(|b| b[1]);
            laser.no_echo_error_value = self.no_echo_error_value;
        }
        let duration = self.simulated_s;
        let still = |d: f64| PhaseConfig {
            duration_s: d,
            robot_speed_mps: 0.0,
            ..PhaseConfig::default()
        };
        s.sim.phase = match self.speed_mps {
            Some(v) if self.moving => {
                let motion = s
                    .sim
                    .phase
                    .iter()
                    .find(|p| p.robot_speed_mps > 0.0)
                    .map(|p| p.motion)
                    .unwrap_or_default();
                let mut phases = Vec::new();
                let lead = self.still_lead_s();
                if lead > 0.0 {
                    phases.push(still(lead));
                }
                phases.push(PhaseConfig {
                    duration_s: duration - lead,
                    robot_speed_mps: v.max(0.05),
                    motion,
                });
                phases
            }
            _ => vec![still(duration)],
        };
    }

    /// Starts the search over the hall where the recording shows its walls ([`Room::hall`]; a
    /// driving robot's corridor sets only the width): `hall.length_m` and `hall.width_m`, each
    /// only when it is among the
    /// keys `fitted` (the search may move it; a key not fitted keeps the base's value),
    /// clamped into the key's range. Returns the keys set and their values.
    pub fn apply_room(&self, s: &mut Scenario, fitted: &[&Param]) -> Vec<(&'static str, f64)> {
        let Some(room) = self.room else {
            return Vec::new();
        };
        let (length, width) = room.hall();
        let mut set = Vec::new();
        for (key, v) in [("hall.length_m", length), ("hall.width_m", width)] {
            let (Some(v), Some(p)) = (v, fitted.iter().find(|p| p.key == key)) else {
                continue;
            };
            let v = v.clamp(p.lo, p.hi);
            p.set(s, &Value::Float(v));
            set.push((p.key, v));
        }
        set
    }

    /// The still phase before a driving robot's first move in an evaluation: the recording's
    /// lead-in (in proportion when [`Self::simulated_s`] is cut short), at most half the
    /// simulation, none under [`LEAD_IN_MIN_S`].
    pub fn still_lead_s(&self) -> f64 {
        let whole = self.duration_s.max(self.period_s);
        let lead = if self.simulated_s < whole {
            self.lead_in_s * self.simulated_s / whole
        } else {
            self.lead_in_s
        }
        .min(self.simulated_s / 2.0);
        if lead >= LEAD_IN_MIN_S { lead } else { 0.0 }
    }

    /// One line on what the phases are, for the report and the written file.
    pub fn phases_line(&self) -> String {
        let d = self.simulated_s;
        let lead = self.still_lead_s();
        let line = match self.speed_mps {
            Some(v) if self.moving => format!(
                "the robot stands {lead:.1} s, then drives {:.1} s at {v:.2} m/s (median odometry speed)",
                d - lead
            ),
            _ => format!("the robot stands still for {d:.1} s"),
        };
        if d < self.duration_s.max(self.period_s) {
            format!(
                "{line}; each evaluation simulates {d:.1} s of the recording's {:.1} s \
                 ({MAX_SIMULATED_PERIODS} scans)",
                self.duration_s
            )
        } else {
            line
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scan `k` (at 10 Hz) of a laser of 181 beams from -90 to +90 degrees, 0.03-5.6 m.
    fn scan_of(k: usize, ranges: Vec<f32>) -> LaserScan {
        LaserScan {
            laser: 0,
            timestamp: k as f64 * 0.1,
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: 1f64.to_radians(),
            range_min: 0.03,
            range_max: 5.6,
            ranges,
        }
    }

    /// A still laser 0.2 m ahead of the robot's reference point, 181 beams from -90 to +90
    /// degrees: a wall 4.8 m ahead of it (seen within 40 degrees), one 3 m to its left (seen
    /// beyond 60 degrees), nothing to its right; in `people` of the scans someone stands 1.5 m
    /// in front of the laser.
    fn scans(n: usize, people: usize) -> Vec<LaserScan> {
        (0..n)
            .map(|k| {
                let ranges = (0..181)
                    .map(|i| {
                        let a = (i as f64 - 90.0).to_radians();
                        if a.abs() < 10f64.to_radians() && k < people {
                            1.5
                        } else if a.abs() < 40f64.to_radians() {
                            (4.8 / a.cos()) as f32
                        } else if a > 60f64.to_radians() {
                            (3.0 / a.sin()) as f32
                        } else {
                            f32::INFINITY
                        }
                    })
                    .collect();
                scan_of(k, ranges)
            })
            .collect()
    }

    /// A still recording of 2,000 scans at 10 Hz (199.9 s) is simulated for 1,300 periods
    /// (130 s) per evaluation, and the phases line says so; one of 500 scans as it is.
    #[test]
    fn an_evaluation_simulates_at_most_1300_scan_periods() {
        let rig = |scans: &[LaserScan]| LogRig {
            mount: LaserMount::default(),
            increment_deg: 1.0,
            beams: scans[0].ranges.len(),
            range_max_m: 5.6,
            range_min_m: 0.03,
            rate_hz: Some(10.0),
        };
        let seq = |n: usize| {
            let all = scans(n, 0);
            let rig = rig(&all);
            let real = ScanSequence {
                rig: vec![rig.mount],
                instants: all
                    .into_iter()
                    .map(|s| (vec![s], qftr_core::scan::Pose2::default()))
                    .collect(),
            };
            log_facts(&real, rig)
        };
        let long = seq(2000);
        assert!(
            (long.duration_s - 199.9).abs() < 1e-6,
            "{}",
            long.duration_s
        );
        assert!(
            (long.simulated_s - 130.0).abs() < 1e-6,
            "{}",
            long.simulated_s
        );
        let line = long.phases_line();
        assert!(
            line.starts_with("the robot stands still for 130.0 s;")
                && line.contains("130.0 s of the recording's 199.9 s"),
            "{line}"
        );
        let mut s = qftr_scenarios::resolve("still-lobby").unwrap();
        long.apply(&mut s);
        let total: f64 = s.sim.phase.iter().map(|p| p.duration_s).sum();
        assert!((total - 130.0).abs() < 1e-6, "{total}");
        // Driving after a 30 s lead-in: the evaluation's lead-in in proportion, 30 * 130 / 199.9.
        let driving = LogFacts {
            moving: true,
            speed_mps: Some(0.8),
            lead_in_s: 30.0,
            ..long.clone()
        };
        let lead = driving.still_lead_s();
        assert!((lead - 30.0 * 130.0 / 199.9).abs() < 1e-9, "{lead}");
        driving.apply(&mut s);
        let d: Vec<f64> = s.sim.phase.iter().map(|p| p.duration_s).collect();
        assert_eq!(d.len(), 2);
        assert!(
            (d[0] - lead).abs() < 1e-12 && (d[0] + d[1] - 130.0).abs() < 1e-9,
            "{d:?}"
        );
        let short = seq(500);
        assert!((short.simulated_s - short.duration_s).abs() < 1e-12);
        assert_eq!(short.phases_line(), "the robot stands still for 49.9 s");
    }

    #[test]
    fn a_still_scanners_room_is_read_off_its_background() {
        let mount = LaserMount {
            x: 0.2,
            ..LaserMount::default()
        };
        let all = scans(10, 3);
        let refs: Vec<&LaserScan> = all.iter().collect();
        let r = room(&refs, &mount);
        // People shorten three scans of ten: the 90th percentile of the hits is the wall's.
        let ahead = r.ahead_m.expect("a wall ahead");
        assert!((ahead - 5.0).abs() < 1e-5, "{ahead}");
        let left = r.left_m.expect("a wall to the left");
        assert!((left - 3.0).abs() < 1e-5, "{left}");
        assert_eq!(r.right_m, None);
        let (length, width) = r.hall();
        assert!((length.unwrap() - 10.0).abs() < 1e-5);
        assert!((width.unwrap() - 6.0).abs() < 1e-5);
        // Turned a quarter left on the robot, the laser's ahead is the robot's left.
        let turned = LaserMount {
            yaw: std::f64::consts::FRAC_PI_2,
            ..LaserMount::default()
        };
        let r = room(&refs, &turned);
        assert!((r.left_m.unwrap() - 4.8).abs() < 1e-5);
        assert_eq!(r.ahead_m, None);
        // No scans: no room.
        assert_eq!(room(&[], &mount), Room::default());
    }

    #[test]
    fn a_driving_robots_corridor_is_its_median_clearance_to_each_side() {
        // A laser 0.2 m ahead and 0.1 m left of the robot's reference point, 181 beams from
        // -90 to +90 degrees. The wall to the left is 1.1 m from the laser (1.2 m from the
        // robot) in 6 scans of 10 and 3.1 m in the others, where it is seen: a person, a
        // pillar, a gap; to the right, nothing within range.
        let mount = LaserMount {
            x: 0.2,
            y: 0.1,
            ..LaserMount::default()
        };
        let all: Vec<LaserScan> = (0..10)
            .map(|k| {
                let wall = if k < 6 { 1.1 } else { 3.1 };
                let ranges = (0..181)
                    .map(|i| {
                        let a = (i as f64 - 90.0).to_radians();
                        if a > 30f64.to_radians() {
                            (wall / a.sin()) as f32
                        } else {
                            f32::INFINITY
                        }
                    })
                    .collect();
                scan_of(k, ranges)
            })
            .collect();
        let refs: Vec<&LaserScan> = all.iter().collect();
        let c = corridor(&refs, &mount);
        let left = c.left_m.expect("a wall to the left");
        assert!((left - 1.2).abs() < 1e-5, "{left}");
        assert_eq!(c.right_m, None);
        assert_eq!(c.ahead_m, None);
        // The hall it suggests: twice the one side seen, no length.
        let (length, width) = c.hall();
        assert_eq!(length, None);
        assert!((width.unwrap() - 2.4).abs() < 1e-5);
        // Seen in fewer than half the scans, a side has no wall.
        assert_eq!(corridor(&refs[..0], &mount), Room::default());
        let mut blind = all.clone();
        for sc in blind.iter_mut().take(6) {
            sc.ranges.iter_mut().for_each(|r| *r = f32::INFINITY);
        }
        let refs: Vec<&LaserScan> = blind.iter().collect();
        assert_eq!(corridor(&refs, &mount).left_m, None);
    }

    #[test]
    fn a_room_sets_only_the_fitted_hall_keys_within_their_ranges() {
        let facts = LogFacts {
            rig: LogRig {
                mount: LaserMount::default(),
                increment_deg: 1.0,
                beams: 181,
                range_max_m: 5.6,
                range_min_m: 0.03,
                rate_hz: Some(10.0),
            },
            min_range_m: 0.03,
            blocked_deg: None,
            no_echo_error_value: false,
            moving: false,
            duration_s: 1.0,
            simulated_s: 1.0,
            lead_in_s: 1.0,
            speed_mps: None,
            period_s: 0.1,
            room: Some(Room {
                ahead_m: Some(2.0),
                left_m: Some(3.0),
                right_m: Some(4.0),
            }),
        };
        let mut s = qftr_scenarios::resolve("paper-hall").expect("paper-hall");
        let width_before = s.sim.hall.width_m;
        let length = crate::calibrate::PARAMS
            .iter()
            .find(|p| p.key == "hall.length_m")
            .expect("hall.length_m");
        // Only the length is fitted: 4 m is below its range, which starts at 10 m.
        let set = facts.apply_room(&mut s, &[length]);
        assert_eq!(set, vec![("hall.length_m", length.lo)]);
        assert_eq!(s.sim.hall.length_m, length.lo);
        assert_eq!(s.sim.hall.width_m, width_before);
    }
}
