//! The built-in scenarios, all defined here: `paper-hall` and its variations (`empty-hall`,
//! `corridor`, `dense-crowd`, `quick`) in code, the others as TOML files in `builtin/` (the
//! `wheelchair` of the shared recording, and the generated buildings `office-floor`,
//! `hospital-ward`, `atrium`, `station-concourse` and `mix`: a new layout per seed, see
//! `qftr_sim::plan`).

use qftr_core::perception::PerceptionParams;
use qftr_sim::config::{CrowdConfig, HallConfig, PhaseConfig, SimConfig};

use crate::error::{Location, ScenarioError};
use crate::scenario::parse::from_toml_with;
use crate::scenario::types::{DatasetConfig, Scenario};

/// The names of the built-in scenarios.
pub const BUILTIN_NAMES: [&str; 14] = [
    "paper-hall",
    "empty-hall",
    "corridor",
    "dense-crowd",
    "quick",
    "wheelchair",
    "still-open",
    "still-lobby",
    "still-doorway",
    "office-floor",
    "hospital-ward",
    "atrium",
    "station-concourse",
    "mix",
];

/// The built-ins written as TOML, by name: `wheelchair` (the shared recording's robot,
/// calibrated with `qftr realism`), its laser standing still (`still-open`, `still-lobby`,
/// `still-doorway`) and the buildings.
const TOML_BUILTINS: [(&str, &str); 9] = [
    ("wheelchair", include_str!("builtin/wheelchair.toml")),
    ("still-open", include_str!("builtin/still-open.toml")),
    ("still-lobby", include_str!("builtin/still-lobby.toml")),
    ("still-doorway", include_str!("builtin/still-doorway.toml")),
    ("office-floor", include_str!("builtin/office-floor.toml")),
    ("hospital-ward", include_str!("builtin/hospital-ward.toml")),
    ("atrium", include_str!("builtin/atrium.toml")),
    (
        "station-concourse",
        include_str!("builtin/station-concourse.toml"),
    ),
    ("mix", include_str!("builtin/mix.toml")),
];

fn phase(duration_s: f64, robot_speed_mps: f64) -> PhaseConfig {
    PhaseConfig {
        duration_s,
        robot_speed_mps,
        ..PhaseConfig::default()
    }
}

/// A built-in scenario by name.
pub fn builtin(name: &str) -> Option<Scenario> {
    let paper = Scenario {
        name: "paper-hall".into(),
        description: "the paper's experiment (Sec. V): a hall, up to 10 people in groups of up to 6; robot still 45 s, then 0.21 m/s for 22 s".into(),
        seed: 1,
        sim: SimConfig::default(),
        perception: PerceptionParams::default(),
        dataset: DatasetConfig::default(),
    };
    let s = match name {
        "paper-hall" => paper,
        "empty-hall" => Scenario {
            name: name.into(),
            description: "paper-hall with nobody in it: every pattern is static (false-positive check)".into(),
            sim: SimConfig {
                crowd: CrowdConfig { people: 0, standing: 0, ..CrowdConfig::default() },
                phase: vec![phase(20.0, 0.0), phase(15.0, 0.21)],
                ..SimConfig::default()
            },
            ..paper
        },
        "corridor" => Scenario {
            name: name.into(),
            description: "a 30 m x 3 m hospital corridor with door frames, pilasters, radiators, wall cabinets and fire extinguishers along its walls, 14 people in groups of up to 4; robot still 20 s, then 0.4 m/s for 30 s".into(),
            sim: SimConfig {
                hall: HallConfig { length_m: 30.0, width_m: 3.0, opening_m: 2.5, clutter_per_100m2: 0.0, wall_features_per_10m: 3.0, ..HallConfig::default() },
                crowd: CrowdConfig { people: 14, max_group_size: 4, ..CrowdConfig::default() },
                phase: vec![phase(20.0, 0.0), phase(30.0, 0.4)],
                ..SimConfig::default()
            },
            ..paper
        },
        "dense-crowd" => Scenario {
            name: name.into(),
            description: "paper-hall with 30 walking people and 4 standing: legs occlude legs".into(),
            sim: SimConfig {
                crowd: CrowdConfig { people: 30, standing: 4, ..CrowdConfig::default() },
                phase: vec![phase(30.0, 0.0), phase(20.0, 0.21)],
                ..SimConfig::default()
            },
            dataset: DatasetConfig { sample_every: 8, ..DatasetConfig::default() },
            ..paper
        },
        "quick" => Scenario {
            name: name.into(),
            description: "a small hall and a few seconds: for tests and `qftr paper --quick`".into(),
            sim: SimConfig {
                hall: HallConfig { length_m: 10.0, width_m: 6.0, opening_m: 2.0, clutter_per_100m2: 3.0, ..HallConfig::default() },
                crowd: CrowdConfig { people: 5, max_group_size: 2, ..CrowdConfig::default() },
                phase: vec![phase(5.0, 0.0), phase(3.0, 0.21)],
                ..SimConfig::default()
            },
            dataset: DatasetConfig { sample_every: 2, ..DatasetConfig::default() },
            ..paper
        },
        _ => {
            let (_, text) = TOML_BUILTINS.iter().find(|(n, _)| *n == name)?;
            return from_toml_with(text, &format!("builtin {name}"), &mut extend_builtin).ok();
        }
    };
    Some(s)
}

