//! Detection methods behind one trait: how a model is learned from labelled patterns and how
//! it scores a pattern. Every command (`paper`, `eval`, `detect`, `train`, `sweep`) learns and
//! classifies through [`Method`], so that methods are compared on the same patterns and folds.
//!
//! - [`qftr`]: the paper's quantified fuzzy temporal rules learned by its GA (the default).
//! - [`no_temporal`]: the same rules with the temporal part fixed to the current scan
//!   (`t_b = 1` only), which measures what the temporal quantifier adds.
//! - [`pnew_threshold`]: one threshold on the pattern's mean `P_new` of the current scan.
//! - [`geometric_rf`]: a random forest on the ROS leg detectors' cluster features
//!   (`geometric-rf`), and on those and `P_new` statistics (`geometric-rf-pnew`).
//!
//! - [`by_phase`]: a model per phase (driving, still) of one robot, any method.
//!
//! The model of every method is a [`KnowledgeBase`] ([`model`]) that names its method
//! ([`KnowledgeBase::method`]); a knowledge base file without the field is `qftr`.

pub mod by_phase;
pub mod geometric_rf;
pub mod model;
pub mod no_temporal;
pub mod pnew_threshold;
pub mod qftr;

pub use by_phase::{fit_by_phase, splits_by_phase};
pub use model::{DEFAULT_THRESHOLD, KnowledgeBase};

use crate::dataset::LabeledPattern;
use crate::learner::{IterStats, LearnerError, ValidGaParams};
use crate::pattern::Pattern;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The name of a method, as written on the command line and in model files.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum MethodName {
    /// The paper's rules (`qftr`).
    #[default]
    #[serde(rename = "qftr")]
    Qftr,
    /// One threshold on the mean `P_new` (`pnew-threshold`).
    #[serde(rename = "pnew-threshold")]
    PnewThreshold,
    /// The paper's rules on the current scan only (`qftr-no-temporal`).
    #[serde(rename = "qftr-no-temporal")]
    QftrNoTemporal,
    /// A random forest on the geometric cluster features (`geometric-rf`).
    #[serde(rename = "geometric-rf")]
    GeometricRf,
    /// The same forest with `P_new` statistics of the cluster's cells (`geometric-rf-pnew`).
    #[serde(rename = "geometric-rf-pnew")]
    GeometricRfPnew,
}

impl MethodName {
    /// Every method, in the order reports list them.
    pub const ALL: [MethodName; 5] = [
        MethodName::Qftr,
        MethodName::QftrNoTemporal,
        MethodName::PnewThreshold,
        MethodName::GeometricRf,
        MethodName::GeometricRfPnew,
    ];

    /// The name as written on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            MethodName::Qftr => "qftr",
            MethodName::PnewThreshold => "pnew-threshold",
            MethodName::QftrNoTemporal => "qftr-no-temporal",
            MethodName::GeometricRf => "geometric-rf",
            MethodName::GeometricRfPnew => "geometric-rf-pnew",
        }
    }

    /// `true` for the default method (model files leave the field out then).
    pub fn is_qftr(&self) -> bool {
        *self == MethodName::Qftr
    }

    /// The method's implementation.
    pub fn method(self) -> &'static dyn Method {
        match self {
            MethodName::Qftr => &qftr::Qftr,
            MethodName::PnewThreshold => &pnew_threshold::PnewThreshold,
            MethodName::QftrNoTemporal => &no_temporal::QftrNoTemporal,
            MethodName::GeometricRf => &geometric_rf::GeometricRf { pnew: false },
            MethodName::GeometricRfPnew => &geometric_rf::GeometricRf { pnew: true },
        }
    }
}

impl fmt::Display for MethodName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A method name that is not one of [`MethodName::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown method `{0}` (methods: qftr, qftr-no-temporal, pnew-threshold, geometric-rf, geometric-rf-pnew)"
)]
pub struct UnknownMethod(pub String);

impl FromStr for MethodName {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        MethodName::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| UnknownMethod(s.to_owned()))
    }
}

/// A detection method: learns a model on labelled patterns, scores a pattern with it.
pub trait Method: Sync {
    /// The method's name (recorded in the model).
    fn name(&self) -> MethodName;

    /// Learns a model on `train`. The GA's parameters drive the rule learners; the others use
    /// what applies (none, for a threshold). Deterministic in `seed`. `observer` is called
    /// after every GA iteration (never, for methods without iterations).
    fn fit(
        &self,
        train: &[&LabeledPattern],
        params: &ValidGaParams,
        seed: u64,
        observer: &mut dyn FnMut(&IterStats),
    ) -> Result<KnowledgeBase, LearnerError>;

    /// The score of `p` under `kb` (a moving object when at least `kb.threshold`) and the
    /// index of the rule that gave it, if any.
    fn score(&self, kb: &KnowledgeBase, p: &Pattern) -> (f32, Option<usize>);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for m in MethodName::ALL {
            assert_eq!(m.as_str().parse::<MethodName>(), Ok(m));
            assert_eq!(m.method().name(), m);
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(json, format!("\"{}\"", m.as_str()));
        }
        assert!("geometric".parse::<MethodName>().is_err());
    }

    #[test]
    fn model_files_record_their_method_and_old_files_read_as_qftr() {
        let old = r#"{"rules": [], "threshold": 0.5}"#;
        assert_eq!(
            KnowledgeBase::from_json(old).unwrap().method,
            MethodName::Qftr
        );
        // The default is left out, so a qftr file is what it was before the field.
        assert!(!KnowledgeBase::new(vec![]).to_json().contains("method"));
        let mut kb = KnowledgeBase::new(vec![]);
        kb.method = MethodName::PnewThreshold;
        kb.threshold = 0.25;
        let back = KnowledgeBase::from_json(&kb.to_json()).unwrap();
        assert_eq!(back, kb);
        assert!(kb.to_json().contains("\"method\": \"pnew-threshold\""));
    }
}
