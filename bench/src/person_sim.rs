//! Person-level scoring on a simulation: the simulate-perceive-score pipeline of `qftr eval
//! --scenario`, `qftr paper`'s fresh scenes and every sweep job. The simulator's people are
//! the truth, the knowledge base's detections are merged and matched as on a real log
//! ([`crate::person`], the DROW convention), against all walking people in range and against
//! the visible ones ([`crate::visible`]).

use crate::moving_people::{Classed, score_moving};
use crate::person::{Window, score};
use crate::report::{DetectionFigures, PersonLevels};
use crate::visible::visible_people;
use qftr_core::dwell::Dwell;
use qftr_core::method::KnowledgeBase;
use qftr_core::pattern::Pattern;
use qftr_core::perception::Perception;
use qftr_scenarios::dataset::person_moves;
use qftr_scenarios::{Scenario, ScenarioError};
use qftr_sim::{BuildingKind, Frame, PersonTruth, Simulation};
use std::collections::BTreeMap;

/// Why [`person_level`] failed.
#[derive(Debug)]
pub enum PersonLevelError {
    /// The simulation failed.
    Scenario(ScenarioError),
    /// The front end refused a scan.
    Perception(String),
}

/// Person-level figures of `kb` on a simulation of `s` with `seed` (see [`person_levels`]):
/// over all the walking people in range.
pub fn person_level(
    s: &Scenario,
    seed: u64,
    kb: &KnowledgeBase,
) -> Result<DetectionFigures, PersonLevelError> {
    Ok(person_levels(s, seed, kb)?.all)
}

/// Person-level figures of `kb` on a simulation of `s` with `seed`: on the frames the data set
/// samples (every `sample_every`-th once `T_BEFORE` frames of history exist), the detections
/// (patterns the knowledge base calls moving, merged into people within 0.5 m) are matched
/// one-to-one within 0.5 m to the walking people (with the target `people`, everybody) inside
/// the hall within the lasers' range,
/// in the robot's frame, once against all of them and once against the visible ones. The
/// knowledge base's perception settings are used when it has them.
pub fn person_levels(
    s: &Scenario,
    seed: u64,
    kb: &KnowledgeBase,
) -> Result<PersonLevels, PersonLevelError> {
    let mut detections: Vec<Vec<[f64; 2]>> = Vec::new();
    let mut truth: BTreeMap<usize, Vec<[f64; 2]>> = BTreeMap::new();
    let mut visible_truth: BTreeMap<usize, Vec<[f64; 2]>> = BTreeMap::new();
    // With the target `people`: the visible people classed walking or standing.
    let split = !s.dataset.target.is_moving();
    let mut classed: BTreeMap<usize, Vec<Classed>> = BTreeMap::new();
    SimRun::new(s, seed, kb)?.each_sampled(s, kb, |f, patterns, detected, scored| {
        // Detections are in the odometry frame, people in the world: both to the robot's.
        let from_odom = f.odom.inverse();
        detections.push(
            patterns
                .iter()
                .zip(detected)
                .filter(|(_, d)| **d)
                .map(|(p, _)| from_odom.transform_point(p.odom_xy))
                .collect(),
        );
        let seen = visible_people(&f.labels);
        let speed = s.dataset.moving_speed_mps;
        let people: Vec<(bool, [f64; 2], bool)> = scored
            .people(f)
            .map(|(p, q)| (seen.contains(&p.id), q, person_moves(p, speed)))
            .collect();
        let k = detections.len() - 1;
        if !people.is_empty() {
            truth.insert(k, people.iter().map(|p| p.1).collect());
        }
        let visible: Vec<[f64; 2]> = people.iter().filter(|p| p.0).map(|p| p.1).collect();
        if !visible.is_empty() {
            visible_truth.insert(k, visible);
        }
        if split {
            let c: Vec<Classed> = people
                .iter()
                .filter(|p| p.0)
                .map(|&(_, xy, walks)| Classed {
                    xy,
                    speed: Some(if walks { f64::INFINITY } else { 0.0 }),
                })
                .collect();
            if !c.is_empty() {
                classed.insert(k, c);
            }
        }
    })?;
    let all = Window {
        min: -std::f64::consts::PI,
        max: std::f64::consts::PI,
    };
    Ok(PersonLevels {
        all: score(&detections, &truth, all).all,
        visible: score(&detections, &visible_truth, all).all,
        visible_split: split.then(|| score_moving(&detections, &classed, all)),
    })
}