/// Every built-in scenario, in [`BUILTIN_NAMES`] order.
pub fn builtins() -> Vec<Scenario> {
    BUILTIN_NAMES.iter().filter_map(|n| builtin(n)).collect()
}

/// The built-in `extends` names (for a text that may extend built-ins only).
pub(crate) fn extend_builtin(name: &str, at: &Location) -> Result<Scenario, ScenarioError> {
    builtin(name).ok_or_else(|| ScenarioError::Extends {
        at: at.clone(),
        reason: format!(
            "`{name}` is not a built-in scenario ({})",
            BUILTIN_NAMES.join(", ")
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::builtin;
    use qftr_sim::{BeamLabel, Simulation};

    /// `still-doorway` shows what it is for: in the laser's front (-15..15 degrees) beams hit
    /// the partition 1.26 m away, beams through the gap get no echo and read as the driver's
    /// error value (0), and legs walk past in the gap with such a beam beside them.
    #[test]
    fn still_doorway_shows_legs_in_a_gap_beside_error_values() {
        let s = builtin("still-doorway").expect("built-in");
        let mut sim = Simulation::new(&s.sim, 1).expect("simulates");
        let (mut partition, mut errors, mut legs_beyond, mut legs_beside_errors) = (0, 0, 0, 0);
        // 60 s at 7.5 Hz (seed 1: 3,026 partition beams, 32,003 error values, 2,798 leg beams
        // through the gap, 2,190 of them within 3 beams of an error value).
        for _ in 0..450 {
            let Some(f) = sim.next_frame() else { break };
            let (scan, labels) = (&f.scans[0], &f.labels[0]);
            assert_eq!(scan.ranges.len(), labels.len());
            let front = |i: usize| {
                (scan.angle_min + i as f64 * scan.angle_increment).abs() <= 15f64.to_radians()
            };
            for (i, (&r, l)) in scan.ranges.iter().zip(labels).enumerate() {
                if !front(i) {
                    continue;
                }
                match l {
                    BeamLabel::Wall if (1.2..1.45).contains(&r) => partition += 1,
                    BeamLabel::Nothing if r < scan.range_min => errors += 1,
                    BeamLabel::Leg { .. } if r > 1.45 => {
                        legs_beyond += 1;
                        let near = i.saturating_sub(3)..(i + 4).min(scan.ranges.len());
                        if near.into_iter().any(|j| scan.ranges[j] < scan.range_min) {
                            legs_beside_errors += 1;
                        }
                    }
                    _ => {}
                }
            }
        }
        assert!(partition > 2_000, "partition beams {partition}");
        assert!(errors > 20_000, "error values {errors}");
        assert!(
            legs_beyond > 1_000,
            "leg beams through the gap {legs_beyond}"
        );
        assert!(
            legs_beside_errors > 1_000,
            "legs beside error values {legs_beside_errors}"
        );
    }
}
