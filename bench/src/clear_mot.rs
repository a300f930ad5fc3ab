//! CLEAR-MOT tracking figures (Bernardin & Stiefelhagen, 2008) with the protocol of the
//! Leigh et al. ICRA 2015 benchmark (angusleigh/leg_tracker_benchmarks, `clear_mot.py`),
//! followed step by step:
//!
//! 1. Tracks and annotated people outside the bearing window are dropped.
//! 2. A pair (track id, person id) matched on an earlier scan is kept while both are present
//!    and closer than [`MATCH_M`] (0.75 m, strictly).
//! 3. The other tracks and people are paired by a minimum-total-distance assignment over the
//!    whole distance matrix (pairs already kept cost 99999, as there), and pairs of that
//!    assignment closer than [`MATCH_M`] are matches.
//! 4. Unmatched tracks are false positives, unmatched people misses.
//! 5. A match is an ID switch when its track was last matched to another person, or when its
//!    track is new to matching and its person was last matched to another track (both ways);
//!    otherwise it is correct. The remembered pairs are updated: any pair sharing a track or
//!    a person with a new match is forgotten, the new matches are remembered.
//! 6. MOTA = 1 - (ID switches + false positives + misses) / annotated objects; MOTP = mean
//!    distance of the matches (metres).

use crate::person::Window;
use qftr_core::track::associate::min_total_pairs;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A track and an annotated person match within this distance (metres), strictly.
pub const MATCH_M: f64 = 0.75;

/// The distance `clear_mot.py` gives pairs that may not be matched again.
const TAKEN: f64 = 99999.0;

/// One identified position (a track or an annotated person), laser frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Labelled {
    /// Track or person id.
    pub id: u64,
    /// Position, metres, laser frame (x forward, y left).
    pub xy: [f64; 2],
}

/// CLEAR-MOT figures over a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ClearMot {
    /// 1 - (id_switches + fp + misses) / objects (`NaN` when no object was annotated;
    /// serialised as null).
    pub mota: f64,
    /// Mean distance of the matches, metres (`NaN` without matches; null).
    pub motp_m: f64,
    /// Matches that changed identity (counted both ways).
    pub id_switches: usize,
    /// Tracks matched to nobody.
    pub fp: usize,
    /// Annotated people matched to no track.
    pub misses: usize,
    /// Annotated people (inside the window) over all scans.
    pub objects: usize,
    /// Matches kept with their identity (`objects = correct + id_switches + misses`).
    pub correct: usize,
    /// Scans scored.
    pub scans: usize,
}

/// The incremental scorer (it remembers matches from scan to scan).
#[derive(Clone, Debug, Default)]
pub struct ClearMotScorer {
    prev: BTreeMap<u64, u64>,
    dist_sum: f64,
    out: ClearMot,
}

/// Distance as `clear_mot.py` computes it: the square root of the sum of squares. Not
/// [`qftr_core::features::dist`] (`hypot`): the two can differ in the last bit, and MOTP and
/// the strict 0.75 m gate stay those of the benchmark's script.
fn sqrt_dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

impl ClearMotScorer {
    /// A scorer with no history.
    pub fn new() -> Self {
        Self::default()
    }

    /// Scores one scan: the tracks reported and the people annotated there, both in the
    /// laser frame; `window` drops both outside its bearings (None keeps all).
    pub fn scan(&mut self, tracks: &[Labelled], truth: &[Labelled], window: Option<Window>) {
        self.scan_ignoring(tracks, truth, &[], window);
    }

