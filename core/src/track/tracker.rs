//! The people tracker: leg detections paired into people, one constant-velocity Kalman filter
//! per person in the odometry frame, global nearest-neighbour association on the Mahalanobis
//! distance, confirmation after M hits in N scans, deletion after misses, and no track
//! started on long-occupied cells (with `still_start_hits`, a track there is confirmed only
//! after that many hits in a row: people standing from the start, for the target `people`). It follows the structure of Leigh et al.'s leg_tracker
//! (ICRA 2015), with a global assignment in place of its greedy one.
//!
//! Deterministic: tracks are kept in creation order, ids count up from 1 and are never
//! reused, pairing and assignment break ties by index.

use super::associate::assign_gated;
use super::kalman::Kalman;
use super::params::{TrackParamsError, TrackerParams};
use serde::Serialize;

/// One leg (or person-sized blob) detected at an instant, odometry frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegDetection {
    /// Centre, metres, odometry frame.
    pub odom_xy: [f64; 2],
    /// Whether it lies on a long-occupied cell ([`super::occupancy::occupied_long`]): it
    /// may update a track but starts none.
    pub static_cell: bool,
}

/// A person made of one or two legs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PersonDetection {
    /// Centre (mean of the legs), metres, odometry frame.
    pub odom_xy: [f64; 2],
    /// Legs it is made of (1 or 2).
    pub legs: u8,
    /// Whether any of its legs lies on a long-occupied cell.
    pub static_cell: bool,
}

/// Pairs legs closer than `pair_m` into people, closest pairs first (ties by index); the
/// legs left over are people alone. People come in order of their first leg.
pub fn pair_legs(legs: &[LegDetection], pair_m: f64) -> Vec<PersonDetection> {
    let n = legs.len();
    let d = |i: usize, j: usize| {
        let (a, b) = (legs[i].odom_xy, legs[j].odom_xy);
        (a[0] - b[0]).hypot(a[1] - b[1])
    };
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let dij = d(i, j);
            if dij < pair_m {
                pairs.push((dij, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut partner: Vec<Option<usize>> = vec![None; n];
    for (_, i, j) in pairs {
        if partner[i].is_none() && partner[j].is_none() {
            partner[i] = Some(j);
            partner[j] = Some(i);
        }
    }
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        match partner[i] {
            Some(j) if j < i => {}
            Some(j) => {
                let (a, b) = (legs[i].odom_xy, legs[j].odom_xy);
                out.push(PersonDetection {
                    odom_xy: [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0],
                    legs: 2,
                    static_cell: legs[i].static_cell || legs[j].static_cell,
                });
            }
            None => out.push(PersonDetection {
                odom_xy: legs[i].odom_xy,
                legs: 1,
                static_cell: legs[i].static_cell,
            }),
        }
    }
    out
}

/// One track.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Identity, from 1, never reused.
    pub id: u64,
    /// The person's state.
    pub kf: Kalman,
    /// Bit `k` set: detected `k` scans ago (bit 0: the last scan).
    pub hit_mask: u64,
    /// Scans since the track started (1 on its first scan).
    pub age: usize,
    /// Scans in a row without a detection.
    pub misses: usize,
    /// Whether it reached `confirm_hits` of `confirm_window` (and `confirm_travel_m`).
    pub confirmed: bool,
    /// Where it started (odometry frame).
    pub start: [f64; 2],
    /// It started on a long-occupied cell ([`TrackerParams::still_start_hits`]).
    pub still_start: bool,
}

impl Track {
    /// Distance from where it started to where it is, metres.
    pub fn displacement(&self) -> f64 {
        let p = self.kf.position();
        (p[0] - self.start[0]).hypot(p[1] - self.start[1])
    }
}

/// A reported (confirmed) track.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackOut {
    /// Identity.
    pub id: u64,
    /// Position, metres, odometry frame.
    pub odom_xy: [f64; 2],
    /// Velocity, m/s, odometry frame.
    pub velocity_xy: [f64; 2],
    /// Share of the last `confirm_window` scans with a detection.
    pub confidence: f64,
    /// Scans since it started.
    pub age_scans: usize,
    /// Scans in a row without a detection (it is coasting when > 0).
    pub misses: usize,
    /// Whether the person is walking: its speed is at least [`MOVING_MPS`].
    pub moving: bool,
}

/// A track at least this fast (m/s) is moving, as an annotated person is (0.3 m/s over its
/// 2 s baseline in the scoring of a real log: above the jitter of someone standing).
pub const MOVING_MPS: f64 = 0.3;

