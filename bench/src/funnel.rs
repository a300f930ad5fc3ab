//! The funnel of a detector on an annotated log (`qftr eval ... --funnel`): for every annotated
//! leg (or person) of every scan, the furthest of six stages it reaches, from being in the
//! scored wedge to being matched by a detection. Counted over a log, it says where annotations
//! are lost: not seen by the laser, not made into a candidate by perception, a candidate that
//! does not look new, no rule firing on it, or a detection below the threshold or too far.
//!
//! The stages of one annotation `a` of a scan:
//! 1. [`Stage::InWindow`]: `a` lies inside the [`Wedge`] (bearing window and range limit);
//! 2. [`Stage::Visible`]: at least [`MIN_HITS`] of the scan's valid end points lie within
//!    [`Unit::visible_m`] of `a`;
//! 3. [`Stage::Candidate`]: a candidate (a pattern of perception) lies within
//!    [`Unit::candidate_m`] of `a`;
//! 4. [`Stage::PNew`]: the nearest such candidate looks new: its best average `P_new` (the
//!    largest mean over its cells, over every `(n_neighbors, t_b)`) is at least [`PNEW_MIN`];
//! 5. [`Stage::RuleFires`]: the knowledge base gives that candidate a DOF above 0;
//! 6. [`Stage::Matched`]: a detection is matched to `a` by the scoring's one-to-one matching
//!    (legs: [`crate::legs`]; people: [`crate::person`], the detections within the range limit
//!    merged into people first).
//!
//! Stages 2 to 6 are judged one by one on an annotation inside the wedge, and the furthest one
//! met is its last stage (every stage before it counts as reached): so `matched` is the scoring's
//! true positives, and a leg found by a detection on fewer than 3 points is not called lost.
//! An annotation outside the wedge reaches no stage.
//!
//! On a simulation ([`crate::funnel_sim`]) every lost annotation also gets a [`Cause`]: the
//! simulator knows what the laser could not see.

use crate::legs::{LEG_MATCH_M, Wedge};
use crate::person::{MATCH_M, MERGE_M, match_pairs, merge_people};
use crate::visible::MIN_LEG_BEAMS;
use qftr_core::features::dist;
use qftr_core::scan::{LaserScan, Reading};
use serde::Serialize;

/// End points an annotation needs nearby to be visible.
pub const MIN_HITS: usize = MIN_LEG_BEAMS;
/// A candidate looks new when its best average `P_new` is at least this.
pub const PNEW_MIN: f32 = 0.5;

/// The valid end points of `scan` (its [`Reading::Hit`] beams), in the laser's frame.
pub fn scan_hits(scan: &LaserScan) -> Vec<[f64; 2]> {
    (0..scan.ranges.len())
        .filter_map(|i| match scan.reading(i) {
            Reading::Hit(r) => {
                let (a, r) = (scan.angle(i), f64::from(r));
                Some([r * a.cos(), r * a.sin()])
            }
            _ => None,
        })
        .collect()
}

/// Why a simulated person is lost before `matched` (the simulator's truth says it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cause {
    /// Another person stands within [`MERGE_M`] of it: their legs make one blob, or the
    /// scoring merges their detections into one.
    Merged,
    /// Not visible: no leg lies in a laser's field of view outside its blocked sector.
    OutOfView,
    /// Not visible: a beam through one of its legs ends on something nearer.
    Occluded,
    /// Not visible because no leg spans [`MIN_HITS`] beams at its range or it lies beyond the
    /// laser's reach; or visible but beyond the perception's `max_range_m`.
    TooFar,
    /// Not visible although its legs are in view and span enough beams: the scanner returned
    /// nothing from them (the physical laser model's dropouts).
    NoEcho,
    /// None of these: lost by perception (no candidate, not new) or by the rules.
    Detector,
}

impl Cause {
    /// Every cause, in output order.
    pub const ALL: [Cause; 6] = [
        Cause::OutOfView,
        Cause::Occluded,
        Cause::TooFar,
        Cause::NoEcho,
        Cause::Merged,
        Cause::Detector,
    ];
}

/// Lost annotations of one stage by [`Cause`] (a simulated funnel's `lost_because`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct LostBecause {
    /// [`Cause::OutOfView`].
    pub out_of_view: usize,
    /// [`Cause::Occluded`].
    pub occluded: usize,
    /// [`Cause::TooFar`].
    pub too_far: usize,
    /// [`Cause::NoEcho`].
    pub no_echo: usize,
    /// [`Cause::Merged`].
    pub merged: usize,
    /// [`Cause::Detector`].
    pub detector: usize,
}