    /// [`Self::scan`] with "don't care" people: `ignored[j]` marks `truth[j]` (missing
    /// entries are false). A track matched with an ignored person is neither a false
    /// positive nor a match that counts; an ignored person unmatched is no miss, and ignored
    /// people are not objects. Matching (and the identities remembered) is as if none were
    /// ignored.
    pub fn scan_ignoring(
        &mut self,
        tracks: &[Labelled],
        truth: &[Labelled],
        ignored: &[bool],
        window: Option<Window>,
    ) {
        let keep = |l: &Labelled| window.is_none_or(|w| w.contains(l.xy));
        let est: Vec<Labelled> = tracks.iter().filter(|l| keep(l)).copied().collect();
        let (gt, skip): (Vec<Labelled>, Vec<bool>) = truth
            .iter()
            .enumerate()
            .filter(|(_, l)| keep(l))
            .map(|(j, l)| (*l, ignored.get(j).copied().unwrap_or(false)))
            .unzip();
        self.out.scans += 1;
        self.out.objects += skip.iter().filter(|s| !**s).count();
        // matches[i] = Some(j): track i with person j.
        let mut matches: Vec<Option<usize>> = vec![None; est.len()];
        let mut gt_taken = vec![false; gt.len()];
        for (&pe, &pg) in &self.prev {
            let (Some(i), Some(j)) = (
                est.iter().position(|e| e.id == pe),
                gt.iter().position(|g| g.id == pg),
            ) else {
                continue;
            };
            if sqrt_dist(est[i].xy, gt[j].xy) < MATCH_M && matches[i].is_none() && !gt_taken[j] {
                matches[i] = Some(j);
                gt_taken[j] = true;
            }
        }
        let d = |i: usize, j: usize| {
            if matches[i].is_none() && !gt_taken[j] {
                sqrt_dist(est[i].xy, gt[j].xy)
            } else {
                TAKEN
            }
        };
        let pairs = min_total_pairs(est.len(), gt.len(), d);
        for (i, j) in pairs {
            if matches[i].is_none() && !gt_taken[j] && sqrt_dist(est[i].xy, gt[j].xy) < MATCH_M {
                matches[i] = Some(j);
                gt_taken[j] = true;
            }
        }
        self.out.fp += matches.iter().filter(|m| m.is_none()).count();
        self.out.misses += gt_taken
            .iter()
            .zip(&skip)
            .filter(|(t, s)| !**t && !**s)
            .count();
        let prev_gt: Vec<u64> = self.prev.values().copied().collect();
        for (i, m) in matches.iter().enumerate() {
            let Some(j) = *m else { continue };
            if skip[j] {
                continue;
            }
            let (e, g) = (est[i].id, gt[j].id);
            match self.prev.get(&e) {
                Some(&pg) if pg == g => self.out.correct += 1,
                Some(_) => self.out.id_switches += 1,
                None if prev_gt.contains(&g) => self.out.id_switches += 1,
                None => self.out.correct += 1,
            }
            self.dist_sum += sqrt_dist(est[i].xy, gt[j].xy);
        }
        let new: Vec<(u64, u64)> = matches
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.map(|j| (est[i].id, gt[j].id)))
            .collect();
        self.prev
            .retain(|pe, pg| !new.iter().any(|(e, g)| e == pe || g == pg));
        self.prev.extend(new);
    }

    /// The figures so far.
    pub fn figures(&self) -> ClearMot {
        let mut f = self.out.clone();
        let matched = f.correct + f.id_switches;
        f.mota = if f.objects > 0 {
            1.0 - (f.id_switches + f.fp + f.misses) as f64 / f.objects as f64
        } else {
            f64::NAN
        };
        f.motp_m = if matched > 0 {
            self.dist_sum / matched as f64
        } else {
            f64::NAN
        };
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l(id: u64, x: f64, y: f64) -> Labelled {
        Labelled { id, xy: [x, y] }
    }

    /// Hand-scored sequence: scan 1, track 1 on person A, track 2 false; scan 2, A missed;
    /// scan 3, track 3 takes A (A was last matched to track 1: a switch), track 1 gone;
    /// scan 4, track 3 on A again (correct), track 1 back on A but A is kept by track 3, so
    /// track 1 is a false positive.
    #[test]
    fn hand_scored_sequence() {
        let mut s = ClearMotScorer::new();
        s.scan(&[l(1, 2.0, 0.0), l(2, 5.0, 0.0)], &[l(10, 2.1, 0.0)], None);
        s.scan(&[], &[l(10, 2.2, 0.0)], None);
        s.scan(&[l(3, 2.3, 0.0)], &[l(10, 2.3, 0.0)], None);
        s.scan(&[l(1, 2.4, 0.0), l(3, 2.5, 0.0)], &[l(10, 2.4, 0.0)], None);
        let f = s.figures();
        assert_eq!(f.objects, 4);
        assert_eq!(f.correct, 2);
        assert_eq!(f.id_switches, 1);
        assert_eq!(f.misses, 1);
        assert_eq!(f.fp, 2);
        assert_eq!(f.correct + f.id_switches + f.misses, f.objects);
        assert!((f.mota - (1.0 - 4.0 / 4.0)).abs() < 1e-12);
        // Matches at 0.1, 0.0, 0.1 m.
        assert!((f.motp_m - 0.2 / 3.0).abs() < 1e-12, "{}", f.motp_m);
    }

    /// A kept match holds even when another track is nearer; beyond 0.75 m it is released.
    #[test]
    fn kept_match_beats_nearer_track_until_the_gate() {
        let mut s = ClearMotScorer::new();
        s.scan(&[l(1, 2.0, 0.0)], &[l(7, 2.0, 0.0)], None);
        // Track 2 is on the person, track 1 0.5 m off: track 1 keeps it, 2 is a false positive.
        s.scan(&[l(1, 2.5, 0.0), l(2, 2.0, 0.0)], &[l(7, 2.0, 0.0)], None);
        let f = s.figures();
        assert_eq!((f.correct, f.fp, f.id_switches), (2, 1, 0));
        // Track 1 drifts to 0.8 m: released; track 2 takes the person (a switch, the
        // person's last track was 1).
        s.scan(&[l(1, 2.8, 0.0), l(2, 2.0, 0.0)], &[l(7, 2.0, 0.0)], None);
        let f = s.figures();
        assert_eq!((f.correct, f.fp, f.id_switches), (2, 2, 1));
    }

    /// The other way round: a track that follows one person, then another.
    #[test]
    fn switch_when_a_track_changes_person() {
        let mut s = ClearMotScorer::new();
        s.scan(&[l(1, 1.0, 0.0)], &[l(7, 1.0, 0.0)], None);
        s.scan(&[l(1, 3.0, 0.0)], &[l(8, 3.0, 0.0)], None);
        let f = s.figures();
        assert_eq!((f.correct, f.id_switches, f.misses, f.fp), (1, 1, 0, 0));
    }

    /// Person 8 stands ("don't care"), person 9 walks. Scan 1: track 1 on the stander, track
    /// 2 on the walker, track 3 on nobody; scan 2: the walker missed, the stander alone.
    #[test]
    fn ignored_people_are_neither_objects_nor_misses_and_tracks_on_them_no_fp() {
        let mut s = ClearMotScorer::new();
        s.scan_ignoring(
            &[l(1, 2.0, 0.0), l(2, 4.0, 0.0), l(3, 6.0, 0.0)],
            &[l(8, 2.1, 0.0), l(9, 4.1, 0.0)],
            &[true, false],
            None,
        );
        s.scan_ignoring(&[], &[l(8, 2.1, 0.0), l(9, 4.5, 0.0)], &[true, false], None);
        let f = s.figures();
        assert_eq!(
            (f.objects, f.correct, f.misses, f.fp, f.id_switches),
            (2, 1, 1, 1, 0)
        );
        assert!((f.mota - (1.0 - 2.0 / 2.0)).abs() < 1e-12);
        assert!((f.motp_m - 0.1).abs() < 1e-9);
        // Without the flags the stander counts: 4 objects, 2 correct, 2 misses.
        let mut all = ClearMotScorer::new();
        all.scan(
            &[l(1, 2.0, 0.0), l(2, 4.0, 0.0), l(3, 6.0, 0.0)],
            &[l(8, 2.1, 0.0), l(9, 4.1, 0.0)],
            None,
        );
        all.scan(&[], &[l(8, 2.1, 0.0), l(9, 4.5, 0.0)], None);
        let a = all.figures();
        assert_eq!((a.objects, a.correct, a.misses, a.fp), (4, 2, 2, 1));
    }

    #[test]
    fn window_drops_both_sides() {
        let mut s = ClearMotScorer::new();
        // Bearing 90 degrees: outside the benchmark's window.
        s.scan(&[l(1, 0.0, 2.0)], &[l(7, 0.0, 2.0)], Some(Window::leigh()));
        let f = s.figures();
        assert_eq!((f.objects, f.fp), (0, 0));
        assert!(f.mota.is_nan());
    }
}
