//! `truth.jsonl`: the ground truth of a simulated dataset, one JSON object per laser scan, in
//! the order of the scans in `scans.clf`.
//!
//! ```json
//! {"scan":0,"frame":0,"laser":0,"time":0.0,
//!  "true_pose":{"x":2.0,"y":5.0,"theta":0.0},"odom":{"x":2.0,"y":5.0,"theta":0.0},
//!  "labels":[["W",120],["-",31],["P3L0",4],["S7",6]],
//!  "people":[{"id":3,"group":1,"position":[4.1,5.2],"velocity":[1.2,0.1],"standing":false,
//!             "legs":[{"leg":0,"laser":0,"position":[4.0,5.3],"radius":0.06}]}]}
//! ```
//!
//! `labels` is the per-beam label run-length encoded as `[code, count]` pairs: `-` nothing
//! within range, `W` a wall, `S<id>` static object `id`, `P<person>L<leg>` a leg of a person.
//! `people` lists everyone in the world at that instant (world frame), each with the leg
//! cross-sections in this scan's plane only.

use std::path::Path;

use qftr_core::scan::Pose2;
use qftr_sim::{BeamLabel, Frame, PersonTruth};
use serde::{Deserialize, Serialize};

use crate::error::{ScenarioError, bad_dataset};

/// A run of equal beam labels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "(String, usize)", try_from = "(String, usize)")]
pub struct LabelRun {
    /// The label.
    pub label: BeamLabel,
    /// Consecutive beams with it (> 0).
    pub count: usize,
}

/// The compact code of a label (`-`, `W`, `S<id>`, `P<person>L<leg>`).
pub fn label_code(l: BeamLabel) -> String {
    match l {
        BeamLabel::Nothing => "-".into(),
        BeamLabel::Wall => "W".into(),
        BeamLabel::Static(id) => format!("S{id}"),
        BeamLabel::Leg { person, leg } => format!("P{person}L{leg}"),
    }
}

/// Parses a label code.
pub fn parse_label_code(s: &str) -> Option<BeamLabel> {
    match s {
        "-" => Some(BeamLabel::Nothing),
        "W" => Some(BeamLabel::Wall),
        _ => {
            if let Some(id) = s.strip_prefix('S') {
                return id.parse().ok().map(BeamLabel::Static);
            }
            let rest = s.strip_prefix('P')?;
            let (person, leg) = rest.split_once('L')?;
            Some(BeamLabel::Leg {
                person: person.parse().ok()?,
                leg: leg.parse().ok()?,
            })
        }
    }
}

impl From<LabelRun> for (String, usize) {
    fn from(r: LabelRun) -> Self {
        (label_code(r.label), r.count)
    }
}

impl TryFrom<(String, usize)> for LabelRun {
    type Error = String;
    fn try_from((code, count): (String, usize)) -> Result<Self, String> {
        let label =
            parse_label_code(&code).ok_or_else(|| format!("unknown beam label `{code}`"))?;
        if count == 0 {
            return Err(format!("empty run of `{code}`"));
        }
        Ok(LabelRun { label, count })
    }
}

/// Run-length encodes per-beam labels.
pub fn encode_labels(labels: &[BeamLabel]) -> Vec<LabelRun> {
    let mut runs: Vec<LabelRun> = Vec::new();
    for &l in labels {
        match runs.last_mut() {
            Some(r) if r.label == l => r.count += 1,
            _ => runs.push(LabelRun { label: l, count: 1 }),
        }
    }
    runs
}

/// Expands runs into per-beam labels; `None` when they exceed `max_beams`.
pub fn decode_labels(runs: &[LabelRun], max_beams: usize) -> Option<Vec<BeamLabel>> {
    let total: usize = runs
        .iter()
        .try_fold(0usize, |a, r| a.checked_add(r.count))?;
    if total > max_beams {
        return None;
    }
    let mut out = Vec::with_capacity(total);
    for r in runs {
        out.extend(std::iter::repeat_n(r.label, r.count));
    }
    Some(out)
}

/// One line of `truth.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthLine {
    /// Index of the scan among the laser lines of `scans.clf`, from 0.
    pub scan: usize,
    /// Index of the frame (instant) the scan belongs to.
    pub frame: usize,
    /// Rig index of the laser.
    pub laser: usize,
    /// Time, seconds.
    pub time: f64,
    /// The robot's true pose, world frame.
    pub true_pose: Pose2,
    /// The robot's odometry pose.
    pub odom: Pose2,
    /// Per-beam labels, run-length encoded.
    pub labels: Vec<LabelRun>,
    /// Everyone in the world, with the leg cross-sections of this laser's plane.
    pub people: Vec<PersonTruth>,
}

/// The truth lines of a frame, `first_scan` being the index of its first scan in the log.
pub fn frame_lines(frame: &Frame, first_scan: usize) -> Vec<TruthLine> {
    frame
        .scans
        .iter()
        .enumerate()
        .map(|(k, scan)| TruthLine {
            scan: first_scan + k,
            frame: frame.index,
            laser: scan.laser,
            time: frame.time,
            true_pose: frame.true_pose,
            odom: frame.odom,
            labels: frame
                .labels
                .get(k)
                .map(|l| encode_labels(l))
                .unwrap_or_default(),
            people: frame
                .people
                .iter()
                .map(|p| PersonTruth {
                    id: p.id,
                    group: p.group,
                    position: p.position,
                    velocity: p.velocity,
                    standing: p.standing,
                    legs: p
                        .legs
                        .iter()
                        .filter(|l| usize::from(l.laser) == scan.laser)
                        .cloned()
                        .collect(),
                    stop: p.stop,
                    carried: p.carried,
                })
                .collect(),
        })
        .collect()
}

/// Reads a `qftr simulate` folder's `truth.jsonl`.
pub fn read_truth(path: &Path) -> Result<Vec<TruthLine>, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|e| bad_dataset(path, None, e.to_string()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| bad_dataset(path, Some(i + 1), e.to_string()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn label() -> impl Strategy<Value = BeamLabel> {
        prop_oneof![
            Just(BeamLabel::Nothing),
            Just(BeamLabel::Wall),
            (0u32..5).prop_map(BeamLabel::Static),
            (0u32..4, 0u8..2).prop_map(|(person, leg)| BeamLabel::Leg { person, leg }),
        ]
    }

    proptest! {
        #[test]
        fn rle_round_trips(labels in prop::collection::vec(label(), 0..200)) {
            let runs = encode_labels(&labels);
            prop_assert!(runs.windows(2).all(|w| w[0].label != w[1].label));
            let json = serde_json::to_string(&runs).unwrap();
            let back: Vec<LabelRun> = serde_json::from_str(&json).unwrap();
            prop_assert_eq!(decode_labels(&back, 1000).unwrap(), labels);
        }
    }

    #[test]
    fn codes_by_hand() {
        let l = [
            BeamLabel::Wall,
            BeamLabel::Wall,
            BeamLabel::Leg { person: 12, leg: 1 },
            BeamLabel::Static(3),
        ];
        let json = serde_json::to_string(&encode_labels(&l)).unwrap();
        assert_eq!(json, r#"[["W",2],["P12L1",1],["S3",1]]"#);
        assert!(serde_json::from_str::<Vec<LabelRun>>(r#"[["X",2]]"#).is_err());
        assert!(serde_json::from_str::<Vec<LabelRun>>(r#"[["W",0]]"#).is_err());
        assert!(decode_labels(&encode_labels(&l), 3).is_none());
    }
}
