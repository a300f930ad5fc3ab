//! Leg-level scoring of detections on a still-scanner log (the `leigh-still-7` protocol of
//! leg_tracker's training recordings): legs are not merged into people; only a wedge of
//! bearings and ranges is scored; detections and annotated legs are matched one-to-one
//! (Hungarian) within [`LEG_MATCH_M`]; annotations listed as "don't care" are taken out of the
//! truth, and a detection left unmatched within [`LEG_MATCH_M`] of one is not a false positive.

use crate::person::{Window, match_pairs};
use crate::report::DetectionFigures;
use qftr_core::features::dist;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A detection matches an annotated leg within this distance (metres).
pub const LEG_MATCH_M: f64 = 0.3;

/// The scored region: a bearing window and a range limit, in the laser's frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wedge {
    /// Bearings scored.
    pub window: Window,
    /// Points at or beyond this range (metres) are not scored.
    pub max_range_m: f64,
}

impl Wedge {
    /// The bearing window `window` with no range limit.
    pub fn unlimited(window: Window) -> Self {
        Self {
            window,
            max_range_m: f64::INFINITY,
        }
    }

    /// Whether `p` (laser frame) lies inside.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        self.window.contains(p) && p[0].hypot(p[1]) < self.max_range_m
    }
}

/// Leg-level figures over a log; serialised flat (`scans`, `legs`, `dont_care`, `ignored`,
/// `tp`, `fp`, `fn`, `precision`, `recall`, `f1`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(into = "LegLevelFlat", from = "LegLevelFlat")]
pub struct LegLevel {
    /// Scans scored.
    pub scans: usize,
    /// Annotated legs inside the wedge, "don't care" ones excluded.
    pub legs: usize,
    /// "Don't care" legs inside the wedge, taken out of the truth.
    pub dont_care: usize,
    /// Detections left unmatched within [`LEG_MATCH_M`] of a "don't care" leg, not counted.
    pub ignored: usize,
    /// Precision, recall and F1 over every scan.
    pub figures: DetectionFigures,
}

/// [`LegLevel`] as `qftr eval --legs --json` prints it (`leg_level`).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct LegLevelFlat {
    scans: usize,
    legs: usize,
    dont_care: usize,
    ignored: usize,
    tp: usize,
    fp: usize,
    #[serde(rename = "fn")]
    fn_: usize,
    precision: f64,
    recall: f64,
    f1: f64,
}

impl From<LegLevel> for LegLevelFlat {
    fn from(l: LegLevel) -> Self {
        let f = l.figures;
        Self {
            scans: l.scans,
            legs: l.legs,
            dont_care: l.dont_care,
            ignored: l.ignored,
            tp: f.tp,
            fp: f.fp,
            fn_: f.fn_,
            precision: f.precision,
            recall: f.recall,
            f1: f.f1,
        }
    }
}

impl From<LegLevelFlat> for LegLevel {
    fn from(l: LegLevelFlat) -> Self {
        Self {
            scans: l.scans,
            legs: l.legs,
            dont_care: l.dont_care,
            ignored: l.ignored,
            figures: DetectionFigures::from_counts(l.tp, l.fp, l.fn_, 0),
        }
    }
}

/// The annotations of `truth` that are not "don't care": per scan, the rows of `truth` equal
/// to none of `dont_care`'s rows of that scan (both read from files with the same columns).
pub fn without_dont_care(
    truth: &BTreeMap<usize, Vec<[f64; 2]>>,
    dont_care: &BTreeMap<usize, Vec<[f64; 2]>>,
) -> BTreeMap<usize, Vec<[f64; 2]>> {
    truth
        .iter()
        .map(|(k, rows)| {
            let dc = dont_care.get(k).map_or(&[][..], Vec::as_slice);
            (
                *k,
                rows.iter().copied().filter(|p| !dc.contains(p)).collect(),
            )
        })
        .collect()
}

