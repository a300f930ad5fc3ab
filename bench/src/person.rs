//! Person-level scoring of detections on a real log (contract: "Person level on real logs";
//! the DROW / DR-SPAAM convention of the data set's README).
//!
//! On every scan, detections (leg blobs) are first merged into people: detections within
//! [`MERGE_M`] of each other (single linkage) are one person, at their mean. Inside the
//! bearing window, people detected and people annotated are matched one-to-one within
//! [`MATCH_M`] by an optimal assignment (Hungarian algorithm); matches are true positives,
//! unmatched detections false positives, unmatched annotations false negatives. A scan with
//! no annotation inside the window has nobody there.

use crate::report::DetectionFigures;
use qftr_core::features::dist;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Detections closer than this (metres) are one person.
pub const MERGE_M: f64 = 0.5;
/// A detection matches an annotated person within this distance (metres).
pub const MATCH_M: f64 = 0.5;

/// The bearing window scored, radians, in the laser's frame (0 ahead, positive left).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// Smallest bearing, radians.
    pub min: f64,
    /// Largest bearing, radians.
    pub max: f64,
}

impl Window {
    /// The `leigh-moving-1` benchmark's window: -80 to +12 degrees.
    pub fn leigh() -> Self {
        Self {
            min: (-80.0f64).to_radians(),
            max: 12.0f64.to_radians(),
        }
    }

    /// Whether `p` (laser frame) lies inside.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let b = p[1].atan2(p[0]);
        b >= self.min && b <= self.max
    }
}

