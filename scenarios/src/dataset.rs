//! Dataset building: frames -> perception -> patterns labelled moving / static from ground
//! truth (paper-notes.md, "The pattern" and "Data sets").
//!
//! Every frame updates the perception grid; frames `k` with `k % sample_every == 0` and
//! `k >= t_before` (the first `T_BEFORE` frames only build the history Eq. (2) needs) are
//! *sampled*: their patterns are computed and labelled. A pattern is a moving object when more
//! than half of its beams hit legs of people who are not standing and whose body speed is above
//! `moving_speed_mps`; every other pattern is static. Under `dataset.target = "people"` a
//! pattern is positive when more than half of its beams hit anyone's legs, walking or standing
//! ([`is_person`]; what a person pushes or pulls is not a leg). The same [`DatasetBuilder`] runs on a
//! simulation in memory ([`build_dataset`]) and on a `qftr simulate` folder
//! ([`dataset_from_dir`]), so both give the same patterns for the same scenario and seed.

use std::collections::HashMap;
use std::path::Path;

use qftr_core::dataset::{Dataset, LabeledPattern};
use qftr_core::pattern::Pattern;
use qftr_core::perception::Perception;
use qftr_core::scan::{LaserMount, LaserScan, Pose2};
use qftr_core::target::Target;
use qftr_sim::{BeamLabel, PersonTruth, Simulation};

use crate::error::{ScenarioError, bad_dataset};
use crate::formats::truth::{decode_labels, read_truth};
use crate::output::manifest::{MANIFEST, read_manifest};
use crate::recordings::carmen::{self, ReadOptions};
use crate::scenario::{Scenario, effective_laser, expected_frames};

/// A labelled example set and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct BuiltDataset {
    /// The labelled patterns of the sampled frames.
    pub dataset: Dataset,
    /// Frames (instants) fed to perception.
    pub scans: usize,
    /// Frames whose patterns were taken.
    pub sampled_scans: usize,
    /// Simulated time, seconds.
    pub simulated_s: f64,
}

/// Whether `p` is a moving object: more than half of its beams hit legs of moving people.
///
/// `labels[k][b]` is the label of beam `b` of the `k`-th scan of the update (`BeamId::laser`
/// indexes the scans of the update); `moving` says which person ids move.
pub fn is_moving(p: &Pattern, labels: &[Vec<BeamLabel>], moving: &dyn Fn(u32) -> bool) -> bool {
    most_beams(
        p,
        labels,
        |l| matches!(l, BeamLabel::Leg { person, .. } if moving(*person)),
    )
}

/// Whether more than half of `p`'s beams have a label for which `hit` holds (a beam outside
/// `labels` has none).
fn most_beams(p: &Pattern, labels: &[Vec<BeamLabel>], hit: impl Fn(&BeamLabel) -> bool) -> bool {
    let hits = p
        .beam_ids
        .iter()
        .filter(|b| {
            labels
                .get(usize::from(b.laser))
                .and_then(|l| l.get(usize::from(b.beam)))
                .is_some_and(&hit)
        })
        .count();
    2 * hits > p.beam_ids.len()
}

/// Whether `p` is a person's leg (target `people`): more than half of its beams hit the legs of
/// people, walking or standing, not what they push or pull.
pub fn is_person(p: &Pattern, labels: &[Vec<BeamLabel>]) -> bool {
    most_beams(
        p,
        labels,
        |l| matches!(l, BeamLabel::Leg { leg, .. } if *leg < 2),
    )
}

/// Whether a person counts as moving: not standing and faster than `threshold` m/s.
pub fn person_moves(p: &PersonTruth, threshold: f64) -> bool {
    !p.standing && p.velocity[0].hypot(p.velocity[1]) > threshold
}

/// Feeds frames to perception and collects the labelled patterns of the sampled ones.
pub struct DatasetBuilder {
    perception: Perception,
    sample_every: usize,
    warmup: usize,
    moving_speed: f64,
    target: Target,
    dataset: Dataset,
    frames: usize,
    sampled: usize,
}

impl DatasetBuilder {
    /// A builder for scenario `s` with the rig's mountings.
    pub fn new(s: &Scenario, rig: &[LaserMount]) -> Result<Self, ScenarioError> {
        Ok(Self {
            perception: Perception::new(s.perception.clone(), rig)?,
            sample_every: s.dataset.sample_every.max(1),
            warmup: s.perception.t_before,
            moving_speed: s.dataset.moving_speed_mps,
            target: s.dataset.target,
            dataset: Dataset::default(),
            frames: 0,
            sampled: 0,
        })
    }

    /// Whether frame `index` is sampled.
    pub fn is_sampled(&self, index: usize) -> bool {
        index >= self.warmup && index.is_multiple_of(self.sample_every)
    }

