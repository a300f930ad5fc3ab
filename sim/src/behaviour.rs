//! What people do besides walking from one end of the hall to the other (issue 11): groups
//! that stop and talk standing in a ring (Kendon's F-formation: members face a shared centre,
//! about 0.7 m apart), people who stop alone, shift their weight from leg to leg, turn and
//! walk on; children (shorter, thinner legs closer together, slower: step frequency scales
//! with the inverse square root of leg length, the Froude-number similarity of walking);
//! long coats and skirts, which at scan heights between their hem and the hip wrap both legs
//! into one wide blob that moves with the legs; and trolleys pushed ahead or cases pulled
//! behind (moving objects: the paper's Sec. I counts "people ... carrying baggage" among
//! them, so their beams are labelled as the person's, `BeamLabel::Leg { leg: 2 }`).
//!
//! Every share in `[crowd]` defaults to 0, and nothing here draws from the crowd's random
//! stream: with the shares at 0 a scene is the one it was before these keys existed.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::config::CrowdConfig;
use crate::frame::{CarriedKind, Stop};
use crate::geom::{Shape2, add, norm, rotate, scale, sub};

/// Half extents (along the walking direction, across), height band, and centre offset from
/// the body (forward, left) of a carried object, metres.
pub(crate) fn carried_geometry(kind: CarriedKind) -> ([f64; 2], [f64; 2], [f64; 2]) {
    match kind {
        CarriedKind::Trolley => ([0.35, 0.225], [0.1, 1.0], [0.25 + 0.35, 0.0]),
        CarriedKind::Case => ([0.2, 0.125], [0.05, 0.65], [-0.75, -0.15]),
    }
}

/// The carried object's cross-section for a body at `pos` heading `heading` (unit), `None`
/// when a plane at `z` does not cut it.
pub(crate) fn carried_shape(
    kind: CarriedKind,
    pos: [f64; 2],
    heading: [f64; 2],
    z: f64,
) -> Option<Shape2> {
    let (half, band, off) = carried_geometry(kind);
    if z < band[0] || z > band[1] {
        return None;
    }
    let left = [-heading[1], heading[0]];
    Some(Shape2::Box {
        center: add(pos, add(scale(heading, off[0]), scale(left, off[1]))),
        half,
        yaw: heading[1].atan2(heading[0]),
    })
}

/// Cloth slack around the legs of a coat or skirt, metres.
const COAT_SLACK: f64 = 0.03;

/// The blob a coat or skirt makes of two leg cross-sections `a` and `b` of radius `r`: a box
/// around both, along the line joining them, `COAT_SLACK` wider on every side.
pub(crate) fn coat_blob(a: [f64; 2], b: [f64; 2], r: f64) -> Shape2 {
    let d = sub(b, a);
    let len = norm(d);
    let yaw = if len > 1e-9 { d[1].atan2(d[0]) } else { 0.0 };
    Shape2::Box {
        center: scale(add(a, b), 0.5),
        half: [len / 2.0 + r + COAT_SLACK, r + COAT_SLACK],
        yaw,
    }
}

/// A person's body: hip height, leg spacing, leg radius at 40 cm, the smallest leg radius and
/// a factor on the step frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Build {
    pub(crate) hip_height: f64,
    pub(crate) leg_spacing: f64,
    pub(crate) leg_radius_40: f64,
    pub(crate) min_radius: f64,
    pub(crate) freq_scale: f64,
}

/// Hip height of the adults whose step frequency is the crowd's formula's, metres.
const ADULT_HIP: f64 = 0.9;

impl Build {
    /// An adult drawn as the crowd always drew one (hip, spacing, radius, in that order).
    pub(crate) fn adult(rng: &mut ChaCha8Rng) -> Self {
        Build {
            hip_height: rng.random_range(0.85..0.95),
            leg_spacing: rng.random_range(0.2..0.3),
            leg_radius_40: rng.random_range(0.05..0.07),
            min_radius: 0.03,
            freq_scale: 1.0,
        }
    }

