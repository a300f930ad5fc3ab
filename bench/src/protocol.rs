//! Evaluation protocols: how training and test patterns are drawn, so that every method is
//! compared on the same splits (issue 12).
//!
//! - `shuffled`: the paper's k folds over scans shuffled with the seed ([`crate::folds`],
//!   Sec. V): neighbouring scans of one walk, with overlapping `P_new` histories, land in
//!   training and test, which flatters any learner.
//! - `blocked`: k folds of contiguous time blocks ([`blocked_splits`]); training scans within
//!   the temporal window `T_BEFORE` of a test block are left out, so no test pattern shares a
//!   scan of its history with a training pattern (the blocked cross-validation of time
//!   series, Roberts et al., *Ecography* 2017).
//! - `fresh_scenes`: learn on every pattern of seed s, test on new simulations (seeds
//!   s+1000 ... s+1004, from [`fresh_seed`]) of the same scenario: the headline figure
//!   (run by [`crate::fresh`]).

use crate::folds::{FoldError, assign_folds};
use crate::report::{DetectionFigures, ProtocolFigures, Stat};
use qftr_core::dataset::{Dataset, LabeledPattern};
use std::collections::BTreeMap;

/// Seed of the first fresh scene of a run with `seed` (the test simulation of a sweep job,
/// the fresh-seed test of `qftr paper`).
pub fn fresh_seed(seed: u64) -> u64 {
    seed.wrapping_add(1000)
}

/// One split: indices into the data set's patterns of the training and the test patterns.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Split {
    /// Training patterns.
    pub train: Vec<usize>,
    /// Test patterns.
    pub test: Vec<usize>,
}

impl Split {
    /// The patterns of `idx` in `data`.
    pub fn pick<'a>(data: &'a Dataset, idx: &[usize]) -> Vec<&'a LabeledPattern> {
        idx.iter().map(|&i| &data.patterns[i]).collect()
    }
}

/// The paper's shuffled folds as splits (test: fold k; training: the other folds).
pub fn shuffled_splits(data: &Dataset, folds: usize, seed: u64) -> Result<Vec<Split>, FoldError> {
    let fold_of = assign_folds(data, folds, seed)?;
    Ok((0..folds)
        .map(|k| {
            let mut s = Split::default();
            for (i, &f) in fold_of.iter().enumerate() {
                if f == k {
                    s.test.push(i);
                } else {
                    s.train.push(i);
                }
            }
            s
        })
        .collect())
}

/// The temporal window of the data set's patterns: the largest `T_BEFORE` (scans).
pub fn temporal_window(data: &Dataset) -> usize {
    data.patterns
        .iter()
        .map(|p| p.pattern.t_before)
        .max()
        .unwrap_or(0)
}

/// Folds of contiguous time blocks: the scans, in time order, are cut into `folds` blocks of
/// about equal moving-example counts (block k ends at the first scan where the running count
/// reaches `(k + 1) / folds` of the total). Test k is block k; training is every other
/// pattern whose scan is more than `gap` scans from every scan of the block (so at least
/// `gap` scans lie between training and test). Deterministic; needs no seed.
pub fn blocked_splits(data: &Dataset, folds: usize, gap: usize) -> Result<Vec<Split>, FoldError> {
    if folds < 2 {
        return Err(FoldError::TooFewFolds(folds));
    }
    let mut moving_of_scan: BTreeMap<usize, usize> = BTreeMap::new();
    for p in &data.patterns {
        *moving_of_scan.entry(p.scan).or_default() += usize::from(p.moving);
    }
    let with_moving = moving_of_scan.values().filter(|&&m| m > 0).count();
    if with_moving < folds {
        return Err(FoldError::TooFewScans {
            folds,
            scans: with_moving,
        });
    }
    let total: usize = moving_of_scan.values().sum();
    // Block of each scan; a block closes once its share is reached, but never before it holds
    // a moving example, and the last blocks keep enough scans with moving examples left.
    let mut block_of: BTreeMap<usize, usize> = BTreeMap::new();
    let (mut k, mut running, mut left_with_moving) = (0usize, 0usize, with_moving);
    let mut block_has_moving = false;
    for (&scan, &m) in &moving_of_scan {
        block_of.insert(scan, k);
        running += m;
        if m > 0 {
            block_has_moving = true;
            left_with_moving -= 1;
        }
        let share_reached = running * folds >= (k + 1) * total;
        let must_close = left_with_moving < folds - k;
        if k + 1 < folds
            && block_has_moving
            && (share_reached || must_close)
            && left_with_moving >= folds - k - 1
        {
            k += 1;
            block_has_moving = false;
        }
    }
    // Each block's first and last scan.
    let mut range = vec![(usize::MAX, 0usize); folds];
    for (&scan, &b) in &block_of {
        range[b].0 = range[b].0.min(scan);
        range[b].1 = range[b].1.max(scan);
    }
    Ok((0..folds)
        .map(|b| {
            let (lo, hi) = range[b];
            let mut s = Split::default();
            for (i, p) in data.patterns.iter().enumerate() {
                if block_of.get(&p.scan) == Some(&b) {
                    s.test.push(i);
                } else if p.scan + gap < lo || p.scan > hi + gap {
                    s.train.push(i);
                }
            }
            s
        })
        .collect())
}

