//! What the simulator hands out at each laser sample: scans, poses and ground truth.

use qftr_core::scan::{LaserScan, Pose2};
use serde::{Deserialize, Serialize};

/// What one beam hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BeamLabel {
    /// Nothing within range (the reading is max range), or, with artefacts, an invalid
    /// reading (0) or a beam that got no return.
    Nothing,
    /// A wall of the hall.
    Wall,
    /// The static object of this id (see [`crate::Scene::objects`]).
    Static(u32),
    /// A leg of a person (walking or standing), or what the person pushes or pulls.
    Leg {
        /// The person's id.
        person: u32,
        /// Which leg: 0 left, 1 right (0 also for the blob of a long coat or skirt that
        /// wraps both); 2 the trolley or case the person pushes or pulls (a moving object
        /// with its person, paper Sec. I).
        leg: u8,
    },
}

/// One laser sample instant: the scans taken then, the robot's poses and the ground truth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Frame counter from 0.
    pub index: usize,
    /// Simulated time, seconds.
    pub time: f64,
    /// The lasers sampled at this instant; `scan.laser` is the rig index, timestamps `time`.
    pub scans: Vec<LaserScan>,
    /// Per scan, per beam: what the beam hit.
    pub labels: Vec<Vec<BeamLabel>>,
    /// The robot's odometry pose (starts at the true start pose and drifts from it).
    pub odom: Pose2,
    /// The robot's true pose, world frame.
    pub true_pose: Pose2,
    /// Every person in the world (in the hall or passing an opening).
    pub people: Vec<PersonTruth>,
}

/// Ground truth of one person at a frame, world frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PersonTruth {
    /// Person id (unique over the run).
    pub id: u32,
    /// Group id (unique over the run; a standing person is a group of one).
    pub group: u32,
    /// Body (torso) centre, metres.
    pub position: [f64; 2],
    /// Body velocity, m/s.
    pub velocity: [f64; 2],
    /// Whether this person stands still (a static object by the paper's definition).
    pub standing: bool,
    /// Leg cross-sections, one per leg and laser layer.
    pub legs: Vec<LegTruth>,
    /// Why a walker stands still on purpose (talking in a ring, pausing), if it does now.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<Stop>,
    /// The trolley or case the person pushes or pulls.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carried: Option<Carried>,
}

/// A trolley or case with its person.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Carried {
    /// What it is.
    pub kind: CarriedKind,
    /// Its footprint, world frame (laser planes cut it over its height band).
    pub shape: crate::geom::Shape2,
}

/// One leg's cross-section in one laser's scan plane.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegTruth {
    /// Which leg: 0 left, 1 right.
    pub leg: u8,
    /// Rig index of the laser whose height this cross-section is at.
    pub laser: u16,
    /// Centre, metres.
    pub position: [f64; 2],
    /// Radius, metres.
    pub radius: f64,
}

/// Why a walker stands still on purpose (`PersonTruth::stop`): such a stillness is behaviour,
/// not a stall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stop {
    /// Standing in a ring with the group, talking.
    Talking,
    /// Stopped alone: standing, shifting weight, turning.
    Pausing,
}

/// What a person pushes or pulls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CarriedKind {
    /// A luggage or shopping trolley pushed ahead: 0.45 m x 0.7 m, from 0.1 to 1.0 m.
    Trolley,
    /// A wheeled case pulled behind and to the right: 0.4 m x 0.25 m, from 0.05 to 0.65 m.
    Case,
}