/// Scores per-scan leg detections (laser frame) against leg annotations inside `wedge`.
/// `detections[k]` are the detections of scan `k`; `dont_care` holds, per scan, the
/// annotations that are neither to be found nor to be held against a detection (they are
/// removed from `truth` where a row of `truth` equals one of them).
pub fn score_legs(
    detections: &[Vec<[f64; 2]>],
    truth: &BTreeMap<usize, Vec<[f64; 2]>>,
    dont_care: &BTreeMap<usize, Vec<[f64; 2]>>,
    wedge: Wedge,
) -> LegLevel {
    let (mut tp, mut fp, mut fn_) = (0, 0, 0);
    let (mut legs, mut dc_count, mut ignored) = (0, 0, 0);
    let none = Vec::new();
    for (k, dets) in detections.iter().enumerate() {
        let dc: Vec<[f64; 2]> = dont_care
            .get(&k)
            .unwrap_or(&none)
            .iter()
            .copied()
            .filter(|p| wedge.contains(*p))
            .collect();
        let gt: Vec<[f64; 2]> = truth
            .get(&k)
            .unwrap_or(&none)
            .iter()
            .copied()
            .filter(|p| wedge.contains(*p) && !dc.contains(p))
            .collect();
        let dets: Vec<[f64; 2]> = dets
            .iter()
            .copied()
            .filter(|p| wedge.contains(*p))
            .collect();
        let pairs = match_pairs(&dets, &gt, LEG_MATCH_M);
        let mut matched = vec![false; dets.len()];
        for &(d, _) in &pairs {
            matched[d] = true;
        }
        let spared = dets
            .iter()
            .zip(&matched)
            .filter(|(p, m)| !**m && dc.iter().any(|q| dist(**p, *q) <= LEG_MATCH_M))
            .count();
        tp += pairs.len();
        fp += dets.len() - pairs.len() - spared;
        fn_ += gt.len() - pairs.len();
        legs += gt.len();
        dc_count += dc.len();
        ignored += spared;
    }
    LegLevel {
        scans: detections.len(),
        legs,
        dont_care: dc_count,
        ignored,
        figures: DetectionFigures::from_counts(tp, fp, fn_, 0),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// leigh-still-7's wedge: -15..15 degrees, below 5 m.
    pub(crate) fn wedge() -> Wedge {
        Wedge {
            window: Window {
                min: (-15.0f64).to_radians(),
                max: 15.0f64.to_radians(),
            },
            max_range_m: 5.0,
        }
    }

    #[test]
    fn legs_are_matched_one_to_one_without_merging() {
        // Scan 0: two legs 0.2 m apart, both detected (no merging into one person: 2 tp);
        // a detection 0.35 m from the nearest leg is a false positive (beyond 0.3 m).
        let truth = BTreeMap::from([(0, vec![[2.0, 0.1], [2.0, -0.1]])]);
        let dets = vec![vec![[2.05, 0.1], [1.95, -0.12], [3.0, 0.0]]];
        let s = score_legs(&dets, &truth, &BTreeMap::new(), wedge());
        assert_eq!((s.figures.tp, s.figures.fp, s.figures.fn_), (2, 1, 0));
        assert_eq!(s.legs, 2);
    }

    #[test]
    fn outside_the_wedge_nothing_counts() {
        // A leg at 20 degrees and a detection at 6 m are outside; a missed leg inside is a
        // false negative.
        let b = 20.0f64.to_radians();
        let truth = BTreeMap::from([(0, vec![[3.0 * b.cos(), 3.0 * b.sin()], [1.0, 0.0]])]);
        let dets = vec![vec![[3.0 * b.cos(), 3.0 * b.sin()], [6.0, 0.0]]];
        let s = score_legs(&dets, &truth, &BTreeMap::new(), wedge());
        assert_eq!((s.figures.tp, s.figures.fp, s.figures.fn_), (0, 0, 1));
    }

    #[test]
    fn dont_care_legs_are_neither_missed_nor_false_positives() {
        // The operator at 0.6 m is "don't care": its rows leave the truth, the detection on it
        // is spared; the walker's leg at 2 m is found.
        let op = [0.6, 0.1];
        let truth = BTreeMap::from([(0, vec![op, [2.0, 0.0]]), (1, vec![op])]);
        let dc = BTreeMap::from([(0, vec![op]), (1, vec![op])]);
        let dets = vec![vec![[0.62, 0.1], [2.0, 0.05]], vec![]];
        let s = score_legs(&dets, &truth, &dc, wedge());
        assert_eq!((s.figures.tp, s.figures.fp, s.figures.fn_), (1, 0, 0));
        assert_eq!((s.legs, s.dont_care, s.ignored), (1, 2, 1));
    }

    #[test]
    fn the_range_limit_is_exclusive_and_the_json_is_flat() {
        // A leg at exactly 5 m is dropped, one at 4.99 m is kept.
        let w = wedge();
        assert!(!w.contains([5.0, 0.0]) && w.contains([4.99, 0.0]));
        assert!(Wedge::unlimited(w.window).contains([50.0, 0.0]));
        let truth = BTreeMap::from([(0, vec![[1.0, 0.0], [2.0, 0.0]])]);
        let dets = vec![vec![[1.0, 0.0]]];
        let s = score_legs(&dets, &truth, &BTreeMap::new(), w);
        let v = serde_json::to_value(s).unwrap();
        // The full key list is the contract, checked through the command in tests/legs.rs.
        assert_eq!(v.as_object().map(|o| o.len()), Some(10));
        assert_eq!((v["tp"].as_u64(), v["fn"].as_u64()), (Some(1), Some(1)));
        assert_eq!(serde_json::from_value::<LegLevel>(v).unwrap(), s);
    }

    #[test]
    fn dont_care_rows_leave_the_truth() {
        let truth = BTreeMap::from([(0, vec![[0.6, 0.1], [2.0, 0.0]]), (3, vec![[1.0, 1.0]])]);
        let dc = BTreeMap::from([(0, vec![[0.6, 0.1]])]);
        let t = without_dont_care(&truth, &dc);
        assert_eq!(t[&0], vec![[2.0, 0.0]]);
        assert_eq!(t[&3], vec![[1.0, 1.0]]);
    }
}