/// Merges detections within `radius` of each other (single linkage) into their means, in
/// order of first member.
pub fn merge_people(points: &[[f64; 2]], radius: f64) -> Vec<[f64; 2]> {
    let n = points.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], i: usize) -> usize {
        let mut r = i;
        while p[r] != r {
            r = p[r];
        }
        let mut i = i;
        while p[i] != r {
            let next = p[i];
            p[i] = r;
            i = next;
        }
        r
    }
    for i in 0..n {
        for j in i + 1..n {
            if dist(points[i], points[j]) <= radius {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
    }
    let mut sums: BTreeMap<usize, ([f64; 2], usize)> = BTreeMap::new();
    for (i, p) in points.iter().enumerate() {
        let r = find(&mut parent, i);
        let e = sums.entry(r).or_insert(([0.0, 0.0], 0));
        e.0[0] += p[0];
        e.0[1] += p[1];
        e.1 += 1;
    }
    sums.into_values()
        .map(|(s, k)| [s[0] / k as f64, s[1] / k as f64])
        .collect()
}

/// Optimal assignment (Hungarian algorithm, O(n^2 m)) of rows to columns of `cost`
/// (`rows <= cols`): the column of each row.
fn hungarian(cost: &[Vec<f64>], cols: usize) -> Vec<usize> {
    let n = cost.len();
    let inf = f64::INFINITY;
    let (mut u, mut v) = (vec![0.0; n + 1], vec![0.0; cols + 1]);
    let (mut p, mut way) = (vec![0usize; cols + 1], vec![0usize; cols + 1]);
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![inf; cols + 1];
        let mut used = vec![false; cols + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let (mut delta, mut j1) = (inf, 0);
            for j in 1..=cols {
                if !used[j] {
                    let cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=cols {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut of_row = vec![0; n];
    for j in 1..=cols {
        if p[j] > 0 {
            of_row[p[j] - 1] = j - 1;
        }
    }
    of_row
}

/// The most one-to-one matches between `a` and `b` within `radius` (ties broken by the
/// smallest total distance).
pub fn matches(a: &[[f64; 2]], b: &[[f64; 2]], radius: f64) -> usize {
    match_pairs(a, b, radius).len()
}

/// The pairs `(index in a, index in b)` of [`matches`]: the most one-to-one matches within
/// `radius`, ties broken by the smallest total distance.
pub fn match_pairs(a: &[[f64; 2]], b: &[[f64; 2]], radius: f64) -> Vec<(usize, usize)> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let swap = a.len() > b.len();
    let (rows, cols) = if swap { (b, a) } else { (a, b) };
    // A pair out of range costs more than any set of pairs in range, so the assignment
    // maximises the number of matches first.
    let big = 1.0 + radius * (rows.len() as f64);
    let cost: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| {
            cols.iter()
                .map(|c| {
                    let d = dist(*r, *c);
                    if d <= radius { d } else { big }
                })
                .collect()
        })
        .collect();
    hungarian(&cost, cols.len())
        .into_iter()
        .enumerate()
        .filter(|&(i, j)| dist(rows[i], cols[j]) <= radius)
        .map(|(i, j)| if swap { (j, i) } else { (i, j) })
        .collect()
}

/// Person-level figures over a log.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PersonLevel {
    /// Scans scored.
    pub scans: usize,
    /// Scans with at least one annotation inside the window.
    pub annotated_scans: usize,
    /// Over every scan.
    pub all: DetectionFigures,
    /// Over the annotated scans only.
    pub annotated: DetectionFigures,
}

/// Scores per-scan detections (laser frame, leg blobs) against annotations.
/// `detections[k]` are the detections of scan `k`.
pub fn score(
    detections: &[Vec<[f64; 2]>],
    truth: &BTreeMap<usize, Vec<[f64; 2]>>,
    window: Window,
) -> PersonLevel {
    let (mut all, mut ann) = ([0usize; 3], [0usize; 3]);
    let mut annotated_scans = 0;
    for (k, dets) in detections.iter().enumerate() {
        let people: Vec<[f64; 2]> = merge_people(dets, MERGE_M)
            .into_iter()
            .filter(|p| window.contains(*p))
            .collect();
        let gt: Vec<[f64; 2]> = truth
            .get(&k)
            .map(|v| v.iter().copied().filter(|p| window.contains(*p)).collect())
            .unwrap_or_default();
        let tp = matches(&people, &gt, MATCH_M);
        let c = [tp, people.len() - tp, gt.len() - tp];
        for i in 0..3 {
            all[i] += c[i];
        }
        if !gt.is_empty() {
            annotated_scans += 1;
            for i in 0..3 {
                ann[i] += c[i];
            }
        }
    }
    PersonLevel {
        scans: detections.len(),
        annotated_scans,
        all: DetectionFigures::from_counts(all[0], all[1], all[2], 0),
        annotated: DetectionFigures::from_counts(ann[0], ann[1], ann[2], 0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::truth::parse_truth;
    use proptest::prelude::*;

    #[test]
    fn two_legs_merge_into_one_person() {
        let m = merge_people(&[[1.0, 0.0], [1.2, 0.0], [3.0, 0.0]], 0.5);
        assert_eq!(m.len(), 2);
        assert!((m[0][0] - 1.1).abs() < 1e-12);
        assert_eq!(m[1], [3.0, 0.0]);
        // Single linkage: a chain of close points is one person.
        assert_eq!(
            merge_people(&[[0.0, 0.0], [0.4, 0.0], [0.8, 0.0]], 0.5).len(),
            1
        );
    }

    #[test]
    fn optimal_matching_beats_greedy() {
        // Greedy would match a0-b0 (0.1) and leave a1 (0.45 from b0, 0.6 from b1) unmatched;
        // the optimum matches a0-b1 (0.4) and a1-b0 (0.45).
        let a = [[0.0, 0.0], [0.55, 0.0]];
        let b = [[0.1, 0.0], [-0.4, 0.0]];
        assert_eq!(matches(&a, &b, 0.5), 2);
        assert_eq!(matches(&a, &[], 0.5), 0);
        assert_eq!(matches(&[[0.0, 0.0]], &[[2.0, 0.0]], 0.5), 0);
    }

    #[test]
    fn scoring_by_hand() {
        let w = Window {
            min: -1.5,
            max: 1.5,
        };
        let truth = parse_truth(
            "scan_index,timestamp,person_id,x,y\n0,1.0,1,2.0,0.0\n0,1.0,2,4.0,1.0\n",
            "truth.csv",
        )
        .unwrap();
        // Scan 0: two legs of person 1 and a false blob; scan 1: nobody annotated, one blob;
        // a blob behind the laser is outside the window.
        let dets = vec![
            vec![[1.9, 0.1], [2.1, -0.1], [6.0, -2.0]],
            vec![[3.0, 0.0], [-3.0, 0.0]],
        ];
        let s = score(&dets, &truth, w);
        assert_eq!((s.all.tp, s.all.fp, s.all.fn_), (1, 2, 1));
        assert_eq!((s.annotated.tp, s.annotated.fp, s.annotated.fn_), (1, 1, 1));
        assert_eq!(s.annotated_scans, 1);
    }

    proptest! {
        #[test]
        fn matching_is_symmetric_and_bounded(
            a in proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 0..7),
            b in proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 0..7),
        ) {
            let a: Vec<[f64; 2]> = a.into_iter().map(|(x, y)| [x, y]).collect();
            let b: Vec<[f64; 2]> = b.into_iter().map(|(x, y)| [x, y]).collect();
            let m = matches(&a, &b, 0.5);
            prop_assert_eq!(m, matches(&b, &a, 0.5));
            prop_assert!(m <= a.len().min(b.len()));
            // At least as many as a greedy matching finds.
            let mut used = vec![false; b.len()];
            let mut greedy = 0;
            for p in &a {
                if let Some(j) = (0..b.len()).find(|&j| !used[j] && dist(*p, b[j]) <= 0.5) {
                    used[j] = true;
                    greedy += 1;
                }
            }
            prop_assert!(m >= greedy);
        }
    }
}
