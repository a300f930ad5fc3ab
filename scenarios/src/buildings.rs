//! The built-in buildings (`office-floor`, `hospital-ward`, `atrium`, `station-concourse`:
//! generated floor plans, a new layout per seed, see `qftr_sim::plan`), and reading the ROS
//! map a scenario's `[map] file` names.

use std::path::Path;
use std::sync::Arc;

use crate::error::{Location, ScenarioError};
use crate::scenario::{Scenario, from_toml_str};

const OFFICE_FLOOR: &str = include_str!("builtin/office-floor.toml");
const HOSPITAL_WARD: &str = include_str!("builtin/hospital-ward.toml");
const ATRIUM: &str = include_str!("builtin/atrium.toml");
const STATION_CONCOURSE: &str = include_str!("builtin/station-concourse.toml");
const MIX: &str = include_str!("builtin/mix.toml");

/// A built-in building scenario by name.
pub(crate) fn builtin(name: &str) -> Option<Scenario> {
    let text = match name {
        "office-floor" => OFFICE_FLOOR,
        "hospital-ward" => HOSPITAL_WARD,
        "atrium" => ATRIUM,
        "station-concourse" => STATION_CONCOURSE,
        "mix" => MIX,
        _ => return None,
    };
    from_toml_str(text, &format!("builtin {name}")).ok()
}

/// Reads the map `s.sim.map.file` names (relative to the scenario `file`) into
/// `s.sim.occupancy`, the path made absolute so that the scenario reads the same map
/// wherever its TOML is written; `at` locates the key for errors.
pub(crate) fn read_map_of(
    s: &mut Scenario,
    file: &str,
    at: &Location,
) -> Result<(), ScenarioError> {
    if s.sim.map.file.is_empty() || s.sim.occupancy.is_some() {
        return Ok(());
    }
    let base = Path::new(file).parent().unwrap_or(Path::new(""));
    let path = base.join(&s.sim.map.file);
    let grid = crate::ros_map::read_map(&path).map_err(|e| ScenarioError::OutOfRange {
        at: at.clone(),
        key: "map.file".into(),
        reason: e.to_string(),
    })?;
    s.sim.map.file = path.canonicalize().unwrap_or(path).display().to_string();
    s.sim.occupancy = Some(Arc::new(grid));
    Ok(())
}
