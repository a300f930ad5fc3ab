//! Table I figures and detection metrics (issue 6).
//!
//! - [`table_figures`]: the paper's Table I row for one fold: rules, crisp fp and fn, and
//!   `% correct = 100 (1 - (fp + fn) / n_ex)` ([`percent_correct`]).
//! - [`detection`]: tp / fp / fn / tn over every pattern, with precision, recall and F1
//!   (the true negatives the paper could not count).
//! - [`mean_sd`]: mean and sample standard deviation over folds.
//! - [`pr_curve`]: precision and recall as the classification threshold varies.
//!
//! A pattern is classified as a moving object when the knowledge base's best DOF is at least
//! its threshold ([`KnowledgeBase::is_moving`]).

use crate::dataset::LabeledPattern;
use crate::method::KnowledgeBase;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The Table I figures of a knowledge base on one fold (training or test).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableFigures {
    /// Rules in the knowledge base.
    pub rules: usize,
    /// Static patterns classified as moving objects.
    pub fp: usize,
    /// Moving-object examples not classified as moving objects.
    pub fn_: usize,
    /// Moving-object examples of the fold (`n_ex`).
    pub n_ex: usize,
    /// `100 (1 - (fp + fn) / n_ex)`, see [`percent_correct`].
    pub percent_correct: f64,
}

/// The paper's "% correct" (paper-notes.md, "Table I arithmetic"):
/// `100 (1 - (fp + fn) / n_ex)`. Works on fold averages too (246.4 examples, fp 2.2,
/// fn 7.4 => 96.10). With no example (`n_ex <= 0`) it is 100 when `fp + fn` is 0, else 0.
pub fn percent_correct(fp: f64, fn_: f64, n_ex: f64) -> f64 {
    if n_ex > 0.0 {
        100.0 * (1.0 - (fp + fn_) / n_ex)
    } else if fp + fn_ == 0.0 {
        100.0
    } else {
        0.0
    }
}

/// The best DOF of `kb` on every pattern, in data order (evaluated in parallel; each value
/// depends on its pattern only, so the result does not depend on the thread count).
fn best_dofs(kb: &KnowledgeBase, data: &[&LabeledPattern]) -> Vec<f32> {
    data.par_iter().map(|p| kb.best(&p.pattern).0).collect()
}

/// Table I figures of `kb` on `data` (crisp counts with `kb`'s threshold).
pub fn table_figures(kb: &KnowledgeBase, data: &[&LabeledPattern]) -> TableFigures {
    let d = detection(kb, data);
    let n_ex = d.tp + d.fn_;
    TableFigures {
        rules: kb.rules.len(),
        fp: d.fp,
        fn_: d.fn_,
        n_ex,
        percent_correct: percent_correct(d.fp as f64, d.fn_ as f64, n_ex as f64),
    }
}

/// Confusion counts over patterns (moving object = positive).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// Moving objects classified as moving.
    pub tp: usize,
    /// Static patterns classified as moving.
    pub fp: usize,
    /// Moving objects classified as static.
    pub fn_: usize,
    /// Static patterns classified as static.
    pub tn: usize,
}

impl Detection {
    /// `tp / (tp + fp)`; 0 when nothing was detected.
    pub fn precision(&self) -> f64 {
        ratio(self.tp, self.tp + self.fp)
    }

    /// `tp / (tp + fn)`; 0 when there is no moving object.
    pub fn recall(&self) -> f64 {
        ratio(self.tp, self.tp + self.fn_)
    }

    /// Harmonic mean of precision and recall; 0 when both are 0.
    pub fn f1(&self) -> f64 {
        let (p, r) = (self.precision(), self.recall());
        if p + r > 0.0 {
            2.0 * p * r / (p + r)
        } else {
            0.0
        }
    }

    /// Adds `other`'s counts to these (pooling folds).
    pub fn merge(&mut self, other: &Detection) {
        self.tp += other.tp;
        self.fp += other.fp;
        self.fn_ += other.fn_;
        self.tn += other.tn;
    }