/// A protocol's figures from the test detection counts of its runs (folds or fresh scenes):
/// `percent_correct` with the paper's arithmetic per run, F1 per run, mean and sample sd over
/// runs, and the counts pooled.
pub fn protocol_figures(runs: &[DetectionFigures]) -> ProtocolFigures {
    let pc: Vec<f64> = runs
        .iter()
        .map(|d| {
            qftr_core::metrics::percent_correct(d.fp as f64, d.fn_ as f64, (d.tp + d.fn_) as f64)
        })
        .collect();
    let f1: Vec<f64> = runs.iter().map(|d| d.f1).collect();
    ProtocolFigures {
        percent_correct: Stat::of(&pc),
        f1: Stat::of(&f1),
        runs: runs.len(),
        detection: runs
            .iter()
            .fold(DetectionFigures::default(), |acc, d| acc.merged(d)),
        seeds: Vec::new(),
        gap_scans: None,
        person: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use qftr_core::pattern::Pattern;

    fn pattern(t_before: usize) -> Pattern {
        Pattern {
            still: false,
            gap: 0.3,
            beams: 3,
            beam_ids: vec![],
            n_cells: 0,
            t_before,
            n_max: 0,
            instants: 0,
            p_new: vec![],
            laser: 0,
            laser_xy: [0.0; 2],
            odom_xy: [0.0; 2],
            shape: Default::default(),
        }
    }

    /// `spec[i] = (scan, moving, static)`.
    fn data(spec: &[(usize, usize, usize)]) -> Dataset {
        let mut patterns = vec![];
        for &(scan, m, s) in spec {
            for i in 0..m + s {
                patterns.push(LabeledPattern {
                    pattern: pattern(10),
                    moving: i < m,
                    scan,
                });
            }
        }
        Dataset { patterns }
    }

    #[test]
    fn blocked_by_hand() {
        // Scans 0, 8, 16, 24 with 2 moving each, 2 folds, gap 10: blocks {0, 8}, {16, 24}.
        let d = data(&[(0, 2, 1), (8, 2, 0), (16, 2, 0), (24, 2, 1)]);
        assert_eq!(temporal_window(&d), 10);
        let s = blocked_splits(&d, 2, 10).unwrap();
        let scans = |idx: &[usize]| {
            let mut v: Vec<usize> = idx.iter().map(|&i| d.patterns[i].scan).collect();
            v.dedup();
            v
        };
        assert_eq!(scans(&s[0].test), vec![0, 8]);
        // 16 is 8 scans from 8 (within the gap): left out; 24 is 16 away: kept.
        assert_eq!(scans(&s[0].train), vec![24]);
        assert_eq!(scans(&s[1].test), vec![16, 24]);
        assert_eq!(scans(&s[1].train), vec![0]);
        assert_eq!(s[0].train.len(), 3);
        // With no gap, training is the other block.
        let s = blocked_splits(&d, 2, 0).unwrap();
        assert_eq!(scans(&s[0].train), vec![16, 24]);
        assert!(blocked_splits(&d, 1, 0).is_err());
        assert!(blocked_splits(&d, 5, 0).is_err());
    }

    #[test]
    fn figures_by_hand() {
        // Run 1: tp 9 fp 1 fn 1 => 80 %, F1 0.9; run 2: tp 10 fp 0 fn 0 => 100 %, F1 1.
        let f = protocol_figures(&[
            DetectionFigures::from_counts(9, 1, 1, 5),
            DetectionFigures::from_counts(10, 0, 0, 5),
        ]);
        assert!((f.percent_correct.mean - 90.0).abs() < 1e-9);
        assert!((f.percent_correct.sd - 200f64.sqrt()).abs() < 1e-9);
        assert!((f.f1.mean - 0.95).abs() < 1e-9);
        assert_eq!(f.runs, 2);
        assert_eq!(f.detection.tp, 19);
    }

    proptest! {
        #[test]
        fn blocks_are_contiguous_and_gapped(
            spec in proptest::collection::vec((1usize..5, 0usize..4, 0usize..3), 6..50),
            folds in 2usize..6,
            gap in 0usize..12,
        ) {
            // Scans in increasing order with the drawn steps.
            let mut scan = 0;
            let spec: Vec<(usize, usize, usize)> = spec
                .into_iter()
                .map(|(step, m, s)| { scan += step; (scan, m, s) })
                .collect();
            let d = data(&spec);
            let with_moving = spec.iter().filter(|s| s.1 > 0).count();
            let r = blocked_splits(&d, folds, gap);
            if with_moving < folds {
                prop_assert!(r.is_err());
                return Ok(());
            }
            let splits = r.unwrap();
            let mut tested = vec![0usize; d.patterns.len()];
            let mut last_hi = None;
            for s in &splits {
                let test_scans: Vec<usize> = s.test.iter().map(|&i| d.patterns[i].scan).collect();
                let (lo, hi) = (*test_scans.iter().min().unwrap(), *test_scans.iter().max().unwrap());
                // Blocks follow each other in time and each holds a moving example.
                if let Some(h) = last_hi { prop_assert!(lo > h); }
                last_hi = Some(hi);
                prop_assert!(s.test.iter().any(|&i| d.patterns[i].moving));
                for &i in &s.test { tested[i] += 1; }
                for &i in &s.train {
                    let t = d.patterns[i].scan;
                    prop_assert!(test_scans.iter().all(|&u| t.abs_diff(u) > gap));
                }
            }
            // Every pattern is tested exactly once.
            prop_assert!(tested.iter().all(|&n| n == 1));
        }
    }
}
