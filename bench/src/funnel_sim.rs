//! The funnel ([`crate::funnel`]) on a simulation, `qftr eval --scenario S --funnel`: every
//! walking person in range of every scan the data set samples (the people
//! [`crate::person_sim::person_levels`] scores), in the robot's frame, followed to the furthest
//! stage it reaches, with the [`Cause`] of each loss read from the simulator's truth:
//! - [`Cause::Merged`] first: another person (walking or standing) within [`MERGE_M`];
//! - a person not visible is [`Cause::OutOfView`] when no leg lies in a laser's field of view
//!   outside its blocked sector, else [`Cause::Occluded`] when a beam through one of its legs
//!   ends on something nearer, else [`Cause::TooFar`] when no leg spans [`MIN_HITS`] beams or it lies
//!   beyond every laser's reach, else [`Cause::NoEcho`];
//! - a visible person lost later is [`Cause::TooFar`] beyond the perception's `max_range_m`,
//!   else [`Cause::Detector`].

use crate::funnel::{
    Candidate, Cause, Funnel, FunnelReport, FunnelScan, MIN_HITS, Stage, Unit, scan_hits,
};
use crate::legs::Wedge;
use crate::person::{MERGE_M, Window};
use crate::person_sim::{PersonLevelError, SimRun};
use qftr_core::features::dist;
use qftr_core::method::KnowledgeBase;
use qftr_core::scan::{LaserScan, Pose2, Reading};
use qftr_scenarios::Scenario;
use qftr_sim::{BeamLabel, Frame, PersonTruth};

/// The funnel of `kb` on a simulation of `s` with `seed`, with the cause of every loss.
pub fn funnel_simulation(
    s: &Scenario,
    seed: u64,
    kb: &KnowledgeBase,
) -> Result<FunnelReport, PersonLevelError> {
    let run = SimRun::new(s, seed, kb)?;
    let rig = Rig {
        mounts: run.sim.rig().iter().map(|m| m.pose()).collect(),
        reach_m: run.sim.lasers().iter().map(|l| l.max_range).collect(),
        blocked: run.sim.lasers().iter().map(|l| l.blocked).collect(),
        max_range_m: f64::from(run.perception.params().max_range_m),
    };
    let all = Window {
        min: -std::f64::consts::PI,
        max: std::f64::consts::PI,
    };
    let mut funnel = Funnel::new(Unit::Person, Wedge::unlimited(all));
    run.each_sampled(s, kb, |f, patterns, detected, scored| {
        // Patterns are in the odometry frame, people in the world: both to the robot's.
        let from_odom = f.odom.inverse();
        let candidates: Vec<Candidate> = patterns
            .iter()
            .map(|p| Candidate {
                xy: from_odom.transform_point(p.odom_xy),
                best_pnew: p.best_summary().average_pnew,
                dof: kb.best(p).0,
            })
            .collect();
        let detections: Vec<[f64; 2]> = patterns
            .iter()
            .zip(detected)
            .filter(|(_, d)| **d)
            .map(|(p, _)| from_odom.transform_point(p.odom_xy))
            .collect();
        let hits: Vec<[f64; 2]> = f
            .scans
            .iter()
            .flat_map(|scan| {
                let mount = rig.mounts[scan.laser];
                scan_hits(scan)
                    .into_iter()
                    .map(move |h| mount.transform_point(h))
            })
            .collect();
        let people: Vec<(&PersonTruth, [f64; 2])> = scored.people(f).collect();
        let annotations: Vec<[f64; 2]> = people.iter().map(|p| p.1).collect();
        let scan = FunnelScan {
            annotations: &annotations,
            hits: &hits,
            candidates: &candidates,
            detections: &detections,
        };
        funnel.add_with_causes(&scan, |i, last| rig.cause(f, people[i].0, last));
    })?;
    Ok(funnel.report())
}

/// What the causes need of the rig and the perception.
struct Rig {
    /// Each laser's mounting, in the robot's frame.
    mounts: Vec<Pose2>,
    /// Each laser's maximum range, metres.
    reach_m: Vec<f64>,
    /// Each laser's blocked sector, radians in its frame.
    blocked: Vec<Option<(f64, f64)>>,
    /// The perception's range limit for candidates (0: none), metres.
    max_range_m: f64,
}