impl LostBecause {
    fn count(&mut self, c: Cause) {
        match c {
            Cause::OutOfView => self.out_of_view += 1,
            Cause::Occluded => self.occluded += 1,
            Cause::TooFar => self.too_far += 1,
            Cause::NoEcho => self.no_echo += 1,
            Cause::Merged => self.merged += 1,
            Cause::Detector => self.detector += 1,
        }
    }

    fn get(&self, c: Cause) -> usize {
        match c {
            Cause::OutOfView => self.out_of_view,
            Cause::Occluded => self.occluded,
            Cause::TooFar => self.too_far,
            Cause::NoEcho => self.no_echo,
            Cause::Merged => self.merged,
            Cause::Detector => self.detector,
        }
    }

    /// The output name of `c`.
    pub fn name(c: Cause) -> &'static str {
        match c {
            Cause::OutOfView => "out_of_view",
            Cause::Occluded => "occluded",
            Cause::TooFar => "too_far",
            Cause::NoEcho => "no_echo",
            Cause::Merged => "merged",
            Cause::Detector => "detector",
        }
    }
}

/// What one annotation is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Unit {
    /// A leg (a row of a leg-level truth, `--legs`).
    Leg,
    /// A person's centre.
    Person,
}

impl Unit {
    /// End points within this distance (metres) make an annotation visible.
    pub fn visible_m(self) -> f64 {
        match self {
            Unit::Leg => 0.2,
            Unit::Person => 0.4,
        }
    }

    /// A candidate within this distance (metres) is the annotation's.
    pub fn candidate_m(self) -> f64 {
        match self {
            Unit::Leg => 0.3,
            Unit::Person => 0.5,
        }
    }

    /// The scoring's matching distance (metres).
    pub fn match_m(self) -> f64 {
        match self {
            Unit::Leg => LEG_MATCH_M,
            Unit::Person => MATCH_M,
        }
    }

    /// The plural in prose.
    pub fn plural(self) -> &'static str {
        match self {
            Unit::Leg => "legs",
            Unit::Person => "people",
        }
    }
}

/// A stage of the funnel, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    /// Inside the bearing window and the range limit.
    InWindow,
    /// Enough end points nearby.
    Visible,
    /// A candidate nearby.
    Candidate,
    /// The nearest candidate looks new.
    PNew,
    /// A rule fires on it.
    RuleFires,
    /// Matched by a detection.
    Matched,
}

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 6] = [
        Stage::InWindow,
        Stage::Visible,
        Stage::Candidate,
        Stage::PNew,
        Stage::RuleFires,
        Stage::Matched,
    ];

    /// The stage's name in the output.
    pub fn name(self) -> &'static str {
        match self {
            Stage::InWindow => "in_window",
            Stage::Visible => "visible",
            Stage::Candidate => "candidate",
            Stage::PNew => "p_new",
            Stage::RuleFires => "rule_fires",
            Stage::Matched => "matched",
        }
    }
}

/// A candidate of perception, with what the funnel asks of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Position in the laser's frame, metres.
    pub xy: [f64; 2],
    /// Its best average `P_new` (see [`qftr_core::pattern::Pattern::best_summary`]).
    pub best_pnew: f32,
    /// The knowledge base's largest DOF on it.
    pub dof: f32,
}

/// One scan as the funnel sees it, all in the laser's frame.
#[derive(Clone, Copy, Debug, Default)]
pub struct FunnelScan<'a> {
    /// The annotations to follow ("don't care" ones already taken out).
    pub annotations: &'a [[f64; 2]],
    /// The scan's valid end points.
    pub hits: &'a [[f64; 2]],
    /// The candidates of the laser's patterns.
    pub candidates: &'a [Candidate],
    /// The detections (DOF at or above the threshold), as the scoring takes them.
    pub detections: &'a [[f64; 2]],
}

