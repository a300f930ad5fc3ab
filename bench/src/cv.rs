//! k-fold cross-validation of the learner (Sec. V): folds over scans (see [`crate::folds`]),
//! one GA run per fold on the other folds, Table I figures on training and test, detection
//! metrics with true negatives on the test fold, and the test DOFs for precision-recall.

use crate::folds::FoldError;
use crate::protocol::{Split, shuffled_splits};
use crate::report::{DetectionFigures, Examples, Figures, FoldReport, PrPoint};
use qftr_core::dataset::{Dataset, LabeledPattern};
use qftr_core::learner::{IterStats, LearnerError, ValidGaParams};
use qftr_core::method::KnowledgeBase;
use qftr_core::method::MethodName;
use qftr_core::metrics::{Detection, TableFigures, detection, table_figures};
use rayon::prelude::*;
use std::time::Instant;
use thiserror::Error;

/// Why a cross-validation could not run.
#[derive(Debug, Error)]
pub enum CvError {
    /// The folds could not be made.
    #[error(transparent)]
    Folds(#[from] FoldError),
    /// The learner refused a fold.
    #[error("fold {fold}: {source}")]
    Learner {
        /// The fold.
        fold: usize,
        /// Why.
        #[source]
        source: LearnerError,
    },
}

/// One fold's outcome.
#[derive(Clone, Debug)]
pub struct FoldResult {
    /// Fold index, from 0.
    pub fold: usize,
    /// The knowledge base learned on the other folds.
    pub kb: KnowledgeBase,
    /// Table I figures on the training folds.
    pub train: TableFigures,
    /// Table I figures on the test fold.
    pub test: TableFigures,
    /// Detection counts on the test fold.
    pub detection: Detection,
    /// Patterns of the training set (moving, static).
    pub train_patterns: Examples,
    /// Patterns of the test set (moving, static).
    pub test_patterns: Examples,
    /// The best DOF and the label of every test pattern (for precision-recall).
    pub test_dofs: Vec<(f32, bool)>,
    /// Seconds the GA took.
    pub learn_s: f64,
}

/// The outcome of a cross-validation.
#[derive(Clone, Debug)]
pub struct CvResult {
    /// Each fold, in order.
    pub folds: Vec<FoldResult>,
}

/// Seed of fold `fold`'s GA, derived from the run's seed (SplitMix64 of both).
pub fn fold_seed(seed: u64, fold: usize) -> u64 {
    let mut z = seed ^ (fold as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Moving and static counts of `data`.
pub fn examples_of(data: &[&LabeledPattern]) -> Examples {
    let moving = data.iter().filter(|p| p.moving).count();
    Examples {
        moving,
        static_: data.len() - moving,
    }
}

/// The Table I figures in the report's type.
pub fn figures(t: &TableFigures) -> Figures {
    Figures {
        rules: t.rules,
        fp: t.fp,
        fn_: t.fn_,
        n_ex: t.n_ex,
        percent_correct: t.percent_correct,
    }
}

/// The detection counts in the report's type.
pub fn detection_figures(d: &Detection) -> DetectionFigures {
    DetectionFigures::from_counts(d.tp, d.fp, d.fn_, d.tn)
}

/// The best DOF of `kb` on every pattern with its label (in parallel, data order).
pub fn dofs(kb: &KnowledgeBase, data: &[&LabeledPattern]) -> Vec<(f32, bool)> {
    data.par_iter()
        .map(|p| (kb.best(&p.pattern).0, p.moving))
        .collect()
}

/// Thresholds of the precision-recall curve: any DOF above 0 (1e-6), then 0.05, 0.10, ...,
/// 1.00. Learned labels are steep (`prec` 0.01), so most DOFs are 0 or 1 and the curve has few
/// distinct points.
pub fn pr_thresholds() -> Vec<f32> {
    std::iter::once(1e-6)
        .chain((1..=20).map(|i| i as f32 / 20.0))
        .collect()
}

/// Precision-recall over `thresholds` from `(dof, moving)` pairs (moving when
/// `dof >= threshold`).
pub fn pr_curve(dofs: &[(f32, bool)], thresholds: &[f32]) -> Vec<PrPoint> {
    thresholds
        .iter()
        .map(|&t| {
            let (mut tp, mut fp, mut fn_, mut tn) = (0, 0, 0, 0);
            for &(d, moving) in dofs {
                match (moving, d >= t) {
                    (true, true) => tp += 1,
                    (false, true) => fp += 1,
                    (true, false) => fn_ += 1,
                    (false, false) => tn += 1,
                }
            }
            let f = DetectionFigures::from_counts(tp, fp, fn_, tn);
            PrPoint {
                threshold: t,
                precision: f.precision,
                recall: f.recall,
            }
        })
        .collect()
}

/// Runs a `folds`-fold cross-validation of the GA on `data`. `observer(fold, stats)` is
/// called after every GA iteration. Deterministic in `seed` (folds from `seed`, fold `k`'s
/// GA from [`fold_seed`]).
pub fn cross_validate(
    data: &Dataset,
    folds: usize,
    params: &ValidGaParams,
    seed: u64,
    observer: &mut dyn FnMut(usize, &IterStats),
) -> Result<CvResult, CvError> {
    let splits = shuffled_splits(data, folds, seed)?;
    cross_validate_splits(data, &splits, MethodName::Qftr, params, seed, observer)
}

/// Learns `method` on the training part of each split and tests it on the test part (fold
/// `k`'s learner seeded with [`fold_seed`]`(seed, k)`). `observer(fold, stats)` is called after
/// every GA iteration.
pub fn cross_validate_splits(
    data: &Dataset,
    splits: &[Split],
    method: MethodName,
    params: &ValidGaParams,
    seed: u64,
    observer: &mut dyn FnMut(usize, &IterStats),
) -> Result<CvResult, CvError> {
    let mut out = Vec::with_capacity(splits.len());
    for (k, split) in splits.iter().enumerate() {
        let train = Split::pick(data, &split.train);
        let test = Split::pick(data, &split.test);
        let t0 = Instant::now();
        let kb = qftr_core::method::fit_by_phase(
            method.method(),
            &train,
            params,
            fold_seed(seed, k),
            &mut |s| observer(k, s),
        )
        .map_err(|source| CvError::Learner { fold: k, source })?;
        let learn_s = t0.elapsed().as_secs_f64();
        out.push(FoldResult {
            fold: k,
            train: table_figures(&kb, &train),
            test: table_figures(&kb, &test),
            detection: detection(&kb, &test),
            train_patterns: examples_of(&train),
            test_patterns: examples_of(&test),
            test_dofs: dofs(&kb, &test),
            kb,
            learn_s,
        });
    }
    Ok(CvResult { folds: out })
}

impl CvResult {
    /// The folds as report entries (rules as the paper's sentences).
    pub fn fold_reports(&self) -> Vec<FoldReport> {
        self.folds
            .iter()
            .map(|f| FoldReport {
                fold: f.fold,
                train: figures(&f.train),
                test: figures(&f.test),
                test_detection: detection_figures(&f.detection),
                patterns: Examples {
                    moving: f.train_patterns.moving + f.test_patterns.moving,
                    static_: f.train_patterns.static_ + f.test_patterns.static_,
                },
                rules: f.kb.rules.iter().map(|r| r.to_string()).collect(),
                learn_s: f.learn_s,
            })
            .collect()
    }

    /// Precision-recall over `thresholds`, test folds merged.
    pub fn pr_curve(&self, thresholds: &[f32]) -> Vec<PrPoint> {
        let all: Vec<(f32, bool)> = self
            .folds
            .iter()
            .flat_map(|f| f.test_dofs.iter().copied())
            .collect();
        pr_curve(&all, thresholds)
    }

    /// Detection counts of the test folds, merged.
    pub fn test_detection(&self) -> Detection {
        let mut d = Detection::default();
        for f in &self.folds {
            d.merge(&f.detection);
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pr_curve_by_hand() {
        let d = [
            (0.9, true),
            (0.6, true),
            (0.4, true),
            (0.7, false),
            (0.1, false),
        ];
        let c = pr_curve(&d, &[0.5, 0.8]);
        // 0.5: tp 2 (0.9, 0.6), fp 1 (0.7), fn 1 (0.4).
        assert!((c[0].precision - 2.0 / 3.0).abs() < 1e-12);
        assert!((c[0].recall - 2.0 / 3.0).abs() < 1e-12);
        // 0.8: tp 1, fp 0, fn 2.
        assert_eq!(c[1].precision, 1.0);
        assert!((c[1].recall - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn fold_seeds_differ_and_repeat() {
        assert_eq!(fold_seed(1, 0), fold_seed(1, 0));
        assert_ne!(fold_seed(1, 0), fold_seed(1, 1));
        assert_ne!(fold_seed(1, 0), fold_seed(2, 0));
    }

    #[test]
    fn synthetic_cross_validation_is_deterministic_and_consistent() {
        use qftr_core::learner::GaParams;
        use qftr_core::learner::synthetic::{SyntheticSpec, synthetic};
        let spec = SyntheticSpec {
            moving: 120,
            statics: 480,
            cells: 4,
            ..Default::default()
        };
        let data = Dataset {
            patterns: synthetic(&spec, 3),
        };
        let params = GaParams {
            max_iterations: 4,
            pop_size: 12,
            ..Default::default()
        }
        .check()
        .unwrap();
        let mut calls = 0;
        let a = cross_validate(&data, 3, &params, 5, &mut |_, _| calls += 1).unwrap();
        assert_eq!(calls, 3 * 4);
        let b = cross_validate(&data, 3, &params, 5, &mut |_, _| {}).unwrap();
        assert_eq!(a.folds.len(), 3);
        let mut test_moving = 0;
        for (fa, fb) in a.folds.iter().zip(&b.folds) {
            assert_eq!(fa.kb, fb.kb);
            assert_eq!(fa.test, fb.test);
            // Every pattern is in exactly one of training and test.
            assert_eq!(
                fa.train_patterns.moving + fa.test_patterns.moving,
                spec.moving
            );
            assert_eq!(fa.test.n_ex, fa.test_patterns.moving);
            let d = fa.detection;
            assert_eq!(d.tp + d.fn_, fa.test.n_ex);
            assert_eq!(d.fp, fa.test.fp);
            assert_eq!(
                fa.test_dofs.len(),
                fa.test_patterns.moving + fa.test_patterns.static_
            );
            test_moving += fa.test_patterns.moving;
        }
        assert_eq!(test_moving, spec.moving);
        // The synthetic set is learnable: better than always saying "static".
        let pc: f64 = a.folds.iter().map(|f| f.test.percent_correct).sum::<f64>() / 3.0;
        assert!(pc > 50.0, "{pc}");
        let reports = a.fold_reports();
        assert_eq!(reports[0].rules.len(), a.folds[0].kb.rules.len());
        let pr = a.pr_curve(&pr_thresholds());
        assert_eq!(pr.len(), 21);
    }
}
