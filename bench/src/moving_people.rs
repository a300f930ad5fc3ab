//! Scoring a real log on the people who walk: the paper's detector finds *moving* objects (a
//! person standing is static by its definition), while a benchmark's annotations cover every
//! person, standing or walking. Each annotation is classed by how fast its person moves, and
//! the people standing become "don't care": a detection on one is neither right nor wrong.
//!
//! An annotation's speed is the distance its person's centre travelled in the odometry frame
//! between the same person's annotations nearest [`SPEED_HALF_S`] before and after it (at
//! most [`SPEED_HALF_S`] + 0.5 s away, else the track's first or last), over the time
//! between; above [`MOVING_MPS`] the person is moving. A track too short to tell (under
//! 0.5 s) counts as moving. Matching is that of [`crate::person`]: detections merged within
//! 0.5 m, one-to-one within 0.5 m by an optimal assignment against all annotations inside the
//! window; matches with moving people are true positives, matches with standing people are
//! ignored, unmatched detections are false positives and unmatched moving people false
//! negatives.

use std::collections::BTreeMap;

use qftr_core::scan::Pose2;

use crate::clear_mot::Labelled;
use crate::person::{MATCH_M, MERGE_M, Window, match_pairs, merge_people};
use crate::report::DetectionFigures;
pub use crate::report::MovingLevel;

/// An annotated person faster than this is moving, m/s. The paper labels a person moving
/// above 0.1 m/s of body speed; an annotated centre jitters by some centimetres from scan to
/// scan (a person shifting their weight, the annotator's click), so over the 2 s baseline the
/// threshold sits at 0.3 m/s, below any walk (0.5 m/s and up) and above a person standing.
pub const MOVING_MPS: f64 = 0.3;
/// Half the baseline of an annotation's speed, seconds.
pub const SPEED_HALF_S: f64 = 1.0;

/// One annotation with its motion class.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Classed {
    /// Position, laser frame.
    pub xy: [f64; 2],
    /// Speed over the baseline, m/s (`None`: the track is too short to tell).
    pub speed: Option<f64>,
}

impl Classed {
    /// Whether the person counts as moving.
    pub fn moving(&self) -> bool {
        self.speed.is_none_or(|v| v > MOVING_MPS)
    }
}

