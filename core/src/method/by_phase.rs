//! One knowledge base for a robot that drives and stands still: a model learned on the
//! patterns seen while driving and, beside it, one learned on those seen while the robot was
//! still ([`crate::pattern::Pattern::still`], by `PerceptionParams::still_m`). A still scanner
//! sees no surface for the first time unless what hid it moved, so the newness of its patterns
//! reads differently (`unseen_not_free` does not apply) and gets its own rules.

use super::{KnowledgeBase, Method};
use crate::dataset::LabeledPattern;
use crate::learner::{IterStats, LearnerError, ValidGaParams};

/// The fewest moving and the fewest static examples each phase needs for its own model;
/// with fewer, one model is learned on every pattern.
pub const MIN_PHASE_EXAMPLES: usize = 20;

/// Whether `train` holds enough patterns of both phases, each with both classes
/// ([`MIN_PHASE_EXAMPLES`]), for a model per phase.
pub fn splits_by_phase(train: &[&LabeledPattern]) -> bool {
    let enough = |still: bool| {
        let part = || train.iter().filter(move |p| p.pattern.still == still);
        part().filter(|p| p.moving).count() >= MIN_PHASE_EXAMPLES
            && part().filter(|p| !p.moving).count() >= MIN_PHASE_EXAMPLES
    };
    enough(true) && enough(false)
}

/// Learns `method` on `train`: when [`splits_by_phase`], a model on the patterns seen while
/// driving with [`KnowledgeBase::still`] learned on the still ones (same GA parameters and
/// seed; `observer` sees both runs, driving first); otherwise one model on all of them.
pub fn fit_by_phase(
    method: &dyn Method,
    train: &[&LabeledPattern],
    params: &ValidGaParams,
    seed: u64,
    observer: &mut dyn FnMut(&IterStats),
) -> Result<KnowledgeBase, LearnerError> {
    if !splits_by_phase(train) {
        return method.fit(train, params, seed, observer);
    }
    let (still, driving): (Vec<&LabeledPattern>, Vec<&LabeledPattern>) =
        train.iter().partition(|p| p.pattern.still);
    let mut kb = method.fit(&driving, params, seed, observer)?;
    let still_kb = method.fit(&still, params, seed, observer)?;
    kb.still = Some(Box::new(still_kb));
    Ok(kb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learner::GaParams;
    use crate::learner::synthetic::{SyntheticSpec, synthetic};
    use crate::method::MethodName;

    fn small(moving: usize, statics: usize, still: bool, seed: u64) -> Vec<LabeledPattern> {
        let spec = SyntheticSpec {
            moving,
            statics,
            ..SyntheticSpec::default()
        };
        let mut data = synthetic(&spec, seed);
        data.iter_mut().for_each(|p| p.pattern.still = still);
        data
    }

    #[test]
    fn each_phase_with_enough_examples_gets_its_own_model() {
        let params = GaParams {
            max_iterations: 3,
            pop_size: 10,
            ..GaParams::default()
        }
        .check()
        .unwrap();
        let method = MethodName::Qftr.method();
        let driving = small(60, 200, false, 1);
        let still = small(40, 150, true, 2);
        let all: Vec<&LabeledPattern> = driving.iter().chain(&still).collect();
        assert!(splits_by_phase(&all));
        let mut iterations = 0;
        let kb = fit_by_phase(method, &all, &params, 7, &mut |_| iterations += 1).unwrap();
        assert_eq!(iterations, 6, "two GA runs of 3 iterations");
        // The same models as learning each phase on its own, with the same seed.
        let alone = |d: &[LabeledPattern]| {
            let refs: Vec<&LabeledPattern> = d.iter().collect();
            method.fit(&refs, &params, 7, &mut |_| {}).unwrap()
        };
        let still_kb = kb.still.as_deref().expect("a still model").clone();
        assert_eq!(still_kb, alone(&still));
        assert_eq!(KnowledgeBase { still: None, ..kb }, alone(&driving));

        // 19 still moving examples are too few: one model on everything, as before.
        let few = small(MIN_PHASE_EXAMPLES - 1, 150, true, 3);
        let all: Vec<&LabeledPattern> = driving.iter().chain(&few).collect();
        assert!(!splits_by_phase(&all));
        let kb = fit_by_phase(method, &all, &params, 7, &mut |_| {}).unwrap();
        assert!(kb.still.is_none());
        assert_eq!(kb, method.fit(&all, &params, 7, &mut |_| {}).unwrap());
    }
}