    /// Feeds one frame: its scans, odometry pose, per-scan per-beam labels and people.
    pub fn push(
        &mut self,
        index: usize,
        scans: &[LaserScan],
        odom: Pose2,
        labels: &[Vec<BeamLabel>],
        people: &[PersonTruth],
    ) -> Result<(), ScenarioError> {
        self.perception.update(scans, odom)?;
        self.frames += 1;
        if !self.is_sampled(index) {
            return Ok(());
        }
        self.sampled += 1;
        let speeds: HashMap<u32, bool> = people
            .iter()
            .map(|p| (p.id, person_moves(p, self.moving_speed)))
            .collect();
        let moving = |id: u32| speeds.get(&id).copied().unwrap_or(false);
        for pattern in self.perception.patterns() {
            let m = match self.target {
                Target::Moving => is_moving(&pattern, labels, &moving),
                Target::People => is_person(&pattern, labels),
            };
            self.dataset.patterns.push(LabeledPattern {
                pattern,
                moving: m,
                scan: index,
            });
        }
        Ok(())
    }

    /// The collected data set.
    pub fn finish(self, simulated_s: f64) -> BuiltDataset {
        BuiltDataset {
            dataset: self.dataset,
            scans: self.frames,
            sampled_scans: self.sampled,
            simulated_s,
        }
    }
}