/// Classes every annotation of `truth` (per scan, laser frame, with ids) by its speed;
/// `times[k]` and `laser_poses[k]` are scan `k`'s time and laser pose in the odometry frame
/// (a log's own poses: with no odometry they are all equal, and the laser is taken as still,
/// right for a still scanner). Annotations of scans past `times` keep no speed.
pub fn classify(
    truth: &BTreeMap<usize, Vec<Labelled>>,
    times: &[f64],
    laser_poses: &[Pose2],
) -> BTreeMap<usize, Vec<Classed>> {
    // Each person's track: (time, odometry-frame position), in time order.
    let mut tracks: BTreeMap<u64, Vec<(f64, [f64; 2])>> = BTreeMap::new();
    for (&k, people) in truth {
        let (Some(&t), Some(pose)) = (times.get(k), laser_poses.get(k)) else {
            continue;
        };
        for p in people {
            tracks
                .entry(p.id)
                .or_default()
                .push((t, pose.transform_point(p.xy)));
        }
    }
    for v in tracks.values_mut() {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    truth
        .iter()
        .map(|(&k, people)| {
            let classed = people
                .iter()
                .map(|p| Classed {
                    xy: p.xy,
                    speed: times
                        .get(k)
                        .zip(tracks.get(&p.id))
                        .and_then(|(&t, track)| speed_at(track, t)),
                })
                .collect();
            (k, classed)
        })
        .collect()
}

/// The speed of `track` around time `t` (see the module's documentation).
fn speed_at(track: &[(f64, [f64; 2])], t: f64) -> Option<f64> {
    let (first, last) = (track.first()?, track.last()?);
    let before = track
        .iter()
        .rev()
        .find(|(u, _)| *u <= t - SPEED_HALF_S && *u >= t - SPEED_HALF_S - 0.5)
        .unwrap_or(first);
    let after = track
        .iter()
        .find(|(u, _)| *u >= t + SPEED_HALF_S && *u <= t + SPEED_HALF_S + 0.5)
        .unwrap_or(last);
    let dt = after.0 - before.0;
    (dt >= 0.5).then(|| {
        let (a, b) = (before.1, after.1);
        (a[0] - b[0]).hypot(a[1] - b[1]) / dt
    })
}

/// Scores per-scan detections (laser frame, leg blobs) against classed annotations.
pub fn score_moving(
    detections: &[Vec<[f64; 2]>],
    truth: &BTreeMap<usize, Vec<Classed>>,
    window: Window,
) -> MovingLevel {
    let (mut tp, mut fp, mut fn_, mut ignored, mut moving, mut standing) = (0, 0, 0, 0, 0, 0);
    for (k, dets) in detections.iter().enumerate() {
        let people: Vec<[f64; 2]> = merge_people(dets, MERGE_M)
            .into_iter()
            .filter(|p| window.contains(*p))
            .collect();
        let gt: Vec<Classed> = truth
            .get(&k)
            .map(|v| {
                v.iter()
                    .copied()
                    .filter(|p| window.contains(p.xy))
                    .collect()
            })
            .unwrap_or_default();
        let xy: Vec<[f64; 2]> = gt.iter().map(|p| p.xy).collect();
        let pairs = match_pairs(&people, &xy, MATCH_M);
        let walking = gt.iter().filter(|p| p.moving()).count();
        let hits = pairs.iter().filter(|&&(_, j)| gt[j].moving()).count();
        tp += hits;
        ignored += pairs.len() - hits;
        fp += people.len() - pairs.len();
        fn_ += walking - hits;
        moving += walking;
        standing += gt.len() - walking;
    }
    MovingLevel {
        all: DetectionFigures::from_counts(tp, fp, fn_, 0),
        ignored,
        moving,
        standing,
        moving_mps: MOVING_MPS,
        standing_recall: if standing == 0 {
            0.0
        } else {
            ignored as f64 / standing as f64
        },
        standing_precision: if ignored + fp == 0 {
            0.0
        } else {
            ignored as f64 / (ignored + fp) as f64
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l(id: u64, x: f64, y: f64) -> Labelled {
        Labelled { id, xy: [x, y] }
    }

    /// Person 1 walks 1.2 m/s along x, person 2 stands (sways 2 cm); the laser does not move.
    /// Scans every 0.5 s.
    #[test]
    fn annotations_are_classed_by_their_speed() {
        let times: Vec<f64> = (0..7).map(|k| 0.5 * f64::from(k)).collect();
        let poses = vec![Pose2::default(); 7];
        let truth: BTreeMap<usize, Vec<Labelled>> = (0..7)
            .map(|k| {
                let t = 0.5 * k as f64;
                (
                    k,
                    vec![l(1, 1.0 + 1.2 * t, 0.0), l(2, 3.0, 0.01 * (k % 2) as f64)],
                )
            })
            .collect();
        let c = classify(&truth, &times, &poses);
        // Scan 3 (t 1.5 s): 1 s before is scan 1, after is scan 5: 2 s apart.
        let p1 = c[&3][0].speed.expect("speed");
        assert!((p1 - 1.2).abs() < 1e-9, "{p1}");
        let p2 = c[&3][1].speed.expect("speed");
        assert!(p2 < 0.01, "{p2}");
        assert!(c[&3][0].moving() && !c[&3][1].moving());
        // Scan 0: nothing 1 s before, the track's first annotation is itself; after: scan 2.
        assert!((c[&0][0].speed.expect("speed") - 1.2).abs() < 1e-9);
    }

    /// A robot driving at 1 m/s past a person standing: in the laser frame the person moves
    /// back at 1 m/s, in the odometry frame not at all.
    #[test]
    fn speeds_are_taken_in_the_odometry_frame() {
        let times: Vec<f64> = (0..5).map(f64::from).collect();
        let poses: Vec<Pose2> = (0..5)
            .map(|k| Pose2 {
                x: f64::from(k),
                y: 0.0,
                theta: 0.0,
            })
            .collect();
        let truth: BTreeMap<usize, Vec<Labelled>> = (0..5)
            .map(|k| (k, vec![l(7, 5.0 - k as f64, 1.0)]))
            .collect();
        let c = classify(&truth, &times, &poses);
        assert!(c[&2][0].speed.expect("speed") < 1e-9);
        // One annotation alone cannot tell: it counts as moving.
        let one: BTreeMap<usize, Vec<Labelled>> = [(0, vec![l(3, 1.0, 0.0)])].into();
        let c = classify(&one, &times, &poses);
        assert_eq!(c[&0][0].speed, None);
        assert!(c[&0][0].moving());
    }

    #[test]
    fn detections_on_people_standing_are_ignored() {
        let w = Window {
            min: -1.5,
            max: 1.5,
        };
        let walk = |x: f64, y: f64| Classed {
            xy: [x, y],
            speed: Some(1.0),
        };
        let stand = |x: f64, y: f64| Classed {
            xy: [x, y],
            speed: Some(0.05),
        };
        // Scan 0: a walker found (two legs), a stander found, a false blob; scan 1: a walker
        // missed, a stander not found.
        let truth: BTreeMap<usize, Vec<Classed>> = [
            (0, vec![walk(2.0, 0.0), stand(4.0, 1.0)]),
            (1, vec![walk(3.0, 0.0), stand(5.0, 0.0)]),
        ]
        .into();
        let dets = vec![
            vec![[1.9, 0.1], [2.1, -0.1], [4.0, 1.1], [6.0, -2.0]],
            vec![],
        ];
        let m = score_moving(&dets, &truth, w);
        assert_eq!((m.all.tp, m.all.fp, m.all.fn_), (1, 1, 1));
        assert_eq!((m.ignored, m.moving, m.standing), (1, 2, 2));
        assert!((m.all.precision - 0.5).abs() < 1e-12 && (m.all.recall - 0.5).abs() < 1e-12);
        // One of the two standers found; of the two detections not on walkers, one is a
        // stander.
        assert!((m.standing_recall - 0.5).abs() < 1e-12);
        assert!((m.standing_precision - 0.5).abs() < 1e-12);
        assert_eq!(score_moving(&[], &BTreeMap::new(), w).standing_recall, 0.0);
    }
}