/// A simulation of a scenario and the front end that reads it, as [`person_levels`] and
/// [`crate::tracking::track_simulation`] run them.
pub(crate) struct SimRun {
    /// The simulation.
    pub(crate) sim: Simulation,
    /// The front end, with the knowledge base's perception settings when it has them, else
    /// the scenario's.
    pub(crate) perception: Perception,
    /// Which of the simulated people are scored.
    pub(crate) scored: ScoredPeople,
    /// The knowledge base's dwell filter (`perception.dwell_s`).
    pub(crate) dwell: Dwell,
}

impl SimRun {
    /// Sets up the simulation of `s` with `seed` and the front end of `kb` over its rig.
    pub(crate) fn new(
        s: &Scenario,
        seed: u64,
        kb: &KnowledgeBase,
    ) -> Result<Self, PersonLevelError> {
        let sim = Simulation::new(&s.sim, seed)
            .map_err(|e| PersonLevelError::Scenario(ScenarioError::from(e)))?;
        let params = kb
            .perception
            .clone()
            .unwrap_or_else(|| s.perception.clone());
        let dwell = Dwell::of(kb, &params);
        let perception = Perception::new(params, &sim.rig())
            .map_err(|e| PersonLevelError::Perception(e.to_string()))?;
        // Nobody leaves a plan (a building, a map, hand walls): everyone in it is inside. In a
        // hall, people outside it are passing an opening.
        let c = &s.sim;
        let plan =
            c.building.kind != BuildingKind::None || c.occupancy.is_some() || !c.wall.is_empty();
        let scored = ScoredPeople {
            moving_speed_mps: s
                .dataset
                .target
                .is_moving()
                .then_some(s.dataset.moving_speed_mps),
            hall: (!plan).then_some([c.hall.length_m, c.hall.width_m]),
            range: sim.lasers().iter().map(|l| l.max_range).fold(0.0, f64::max),
        };
        Ok(Self {
            sim,
            perception,
            scored,
            dwell,
        })
    }
}

impl SimRun {
    /// Runs the simulation to its end, every frame through the front end, and hands each
    /// frame the data set of `s` samples (every `sample_every`-th once `t_before` frames of
    /// history exist) to `visit` with its patterns, which of them `kb` detects and the people
    /// scored. With the dwell filter on, `kb` reads every frame after the first `t_before`
    /// (the filter needs each one), not only the sampled ones.
    pub(crate) fn each_sampled(
        mut self,
        s: &Scenario,
        kb: &KnowledgeBase,
        mut visit: impl FnMut(&Frame, &[Pattern], &[bool], &ScoredPeople),
    ) -> Result<(), PersonLevelError> {
        let (every, warmup) = (
            s.dataset.sample_every.max(1),
            self.perception.params().t_before,
        );
        while let Some(f) = self.sim.next_frame() {
            self.perception
                .update(&f.scans, f.odom)
                .map_err(|e| PersonLevelError::Perception(e.to_string()))?;
            if f.index < warmup {
                continue;
            }
            let sampled = f.index.is_multiple_of(every);
            if !sampled && !self.dwell.is_on() {
                continue;
            }
            let patterns = self.perception.patterns();
            let detected = self.dwell.detect(kb, f.time, &patterns);
            if sampled {
                visit(&f, &patterns, &detected, &self.scored);
            }
        }
        Ok(())
    }
}

/// The simulated people scored: walking (faster than the data set's moving speed; with the
/// target `people`, standing too), inside the hall (any of them in a plan) and within the
/// lasers' longest range of the robot.
pub(crate) struct ScoredPeople {
    /// `None`: everybody (the target `people`).
    moving_speed_mps: Option<f64>,
    /// The hall's length and width; `None` in a plan.
    hall: Option<[f64; 2]>,
    range: f64,
}

impl ScoredPeople {
    /// The people of `f` scored, each with its position in the robot's frame.
    pub(crate) fn people<'f>(
        &self,
        f: &'f Frame,
    ) -> impl Iterator<Item = (&'f PersonTruth, [f64; 2])> + 'f {
        let Self {
            moving_speed_mps,
            hall,
            range,
        } = *self;
        let from_world = f.true_pose.inverse();
        f.people
            .iter()
            .filter(move |p| moving_speed_mps.is_none_or(|v| person_moves(p, v)))
            .filter(move |p| {
                let [x, y] = p.position;
                hall.is_none_or(|[l, w]| (0.0..=l).contains(&x) && (0.0..=w).contains(&y))
            })
            .map(move |p| (p, from_world.transform_point(p.position)))
            .filter(move |(_, q)| q[0].hypot(q[1]) <= range)
    }
}