/// The tracker.
#[derive(Clone, Debug)]
pub struct Tracker {
    params: TrackerParams,
    tracks: Vec<Track>,
    next_id: u64,
    last_time: Option<f64>,
    scratch: Vec<PersonDetection>,
}

impl Tracker {
    /// A tracker with no track; the settings are checked.
    pub fn new(params: TrackerParams) -> Result<Self, TrackParamsError> {
        params.check()?;
        Ok(Self {
            params,
            tracks: Vec::new(),
            next_id: 1,
            last_time: None,
            scratch: Vec::new(),
        })
    }

    /// Its settings.
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// Every live track (tentative ones included), in creation order.
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    fn window_mask(&self) -> u64 {
        if self.params.confirm_window >= 64 {
            u64::MAX
        } else {
            (1u64 << self.params.confirm_window) - 1
        }
    }

    /// One scan at `time` (seconds) with its leg detections (odometry frame): predict,
    /// pair, associate, update, confirm, delete, start new tracks.
    pub fn update(&mut self, time: f64, legs: &[LegDetection]) {
        let p = &self.params;
        let dt = match self.last_time {
            Some(t0) if time > t0 && (time - t0).is_finite() => time - t0,
            Some(_) => p.fallback_dt,
            None => 0.0,
        };
        if self.last_time.is_none_or(|t0| time > t0) {
            self.last_time = Some(time);
        }
        if dt > 0.0 {
            for t in &mut self.tracks {
                t.kf.predict(dt, p.accel_sd);
                t.kf.clip_speed(p.max_speed);
            }
        }
        let mut people = std::mem::take(&mut self.scratch);
        people.clear();
        people.extend(
            pair_legs(legs, p.pair_m)
                .into_iter()
                .filter(|d| d.odom_xy.iter().all(|v| v.is_finite())),
        );
        let (gate2, gate_m, sd) = (p.gate_mahalanobis2, p.gate_m, p.measurement_sd_m);
        let tracks = &self.tracks;
        let assigned = assign_gated(tracks.len(), people.len(), gate2, |r, c| {
            let (a, b) = (tracks[r].kf.position(), people[c].odom_xy);
            if (a[0] - b[0]).hypot(a[1] - b[1]) > gate_m {
                return None;
            }
            Some(tracks[r].kf.mahalanobis2(b, sd))
        });
        let mut used = vec![false; people.len()];
        let wmask = self.window_mask();
        for (t, a) in self.tracks.iter_mut().zip(&assigned) {
            t.age += 1;
            t.hit_mask <<= 1;
            match a {
                Some(c) => {
                    used[*c] = true;
                    t.kf.update(people[*c].odom_xy, sd);
                    t.kf.clip_speed(p.max_speed);
                    t.hit_mask |= 1;
                    t.misses = 0;
                }
                None => t.misses += 1,
            }
            let window_hits = (t.hit_mask & wmask).count_ones() as usize;
            if t.still_start {
                // Hits in a row: such a track dies at its first miss before confirmation.
                if !t.confirmed && t.misses == 0 && t.age >= p.still_start_hits {
                    t.confirmed = true;
                }
            } else if !t.confirmed
                && window_hits >= p.confirm_hits
                && t.displacement() >= p.confirm_travel_m
            {
                t.confirmed = true;
            }
        }
        let (m, n, max_misses) = (p.confirm_hits, p.confirm_window, p.max_misses);
        self.tracks.retain(|t| {
            if t.confirmed {
                t.misses <= max_misses
            } else if t.still_start {
                t.misses == 0
            } else if t.age < n {
                // Young: it lives while it can still reach M hits in its first N scans.
                let hits = t.hit_mask.count_ones() as usize;
                hits + (n - t.age) >= m
            } else {
                // Waiting to travel: it lives while it keeps M hits in its last N scans.
                (t.hit_mask & wmask).count_ones() as usize >= m
            }
        });
        for (d, used) in people.iter().zip(used) {
            if used || (d.static_cell && p.still_start_hits == 0) {
                continue;
            }
            let mut t = Track {
                id: self.next_id,
                kf: Kalman::new(d.odom_xy, sd, p.initial_velocity_sd),
                hit_mask: 1,
                age: 1,
                misses: 0,
                confirmed: !d.static_cell && m <= 1 && p.confirm_travel_m == 0.0,
                start: d.odom_xy,
                still_start: d.static_cell,
            };
            t.kf.clip_speed(p.max_speed);
            self.next_id += 1;
            self.tracks.push(t);
        }
        self.scratch = people;
    }

