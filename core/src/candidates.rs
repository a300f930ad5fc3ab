//! How candidates are made from the merged range histogram ([`crate::segment`]).
//!
//! - [`Candidates::Minima`]: the paper's local minima (Sec. II): runs nearer than the beams
//!   on both sides. A leg beside a nearer leg or object is not a minimum, so no rule sees it.
//! - [`Candidates::Segments`]: every jump-distance segment of plausible width, as the leg
//!   detectors of ROS (`leg_detector`, Leigh et al.'s `leg_tracker`) cluster a scan: the
//!   histogram is cut where consecutive ranges differ by more than `jump_m`, and each run of
//!   obstacle returns whose width is within `[min_width_m, max_width_m]` is a candidate. The
//!   depth jump on each side is kept signed ([`Segment::gap_left`], [`Segment::gap_right`]:
//!   positive when the neighbour is farther, negative when it is nearer), and the pattern's
//!   `gap` is the larger one (the jump to the background on the side that has one), so a leg
//!   beside a nearer object is seen. A segment must stand out on at least one side
//!   (`gap >= min_gap_m`).

use crate::segment::{Run, SegmentParams, local_minima};
use serde::{Deserialize, Serialize};

/// How candidates are made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Candidates {
    /// The paper's local minima of the range histogram (default).
    #[default]
    Minima,
    /// Every jump-distance segment of plausible width.
    Segments,
}

impl Candidates {
    /// The name as written on the command line and in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Candidates::Minima => "minima",
            Candidates::Segments => "segments",
        }
    }

    /// `true` for the default (files leave the field out then).
    pub fn is_minima(&self) -> bool {
        *self == Candidates::Minima
    }

    /// The candidates of a histogram given by `ranges` and `hits` (see [`local_minima`] and
    /// [`segments`]).
    pub fn runs(
        self,
        ranges: &[f32],
        hits: &[bool],
        circular: bool,
        p: &SegmentParams,
        width: impl Fn(usize, usize) -> f32,
    ) -> Vec<Run> {
        match self {
            Candidates::Minima => local_minima(ranges, hits, circular, p, width),
            Candidates::Segments => segments(ranges, hits, circular, p, width)
                .into_iter()
                .map(|s| s.run)
                .collect(),
        }
    }
}

impl std::str::FromStr for Candidates {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "minima" => Ok(Candidates::Minima),
            "segments" => Ok(Candidates::Segments),
            other => Err(format!(
                "unknown candidates `{other}` (candidates: minima, segments)"
            )),
        }
    }
}

/// One jump-distance segment with its signed depth jumps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The run; its `gap` is the larger of the two signed jumps.
    pub run: Run,
    /// Range of the left neighbour minus the run's first range, metres (negative: nearer).
    pub gap_left: f32,
    /// Range of the right neighbour minus the run's last range, metres (negative: nearer).
    pub gap_right: f32,
}

/// Every segment between two cuts (consecutive ranges more than `jump_m` apart) made only of
/// obstacle returns, of width in `[min_width_m, max_width_m]`, that stands out from the
/// background on at least one side (larger signed jump `>= min_gap_m`). Segments touching the
/// ends of a non-circular histogram are left out (one side is unseen).
pub fn segments(
    ranges: &[f32],
    hits: &[bool],
    circular: bool,
    p: &SegmentParams,
    width: impl Fn(usize, usize) -> f32,
) -> Vec<Segment> {
    let n = ranges.len().min(hits.len());
    let mut out = Vec::new();
    if n < 3 {
        return out;
    }
    let cut = |i: usize| (ranges[i] - ranges[(i + 1) % n]).abs() > p.jump_m;
    let first_cut = if circular {
        match (0..n).find(|&i| cut(i)) {
            Some(i) => i,
            None => return out,
        }
    } else {
        n - 1
    };
    let start0 = (first_cut + 1) % n;
    let mut k = 0;
    while k < n {
        let s = (start0 + k) % n;
        let mut len = 1;
        while k + len < n && !cut((s + len - 1) % n) {
            len += 1;
        }
        let e = (s + len - 1) % n;
        k += len;
        let (has_left, has_right) = (circular || s > 0, circular || e < n - 1);
        if !(has_left && has_right) || len >= n {
            continue;
        }
        let gap_left = ranges[(s + n - 1) % n] - ranges[s];
        let gap_right = ranges[(e + 1) % n] - ranges[e];
        let gap = gap_left.max(gap_right);
        if !(gap > p.jump_m && gap >= p.min_gap_m) {
            continue;
        }
        if !(0..len).all(|q| hits[(s + q) % n]) {
            continue;
        }
        let w = width(s, e);
        if w > p.max_width_m || w < p.min_width_m {
            continue;
        }
        out.push(Segment {
            run: Run { start: s, len, gap },
            gap_left,
            gap_right,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn none(_: usize, _: usize) -> f32 {
        0.0
    }

    /// A wall at 3 m, a post at 1.0 m (beams 10-13) and right beside it a leg at 1.5 m
    /// (beams 14-17): the leg is nearer than the wall but farther than the post.
    fn leg_beside_a_post() -> Vec<f32> {
        let mut r = vec![3.0f32; 30];
        r[10..14].fill(1.0);
        r[14..18].fill(1.5);
        r
    }

    #[test]
    fn a_leg_beside_a_nearer_object_is_a_segment_not_a_minimum() {
        let r = leg_beside_a_post();
        let hits = vec![true; r.len()];
        let p = SegmentParams::default();
        let minima = local_minima(&r, &hits, false, &p, none);
        assert_eq!(minima.len(), 1);
        assert_eq!((minima[0].start, minima[0].len), (10, 4));
        let segs = segments(&r, &hits, false, &p, none);
        let found: Vec<(usize, usize)> = segs.iter().map(|s| (s.run.start, s.run.len)).collect();
        // The post, the leg; the wall pieces touch the ends (left out) or stand out nowhere.
        assert_eq!(found, vec![(10, 4), (14, 4)]);
        let leg = segs[1];
        // Signed: the post on its left is 0.5 m nearer, the wall on its right 1.5 m farther.
        assert!((leg.gap_left + 0.5).abs() < 1e-6);
        assert!((leg.gap_right - 1.5).abs() < 1e-6);
        assert!((leg.run.gap - 1.5).abs() < 1e-6);
        assert_eq!(
            Candidates::Segments.runs(&r, &hits, false, &p, none).len(),
            2
        );
        assert_eq!(Candidates::Minima.runs(&r, &hits, false, &p, none), minima);
    }

    #[test]
    fn width_and_no_returns_filter_segments() {
        let r = leg_beside_a_post();
        let mut hits = vec![true; r.len()];
        let p = SegmentParams {
            max_width_m: 0.5,
            ..SegmentParams::default()
        };
        // Width = 0.1 m per beam of the run.
        let width = |a: usize, b: usize| 0.1 * (b - a) as f32;
        assert_eq!(segments(&r, &hits, false, &p, width).len(), 2);
        let narrow = SegmentParams {
            max_width_m: 0.2,
            ..p
        };
        assert!(segments(&r, &hits, false, &narrow, width).is_empty());
        hits[15] = false;
        assert_eq!(segments(&r, &hits, false, &p, width).len(), 1);
    }

    #[test]
    fn names_parse() {
        for c in [Candidates::Minima, Candidates::Segments] {
            assert_eq!(c.as_str().parse::<Candidates>(), Ok(c));
        }
        assert!("blobs".parse::<Candidates>().is_err());
    }
}