/// The last stage of each annotation of `scan` (`None`: outside the wedge).
pub fn last_stages(scan: &FunnelScan, unit: Unit, wedge: Wedge) -> Vec<Option<Stage>> {
    let inside: Vec<usize> = (0..scan.annotations.len())
        .filter(|&i| wedge.contains(scan.annotations[i]))
        .collect();
    let gt: Vec<[f64; 2]> = inside.iter().map(|&i| scan.annotations[i]).collect();
    // The scoring's matching, as `legs::score_legs` and `person::score` do it (people: the
    // detections in range merged, then those in the window).
    let found: Vec<[f64; 2]> = match unit {
        Unit::Leg => scan.detections.to_vec(),
        Unit::Person => {
            let in_range: Vec<[f64; 2]> = scan
                .detections
                .iter()
                .copied()
                .filter(|p| p[0].hypot(p[1]) < wedge.max_range_m)
                .collect();
            merge_people(&in_range, MERGE_M)
        }
    }
    .into_iter()
    .filter(|p| wedge.contains(*p))
    .collect();
    let mut matched = vec![false; scan.annotations.len()];
    for (_, g) in match_pairs(&found, &gt, unit.match_m()) {
        matched[inside[g]] = true;
    }
    scan.annotations
        .iter()
        .enumerate()
        .map(|(i, &a)| {
            if !wedge.contains(a) {
                return None;
            }
            if matched[i] {
                return Some(Stage::Matched);
            }
            let nearest = scan
                .candidates
                .iter()
                .map(|c| (dist(c.xy, a), c))
                .filter(|(d, _)| *d <= unit.candidate_m())
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .map(|(_, c)| c);
            let stage = match nearest {
                Some(c) if c.best_pnew >= PNEW_MIN && c.dof > 0.0 => Stage::RuleFires,
                Some(c) if c.best_pnew >= PNEW_MIN => Stage::PNew,
                Some(_) => Stage::Candidate,
                None => {
                    let near = scan
                        .hits
                        .iter()
                        .filter(|h| dist(**h, a) <= unit.visible_m())
                        .count();
                    if near >= MIN_HITS {
                        Stage::Visible
                    } else {
                        Stage::InWindow
                    }
                }
            };
            Some(stage)
        })
        .collect()
}

/// The funnel counted over scans.
#[derive(Clone, Debug, PartialEq)]
pub struct Funnel {
    unit: Unit,
    wedge: Wedge,
    annotations: usize,
    /// Annotations whose last stage is `Stage::ALL[k]`.
    last: [usize; 6],
    /// With causes ([`Funnel::add_with_causes`]): those of `last[k]`, by cause.
    causes: Option<[LostBecause; 6]>,
}

impl Funnel {
    /// An empty funnel of `unit`s scored inside `wedge`.
    pub fn new(unit: Unit, wedge: Wedge) -> Self {
        Self {
            unit,
            wedge,
            annotations: 0,
            last: [0; 6],
            causes: None,
        }
    }

    /// Counts the annotations of one scan.
    pub fn add(&mut self, scan: &FunnelScan) {
        for s in last_stages(scan, self.unit, self.wedge) {
            self.annotations += 1;
            if let Some(s) = s {
                self.last[s as usize] += 1;
            }
        }
    }

    /// Counts the annotations of one scan as [`Funnel::add`] does, and the cause of each one
    /// lost: `cause(i, last)` for annotation `i` of `scan` whose last stage `last` is not
    /// [`Stage::Matched`].
    pub fn add_with_causes(
        &mut self,
        scan: &FunnelScan,
        mut cause: impl FnMut(usize, Stage) -> Cause,
    ) {
        let causes = self.causes.get_or_insert_with(Default::default);
        for (i, s) in last_stages(scan, self.unit, self.wedge)
            .into_iter()
            .enumerate()
        {
            self.annotations += 1;
            if let Some(s) = s {
                self.last[s as usize] += 1;
                if s != Stage::Matched {
                    causes[s as usize].count(cause(i, s));
                }
            }
        }
    }

    /// The counts, per stage.
    pub fn report(&self) -> FunnelReport {
        let mut before = self.annotations;
        let share = |n: usize| {
            if self.annotations == 0 {
                0.0
            } else {
                n as f64 / self.annotations as f64
            }
        };
        let stages: Vec<StageCount> = Stage::ALL
            .iter()
            .map(|&s| {
                let reached: usize = self.last[s as usize..].iter().sum();
                let lost = before - reached;
                before = reached;
                // Lost at stage k: the annotations whose last stage is k - 1.
                let lost_because = match (self.causes, s as usize) {
                    (Some(c), k) if k > 0 => Some(c[k - 1]),
                    _ => None,
                };
                StageCount {
                    name: s.name(),
                    reached,
                    share: share(reached),
                    lost,
                    lost_because,
                }
            })
            .collect();
        // The first stage of the largest loss; none when nothing is lost.
        let most_lost_at = stages
            .iter()
            .filter(|s| s.lost > 0)
            .fold(None::<&StageCount>, |best, s| match best {
                Some(b) if b.lost >= s.lost => Some(b),
                _ => Some(s),
            })
            .map(|s| s.name);
        FunnelReport {
            unit: self.unit,
            annotations: self.annotations,
            visible_m: self.unit.visible_m(),
            candidate_m: self.unit.candidate_m(),
            match_m: self.unit.match_m(),
            min_hits: MIN_HITS,
            pnew_min: PNEW_MIN,
            stages,
            most_lost_at,
        }
    }
}