/// How the lasers of one frame saw a person's legs.
#[derive(Debug, Default, PartialEq)]
struct LegView {
    /// Some leg lies in a laser's field of view, outside its blocked sector.
    in_view: bool,
    /// A beam through one of its legs ended on something nearer (not the person).
    occluded: bool,
    /// The most beams one leg spans, over legs and lasers.
    most_beams: usize,
    /// Some laser reaches it (its nearest leg within that laser's maximum range).
    in_reach: bool,
    /// The distance from the nearest laser to the person's centre, metres.
    nearest_m: f64,
}

impl Rig {
    /// Why `p`, whose last stage in frame `f` is `last` (not `matched`), is lost.
    fn cause(&self, f: &Frame, p: &PersonTruth, last: Stage) -> Cause {
        let crowded = f
            .people
            .iter()
            .any(|o| o.id != p.id && dist(o.position, p.position) < MERGE_M);
        if crowded {
            return Cause::Merged;
        }
        let view = self.view(f, p);
        if last == Stage::InWindow {
            if !view.in_view {
                Cause::OutOfView
            } else if view.occluded {
                Cause::Occluded
            } else if view.most_beams < MIN_HITS || !view.in_reach {
                Cause::TooFar
            } else {
                Cause::NoEcho
            }
        } else if self.max_range_m > 0.0 && view.nearest_m > self.max_range_m {
            Cause::TooFar
        } else {
            Cause::Detector
        }
    }

    /// How the lasers of `f` saw `p`'s legs (each laser the cross-sections at its height).
    fn view(&self, f: &Frame, p: &PersonTruth) -> LegView {
        let mut v = LegView {
            nearest_m: f64::INFINITY,
            ..LegView::default()
        };
        for (scan, labels) in f.scans.iter().zip(&f.labels) {
            let k = scan.laser;
            let laser = f.true_pose.compose(&self.mounts[k]);
            let centre = laser.inverse_transform_point(p.position);
            v.nearest_m = v.nearest_m.min(centre[0].hypot(centre[1]));
            for leg in p.legs.iter().filter(|l| usize::from(l.laser) == k) {
                let [x, y] = laser.inverse_transform_point(leg.position);
                let d = x.hypot(y);
                v.in_reach |= d - leg.radius <= self.reach_m[k];
                let bearing = y.atan2(x);
                let last = scan.angle_min
                    + scan.angle_increment * scan.ranges.len().saturating_sub(1) as f64;
                let blocked = self.blocked[k].is_some_and(|(lo, hi)| (lo..=hi).contains(&bearing));
                v.in_view |= (scan.angle_min..=last).contains(&bearing) && !blocked;
                let beams = spanned(scan, bearing, (leg.radius / d).min(1.0).asin());
                v.most_beams = v.most_beams.max(beams.len());
                v.occluded |= beams.into_iter().any(|i| {
                    let own = matches!(labels.get(i), Some(BeamLabel::Leg { person, .. }) if *person == p.id);
                    !own && matches!(scan.reading(i), Reading::Hit(r) if f64::from(r) < d - leg.radius)
                });
            }
        }
        v
    }
}

