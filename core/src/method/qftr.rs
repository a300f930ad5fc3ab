//! `qftr`: the paper's method. Quantified fuzzy temporal rules (Fig. 4) learned by the
//! cooperative-competitive GA (Sec. IV); a pattern is a moving object when the best DOF of the
//! rules reaches the threshold.

use super::{KnowledgeBase, Method, MethodName};
use crate::dataset::LabeledPattern;
use crate::learner::{IterStats, LearnerError, ValidGaParams, learn};
use crate::pattern::Pattern;

/// The paper's rules and GA.
#[derive(Clone, Copy, Debug, Default)]
pub struct Qftr;

impl Method for Qftr {
    fn name(&self) -> MethodName {
        MethodName::Qftr
    }

    fn fit(
        &self,
        train: &[&LabeledPattern],
        params: &ValidGaParams,
        seed: u64,
        observer: &mut dyn FnMut(&IterStats),
    ) -> Result<KnowledgeBase, LearnerError> {
        learn(train, params, seed, observer).map(KnowledgeBase::from)
    }

    fn score(&self, kb: &KnowledgeBase, p: &Pattern) -> (f32, Option<usize>) {
        kb.best_rule(p, |r, p| r.dof(p))
    }
}