/// One stage of [`FunnelReport`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StageCount {
    /// The stage ([`Stage::name`]).
    pub name: &'static str,
    /// Annotations reaching it (its last stage is this one or a later one).
    pub reached: usize,
    /// `reached` over every annotation (0 when there is none).
    pub share: f64,
    /// Annotations that reached the stage before (every annotation, for the first) but not
    /// this one.
    pub lost: usize,
    /// On a simulation, `lost` by cause (none for the first stage: outside the window).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lost_because: Option<LostBecause>,
}

/// The funnel as `qftr eval --funnel --json` prints it (`funnel`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FunnelReport {
    /// What an annotation is.
    pub unit: Unit,
    /// Annotations followed, over every scan (inside the wedge or not).
    pub annotations: usize,
    /// The visibility radius, metres.
    pub visible_m: f64,
    /// The candidate radius, metres.
    pub candidate_m: f64,
    /// The matching distance, metres.
    pub match_m: f64,
    /// End points needed for visibility.
    pub min_hits: usize,
    /// The smallest best average `P_new` of a candidate that looks new.
    pub pnew_min: f32,
    /// The stages, in order.
    pub stages: Vec<StageCount>,
    /// The stage that loses most (the first of equals; none when nothing is lost).
    pub most_lost_at: Option<&'static str>,
}

