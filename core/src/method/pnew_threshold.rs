//! `pnew-threshold`: the simplest use of the paper's occupancy cue. A pattern's score is the
//! mean of `P_new` (Eq. 2) over its cells in the current scan with no neighbours
//! (`n_neighbors = 0`, `t_b = 1`: `average_pnew` of Eq. 10), and one threshold, learned on the
//! training patterns, decides: a moving object when the score reaches it. The threshold
//! minimises the paper's error count `fp + fn` on training (ties: the larger threshold).

use super::{KnowledgeBase, Method, MethodName};
use crate::dataset::LabeledPattern;
use crate::learner::{IterStats, LearnerError, ValidGaParams};
use crate::pattern::Pattern;

/// One threshold on the mean `P_new`.
#[derive(Clone, Copy, Debug, Default)]
pub struct PnewThreshold;

/// Smallest threshold a model may hold (a knowledge base's threshold is in (0, 1]).
const MIN_THRESHOLD: f32 = 1e-6;

/// The pattern's score: mean `P_new` of its cells, current scan, `n_neighbors = 0`.
pub fn mean_pnew(p: &Pattern) -> f32 {
    p.summary(0, 1).average_pnew
}

/// The threshold on `(score, moving)` pairs that minimises `fp + fn` (a pattern is moving
/// when its score is at least the threshold); candidates are the midpoints between
/// consecutive distinct scores, and one above the largest. Ties keep the larger threshold.
/// Clamped into `(0, 1]`.
pub fn best_threshold(scored: &[(f32, bool)]) -> f32 {
    let mut s: Vec<(f32, bool)> = scored.to_vec();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    let positives = s.iter().filter(|x| x.1).count();
    // Threshold above everything: every moving pattern is a false negative.
    let mut best_err = positives;
    let mut best_t = 1.0f32;
    // Walk from the top: lowering the threshold below s[i] detects s[i..].
    let (mut tp, mut fp) = (0usize, 0usize);
    let mut i = s.len();
    while i > 0 {
        let v = s[i - 1].0;
        // Take in every pattern with score v.
        while i > 0 && s[i - 1].0 == v {
            if s[i - 1].1 {
                tp += 1;
            } else {
                fp += 1;
            }
            i -= 1;
        }
        let t = if i > 0 { (v + s[i - 1].0) / 2.0 } else { v };
        let err = fp + (positives - tp);
        if err < best_err {
            best_err = err;
            best_t = t;
        }
    }
    best_t.clamp(MIN_THRESHOLD, 1.0)
}

impl Method for PnewThreshold {
    fn name(&self) -> MethodName {
        MethodName::PnewThreshold
    }

    fn fit(
        &self,
        train: &[&LabeledPattern],
        _params: &ValidGaParams,
        _seed: u64,
        _observer: &mut dyn FnMut(&IterStats),
    ) -> Result<KnowledgeBase, LearnerError> {
        let moving = train.iter().filter(|l| l.moving).count();
        if moving == 0 {
            return Err(LearnerError::NoExamples {
                patterns: train.len(),
            });
        }
        let scored: Vec<(f32, bool)> = train
            .iter()
            .map(|l| (mean_pnew(&l.pattern), l.moving))
            .collect();
        let mut kb = KnowledgeBase::new(Vec::new());
        kb.threshold = best_threshold(&scored);
        kb.method = MethodName::PnewThreshold;
        Ok(kb)
    }

    fn score(&self, _kb: &KnowledgeBase, p: &Pattern) -> (f32, Option<usize>) {
        (mean_pnew(p), Some(0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_by_hand() {
        // Sorted: 0.1 s, 0.2 s, 0.35 m, 0.4 m, 0.5 s, 0.8 m, 0.9 m. Errors (fp + fn) of the
        // midpoints from the top: 0.85: 3, 0.65: 2, 0.45: 3, 0.375: 2, 0.275: 1, 0.15: 2.
        let d = [
            (0.5, false),
            (0.1, false),
            (0.9, true),
            (0.4, true),
            (0.35, true),
            (0.2, false),
            (0.8, true),
        ];
        assert!((best_threshold(&d) - 0.275).abs() < 1e-6);
        // A tie (0.65 and 0.3 err once each) keeps the larger threshold.
        let tie = [
            (0.1, false),
            (0.2, false),
            (0.4, true),
            (0.5, false),
            (0.8, true),
            (0.9, true),
        ];
        assert!((best_threshold(&tie) - 0.65).abs() < 1e-6);
        // Separable: the midpoint of the boundary.
        assert!((best_threshold(&[(0.2, false), (0.6, true)]) - 0.4).abs() < 1e-6);
        // All moving at 0: clamped above 0.
        assert_eq!(best_threshold(&[(0.0, true)]), MIN_THRESHOLD);
        // Nothing moving: above everything.
        assert_eq!(best_threshold(&[(0.3, false)]), 1.0);
    }
}