    /// The confirmed tracks that have missed at most `report_misses` scans in a row, in
    /// creation order.
    pub fn reported(&self) -> Vec<TrackOut> {
        let wmask = self.window_mask();
        let n = self.params.confirm_window as f64;
        self.tracks
            .iter()
            .filter(|t| t.confirmed && t.misses <= self.params.report_misses)
            .map(|t| TrackOut {
                id: t.id,
                odom_xy: t.kf.position(),
                velocity_xy: t.kf.velocity(),
                confidence: (t.hit_mask & wmask).count_ones() as f64 / n,
                age_scans: t.age,
                misses: t.misses,
                moving: {
                    let [vx, vy] = t.kf.velocity();
                    vx.hypot(vy) >= MOVING_MPS
                },
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn leg(x: f64, y: f64) -> LegDetection {
        LegDetection {
            odom_xy: [x, y],
            static_cell: false,
        }
    }

    #[test]
    fn legs_pair_closest_first() {
        // 0-1 at 0.3 m, 1-2 at 0.2 m: 1 and 2 pair, 0 stays alone; 3 is far.
        let legs = [leg(0.0, 0.0), leg(0.3, 0.0), leg(0.5, 0.0), leg(5.0, 0.0)];
        let p = pair_legs(&legs, 0.5);
        assert_eq!(p.len(), 3);
        assert_eq!(p[0].odom_xy, [0.0, 0.0]);
        assert_eq!(p[0].legs, 1);
        assert!((p[1].odom_xy[0] - 0.4).abs() < 1e-12);
        assert_eq!(p[1].legs, 2);
        assert_eq!(p[2].odom_xy, [5.0, 0.0]);
    }

    fn params() -> TrackerParams {
        TrackerParams {
            confirm_hits: 3,
            confirm_window: 4,
            max_misses: 2,
            report_misses: 2,
            ..Default::default()
        }
    }

    /// A person standing where the grid has long been occupied: no track by default; with
    /// `still_start_hits` 5, confirmed on the fifth hit in a row (never reported before), and a
    /// miss before that ends it; once confirmed it coasts through misses as any track.
    #[test]
    fn a_track_starts_on_a_person_standing_only_with_hits_in_a_row() {
        let still = LegDetection {
            odom_xy: [2.0, 1.0],
            static_cell: true,
        };
        let run = |p: TrackerParams, pattern: &[bool]| {
            let mut tr = Tracker::new(p).unwrap();
            let mut reported = Vec::new();
            for (k, &seen) in pattern.iter().enumerate() {
                let dets: &[LegDetection] = if seen { &[still] } else { &[] };
                tr.update(0.1 * (k + 1) as f64, dets);
                reported.push(tr.reported().len());
            }
            reported
        };
        assert_eq!(run(params(), &[true; 8]), vec![0; 8]);
        let p = TrackerParams {
            still_start_hits: 5,
            ..params()
        };
        assert_eq!(run(p.clone(), &[true; 6]), vec![0, 0, 0, 0, 1, 1]);
        // A miss at the fourth scan: that track ends, the next starts over.
        let seen = [true, true, true, false, true, true, true, true, true];
        assert_eq!(run(p.clone(), &seen), vec![0, 0, 0, 0, 0, 0, 0, 0, 1]);
        // Confirmed, then two misses (max_misses 2): still reported.
        let seen = [true, true, true, true, true, false, false];
        assert_eq!(run(p, &seen), vec![0, 0, 0, 0, 1, 1, 1]);
        assert_eq!(
            TrackerParams::for_target(crate::target::Target::People).still_start_hits,
            super::super::params::PEOPLE_STILL_START_HITS
        );
        assert_eq!(
            TrackerParams::for_target(crate::target::Target::Moving),
            TrackerParams::default()
        );
    }

    /// A person walking past: confirmed on the third hit, carried through a one-scan gap,
    /// deleted after `max_misses` misses; a lone false detection never confirms.
    #[test]
    fn life_of_a_track() {
        let mut tr = Tracker::new(params()).unwrap();
        let mut t = 0.0;
        let mut step = |tr: &mut Tracker, dets: &[LegDetection]| {
            t += 0.1;
            tr.update(t, dets);
        };
        step(&mut tr, &[leg(1.0, 0.0), leg(1.2, 0.1), leg(4.0, 4.0)]);
        assert_eq!(tr.tracks().len(), 2);
        assert!(tr.reported().is_empty());
        step(&mut tr, &[leg(1.1, 0.0), leg(1.3, 0.1)]);
        assert!(tr.reported().is_empty());
        step(&mut tr, &[leg(1.2, 0.0), leg(1.4, 0.1)]);
        let r = tr.reported();
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].id, 1);
        assert_eq!(r[0].age_scans, 3);
        // The false detection (id 2) had 1 hit in 3 scans of a window of 4: deleted.
        assert_eq!(tr.tracks().len(), 1);
        // Occlusion of one scan: still reported, coasting forward.
        step(&mut tr, &[]);
        let r = tr.reported();
        assert_eq!((r.len(), r[0].misses), (1, 1));
        assert!(r[0].velocity_xy[0] > 0.2, "{:?}", r[0].velocity_xy);
        step(&mut tr, &[leg(1.4, 0.0), leg(1.6, 0.1)]);
        assert_eq!(tr.reported()[0].misses, 0);
        assert_eq!(tr.reported()[0].id, 1);
        for _ in 0..3 {
            step(&mut tr, &[]);
        }
        assert!(tr.tracks().is_empty());
        // A new person gets a new id.
        step(&mut tr, &[leg(0.0, 0.0)]);
        assert_eq!(tr.tracks()[0].id, 3);
    }

    /// With `confirm_travel_m`, a detection that stays put is never confirmed (it stays
    /// tentative while detected), a walker is, once 0.5 m from where it started.
    #[test]
    fn confirmation_waits_for_travel() {
        let p = TrackerParams {
            confirm_travel_m: 0.5,
            ..params()
        };
        let mut tr = Tracker::new(p).unwrap();
        for k in 0..12 {
            let x = 1.0 + 0.1 * k as f64;
            tr.update(k as f64 * 0.1, &[leg(x, 0.0), leg(5.0, 5.0)]);
            let r = tr.reported();
            let moved = tr.tracks()[0].displacement();
            assert_eq!(
                r.iter().any(|t| t.id == 1),
                moved >= 0.5,
                "scan {k}: {moved}"
            );
            assert!(r.iter().all(|t| t.id != 2));
        }
        assert_eq!(tr.reported().len(), 1);
        assert_eq!(tr.tracks().len(), 2);
    }

    #[test]
    fn static_cells_start_no_track() {
        let mut tr = Tracker::new(params()).unwrap();
        let d = LegDetection {
            odom_xy: [1.0, 1.0],
            static_cell: true,
        };
        for k in 0..5 {
            tr.update(k as f64 * 0.1, &[d]);
        }
        assert!(tr.tracks().is_empty());
    }

    proptest! {
        /// On any stream of detections: ids are never reused and increase with creation, and
        /// a reported track has had at least M hits within some window of N scans.
        #[test]
        fn ids_never_reused_and_confirmation_needs_m_hits(
            scans in proptest::collection::vec(
                proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 0..5), 1..40),
        ) {
            let p = params();
            let mut tr = Tracker::new(p.clone()).unwrap();
            let mut seen_ids: Vec<u64> = Vec::new();
            let mut hits: std::collections::BTreeMap<u64, Vec<bool>> = Default::default();
            for (k, s) in scans.iter().enumerate() {
                let legs: Vec<_> = s.iter().map(|&(x, y)| leg(x, y)).collect();
                let before: Vec<u64> = tr.tracks().iter().map(|t| t.id).collect();
                tr.update(k as f64 * 0.13, &legs);
                for t in tr.tracks() {
                    if !before.contains(&t.id) {
                        // A new id is larger than every id seen so far.
                        prop_assert!(seen_ids.iter().all(|&i| i < t.id));
                        seen_ids.push(t.id);
                    }
                    hits.entry(t.id).or_default().push(t.misses == 0);
                }
                for r in tr.reported() {
                    let h = &hits[&r.id];
                    let ok = h.windows(p.confirm_window.min(h.len())).any(|w| {
                        w.iter().filter(|&&b| b).count() >= p.confirm_hits
                    });
                    prop_assert!(ok, "track {} reported with hits {:?}", r.id, h);
                }
                // Ids of live tracks are distinct and in creation order.
                let ids: Vec<u64> = tr.tracks().iter().map(|t| t.id).collect();
                prop_assert!(ids.windows(2).all(|w| w[0] < w[1]));
            }
        }

        /// Same input, same output.
        #[test]
        fn deterministic(
            scans in proptest::collection::vec(
                proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 0..5), 1..20),
        ) {
            let run = || {
                let mut tr = Tracker::new(params()).unwrap();
                let mut out = Vec::new();
                for (k, s) in scans.iter().enumerate() {
                    let legs: Vec<_> = s.iter().map(|&(x, y)| leg(x, y)).collect();
                    tr.update(k as f64 * 0.1, &legs);
                    out.push(tr.reported());
                }
                out
            };
            prop_assert_eq!(run(), run());
        }
    }
}
