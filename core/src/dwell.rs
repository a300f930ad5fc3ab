//! A moving object does not dwell: the filter that drops a detection of the target `moving`
//! once one place of the odometry frame has been detected for longer than `dwell_s`
//! (beyond the paper, issue 22).
//!
//! A knowledge base's rules fire on what looks new. Beside a still scanner, furniture with a
//! ragged edge or a shiny face looks a little new now and then, and the rules learned for a
//! still robot accept a small `P_new`, so the same spot is detected again and again, for
//! minutes, while nobody is there. A walking leg is at one spot for one stance, about half a
//! second. The filter keeps, for every place detected, where and when it was first detected
//! and when last; a detection within `dwell_m` of a place first detected more than `dwell_s`
//! before is dropped. A place not detected for `dwell_gap_s` is forgotten. The settings are
//! [`crate::perception::PerceptionParams`]' `dwell_*`, chosen on simulated scenes
//! (docs/dwell.md).

use crate::method::KnowledgeBase;
use crate::pattern::Pattern;

/// Times closer than this are the same time, seconds: a log's stamps written in another
/// format (a CARMEN line's decimal, an MCAP record's nanoseconds) differ in their last bits,
/// and a boundary that falls on a frame must fall the same way for both.
pub const SAME_TIME_S: f64 = 1e-6;

/// The filter's settings: a detection within `radius_m` of a place detected without a break
/// of more than `gap_s` since more than `hold_s` ago is dropped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DwellParams {
    /// The radius of a place, metres.
    pub radius_m: f64,
    /// How long a place may be detected before its detections are dropped, seconds; 0 turns
    /// the filter off.
    pub hold_s: f64,
    /// A place not detected for this long is forgotten, seconds.
    pub gap_s: f64,
}

impl DwellParams {
    /// Whether the filter drops anything at all.
    pub fn is_on(&self) -> bool {
        self.hold_s > 0.0 && self.radius_m > 0.0 && self.gap_s > 0.0
    }
}

/// One place detected: where it was first detected (it does not follow later detections, so
/// a slow walker leaves it), when first and when last.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Place {
    xy: [f64; 2],
    first: f64,
    last: f64,
}

/// The places detected so far (see the module's documentation).
#[derive(Clone, Debug, Default)]
pub struct Dwell {
    params: Option<DwellParams>,
    places: Vec<Place>,
}

impl Dwell {
    /// A filter with `params` (off when `params` is off).
    pub fn new(params: DwellParams) -> Self {
        Self {
            params: params.is_on().then_some(params),
            places: Vec::new(),
        }
    }

    /// The filter of `kb` over its perception settings `params`: on for the target `moving`
    /// (a person standing is what the target `people` also finds).
    pub fn of(kb: &KnowledgeBase, params: &crate::perception::PerceptionParams) -> Self {
        if kb.target.is_moving() {
            Self::new(params.dwell())
        } else {
            Self::default()
        }
    }

    /// Whether the filter drops anything at all.
    pub fn is_on(&self) -> bool {
        self.params.is_some()
    }

    /// Forgets every place (the odometry frame starts again).
    pub fn forget(&mut self) {
        self.places.clear();
    }

    /// Which of one instant's `patterns` (at time `t`) `kb` detects: its rules fire
    /// ([`KnowledgeBase::is_moving`]) and the filter keeps it ([`Dwell::keep`]).
    pub fn detect(&mut self, kb: &KnowledgeBase, t: f64, patterns: &[Pattern]) -> Vec<bool> {
        let fired: Vec<bool> = patterns.iter().map(|p| kb.is_moving(p)).collect();
        let at: Vec<[f64; 2]> = patterns
            .iter()
            .zip(&fired)
            .filter(|(_, f)| **f)
            .map(|(p, _)| p.odom_xy)
            .collect();
        let mut kept = self.keep(t, &at).into_iter();
        fired
            .into_iter()
            .map(|f| f && kept.next().unwrap_or(true))
            .collect()
    }

