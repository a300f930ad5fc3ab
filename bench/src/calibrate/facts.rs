//! What a recording shows directly, which `qftr calibrate` sets rather than fits: the laser
//! (through [`crate::realism_sim::with_log_rig`], plus its minimum range, the sector its
//! robot's body blocks and whether its driver reports a missing echo as an error value), and
//! whether, how long and how fast the robot drives (the run's phases).

use qftr_core::scan::{Reading, classify_range};
use qftr_scenarios::Scenario;
use qftr_sim::config::PhaseConfig;
use serde::Serialize;

use crate::realism::{ScanSequence, inner_error_runs};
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
    /// How long it stands still before it first moves, seconds.
    pub lead_in_s: f64,
    /// Its median speed while moving, m/s (odometry).
    pub speed_mps: Option<f64>,
    /// The scan period, seconds.
    pub period_s: f64,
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
    LogFacts {
        min_range_m: rig.range_min_m,
        rig,
        blocked_deg,
        no_echo_error_value: !scans.is_empty()
            && runs as f64 >= ERROR_RUNS_PER_SCAN * scans.len() as f64,
        moving,
        duration_s,
        lead_in_s,
        speed_mps,
        period_s,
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
        let duration = self.duration_s.max(self.period_s);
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
                let lead = self.lead_in_s.min(duration / 2.0);
                if lead >= LEAD_IN_MIN_S {
                    phases.push(still(lead));
                }
                let lead = phases.first().map_or(0.0, |p| p.duration_s);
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

    /// One line on what the phases are, for the report and the written file.
    pub fn phases_line(&self) -> String {
        match self.speed_mps {
            Some(v) if self.moving => format!(
                "the robot stands {:.1} s, then drives {:.1} s at {:.2} m/s (median odometry speed)",
                if self.lead_in_s >= LEAD_IN_MIN_S {
                    self.lead_in_s.min(self.duration_s / 2.0)
                } else {
                    0.0
                },
                self.duration_s
                    - if self.lead_in_s >= LEAD_IN_MIN_S {
                        self.lead_in_s.min(self.duration_s / 2.0)
                    } else {
                        0.0
                    },
                v
            ),
            _ => format!("the robot stands still for {:.1} s", self.duration_s),
        }
    }
}