    /// Counts one pattern with ground truth `moving` and decision `detected`.
    fn count(&mut self, moving: bool, detected: bool) {
        match (moving, detected) {
            (true, true) => self.tp += 1,
            (false, true) => self.fp += 1,
            (true, false) => self.fn_ += 1,
            (false, false) => self.tn += 1,
        }
    }
}

fn ratio(num: usize, den: usize) -> f64 {
    if den == 0 {
        0.0
    } else {
        num as f64 / den as f64
    }
}

/// Detection counts of `kb` (with its threshold) over every pattern of `data`.
pub fn detection(kb: &KnowledgeBase, data: &[&LabeledPattern]) -> Detection {
    let dofs = best_dofs(kb, data);
    let mut d = Detection::default();
    for (p, dof) in data.iter().zip(dofs) {
        d.count(p.moving, dof >= kb.threshold_for(&p.pattern));
    }
    d
}

/// A mean and a sample standard deviation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanSd {
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (divides by `n - 1`).
    pub sd: f64,
}

/// Mean and sample standard deviation (`n - 1`) of `xs`; one value => sd 0; no value =>
/// mean 0 and sd 0.
pub fn mean_sd(xs: &[f64]) -> MeanSd {
    if xs.is_empty() {
        return MeanSd { mean: 0.0, sd: 0.0 };
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let sd = if xs.len() < 2 {
        0.0
    } else {
        (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    };
    MeanSd { mean, sd }
}

/// Precision and recall of `kb` over `data` for each classification threshold (a pattern is
/// moving when its best DOF is `>= threshold`): `(threshold, precision, recall)` in the order
/// of `thresholds`. The DOFs are computed once.
pub fn pr_curve(
    kb: &KnowledgeBase,
    data: &[&LabeledPattern],
    thresholds: &[f32],
) -> Vec<(f32, f64, f64)> {
    let dofs = best_dofs(kb, data);
    thresholds
        .iter()
        .map(|&t| {
            let mut d = Detection::default();
            for (p, &dof) in data.iter().zip(&dofs) {
                d.count(p.moving, dof >= t);
            }
            (t, d.precision(), d.recall())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The GA (Fig. 7) learns a synthetic data set: 30 iterations, each observed, and its
    /// knowledge base scores above 95 % on the training set and on a fresh one.
    #[test]
    fn learns_a_synthetic_data_set() {
        use crate::learner::synthetic::{SyntheticSpec, synthetic};
        use crate::learner::{GaParams, learn};
        let spec = SyntheticSpec {
            moving: 300,
            statics: 1200,
            ..SyntheticSpec::default()
        };
        let train = synthetic(&spec, 1);
        let test = synthetic(&spec, 2);
        let train: Vec<&LabeledPattern> = train.iter().collect();
        let test: Vec<&LabeledPattern> = test.iter().collect();
        let params = GaParams {
            max_iterations: 30,
            ..GaParams::default()
        }
        .check()
        .unwrap();
        let mut seen = Vec::new();
        let kb = KnowledgeBase::from(
            learn(&train, &params, 5, &mut |s| seen.push(s.iteration)).unwrap(),
        );
        assert_eq!(seen, (1..=30).collect::<Vec<_>>());
        assert!(!kb.rules.is_empty());
        for data in [&train, &test] {
            let t = table_figures(&kb, data);
            let d = detection(&kb, data);
            let accuracy = (d.tp + d.tn) as f64 / data.len() as f64;
            assert!(t.percent_correct > 95.0, "{t:?} {d:?}");
            assert!(accuracy > 0.95, "{d:?}");
        }
    }

    #[test]
    fn table1_arithmetic_reproduces_the_papers_row() {
        // Test fold: 246.4 examples, fp 2.2, fn 7.4 => 96.10 %.
        let test = percent_correct(2.2, 7.4, 246.4);
        assert!((test - 96.10).abs() < 0.005, "{test}");
        // Training fold: 985.6 examples, fp 11.4, fn 19.6 => 96.85 %.
        let train = percent_correct(11.4, 19.6, 985.6);
        assert!((train - 96.85).abs() < 0.005, "{train}");
        assert_eq!(percent_correct(0.0, 0.0, 0.0), 100.0);
        assert_eq!(percent_correct(1.0, 0.0, 0.0), 0.0);
    }

    #[test]
    fn precision_recall_f1_by_hand() {
        let d = Detection {
            tp: 8,
            fp: 2,
            fn_: 4,
            tn: 86,
        };
        assert!((d.precision() - 0.8).abs() < 1e-12);
        assert!((d.recall() - 2.0 / 3.0).abs() < 1e-12);
        // 2 * 0.8 * 2/3 / (0.8 + 2/3) = (16/15) / (22/15) = 8/11.
        assert!((d.f1() - 8.0 / 11.0).abs() < 1e-12);
        let mut m = d;
        m.merge(&Detection {
            tp: 1,
            fp: 1,
            fn_: 1,
            tn: 1,
        });
        assert_eq!(
            m,
            Detection {
                tp: 9,
                fp: 3,
                fn_: 5,
                tn: 87
            }
        );
        let none = Detection::default();
        assert_eq!(
            (none.precision(), none.recall(), none.f1()),
            (0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn mean_sd_is_the_sample_sd() {
        // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, squared deviations sum 32, sample var 32/7.
        let m = mean_sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert!((m.mean - 5.0).abs() < 1e-12);
        assert!((m.sd - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(mean_sd(&[3.5]), MeanSd { mean: 3.5, sd: 0.0 });
        assert_eq!(mean_sd(&[]), MeanSd { mean: 0.0, sd: 0.0 });
    }

    use crate::fuzzy::Trapezoid;
    use crate::pattern::Pattern;
    use crate::qftp::{Persistence, Qftp};
    use crate::rule::Rule;
    use proptest::prelude::*;

    /// A pattern whose P_new values are all 1: under [`gap_rule`] its DOF is its gap.
    fn lp(gap: f32, beams: u32, moving: bool) -> LabeledPattern {
        LabeledPattern {
            pattern: Pattern {
                still: false,
                gap,
                beams,
                beam_ids: Vec::new(),
                n_cells: 2,
                t_before: 2,
                n_max: 0,
                instants: 2,
                p_new: vec![1.0; 4],
                laser: 0,
                laser_xy: [0.0, 0.0],
                odom_xy: [0.0, 0.0],
                shape: Default::default(),
            },
            moving,
            scan: 0,
        }
    }

    /// mu_big_gap(x) = x on [0, 1] (the label <0, 1, 4, 4>), beams >= 2, QFTP fulfilled by
    /// all-ones P_new: DOF = gap.
    fn gap_rule() -> KnowledgeBase {
        let sh = |b: f32, prec: f32, max: f32| Trapezoid::right_shoulder(b, prec, max).unwrap();
        KnowledgeBase::new(vec![Rule {
            big_gap: Trapezoid::new(0.0, 1.0, 4.0, 4.0).unwrap(),
            n_neighbors: 0,
            qftp: Qftp {
                high_new: sh(0.5, 0.01, 1.0),
                q_s: sh(0.5, 0.01, 1.0),
                s_t: Trapezoid::new(0.0, 1.0, 2.0, 3.0).unwrap(),
                q_t: sh(0.5, 0.01, 1.0),
                persistence: Persistence::PartialPersistence,
            },
            high_beams: sh(2.0, 1.0, 30.0),
            leg_width: None,
        }])
    }

    fn data() -> Vec<LabeledPattern> {
        vec![
            lp(1.0, 4, true),   // DOF 1
            lp(0.5, 4, true),   // 0.5
            lp(0.25, 4, true),  // 0.25
            lp(0.75, 4, false), // 0.75
            lp(0.75, 1, false), // 0 (one beam)
            lp(0.5, 4, false),  // 0.5
        ]
    }

    #[test]
    fn counts_by_hand_with_threshold_half() {
        let kb = gap_rule();
        let data = data();
        let refs: Vec<&LabeledPattern> = data.iter().collect();
        for (p, dof) in data.iter().zip([1.0, 0.5, 0.25, 0.75, 0.0, 0.5]) {
            assert!((kb.best(&p.pattern).0 - dof).abs() < 1e-6);
        }
        let d = detection(&kb, &refs);
        assert_eq!(
            d,
            Detection {
                tp: 2,
                fp: 2,
                fn_: 1,
                tn: 1
            }
        );
        let t = table_figures(&kb, &refs);
        assert_eq!((t.rules, t.fp, t.fn_, t.n_ex), (1, 2, 1, 3));
        assert!((t.percent_correct - 0.0).abs() < 1e-12);
        // Only the first three patterns: fp 0, fn 1 of 3 => 66.67 %.
        let t = table_figures(&kb, &refs[..3]);
        assert!((t.percent_correct - 200.0 / 3.0).abs() < 1e-9);
    }

    #[test]
    fn pr_curve_by_hand() {
        let kb = gap_rule();
        let data = data();
        let refs: Vec<&LabeledPattern> = data.iter().collect();
        let curve = pr_curve(&kb, &refs, &[0.1, 0.5, 0.9]);
        // 0.1: tp 3, fp 2 => p 3/5, r 1. 0.5: tp 2, fp 2 => 1/2, 2/3. 0.9: tp 1, fp 0 => 1, 1/3.
        let expected = [
            (0.1, 0.6, 1.0),
            (0.5, 0.5, 2.0 / 3.0),
            (0.9, 1.0, 1.0 / 3.0),
        ];
        assert_eq!(curve.len(), 3);
        for ((t, p, r), (et, ep, er)) in curve.into_iter().zip(expected) {
            assert_eq!(t, et);
            assert!(
                (p - ep).abs() < 1e-12 && (r - er).abs() < 1e-12,
                "{t}: {p} {r}"
            );
        }
    }

    proptest! {
        #[test]
        fn detection_partitions_the_patterns(
            gaps in proptest::collection::vec((0.0f32..2.0, 1u32..6, any::<bool>()), 0..40),
            threshold in 0.05f32..1.0,
        ) {
            let data: Vec<LabeledPattern> =
                gaps.iter().map(|&(g, b, m)| lp(g, b, m)).collect();
            let refs: Vec<&LabeledPattern> = data.iter().collect();
            let mut kb = gap_rule();
            kb.threshold = threshold;
            let d = detection(&kb, &refs);
            prop_assert_eq!(d.tp + d.fp + d.fn_ + d.tn, data.len());
            prop_assert_eq!(d.tp + d.fn_, data.iter().filter(|p| p.moving).count());
            let t = table_figures(&kb, &refs);
            prop_assert_eq!((t.fp, t.fn_), (d.fp, d.fn_));
            for x in [d.precision(), d.recall(), d.f1()] {
                prop_assert!((0.0..=1.0).contains(&x));
            }
            // Recall never grows with the threshold.
            let curve = pr_curve(&kb, &refs, &[0.1, 0.4, 0.7, 1.0]);
            prop_assert!(curve.windows(2).all(|w| w[0].2 >= w[1].2));
        }

        #[test]
        fn mean_sd_is_shift_invariant(
            xs in proptest::collection::vec(-1e3f64..1e3, 1..20),
            shift in -1e3f64..1e3,
        ) {
            let m = mean_sd(&xs);
            let shifted: Vec<f64> = xs.iter().map(|x| x + shift).collect();
            let s = mean_sd(&shifted);
            prop_assert!(m.sd >= 0.0);
            prop_assert!((s.mean - m.mean - shift).abs() < 1e-6);
            prop_assert!((s.sd - m.sd).abs() < 1e-6);
        }
    }
}
