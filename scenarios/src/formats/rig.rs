//! One laser of the simulated rig as the dataset files describe it: its name, CARMEN message
//! type, mounting and beam layout (recorded in `manifest.json`, used by every writer).

use qftr_core::scan::LaserMount;
use serde::{Deserialize, Serialize};

/// One laser of the rig, as the manifest records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigEntry {
    /// Rig index.
    pub index: usize,
    /// The laser's name.
    pub name: String,
    /// Its CARMEN message type (`ROBOTLASER<index + 1>`).
    pub message: String,
    /// Its mounting on the robot.
    pub mount: LaserMount,
    /// Beams per scan.
    #[serde(default)]
    pub beams: usize,
    /// Bearing of beam 0 in the laser's frame, radians; beam `i` is at
    /// `angle_min + i * angle_increment` (counter-clockwise, 0 straight ahead).
    #[serde(default)]
    pub angle_min: f64,
    /// Bearing step between beams, radians.
    #[serde(default)]
    pub angle_increment: f64,
    /// Maximum range, metres (a reading at it is no return).
    #[serde(default)]
    pub range_max: f64,
}

/// The rig of a simulation, as the manifest records it.
pub fn rig_of(sim: &qftr_sim::Simulation) -> Vec<RigEntry> {
    sim.lasers()
        .iter()
        .enumerate()
        .map(|(index, l)| RigEntry {
            index,
            name: l.name.clone(),
            message: format!("ROBOTLASER{}", index + 1),
            mount: l.mount,
            beams: l.beams,
            angle_min: l.angle_min(),
            angle_increment: l.increment,
            range_max: l.max_range,
        })
        .collect()
}