/// The beams of `scan` whose bearings lie within `half` of `bearing` (laser frame, radians).
fn spanned(scan: &LaserScan, bearing: f64, half: f64) -> std::ops::Range<usize> {
    if !(bearing.is_finite() && half.is_finite()) {
        return 0..0;
    }
    let n = scan.ranges.len();
    let at = |a: f64| (a - scan.angle_min) / scan.angle_increment;
    let lo = at(bearing - half).ceil().max(0.0);
    let hi = (at(bearing + half).floor() + 1.0).min(n as f64);
    if lo < hi {
        lo as usize..hi as usize
    } else {
        0..0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use qftr_sim::LegTruth;

    /// A laser at the origin facing +x, 181 beams of 1 degree over -90..90 degrees, every
    /// beam reading `ranges`.
    fn scan(ranges: Vec<f32>) -> LaserScan {
        LaserScan {
            laser: 0,
            timestamp: 0.0,
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: 1f64.to_radians(),
            range_min: 0.05,
            range_max: 10.0,
            ranges,
        }
    }

    fn person(id: u32, x: f64, y: f64) -> PersonTruth {
        let leg = |leg: u8, dy: f64| LegTruth {
            leg,
            laser: 0,
            position: [x, y + dy],
            radius: 0.06,
        };
        PersonTruth {
            id,
            group: id,
            position: [x, y],
            velocity: [1.0, 0.0],
            standing: false,
            legs: vec![leg(0, 0.1), leg(1, -0.1)],
            stop: None,
            carried: None,
        }
    }

    fn frame(ranges: Vec<f32>, labels: Vec<BeamLabel>, people: Vec<PersonTruth>) -> Frame {
        Frame {
            index: 0,
            time: 0.0,
            scans: vec![scan(ranges)],
            labels: vec![labels],
            odom: Pose2::new(0.0, 0.0, 0.0),
            true_pose: Pose2::new(0.0, 0.0, 0.0),
            people,
        }
    }

    fn rig() -> Rig {
        Rig {
            mounts: vec![Pose2::new(0.0, 0.0, 0.0)],
            reach_m: vec![10.0],
            blocked: vec![Some((-1.5, -1.0))],
            max_range_m: 5.0,
        }
    }

    #[test]
    fn spanned_beams_by_hand() {
        let s = scan(vec![10.0; 181]);
        // Bearing 0 is beam 90; +-2.5 degrees spans beams 88..=92.
        assert_eq!(spanned(&s, 0.0, 2.5f64.to_radians()), 88..93);
        // Off the field of view: clamped, then empty.
        assert_eq!(spanned(&s, -1.6, 0.02), 0..0);
        assert_eq!(spanned(&s, f64::NAN, 0.1), 0..0);
    }

    #[test]
    fn each_cause_by_hand() {
        let r = rig();
        // A person 2 m ahead: each leg (0.06 m at 2 m) spans beams of +-1.7 degrees, 3 beams.
        let p = person(1, 2.0, 0.0);
        let nothing = vec![BeamLabel::Nothing; 181];
        // Every beam reads 10 m (no echo from the legs): in view, wide enough, not occluded.
        let f = frame(vec![10.0; 181], nothing.clone(), vec![p.clone()]);
        assert_eq!(r.cause(&f, &p, Stage::InWindow), Cause::NoEcho);
        // A wall 1 m ahead across the front: occluded.
        let f = frame(vec![1.0; 181], vec![BeamLabel::Wall; 181], vec![p.clone()]);
        assert_eq!(r.cause(&f, &p, Stage::InWindow), Cause::Occluded);
        // Beams that end on its own legs do not occlude it.
        let own = vec![BeamLabel::Leg { person: 1, leg: 0 }; 181];
        let f = frame(vec![1.95; 181], own, vec![p.clone()]);
        assert_eq!(r.cause(&f, &p, Stage::InWindow), Cause::NoEcho);
        // At 8 m a leg spans fewer than 3 beams: too far; visible there, beyond the
        // perception's 5 m: too far; at 2 m, visible and lost: the detector.
        let far = person(1, 8.0, 0.0);
        let f = frame(vec![10.0; 181], nothing.clone(), vec![far.clone()]);
        assert_eq!(r.cause(&f, &far, Stage::InWindow), Cause::TooFar);
        assert_eq!(r.cause(&f, &far, Stage::Candidate), Cause::TooFar);
        let f = frame(vec![10.0; 181], nothing.clone(), vec![p.clone()]);
        assert_eq!(r.cause(&f, &p, Stage::PNew), Cause::Detector);
        // Behind the laser, or in its blocked sector (-1.5..-1 rad): out of view.
        let behind = person(1, -2.0, 0.0);
        let f = frame(vec![10.0; 181], nothing.clone(), vec![behind.clone()]);
        assert_eq!(r.cause(&f, &behind, Stage::InWindow), Cause::OutOfView);
        let a = -1.2f64;
        let hidden = person(1, 2.0 * a.cos(), 2.0 * a.sin());
        let f = frame(vec![10.0; 181], nothing.clone(), vec![hidden.clone()]);
        assert_eq!(r.cause(&f, &hidden, Stage::InWindow), Cause::OutOfView);
        // A neighbour 0.4 m away: merged, whatever the stage.
        let n = person(2, 2.0, 0.4);
        let f = frame(
            vec![1.0; 181],
            vec![BeamLabel::Wall; 181],
            vec![p.clone(), n],
        );
        assert_eq!(r.cause(&f, &p, Stage::InWindow), Cause::Merged);
        assert_eq!(r.cause(&f, &p, Stage::RuleFires), Cause::Merged);
    }
}
