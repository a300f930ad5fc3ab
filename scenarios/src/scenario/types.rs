//! The scenario itself: the world ([`SimConfig`]), the perception front end and how the data
//! set is sampled, with what follows from them directly (a rig laser's effective settings, the
//! frames a run has, the scenario as a TOML table).

use qftr_core::perception::PerceptionParams;
use qftr_core::target::Target;
use qftr_sim::config::{LaserConfig, RigLaserConfig, SimConfig};
use serde::{Deserialize, Serialize};

/// A complete, validated scenario: the world, the detector's front end and how the data set is
/// sampled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Name (a built-in's, or the file's `name`).
    pub name: String,
    /// One line on what it is for.
    pub description: String,
    /// Default seed (`--seed` overrides it).
    pub seed: u64,
    /// The simulated world.
    pub sim: SimConfig,
    /// The perception front end (grid, `P_new`, segmentation).
    pub perception: PerceptionParams,
    /// How patterns are sampled and labelled.
    pub dataset: DatasetConfig,
}

/// How the data set is drawn from a run (paper-notes.md, "Data sets").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DatasetConfig {
    /// Scans (frames) between sampled scans: every frame updates the grid, only frames
    /// `0, k, 2k, ...` give patterns. Chosen for `paper-hall` so that the moving examples land
    /// near the paper's 623 + 609.
    pub sample_every: usize,
    /// A pattern is a moving object when most of its beams hit legs of people whose body speed
    /// is above this, m/s (paper-notes.md: 0.1).
    pub moving_speed_mps: f64,
    /// What a positive pattern is: `moving` (the paper's moving objects, the default, left out
    /// of files) or `people` (anyone's legs, walking or standing; see [`Target`]).
    #[serde(skip_serializing_if = "Target::is_moving")]
    pub target: Target,
}

impl Default for DatasetConfig {
    fn default() -> Self {
        Self {
            sample_every: PAPER_HALL_SAMPLE_EVERY,
            moving_speed_mps: 0.1,
            target: Target::Moving,
        }
    }
}

/// `sample_every` of `paper-hall`, calibrated so that its moving examples land near 1232 (seeds
/// 1-3 with people who no longer stall: 1159, 1151, 1181; every 5th scan gave 1414, 1396, 1424).
pub const PAPER_HALL_SAMPLE_EVERY: usize = 6;

/// The laser settings of rig entry `r`, its overrides applied.
pub fn effective_laser(sim: &SimConfig, r: &RigLaserConfig) -> LaserConfig {
    LaserConfig {
        resolution_deg: r.resolution_deg.unwrap_or(sim.laser.resolution_deg),
        rate_hz: r.rate_hz.unwrap_or(sim.laser.rate_hz),
        max_range_m: r.max_range_m.unwrap_or(sim.laser.max_range_m),
        min_range_m: r.min_range_m.unwrap_or(sim.laser.min_range_m),
        range_noise_sd_m: r.range_noise_sd_m.unwrap_or(sim.laser.range_noise_sd_m),
    }
}

/// Frames a run of `s` is expected to have (for progress bars): the fastest laser's samples.
pub fn expected_frames(s: &Scenario) -> usize {
    let rate = s
        .sim
        .rig
        .iter()
        .map(|r| effective_laser(&s.sim, r).rate_hz)
        .fold(0.0, f64::max);
    (s.sim.duration_s() * rate).round() as usize
}

/// The scenario as a flat TOML table (the file layout: `[hall]` at the top level).
pub(crate) fn to_table(s: &Scenario) -> Result<toml::Table, String> {
    let mut t = toml::Table::new();
    t.insert("name".into(), toml::Value::String(s.name.clone()));
    t.insert(
        "description".into(),
        toml::Value::String(s.description.clone()),
    );
    let seed = i64::try_from(s.seed)
        .map_err(|_| format!("seed {} does not fit a TOML integer", s.seed))?;
    t.insert("seed".into(), toml::Value::Integer(seed));
    let sim = toml::Table::try_from(&s.sim).map_err(|e| e.to_string())?;
    t.extend(sim);
    t.insert(
        "perception".into(),
        toml::Value::Table(toml::Table::try_from(&s.perception).map_err(|e| e.to_string())?),
    );
    t.insert(
        "dataset".into(),
        toml::Value::Table(toml::Table::try_from(&s.dataset).map_err(|e| e.to_string())?),
    );
    Ok(t)
}

impl Scenario {
    /// The scenario as a TOML scenario file that [`from_toml_str`](crate::from_toml_str) reads
    /// back to the same scenario.
    pub fn to_toml(&self) -> String {
        match to_table(self) {
            Ok(t) => toml::to_string_pretty(&t).unwrap_or_default(),
            Err(e) => format!("# cannot write this scenario as TOML: {e}\n"),
        }
    }
}
