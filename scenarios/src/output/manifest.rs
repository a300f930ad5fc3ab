//! `manifest.json`: what a `qftr simulate` folder holds (the resolved scenario and seed, the rig,
//! the files written), written last, and read back by [`read_manifest`].

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{ScenarioError, bad_dataset};
use crate::formats::drow::DrowSequence;
use crate::formats::rig::RigEntry;
use crate::scenario::Scenario;

/// `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The scenario, resolved (every key).
    pub scenario: Scenario,
    /// The seed of the run.
    pub seed: u64,
    /// The program's version.
    pub version: String,
    /// Simulated time, seconds.
    pub simulated_s: f64,
    /// Wall-clock time of the run, seconds (with `setup_s`, the only fields that differ between
    /// two runs).
    pub wall_s: f64,
    /// Of `wall_s`, the seconds spent building the world before its first step (a map's
    /// fields, the walkable region, the people); 0 in manifests written before it was kept.
    #[serde(default)]
    pub setup_s: f64,
    /// Laser scans written (laser lines of `scans.clf`, lines of `truth.jsonl`).
    pub scans: usize,
    /// Frames (instants at which one or more lasers sampled).
    pub frames: usize,
    /// The rig.
    pub rig: Vec<RigEntry>,
    /// The files written, relative to the folder.
    pub files: Vec<String>,
    /// How the DROW sequences are named ([`crate::formats::drow::NAMING`]), when there are any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drow_naming: Option<String>,
    /// The DROW sequences written (`--format drow` / `drow-450`): each one's files, beam
    /// layout, field of view and no-return value.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub drow: Vec<DrowSequence>,
}

/// The `kind` of a split dataset's manifest (`qftr dataset`,
/// [`crate::output::split_dataset::SplitManifest`]).
pub const SPLIT_KIND: &str = "qftr-dataset";

/// The manifest's name in a dataset folder.
pub const MANIFEST: &str = "manifest.json";

/// Writes `manifest` as `dir/manifest.json` (pretty JSON, a final newline).
pub(crate) fn write_manifest<T: Serialize>(dir: &Path, manifest: &T) -> Result<(), ScenarioError> {
    let path = dir.join(MANIFEST);
    let json = serde_json::to_string_pretty(manifest).map_err(|e| ScenarioError::Write {
        path: path.clone(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(&path, json + "\n").map_err(crate::error::werr(&path))
}

/// Reads a `qftr simulate` folder's `manifest.json`.
pub fn read_manifest(dir: &Path) -> Result<Manifest, ScenarioError> {
    let path = dir.join(MANIFEST);
    let text =
        std::fs::read_to_string(&path).map_err(|e| bad_dataset(&path, None, e.to_string()))?;
    if let Ok(v) = serde_json::from_str::<serde_json::Value>(&text)
        && v.get("kind").and_then(|k| k.as_str()) == Some(SPLIT_KIND)
    {
        return Err(bad_dataset(
            &path,
            None,
            "a split DROW dataset (`qftr dataset`), not a `qftr simulate` folder: give one of \
             its runs' scenario and seed (--scenario, --seed) instead",
        ));
    }
    serde_json::from_str(&text).map_err(|e| bad_dataset(&path, Some(e.line()), e.to_string()))
}
