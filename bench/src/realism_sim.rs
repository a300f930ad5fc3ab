//! A scenario simulated with a recording's rig, and the statistics of the run: what
//! `qftr realism` compares with the recording and what `qftr calibrate` searches over.
//!
//! The recording's laser 0 (its mounting from the first message, its field of view,
//! resolution, maximum range and rate) replaces the scenario's first laser; the scenario's
//! other lasers are dropped, and everything else (artefacts, noise, the laser's blocked
//! sector) stays the scenario's. [`log_rig`] reads the rig, [`with_log_rig`] lays it on a
//! scenario, [`simulate`] runs it and [`simulated_statistics`] gives its samples
//! ([`crate::realism::statistics`]).

use qftr_core::perception::PerceptionParams;
use qftr_core::scan::LaserMount;
use qftr_scenarios::recordings::LaserLog;
use qftr_scenarios::{Scenario, ScenarioError};
use qftr_sim::Simulation;
use thiserror::Error;

use crate::realism::{self, Samples, ScanSequence};

/// The recording's laser 0 as a simulated laser needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct LogRig {
    /// The laser's pose on the robot (from its first message).
    pub mount: LaserMount,
    /// Angle between beams, degrees.
    pub increment_deg: f64,
    /// Beams per scan.
    pub beams: usize,
    /// The scanner's maximum range, metres.
    pub range_max_m: f64,
    /// The scanner's minimum range, metres.
    pub range_min_m: f64,
    /// Scans per second over the recording (`None` with fewer than two distinct times).
    pub rate_hz: Option<f64>,
}

/// Why a recording and a scenario cannot be compared.
#[derive(Debug, Error)]
pub enum RealismSimError {
    /// The recording has no message of laser 0.
    #[error("no message of laser 0")]
    NoLaser0,
    /// The scenario with the recording's rig is not valid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The simulator refused the scenario.
    #[error("scenario {name}: {reason}")]
    Sim {
        /// The scenario's name.
        name: String,
        /// What the simulator said.
        reason: String,
    },
}

/// The log's rig (laser poses relative to the robot's, from each laser's first message) and
/// its instants.
pub fn log_scan_sequence(log: &LaserLog) -> ScanSequence {
    let n = log
        .lasers
        .iter()
        .map(|m| m.laser)
        .max()
        .map_or(0, |m| m + 1);
    let mut rig: Vec<Option<LaserMount>> = vec![None; n];
    for m in &log.lasers {
        if rig[m.laser].is_none() {
            let rel = m.robot_pose.inverse().compose(&m.laser_pose);
            rig[m.laser] = Some(LaserMount {
                x: rel.x,
                y: rel.y,
                yaw: rel.theta,
                height: 0.4,
            });
        }
    }
    ScanSequence {
        rig: rig.into_iter().map(Option::unwrap_or_default).collect(),
        instants: log
            .instants()
            .into_iter()
            .map(|i| (i.scans, i.odom))
            .collect(),
    }
}

/// The rig of the recording's laser 0; `mount` is its mounting (`log_scan_sequence(log).rig[0]`).
pub fn log_rig(log: &LaserLog, mount: LaserMount) -> Result<LogRig, RealismSimError> {
    let first = log
        .lasers
        .iter()
        .find(|m| m.laser == 0)
        .ok_or(RealismSimError::NoLaser0)?;
    let sc = &first.scan;
    let times: Vec<f64> = log
        .lasers
        .iter()
        .filter(|m| m.laser == 0)
        .map(|m| m.scan.timestamp)
        .collect();
    let rate_hz = (times.len() > 1 && times[times.len() - 1] > times[0])
        .then(|| (times.len() - 1) as f64 / (times[times.len() - 1] - times[0]));
    Ok(LogRig {
        mount,
        increment_deg: sc.angle_increment.to_degrees(),
        beams: sc.ranges.len(),
        range_max_m: f64::from(sc.range_max),
        range_min_m: f64::from(sc.range_min),
        rate_hz,
    })
}

/// Lays the recording's rig on `s`: its laser 0 replaces the scenario's first laser (mount,
/// field of view, resolution, maximum range, rate rounded to 1 mHz; the scenario's rate when
/// the recording has none), the other lasers are dropped.
pub fn with_log_rig(s: &mut Scenario, rig: &LogRig) {
    let mut laser = s.sim.rig.first().cloned().unwrap_or_default();
    laser.x_m = rig.mount.x;
    laser.y_m = rig.mount.y;
    laser.yaw_deg = rig.mount.yaw.to_degrees();
    laser.resolution_deg = Some(rig.increment_deg);
    laser.fov_deg = rig.increment_deg * (rig.beams.max(1) - 1) as f64;
    laser.max_range_m = Some(rig.range_max_m);
    let rate = rig.rate_hz.unwrap_or(s.sim.laser.rate_hz);
    laser.rate_hz = Some((rate * 1000.0).round() / 1000.0);
    s.sim.rig = vec![laser];
}

/// Runs `s` (validated first) with `seed`: every frame's scans and odometry.
pub fn simulate(s: &Scenario, seed: u64) -> Result<ScanSequence, RealismSimError> {
    s.validate()?;
    let mut sim = Simulation::new(&s.sim, seed).map_err(|e| RealismSimError::Sim {
        name: s.name.clone(),
        reason: e.to_string(),
    })?;
    let mut instants = Vec::new();
    while let Some(f) = sim.next_frame() {
        instants.push((f.scans, f.odom));
    }
    Ok(ScanSequence {
        rig: sim.rig(),
        instants,
    })
}

/// The statistics of a run of `s` with `seed` (perception with `params`), and its number of
/// instants.
pub fn simulated_statistics(
    s: &Scenario,
    seed: u64,
    params: &PerceptionParams,
) -> Result<(Samples, usize), RealismSimError> {
    let run = simulate(s, seed)?;
    Ok((realism::statistics(&run, params), run.instants.len()))
}