    /// A child of 5-10 years: hip 0.55-0.7 m, legs 12-18 cm apart, 3.5-4.5 cm radius at
    /// 40 cm; steps `sqrt(0.9 / hip)` times as often as an adult at the same speed.
    pub(crate) fn child(rng: &mut ChaCha8Rng) -> Self {
        let hip_height = rng.random_range(0.55..0.7);
        Build {
            hip_height,
            leg_spacing: rng.random_range(0.12..0.18),
            leg_radius_40: rng.random_range(0.035..0.045),
            min_radius: 0.02,
            freq_scale: (ADULT_HIP / hip_height).sqrt(),
        }
    }

    /// Leg radius at height `z` (grows 5 mm per 10 cm), `None` at or above the hip.
    pub(crate) fn leg_radius(&self, z: f64) -> Option<f64> {
        (z < self.hip_height)
            .then(|| (self.leg_radius_40 + 0.05 * (z - 0.4)).clamp(self.min_radius, 0.1))
    }
}

/// Children walk this fraction of the speed drawn for adults (and their group with them).
pub(crate) const CHILD_SPEED: f64 = 0.75;

/// What the behaviour stream decides for a new person: child or adult, coat hem height,
/// carried object.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Traits {
    pub(crate) child: bool,
    /// Height of a long coat's or skirt's hem, metres (`None`: legs seen apart).
    pub(crate) coat_hem: Option<f64>,
    pub(crate) carried: Option<CarriedKind>,
}

/// Draws with probability `p`, drawing nothing when `p` is 0 (so that scenes without the key
/// stay as they were).
pub(crate) fn chance(rng: &mut ChaCha8Rng, p: f64) -> bool {
    p > 0.0 && rng.random_bool(p.min(1.0))
}

/// The traits of a new person; `alone` walkers may push a trolley or pull a case.
pub(crate) fn draw_traits(cfg: &CrowdConfig, rng: &mut ChaCha8Rng, alone: bool) -> Traits {
    let child = chance(rng, cfg.children_share);
    // Long coats and skirts on adults: hems from mid-calf to ankle.
    let coat_hem = (!child && chance(rng, cfg.coat_share)).then(|| rng.random_range(0.1..0.45));
    let carried = (alone && !child && chance(rng, cfg.trolley_share)).then(|| {
        if rng.random_bool(0.5) {
            CarriedKind::Trolley
        } else {
            CarriedKind::Case
        }
    });
    Traits {
        child,
        coat_hem,
        carried,
    }
}

/// A stop a group will make on its way.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct StopPlan {
    pub(crate) kind: Stop,
    /// How long it lasts, seconds.
    pub(crate) duration_s: f64,
    /// Whether a pausing walker turns back when it walks on.
    pub(crate) turn_back: bool,
}

/// Draws whether a group of `size` stops on its way: groups of 2 or more talk
/// (`talk_share`), walkers alone pause (`pause_share`).
pub(crate) fn draw_stop(cfg: &CrowdConfig, rng: &mut ChaCha8Rng, size: usize) -> Option<StopPlan> {
    if size >= 2 && chance(rng, cfg.talk_share) {
        Some(StopPlan {
            kind: Stop::Talking,
            duration_s: rng.random_range(cfg.talk_min_s..=cfg.talk_max_s),
            turn_back: false,
        })
    } else if size == 1 && chance(rng, cfg.pause_share) {
        Some(StopPlan {
            kind: Stop::Pausing,
            duration_s: rng.random_range(cfg.pause_min_s..=cfg.pause_max_s),
            turn_back: rng.random_bool(0.3),
        })
    } else {
        None
    }
}

/// Spacing of neighbours in a talking ring, metres.
const RING_SPACING: f64 = 0.75;

/// Radius of a talking ring of `n` people: neighbours `RING_SPACING` apart (two people face
/// each other at that distance).
pub(crate) fn ring_radius(n: usize) -> f64 {
    if n <= 2 {
        RING_SPACING / 2.0
    } else {
        RING_SPACING / (2.0 * (std::f64::consts::PI / n as f64).sin())
    }
}