/// Simulates `s` with `seed`, runs perception over every frame and labels the patterns of the
/// sampled ones (in memory). `progress(done, total)` is called after every frame.
pub fn build_dataset(
    s: &Scenario,
    seed: u64,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<BuiltDataset, ScenarioError> {
    let mut sim = Simulation::new(&s.sim, seed)?;
    let mut builder = DatasetBuilder::new(s, &sim.rig())?;
    let total = expected_frames(s);
    let mut done = 0;
    while let Some(frame) = sim.next_frame() {
        builder.push(
            frame.index,
            &frame.scans,
            frame.odom,
            &frame.labels,
            &frame.people,
        )?;
        done += 1;
        progress(done, total.max(done));
    }
    Ok(builder.finish(sim.duration_s()))
}

/// Builds the data set of a `qftr simulate` folder (`manifest.json`, `scans.clf`,
/// `truth.jsonl`): the same patterns as [`build_dataset`] on the manifest's scenario and seed.
pub fn dataset_from_dir(
    dir: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<BuiltDataset, ScenarioError> {
    let manifest = read_manifest(dir)?;
    let s = &manifest.scenario;
    // A hand-edited manifest must not smuggle in a scenario no file could hold.
    s.validate()
        .map_err(|e| bad_dataset(&dir.join(MANIFEST), None, format!("scenario: {e}")))?;
    if manifest.rig.len() != s.sim.rig.len() {
        return Err(bad_dataset(
            &dir.join(MANIFEST),
            None,
            format!(
                "{} rig entries for a scenario of {} lasers",
                manifest.rig.len(),
                s.sim.rig.len()
            ),
        ));
    }
    let clf = dir.join("scans.clf");
    let truth_path = dir.join("truth.jsonl");
    let opts = ReadOptions {
        range_min: s
            .sim
            .rig
            .iter()
            .map(|r| effective_laser(&s.sim, r).min_range_m as f32)
            .collect(),
        ..ReadOptions::default()
    };
    let log = carmen::read_log_with(&clf, &opts)?;
    let truth = read_truth(&truth_path)?;
    if truth.len() != log.lasers.len() {
        return Err(bad_dataset(
            &truth_path,
            None,
            format!(
                "{} truth lines for {} laser scans in {}",
                truth.len(),
                log.lasers.len(),
                clf.display()
            ),
        ));
    }
    let rig: Vec<LaserMount> = manifest.rig.iter().map(|r| r.mount).collect();
    let mut builder = DatasetBuilder::new(s, &rig)?;
    let total = truth.last().map(|t| t.frame + 1).unwrap_or(0);
    let mut i = 0;
    let mut done = 0;
    while i < truth.len() {
        let frame = truth[i].frame;
        let mut j = i;
        while j < truth.len() && truth[j].frame == frame {
            j += 1;
        }
        let mut scans = Vec::with_capacity(j - i);
        let mut labels = Vec::with_capacity(j - i);
        for (k, (t, m)) in truth.iter().zip(&log.lasers).enumerate().take(j).skip(i) {
            if t.scan != k || t.laser != m.laser || t.time != m.scan.timestamp {
                return Err(bad_dataset(
                    &truth_path,
                    Some(k + 1),
                    format!(
                        "does not match laser line {} of {} (scan, laser or time differ)",
                        m.line,
                        clf.display()
                    ),
                ));
            }
            let l = decode_labels(&t.labels, m.scan.ranges.len())
                .filter(|l| l.len() == m.scan.ranges.len())
                .ok_or_else(|| {
                    bad_dataset(
                        &truth_path,
                        Some(k + 1),
                        format!("labels do not cover the {} beams", m.scan.ranges.len()),
                    )
                })?;
            scans.push(m.scan.clone());
            labels.push(l);
        }
        builder.push(
            frame,
            &scans,
            log.lasers[i].robot_pose,
            &labels,
            &truth[i].people,
        )?;
        done += 1;
        progress(done, total.max(done));
        i = j;
    }
    Ok(builder.finish(manifest.simulated_s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use qftr_core::pattern::BeamId;

    fn pattern(beams: &[(u16, u16)]) -> Pattern {
        Pattern {
            still: false,
            gap: 0.5,
            beams: beams.len() as u32,
            beam_ids: beams
                .iter()
                .map(|&(laser, beam)| BeamId { laser, beam })
                .collect(),
            n_cells: 0,
            t_before: 1,
            n_max: 0,
            instants: 0,
            p_new: vec![],
            laser: 0,
            laser_xy: [0.0; 2],
            odom_xy: [0.0; 2],
            shape: Default::default(),
        }
    }

    #[test]
    fn label_rule_by_hand() {
        let leg = |person| BeamLabel::Leg { person, leg: 0 };
        let labels = vec![
            vec![
                BeamLabel::Wall,
                leg(1),
                leg(1),
                leg(2),
                BeamLabel::Static(0),
            ],
            vec![leg(1), leg(3)],
        ];
        let moving = |id: u32| id == 1 || id == 2;
        // 2 of 3 beams on moving legs.
        assert!(is_moving(
            &pattern(&[(0, 0), (0, 1), (0, 2)]),
            &labels,
            &moving
        ));
        // Half is not most.
        assert!(!is_moving(&pattern(&[(0, 0), (0, 1)]), &labels, &moving));
        // Legs of two moving people make one moving pattern; beams across lasers count.
        assert!(!is_moving(
            &pattern(&[(0, 0), (0, 3), (1, 0), (0, 4)]),
            &labels,
            &moving
        ));
        assert!(is_moving(
            &pattern(&[(0, 2), (0, 3), (1, 0)]),
            &labels,
            &moving
        ));
        // A standing (non-moving) person's legs are static.
        assert!(!is_moving(&pattern(&[(1, 1)]), &labels, &moving));
        // Beams out of range are not legs.
        assert!(!is_moving(&pattern(&[(7, 0), (0, 99)]), &labels, &moving));
        // A trolley or case (leg 2) moves with its person (paper Sec. I: baggage is a moving
        // object), and stands with a person who stands.
        let carried = vec![vec![
            BeamLabel::Leg { person: 1, leg: 2 },
            BeamLabel::Leg { person: 1, leg: 2 },
            BeamLabel::Leg { person: 3, leg: 2 },
        ]];
        assert!(is_moving(&pattern(&[(0, 0), (0, 1)]), &carried, &moving));
        assert!(!is_moving(&pattern(&[(0, 2)]), &carried, &moving));
    }

    #[test]
    fn people_label_every_leg_and_no_trolley() {
        let leg = |person, leg| BeamLabel::Leg { person, leg };
        let labels = vec![vec![
            BeamLabel::Wall,
            leg(1, 0),
            leg(3, 1),
            leg(3, 1),
            leg(1, 2),
            leg(1, 2),
            BeamLabel::Static(0),
        ]];
        // A standing person's leg (3) is a person; so are two people's legs together.
        assert!(is_person(&pattern(&[(0, 2), (0, 3)]), &labels));
        assert!(is_person(&pattern(&[(0, 1), (0, 2), (0, 3)]), &labels));
        // A trolley (leg 2), a wall beside a leg, a chair leg: not.
        assert!(!is_person(&pattern(&[(0, 4), (0, 5)]), &labels));
        assert!(!is_person(&pattern(&[(0, 0), (0, 1)]), &labels));
        assert!(!is_person(&pattern(&[(0, 6)]), &labels));
        assert!(!is_person(&pattern(&[(3, 0)]), &labels));
    }

    #[test]
    fn speed_threshold() {
        let p = PersonTruth {
            id: 0,
            group: 0,
            position: [0.0; 2],
            velocity: [0.06, 0.08],
            standing: false,
            legs: vec![],
            stop: None,
            carried: None,
        };
        assert!(!person_moves(&p, 0.1));
        assert!(person_moves(&p, 0.099));
        assert!(!person_moves(
            &PersonTruth {
                standing: true,
                velocity: [1.0, 0.0],
                ..p.clone()
            },
            0.1
        ));
    }
}
