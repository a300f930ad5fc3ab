//! Cross-validation folds over scans, balanced by moving-example count.
//!
//! The paper (Sec. V) splits the 1232 examples into five subsets of about 246. Here a fold is a
//! set of *scans*: every pattern of a scan (its moving examples and its static patterns) goes
//! to the scan's fold, so static patterns follow their scan (paper-notes.md, "Data sets").
//! Scans are shuffled with the run's seed, then dealt largest first to the fold with the
//! fewest moving examples so far (ties: fewest patterns, then lowest index), which keeps the
//! folds within one scan's worth of examples of each other.

use qftr_core::dataset::Dataset;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use thiserror::Error;

/// Why folds could not be made.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum FoldError {
    /// Fewer than two folds were asked for.
    #[error("cross-validation needs at least 2 folds, got {0}")]
    TooFewFolds(usize),
    /// Not enough scans with moving examples to give every fold one.
    #[error(
        "{folds} folds need at least {folds} scans with moving examples, the data set has {scans}"
    )]
    TooFewScans {
        /// Folds asked for.
        folds: usize,
        /// Scans that hold at least one moving example.
        scans: usize,
    },
}

/// The fold of every pattern of `data` (same order as `data.patterns`), `0..folds`.
///
/// Deterministic in `seed`; the fold sizes in moving examples differ by at most the largest
/// number of moving examples of one scan.
pub fn assign_folds(data: &Dataset, folds: usize, seed: u64) -> Result<Vec<usize>, FoldError> {
    if folds < 2 {
        return Err(FoldError::TooFewFolds(folds));
    }
    // scan -> (moving, total), in scan order for a seed-only permutation.
    let mut per_scan: BTreeMap<usize, (usize, usize)> = BTreeMap::new();
    for p in &data.patterns {
        let e = per_scan.entry(p.scan).or_default();
        e.0 += usize::from(p.moving);
        e.1 += 1;
    }
    let with_moving = per_scan.values().filter(|c| c.0 > 0).count();
    if with_moving < folds {
        return Err(FoldError::TooFewScans {
            folds,
            scans: with_moving,
        });
    }
    let mut scans: Vec<(usize, (usize, usize))> = per_scan.into_iter().collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    scans.shuffle(&mut rng);
    // Stable sort: equal counts keep their shuffled order.
    scans.sort_by_key(|s| std::cmp::Reverse(s.1.0));
    let mut load = vec![(0usize, 0usize); folds];
    let mut fold_of_scan: BTreeMap<usize, usize> = BTreeMap::new();
    for (scan, (moving, total)) in scans {
        let f = (0..folds)
            .min_by_key(|&f| (load[f].0, load[f].1, f))
            .unwrap_or(0);
        load[f].0 += moving;
        load[f].1 += total;
        fold_of_scan.insert(scan, f);
    }
    Ok(data
        .patterns
        .iter()
        .map(|p| fold_of_scan.get(&p.scan).copied().unwrap_or(0))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use qftr_core::dataset::LabeledPattern;
    use qftr_core::pattern::Pattern;

    fn pattern() -> Pattern {
        Pattern {
            still: false,
            gap: 0.3,
            beams: 3,
            beam_ids: vec![],
            n_cells: 0,
            t_before: 1,
            n_max: 0,
            instants: 0,
            p_new: vec![],
            laser: 0,
            laser_xy: [0.0; 2],
            odom_xy: [0.0; 2],
            shape: Default::default(),
        }
    }

    /// `spec[s] = (moving, static)` patterns of scan `s`.
    fn data(spec: &[(usize, usize)]) -> Dataset {
        let mut patterns = vec![];
        for (scan, &(m, s)) in spec.iter().enumerate() {
            for i in 0..m + s {
                patterns.push(LabeledPattern {
                    pattern: pattern(),
                    moving: i < m,
                    scan,
                });
            }
        }
        Dataset { patterns }
    }

    #[test]
    fn too_few_folds_or_scans_are_errors() {
        let d = data(&[(2, 1), (0, 3), (1, 0)]);
        assert_eq!(assign_folds(&d, 1, 0), Err(FoldError::TooFewFolds(1)));
        assert_eq!(
            assign_folds(&d, 3, 0),
            Err(FoldError::TooFewScans { folds: 3, scans: 2 })
        );
    }

    #[test]
    fn hand_example_balances_moving_counts() {
        // Scans with 4, 3, 2, 1 moving examples into 2 folds: largest first gives 4+1 and 3+2.
        let d = data(&[(4, 0), (3, 0), (2, 0), (1, 0)]);
        let f = assign_folds(&d, 2, 9).unwrap();
        let mut count = [0; 2];
        for (p, &k) in d.patterns.iter().zip(&f) {
            count[k] += usize::from(p.moving);
        }
        assert_eq!(count, [5, 5]);
    }

    proptest! {
        #[test]
        fn folds_follow_scans_balance_and_repeat(
            spec in proptest::collection::vec((0usize..6, 0usize..6), 5..60),
            folds in 2usize..6,
            seed in any::<u64>(),
        ) {
            let d = data(&spec);
            let with_moving = spec.iter().filter(|s| s.0 > 0).count();
            let r = assign_folds(&d, folds, seed);
            if with_moving < folds {
                prop_assert!(r.is_err());
                return Ok(());
            }
            let f = r.unwrap();
            prop_assert_eq!(&f, &assign_folds(&d, folds, seed).unwrap());
            let mut moving = vec![0usize; folds];
            let mut fold_of_scan = BTreeMap::new();
            for (p, &k) in d.patterns.iter().zip(&f) {
                prop_assert!(k < folds);
                // Every pattern of a scan is in the same fold.
                prop_assert_eq!(*fold_of_scan.entry(p.scan).or_insert(k), k);
                moving[k] += usize::from(p.moving);
            }
            let largest = spec.iter().map(|s| s.0).max().unwrap_or(0);
            let (lo, hi) = (moving.iter().min().unwrap(), moving.iter().max().unwrap());
            prop_assert!(hi - lo <= largest, "{moving:?}");
            prop_assert!(*lo > 0);
        }
    }
}