/// Places of a ring of members at `positions` around `center`: member `i` gets the place at
/// the angle of its rank around the centre, so nobody crosses the ring to reach theirs.
pub(crate) fn ring_places(center: [f64; 2], positions: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let n = positions.len();
    let r = ring_radius(n);
    let angle = |p: [f64; 2]| {
        let d = sub(p, center);
        d[1].atan2(d[0])
    };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| angle(positions[a]).total_cmp(&angle(positions[b])));
    let start = order.first().map_or(0.0, |&i| angle(positions[i]));
    let mut out = vec![center; n];
    for (rank, &i) in order.iter().enumerate() {
        let a = start + rank as f64 * std::f64::consts::TAU / n as f64;
        out[i] = add(center, rotate([r, 0.0], a));
    }
    out
}

/// Weight shifting while standing: how far the unloaded foot sits ahead of its neutral
/// place `t` seconds into a stop, metres. The weight moves to the other leg every `period`
/// seconds; the unloaded knee bends and its foot eases forward up to `reach` and back.
pub(crate) fn weight_shift(t: f64, period: f64, reach: f64) -> (usize, f64) {
    let k = (t / period).floor();
    let leg = (k as i64).rem_euclid(2) as usize;
    let u = t / period - k;
    (leg, reach * (std::f64::consts::PI * u).sin().powi(2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn ring_members_stand_apart_on_a_circle_around_the_centre() {
        assert!((ring_radius(2) - 0.375).abs() < 1e-12);
        // Six around a hexagon: the side equals the radius.
        assert!((ring_radius(6) - 0.75).abs() < 1e-12);
        let c = [5.0, 3.0];
        let at = [[6.0, 3.0], [5.0, 4.0], [4.0, 3.0], [5.0, 2.0]];
        let places = ring_places(c, &at);
        for (p, q) in places.iter().zip(&at) {
            assert!((norm(sub(*p, c)) - ring_radius(4)).abs() < 1e-9);
            // Each member's place lies on its own side of the centre.
            assert!(
                crate::geom::dot(sub(*p, c), sub(*q, c)) > 0.0,
                "{p:?} {q:?}"
            );
        }
    }

    #[test]
    fn weight_moves_from_leg_to_leg() {
        assert_eq!(weight_shift(0.0, 2.0, 0.06), (0, 0.0));
        let (leg, x) = weight_shift(1.0, 2.0, 0.06);
        assert_eq!(leg, 0);
        assert!((x - 0.06).abs() < 1e-12);
        assert_eq!(weight_shift(3.0, 2.0, 0.06).0, 1);
    }

    #[test]
    fn a_coat_wraps_both_legs() {
        let b = coat_blob([0.0, 0.0], [0.3, 0.0], 0.06);
        let Shape2::Box { center, half, yaw } = b else {
            panic!()
        };
        assert_eq!(center, [0.15, 0.0]);
        assert!((half[0] - (0.15 + 0.06 + COAT_SLACK)).abs() < 1e-12);
        assert!((half[1] - 0.09).abs() < 1e-12);
        assert_eq!(yaw, 0.0);
        for p in [[0.0, 0.0], [0.3, 0.0], [0.15, 0.05]] {
            assert!(b.distance(p).0 <= 0.0, "{p:?} outside");
        }
    }

    #[test]
    fn trolleys_go_ahead_and_cases_behind() {
        let t = carried_shape(CarriedKind::Trolley, [1.0, 1.0], [0.0, 1.0], 0.4).unwrap();
        assert!(t.center()[1] > 1.5 && (t.center()[0] - 1.0).abs() < 1e-9);
        let c = carried_shape(CarriedKind::Case, [1.0, 1.0], [1.0, 0.0], 0.4).unwrap();
        assert!(c.center()[0] < 0.5 && c.center()[1] < 1.0);
        assert!(carried_shape(CarriedKind::Case, [1.0, 1.0], [1.0, 0.0], 0.7).is_none());
    }

    #[test]
    fn children_are_smaller_and_step_faster() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..50 {
            let c = Build::child(&mut rng);
            let a = Build::adult(&mut rng);
            assert!(c.hip_height < a.hip_height && c.leg_spacing < a.leg_spacing);
            assert!(c.leg_radius(0.4).unwrap() < a.leg_radius(0.4).unwrap());
            assert!(c.freq_scale > 1.1);
            // Above a child's hip the laser sees no leg.
            assert!(c.leg_radius(0.72).is_none());
        }
    }

    fn behaving(crowd: CrowdConfig, seconds: f64) -> crate::SimConfig {
        crate::SimConfig {
            crowd,
            phase: vec![crate::PhaseConfig {
                duration_s: seconds,
                ..crate::PhaseConfig::default()
            }],
            ..crate::SimConfig::default()
        }
    }

    /// Groups stop and talk in a ring, then walk on; walkers alone pause and walk on;
    /// trolleys and cases are seen and labelled as their person's.
    #[test]
    fn groups_talk_in_rings_and_walk_on_and_trolleys_are_seen() {
        let cfg = behaving(
            CrowdConfig {
                people: 12,
                talk_share: 1.0,
                talk_min_s: 3.0,
                talk_max_s: 6.0,
                pause_share: 0.5,
                pause_min_s: 2.0,
                pause_max_s: 4.0,
                trolley_share: 0.5,
                children_share: 0.2,
                ..CrowdConfig::default()
            },
            40.0,
        );
        let mut sim = crate::Simulation::new(&cfg, 4).unwrap();
        let mut talked = std::collections::BTreeMap::<u32, f64>::new();
        let mut walked_on = 0;
        let mut paused = 0;
        let mut carried_beams = 0;
        let mut ring_ok = 0;
        while let Some(f) = sim.next_frame() {
            for l in f.labels.iter().flatten() {
                if matches!(l, crate::BeamLabel::Leg { leg: 2, .. }) {
                    carried_beams += 1;
                }
            }
            for p in &f.people {
                let speed = norm(p.velocity);
                match p.stop {
                    Some(Stop::Talking) => {
                        talked.insert(p.id, f.time);
                        // Still talkers stand within a ring's reach of a group mate.
                        if speed < 0.05 {
                            let near = f.people.iter().any(|q| {
                                q.id != p.id
                                    && q.group == p.group
                                    && norm(sub(q.position, p.position))
                                        < 2.0 * ring_radius(6) + 0.2
                            });
                            assert!(near, "talker {} alone at {:.1} s", p.id, f.time);
                            ring_ok += 1;
                        }
                    }
                    Some(Stop::Pausing) => paused += 1,
                    None => {
                        if talked.get(&p.id).is_some_and(|t| f.time > t + 1.0) && speed > 0.5 {
                            walked_on += 1;
                            talked.remove(&p.id);
                        }
                    }
                }
            }
        }
        assert!(ring_ok > 100, "{ring_ok} still talker frames");
        assert!(walked_on >= 2, "{walked_on} talkers walked on");
        assert!(paused > 10, "{paused} pausing frames");
        assert!(
            carried_beams > 50,
            "{carried_beams} beams on trolleys and cases"
        );
    }

    /// With everybody in a long coat, the rear laser (0.6 m, above every hem) never sees a
    /// right leg on its own: both legs are one blob, labelled as the left.
    #[test]
    fn coats_merge_both_legs_into_one_blob() {
        let cfg = behaving(
            CrowdConfig {
                coat_share: 1.0,
                ..CrowdConfig::default()
            },
            15.0,
        );
        let mut sim = crate::Simulation::new(&cfg, 2).unwrap();
        let (mut left, mut right) = (0, 0);
        while let Some(f) = sim.next_frame() {
            for (scan, labels) in f.scans.iter().zip(&f.labels) {
                for l in labels {
                    if let crate::BeamLabel::Leg { leg, .. } = l {
                        match (scan.laser, leg) {
                            (1, 0) => left += 1,
                            (1, 1) => right += 1,
                            _ => {}
                        }
                    }
                }
            }
        }
        assert!(left > 500, "{left}");
        assert_eq!(right, 0);
    }

    #[test]
    fn zero_shares_draw_nothing() {
        let cfg = CrowdConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let before = rng.get_word_pos();
        assert_eq!(draw_traits(&cfg, &mut rng, true), Traits::default());
        assert_eq!(draw_stop(&cfg, &mut rng, 3), None);
        assert_eq!(rng.get_word_pos(), before);
    }
}