impl FunnelReport {
    /// The terminal table: stage, reached, share, lost; and the stage that loses most.
    /// On a simulation, the lost ones by cause as well.
    pub fn table(&self) -> String {
        let causes = self.stages.iter().any(|st| st.lost_because.is_some());
        let mut s = format!(
            "funnel ({} annotated {}):\n{:<12} {:>8} {:>7} {:>8}",
            self.annotations,
            self.unit.plural(),
            "stage",
            "reached",
            "share",
            "lost"
        );
        if causes {
            s += " | lost because:";
            for c in Cause::ALL {
                s += &format!(" {:>11}", LostBecause::name(c));
            }
        }
        s.push('\n');
        for st in &self.stages {
            s += &format!(
                "{:<12} {:>8} {:>6.1}% {:>8}",
                st.name,
                st.reached,
                100.0 * st.share,
                st.lost
            );
            if let Some(b) = &st.lost_because {
                s += &format!(" | {:13}", "");
                for c in Cause::ALL {
                    s += &format!(" {:>11}", b.get(c));
                }
            }
            s.push('\n');
        }
        match self.most_lost_at {
            Some(name) => {
                let lost = self
                    .stages
                    .iter()
                    .find(|st| st.name == name)
                    .map_or(0, |st| st.lost);
                s += &format!("most lost at: {name} ({lost} of {})\n", self.annotations);
            }
            None => s += "most lost at: none (nothing lost)\n",
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::legs::tests::wedge;

    fn cand(x: f64, y: f64, best_pnew: f32, dof: f32) -> Candidate {
        Candidate {
            xy: [x, y],
            best_pnew,
            dof,
        }
    }

    #[test]
    fn each_leg_stops_at_its_own_stage() {
        // Legs at x = 1, 2, 3, 4 m (y = 0) and one at 20 degrees (outside).
        let b = 20.0f64.to_radians();
        let ann = [
            [1.0, 0.0],
            [2.0, 0.0],
            [3.0, 0.0],
            [4.0, 0.0],
            [2.0 * b.cos(), 2.0 * b.sin()],
            [4.5, 0.5],
        ];
        // Three end points within 0.2 m of legs 1-4, two of the sixth (not visible).
        let mut hits = Vec::new();
        for x in [1.0, 2.0, 3.0, 4.0] {
            hits.extend([[x - 0.05, 0.0], [x, 0.05], [x + 0.1, 0.1]]);
        }
        hits.extend([[4.5, 0.45], [4.5, 0.55], [4.5, 0.75]]);
        // Leg 1: no candidate (visible); leg 2: an old candidate 0.25 m away; leg 3: a new
        // candidate no rule fires on (and an old one farther away, not the nearest); leg 4: a
        // new candidate with DOF 0.3 but no detection (below threshold).
        let cands = [
            cand(2.0, 0.25, 0.2, 0.0),
            cand(3.1, 0.0, 0.7, 0.0),
            cand(3.0, 0.2, 0.1, 0.9),
            cand(4.0, 0.1, 0.5, 0.3),
        ];
        let scan = FunnelScan {
            annotations: &ann,
            hits: &hits,
            candidates: &cands,
            detections: &[],
        };
        let got = last_stages(&scan, Unit::Leg, wedge());
        use Stage::*;
        assert_eq!(
            got,
            vec![
                Some(Visible),
                Some(Candidate),
                Some(PNew),
                Some(RuleFires),
                None,
                Some(InWindow)
            ]
        );
    }

    #[test]
    fn matching_is_the_scoring_one_to_one() {
        // Two legs 0.2 m apart and one detection between them: one is matched, the other
        // (with no end point, no candidate) stays in the window. A detection 0.35 m away
        // matches nothing.
        let ann = [[2.0, 0.1], [2.0, -0.1], [3.0, 0.0]];
        let dets = [[2.0, 0.08], [3.35, 0.0]];
        let scan = FunnelScan {
            annotations: &ann,
            detections: &dets,
            ..Default::default()
        };
        let got = last_stages(&scan, Unit::Leg, wedge());
        let matched = got.iter().filter(|s| **s == Some(Stage::Matched)).count();
        assert_eq!(matched, 1);
        assert_eq!(got[0], Some(Stage::Matched));
        assert_eq!(got[2], Some(Stage::InWindow));
        // A detection outside the wedge (5.2 m) matches no leg, even at 0.2 m of it.
        let ann = [[4.9, 0.0]];
        let dets = [[5.1, 0.0]];
        let scan = FunnelScan {
            annotations: &ann,
            detections: &dets,
            ..Default::default()
        };
        assert_eq!(
            last_stages(&scan, Unit::Leg, wedge()),
            vec![Some(Stage::InWindow)]
        );
    }

    #[test]
    fn people_merge_legs_and_use_wider_radii() {
        // Two leg detections 0.3 m apart merge into one person at (2, 0), matched to the
        // person annotated at (2, 0.3); a candidate 0.45 m from the second person is its
        // (0.5 m for people).
        let ann = [[2.0, 0.3], [4.0, 0.0]];
        let dets = [[2.0, 0.15], [2.0, -0.15]];
        let cands = [cand(4.45, 0.0, 0.1, 0.0)];
        let scan = FunnelScan {
            annotations: &ann,
            hits: &[],
            candidates: &cands,
            detections: &dets,
        };
        assert_eq!(
            last_stages(&scan, Unit::Person, Wedge::unlimited(wedge().window)),
            vec![Some(Stage::Matched), Some(Stage::Candidate)]
        );
        // As legs: the first detection is 0.15 m from (2, 0.3); the candidate is beyond 0.3 m.
        assert_eq!(
            last_stages(&scan, Unit::Leg, wedge()),
            vec![Some(Stage::Matched), Some(Stage::InWindow)]
        );
    }

    #[test]
    fn counts_per_stage_by_hand() {
        let mut f = Funnel::new(Unit::Leg, wedge());
        // Scan 0: a matched leg and one outside; scan 1: a leg visible only (three end points
        // beside it), and one with nothing near.
        let b = 20.0f64.to_radians();
        f.add(&FunnelScan {
            annotations: &[[1.0, 0.0], [b.cos(), b.sin()]],
            detections: &[[1.0, 0.0]],
            ..Default::default()
        });
        f.add(&FunnelScan {
            annotations: &[[2.0, 0.0], [3.0, 0.0]],
            hits: &[[2.0, 0.0], [2.0, 0.1], [2.1, 0.0]],
            ..Default::default()
        });
        let r = f.report();
        assert_eq!(r.annotations, 4);
        let reached: Vec<usize> = r.stages.iter().map(|s| s.reached).collect();
        let lost: Vec<usize> = r.stages.iter().map(|s| s.lost).collect();
        assert_eq!(reached, vec![3, 2, 1, 1, 1, 1]);
        assert_eq!(lost, vec![1, 1, 1, 0, 0, 0]);
        assert!((r.stages[0].share - 0.75).abs() < 1e-12);
        // Equal losses: the first stage is named.
        assert_eq!(r.most_lost_at, Some("in_window"));
        let t = r.table();
        assert!(t.contains("most lost at: in_window (1 of 4)"), "{t}");
        assert!(t.contains("rule_fires"), "{t}");
        let v = serde_json::to_value(&r).unwrap();
        assert_eq!(v["unit"], "leg");
        assert_eq!(v["stages"][5]["name"], "matched");
        assert_eq!(
            Funnel::new(Unit::Person, wedge()).report().most_lost_at,
            None
        );
    }
}