    /// The detections of one instant at time `t` (odometry frame): whether each is kept. Each
    /// joins the nearest place within the radius (a new place when there is none); it is
    /// dropped when that place was first detected more than `hold_s` before `t`. A time
    /// earlier than the last one seen (a log that goes back) forgets every place.
    pub fn keep(&mut self, t: f64, detections: &[[f64; 2]]) -> Vec<bool> {
        let Some(p) = self.params else {
            return vec![true; detections.len()];
        };
        if !t.is_finite() {
            return vec![true; detections.len()];
        }
        if self.places.iter().any(|q| q.last > t + SAME_TIME_S) {
            self.places.clear();
        }
        self.places.retain(|q| t - q.last <= p.gap_s + SAME_TIME_S);
        let known = self.places.len();
        detections
            .iter()
            .map(|&xy| {
                if !(xy[0].is_finite() && xy[1].is_finite()) {
                    return true;
                }
                let nearest = self.places[..known]
                    .iter()
                    .enumerate()
                    .map(|(i, q)| (i, (q.xy[0] - xy[0]).hypot(q.xy[1] - xy[1])))
                    .filter(|&(_, d)| d <= p.radius_m)
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                match nearest {
                    Some((i, _)) => {
                        let q = &mut self.places[i];
                        q.last = q.last.max(t);
                        t - q.first <= p.hold_s + SAME_TIME_S
                    }
                    None => {
                        self.places.push(Place {
                            xy,
                            first: t,
                            last: t,
                        });
                        true
                    }
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dwell() -> Dwell {
        Dwell::new(DwellParams {
            radius_m: 0.3,
            hold_s: 2.0,
            gap_s: 1.0,
        })
    }

    #[test]
    fn a_place_detected_longer_than_hold_s_is_dropped() {
        let mut d = dwell();
        // 0.0, 0.5, ... 2.0 s kept (2.0 - 0.0 is not more than 2 s); 2.5 s dropped.
        for k in 0..=4 {
            assert_eq!(d.keep(k as f64 * 0.5, &[[1.0, 1.0]]), vec![true], "{k}");
        }
        assert_eq!(d.keep(2.5, &[[1.1, 1.0]]), vec![false]);
        // A detection 0.4 m away is another place.
        assert_eq!(d.keep(3.0, &[[1.0, 1.0], [1.4, 1.0]]), vec![false, true]);
    }

    #[test]
    fn a_walker_leaves_its_place_and_a_gap_forgets_it() {
        let mut d = dwell();
        // 0.5 m/s, detected at 7.5 Hz for 10 s: a new place every 0.3 m, none held 2 s.
        for k in 0..75 {
            let t = k as f64 / 7.5;
            assert_eq!(d.keep(t, &[[0.5 * t, 0.0]]), vec![true], "{t}");
        }
        // A place seen again after more than gap_s starts again.
        let mut d = dwell();
        d.keep(0.0, &[[0.0, 0.0]]);
        d.keep(1.0, &[[0.0, 0.0]]);
        d.keep(2.1, &[[0.0, 0.0]]);
        assert_eq!(d.keep(3.2, &[[0.0, 0.0]]), vec![true]);
        assert_eq!(d.keep(5.3, &[[0.0, 0.0]]), vec![true]);
    }

    #[test]
    fn off_time_going_back_and_nan_keep_everything() {
        let mut off = Dwell::new(DwellParams {
            radius_m: 0.3,
            hold_s: 0.0,
            gap_s: 1.0,
        });
        for k in 0..100 {
            assert_eq!(off.keep(k as f64, &[[0.0, 0.0]]), vec![true]);
        }
        let mut d = dwell();
        for k in 0..=10 {
            d.keep(k as f64 * 0.5, &[[0.0, 0.0]]);
        }
        assert_eq!(d.keep(5.5, &[[0.0, 0.0]]), vec![false]);
        // The log starts again: every place is forgotten.
        assert_eq!(d.keep(0.0, &[[0.0, 0.0]]), vec![true]);
        assert_eq!(d.keep(f64::NAN, &[[0.0, 0.0]]), vec![true]);
        assert_eq!(d.keep(0.1, &[[f64::NAN, 0.0]]), vec![true]);
    }

    #[test]
    fn off_by_default_and_for_the_target_people() {
        let off = crate::perception::PerceptionParams::default();
        let mut kb = KnowledgeBase::new(Vec::new());
        assert!(!Dwell::of(&kb, &off).is_on());
        let on = crate::perception::PerceptionParams {
            dwell_s: 3.0,
            ..off
        };
        assert!(Dwell::of(&kb, &on).is_on());
        kb.target = crate::target::Target::People;
        assert!(!Dwell::of(&kb, &on).is_on());
    }

    #[test]
    fn stamps_that_differ_in_their_last_bits_decide_alike() {
        // 10 Hz stamps as a decimal log writes them and as sums of 0.1 give them.
        let (mut a, mut b) = (dwell(), dwell());
        let mut sum = 0.0;
        for k in 0..60 {
            let decimal = k as f64 / 10.0;
            assert_eq!(
                a.keep(decimal, &[[0.0, 0.0]]),
                b.keep(sum, &[[0.0, 0.0]]),
                "{decimal} {sum}"
            );
            sum += 0.1;
        }
    }

    #[test]
    fn two_detections_of_one_instant_join_one_place() {
        let mut d = dwell();
        assert_eq!(d.keep(0.0, &[[0.0, 0.0], [0.1, 0.0]]), vec![true, true]);
        assert_eq!(d.keep(2.5, &[[0.0, 0.0], [0.1, 0.0]]), vec![true, true]);
        assert_eq!(d.keep(3.0, &[[0.05, 0.0]]), vec![true]);
    }

    proptest::proptest! {
        /// Whatever moves faster than `radius_m / hold_s` is never dropped; whatever is
        /// detected at one spot more often than every `gap_s` is dropped from `hold_s` on.
        #[test]
        fn walkers_are_kept_and_fixtures_dropped(
            radius in 0.05f64..0.5, hold in 0.5f64..5.0, gap in 0.3f64..5.0,
            speed_factor in 1.01f64..20.0, heading in -3.2f64..3.2, dt in 0.02f64..0.3,
            x0 in -50.0f64..50.0, y0 in -50.0f64..50.0,
        ) {
            let p = DwellParams { radius_m: radius, hold_s: hold, gap_s: gap };
            let v = speed_factor * radius / hold;
            let mut walker = Dwell::new(p);
            let mut fixture = Dwell::new(p);
            let fixture_dt = dt.min(gap * 0.9);
            for k in 0..400 {
                let t = k as f64 * dt;
                let xy = [x0 + v * t * heading.cos(), y0 + v * t * heading.sin()];
                proptest::prop_assert_eq!(walker.keep(t, &[xy]), vec![true], "walker at {}", t);
                let tf = k as f64 * fixture_dt;
                let kept = fixture.keep(tf, &[[x0, y0]]);
                proptest::prop_assert_eq!(kept, vec![tf <= hold], "fixture at {}", tf);
            }
        }
    }
}
